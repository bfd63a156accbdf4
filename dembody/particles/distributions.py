"""Particle size distributions: fixed, uniform in diameter, sieve table by mass fraction."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SizeFixed:
    """All particles of one diameter [m]."""

    diameter: float

    def sample(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """`count` diameters [m]."""
        return np.full(count, self.diameter)

    def mean_volume(self) -> float:
        """Mean particle volume [m^3]."""
        return np.pi / 6.0 * self.diameter ** 3

    @property
    def max_diameter(self) -> float:
        """Largest diameter [m]."""
        return self.diameter

    @property
    def min_diameter(self) -> float:
        """Smallest diameter [m]."""
        return self.diameter


@dataclass(frozen=True)
class SizeUniform:
    """Diameters uniformly distributed (by number) in [min_diameter, max_diameter] [m]."""

    min_diameter: float
    max_diameter: float

    def sample(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """`count` diameters [m]."""
        return rng.uniform(self.min_diameter, self.max_diameter, count)

    def mean_volume(self) -> float:
        """Mean particle volume [m^3]: pi/6 E[d^3] for d uniform."""
        a, b = self.min_diameter, self.max_diameter
        if b == a:
            return np.pi / 6.0 * a ** 3
        return np.pi / 6.0 * (b ** 4 - a ** 4) / (4.0 * (b - a))


@dataclass(frozen=True)
class SizeSieve:
    """Sieve table: classes (lower diameter [m], upper diameter [m], mass fraction); uniform by number
    inside a class. Mass fractions are normalised to sum 1."""

    classes: tuple[tuple[float, float, float], ...]

    def _number_weights(self) -> np.ndarray:
        # Number fraction of a class = its mass fraction / mean particle volume of the class.
        w = np.array([frac / SizeUniform(lo, hi).mean_volume() for lo, hi, frac in self.classes])
        return w / w.sum()

    def sample(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """`count` diameters [m]."""
        which = rng.choice(len(self.classes), size=count, p=self._number_weights())
        lo = np.array([c[0] for c in self.classes])[which]
        hi = np.array([c[1] for c in self.classes])[which]
        return lo + (hi - lo) * rng.random(count)

    def mean_volume(self) -> float:
        """Mean particle volume [m^3] by number."""
        w = self._number_weights()
        return float(sum(wk * SizeUniform(lo, hi).mean_volume() for wk, (lo, hi, _) in zip(w, self.classes)))

    @property
    def max_diameter(self) -> float:
        """Largest diameter [m]."""
        return max(c[1] for c in self.classes)

    @property
    def min_diameter(self) -> float:
        """Smallest diameter [m]."""
        return min(c[0] for c in self.classes)


SizeDistribution = SizeFixed | SizeUniform | SizeSieve

"""Multisphere grain templates (issue 20): member spheres fixed in a body frame, and the mass
properties of their union.

A `Template` holds sphere centres [m] (body frame) and radii [m]. Its spheres must form one connected
cluster (each touching or overlapping another, else the grain falls apart). `mass_properties`
integrates the density over the union of the spheres:

- non-overlapping members (touching at most): exact, the spheres' own mass and inertia moved to the
  common centre of mass (parallel axes);
- overlapping members: a quasi-Monte-Carlo volume integral (scrambled Sobol points in the bounding
  box, `scipy.stats.qmc`) of 1, x and x x^T over the union, the sample count doubled until the volume
  and the principal moments change by less than `rel_tol` between two doublings (the convergence
  check; the result states the samples and the last change).

The principal frame (eigenvectors, right-handed) and moments come with the result; a grain is then
a rigid body of `dembody.physics.rigid_body`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

TOUCH_TOL = 1e-9          # relative: spheres closer than (r_i + r_j)(1 + TOUCH_TOL) touch
QMC_START = 2 ** 14       # Sobol points in the first estimate
QMC_MAX = 2 ** 22         # at most this many points (the estimate then says it did not converge)


@dataclass(frozen=True)
class Template:
    """Member spheres of a grain: `offsets` [k, 3] (m, body frame), `radii` [k] (m); `name`."""

    offsets: np.ndarray
    radii: np.ndarray
    name: str = "grain"

    def __post_init__(self) -> None:
        off = np.ascontiguousarray(self.offsets, dtype=np.float64).reshape(-1, 3)
        rad = np.ascontiguousarray(self.radii, dtype=np.float64).reshape(-1)
        if len(off) != len(rad) or not len(rad):
            raise ValueError(f"template {self.name!r}: {len(off)} offsets and {len(rad)} radii; allowed: one radius "
                             "per sphere, at least one sphere")
        if not (np.all(np.isfinite(off)) and np.all(np.isfinite(rad))):
            raise ValueError(f"template {self.name!r}: offsets and radii must be finite")
        if not np.all(rad > 0):
            raise ValueError(f"template {self.name!r}: radii = {rad.tolist()} m; allowed: all > 0")
        object.__setattr__(self, "offsets", off)
        object.__setattr__(self, "radii", rad)
        apart = self._unconnected()
        if apart:
            raise ValueError(f"template {self.name!r}: spheres {apart} touch no other sphere of the grain (it would "
                             "fall apart); allowed: one connected cluster (touching or overlapping)")

    def _unconnected(self) -> list[int]:
        """Spheres not connected to sphere 0 through touching / overlapping neighbours."""
        k = len(self.radii)
        d = np.linalg.norm(self.offsets[:, None] - self.offsets[None], axis=2)
        touch = d <= (self.radii[:, None] + self.radii[None]) * (1.0 + TOUCH_TOL)
        seen, todo = {0}, [0]
        while todo:
            i = todo.pop()
            for j in np.flatnonzero(touch[i]):
                if int(j) not in seen:
                    seen.add(int(j))
                    todo.append(int(j))
        return [i for i in range(k) if i not in seen]

    @property
    def count(self) -> int:
        return len(self.radii)

    def overlapping(self) -> bool:
        """Whether any two members overlap (more than touching)."""
        d = np.linalg.norm(self.offsets[:, None] - self.offsets[None], axis=2)
        gap = d - (self.radii[:, None] + self.radii[None])
        np.fill_diagonal(gap, np.inf)
        return bool(np.any(gap < -TOUCH_TOL * (self.radii[:, None] + self.radii[None])))

    def extent(self, axis: int = 0) -> float:
        """Length [m] of the grain along its template axis `axis` (0, 1, 2), end to end."""
        x = self.offsets[:, axis]
        return float((x + self.radii).max() - (x - self.radii).min())

    def bounding_radius(self) -> float:
        """Radius [m] of the smallest sphere about the body origin holding all members."""
        return float(np.max(np.linalg.norm(self.offsets, axis=1) + self.radii))

    def aspect_ratio(self) -> float:
        """Length over width of the grain: its extent along the principal axis of least inertia over
        the largest extent across it (members' bounds, exact for members on a line)."""
        props = mass_properties(self, 1.0)
        axis = props.principal_axes[:, 0]
        along = self.offsets @ axis
        length = float((along + self.radii).max() - (along - self.radii).min())
        across = [props.principal_axes[:, k] for k in (1, 2)]
        width = max(float((self.offsets @ a + self.radii).max() - (self.offsets @ a - self.radii).min()) for a in across)
        return length / width


@dataclass(frozen=True)
class MassProperties:
    """Of a template at a density (SI): volume [m^3], mass [kg], centre of mass [m] (body frame),
    inertia tensor about it [kg m^2] (body frame), principal moments (ascending) and axes (columns,
    right-handed); `method` 'exact' or 'qmc' with its `samples` and last relative `change`."""

    volume: float
    mass: float
    centre_of_mass: np.ndarray
    inertia: np.ndarray
    principal_moments: np.ndarray
    principal_axes: np.ndarray
    method: str
    samples: int = 0
    change: float = 0.0
    converged: bool = True
    notes: dict = field(default_factory=dict)


def _principal(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    values, vectors = np.linalg.eigh(0.5 * (inertia + inertia.T))
    if np.linalg.det(vectors) < 0:
        vectors[:, 2] *= -1.0
    return values, vectors


def _exact(t: Template, density: float) -> MassProperties:
    v = 4.0 / 3.0 * math.pi * t.radii ** 3
    m = density * v
    com = (m[:, None] * t.offsets).sum(axis=0) / m.sum()
    r = t.offsets - com
    inertia = np.zeros((3, 3))
    for mi, ri, rad in zip(m, r, t.radii):
        inertia += 0.4 * mi * rad * rad * np.eye(3) + mi * (np.dot(ri, ri) * np.eye(3) - np.outer(ri, ri))
    values, vectors = _principal(inertia)
    return MassProperties(float(v.sum()), float(m.sum()), com, inertia, values, vectors, "exact")


def _qmc_moments(t: Template, n: int, seed: int) -> tuple[float, np.ndarray, np.ndarray]:
    """(volume, first moment, second moment) of the union by n scrambled Sobol points in the box."""
    from scipy.stats import qmc

    lo = (t.offsets - t.radii[:, None]).min(axis=0)
    hi = (t.offsets + t.radii[:, None]).max(axis=0)
    box = float(np.prod(hi - lo))
    pts = qmc.scale(qmc.Sobol(3, scramble=True, seed=seed).random(n), lo, hi)
    inside = np.zeros(n, bool)
    for c, rad in zip(t.offsets, t.radii):
        inside |= np.sum((pts - c) ** 2, axis=1) <= rad * rad
    x = pts[inside]
    w = box / n
    return w * len(x), w * x.sum(axis=0), w * (x.T @ x)


def mass_properties(template: Template, density: float, rel_tol: float = 1e-3, seed: int = 1,
                    method: str = "auto") -> MassProperties:
    """Mass properties of the union of the template's spheres at `density` [kg/m^3] (module
    docstring): exact without overlaps, else quasi-Monte-Carlo to `rel_tol` in the volume and the
    principal moments (doubling the samples from QMC_START up to QMC_MAX). `method`: 'auto', or
    'qmc' / 'exact' to force one ('exact' refuses overlapping members)."""
    if not (math.isfinite(density) and density > 0):
        raise ValueError(f"density = {density!r} kg/m^3 is not allowed (allowed: finite, > 0)")
    if method not in ("auto", "qmc", "exact"):
        raise ValueError(f"method = {method!r} is not allowed (allowed: 'auto', 'qmc', 'exact')")
    if method == "exact" and template.overlapping():
        raise ValueError(f"method = 'exact': template {template.name!r} has overlapping spheres; allowed: 'qmc'")
    if method == "exact" or (method == "auto" and not template.overlapping()):
        return _exact(template, density)
    n, previous, change = QMC_START, None, math.inf
    while True:
        vol, first, second = _qmc_moments(template, n, seed)
        com = first / vol
        second_c = second - vol * np.outer(com, com)
        inertia = density * (np.trace(second_c) * np.eye(3) - second_c)
        values, vectors = _principal(inertia)
        current = np.r_[vol, values]
        if previous is not None:
            change = float(np.max(np.abs(current - previous) / np.abs(current)))
            if change < rel_tol or 2 * n > QMC_MAX:
                break
        previous, n = current, 2 * n
    return MassProperties(float(vol), float(density * vol), com, inertia, values, vectors, "qmc", n, change,
                          bool(change < rel_tol))


def line_template(count: int, radius: float, spacing: float, name: str = "line") -> Template:
    """`count` equal spheres of `radius` [m] on the x axis, `spacing` [m] apart, centred on the origin
    (spacing < 2 radius: overlapping; = 2 radius: touching)."""
    if not (isinstance(count, int) and count >= 1):
        raise ValueError(f"count = {count!r} is not allowed (allowed: an integer >= 1)")
    x = (np.arange(count) - 0.5 * (count - 1)) * spacing
    return Template(np.c_[x, np.zeros(count), np.zeros(count)], np.full(count, radius), name)


#: Wheat (REFERENCE.md section 5, Table 5-5; the dissertation's grain is a multisphere of about 5-7 mm):
#: five overlapping spheres on a line, the middle three of radius 1.6 mm and the end ones 1.2 mm,
#: 1.1 mm apart: a grain 6.8 mm long and 3.2 mm thick (aspect ratio 2.1, as wheat kernels of 6-7 mm by
#: about 3-3.5 mm). The shape is ours (the text gives no template); see docs/rigid_bodies.md.
WHEAT = Template(np.array([[-2.2e-3, 0, 0], [-1.1e-3, 0, 0], [0.0, 0, 0], [1.1e-3, 0, 0], [2.2e-3, 0, 0]]),
                 np.array([1.2e-3, 1.6e-3, 1.6e-3, 1.6e-3, 1.2e-3]), "wheat")


def aspect_template(length: float, aspect: float, members: int = 3, name: str | None = None) -> Template:
    """`line_template` of `members` equal overlapping spheres `length` [m] long end to end with
    `aspect` = length / width (>= 1; the width is the spheres' diameter)."""
    if not (math.isfinite(length) and length > 0):
        raise ValueError(f"length = {length!r} m; allowed: finite, > 0")
    if not (math.isfinite(aspect) and aspect >= 1.0):
        raise ValueError(f"aspect = {aspect!r}; allowed: >= 1 (length over width)")
    if int(members) != members or members < 1 or (members == 1 and aspect != 1.0):
        raise ValueError(f"members = {members!r} with aspect {aspect:g}; allowed: an integer >= 1 (1 only for "
                         "aspect 1)")
    r = 0.5 * length / aspect
    spacing = (length - 2.0 * r) / (members - 1) if members > 1 else 0.0
    return line_template(int(members), r, spacing, name or f"line{int(members)}_aspect{aspect:g}")


def equal_volume_diameter(template: Template) -> float:
    """Diameter [m] of the sphere with the volume of the template's union of spheres."""
    return float((6.0 * mass_properties(template, 1.0).volume / math.pi) ** (1.0 / 3.0))

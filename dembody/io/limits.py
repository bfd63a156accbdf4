"""What a case may ask for: the physical ranges of its numbers (the annotated types the case and
machine schemas use), the most steps a run, an output interval and a machine step may take, and the
memory a case would allocate (estimated from its particle counts, masses and fill heights, its size
distributions, its neighbour lists and its mesh triangles) against a configurable cap.

The ranges are generous - they refuse what no physical case holds (a density of 1e300 kg/m^3, a
diameter of 1e-300 m, a pendulum of 1e300 m) and what would overflow the arithmetic, not unusual
cases. `case_problems(case)` lists every problem of a validated case (empty when it may run); the
cap on memory is, in this order, the case's `limits.max_memory_bytes`, the environment variable
`DEMBODY_MAX_MEMORY_BYTES`, or `DEFAULT_MEMORY_FRACTION` of the machine's RAM.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

from pydantic import AfterValidator, Field
from pydantic_core import core_schema

# ---------------------------------------------------------------- physical ranges (SI units)
LENGTH_MAX = 1.0e4          # m: coordinates and sizes (= geometry.mesh.MAX_EXTENT)
SPEED_MAX = 1.0e4           # m/s
ANGULAR_SPEED_MAX = 1.0e5   # rad/s
ACCELERATION_MAX = 1.0e4    # m/s^2 (about 1000 g)
ANGLE_MAX = 1.0e4           # rad or deg: an initial angle or a phase
DIAMETER_MIN = 1.0e-6       # m: below this the contact arithmetic loses its digits
DIAMETER_MAX = 10.0         # m
TIME_MAX = 1.0e9            # s: a start, an interval or a ramp time
DIRECTION_MIN_LENGTH = 1.0e-6  # a direction vector shorter than this is taken as zero

# ---------------------------------------------------------------- steps and counts
MAX_STEPS_PER_RUN = 1_000_000_000      # time.end / time.step (and --until / time.step)
MAX_OUTPUT_FRAMES = 10_000_000         # output frames of a run
MAX_MACHINE_SUBSTEPS = 1_000_000       # integrator steps per exchange with the machine
MAX_PARTICLE_COUNT = 1_000_000_000     # one packing's count

# ---------------------------------------------------------------- memory
BYTES_PER_PARTICLE = 1024        # particle arrays, loads, sort keys and reference positions
BYTES_PER_MESH_PARTICLE = 912    # the mesh-contact slots, only with bodies (docs/architecture.md)
BYTES_PER_PAIR = 64              # partner, reverse slot, history and loads of one Verlet pair
BYTES_PER_TRIANGLE = 512         # body-frame and world triangles, edges, grid entries
BYTES_PER_PACKING_CELL = 8       # the packing grid of an insertion region
MEMORY_ENV = "DEMBODY_MAX_MEMORY_BYTES"
DEFAULT_MEMORY_FRACTION = 0.5


@dataclass(frozen=True)
class AtLeast:
    """Pydantic metadata: a number below `minimum` is refused with the whole allowed range (the
    field's other bounds are pydantic constraints, listed in `allowed`)."""

    minimum: float
    allowed: str

    def __get_pydantic_core_schema__(self, source, handler):
        return core_schema.no_info_after_validator_function(self._check, handler(source))

    def _check(self, value):
        if value is not None and value < self.minimum:
            raise ValueError(f"too small; allowed: {self.allowed}")
        return value


def _direction(v: tuple[float, float, float]) -> tuple[float, float, float]:
    if math.hypot(*v) < DIRECTION_MIN_LENGTH:
        raise ValueError(f"a direction must not be zero (length {math.hypot(*v):.3g}); allowed: a vector of "
                         f"length >= {DIRECTION_MIN_LENGTH:g}")
    return v


def _not_nan(v: float) -> float:
    if math.isnan(v):
        raise ValueError("not a number; allowed: a number, or .inf / -.inf")
    return v


Coordinate = Annotated[float, Field(ge=-LENGTH_MAX, le=LENGTH_MAX)]
Position = tuple[Coordinate, Coordinate, Coordinate]
Length = Annotated[float, Field(gt=0, le=LENGTH_MAX)]
SpeedComponent = Annotated[float, Field(ge=-SPEED_MAX, le=SPEED_MAX)]
VelocityVector = tuple[SpeedComponent, SpeedComponent, SpeedComponent]
AngularComponent = Annotated[float, Field(ge=-ANGULAR_SPEED_MAX, le=ANGULAR_SPEED_MAX)]
AngularVelocityVector = tuple[AngularComponent, AngularComponent, AngularComponent]
AccelerationComponent = Annotated[float, Field(ge=-ACCELERATION_MAX, le=ACCELERATION_MAX)]
AccelerationVector = tuple[AccelerationComponent, AccelerationComponent, AccelerationComponent]
Angle = Annotated[float, Field(ge=-ANGLE_MAX, le=ANGLE_MAX)]
DirectionComponent = Annotated[float, Field(ge=-1.0e6, le=1.0e6)]
Direction = Annotated[tuple[DirectionComponent, DirectionComponent, DirectionComponent], AfterValidator(_direction)]
Diameter = Annotated[float, Field(gt=0, le=DIAMETER_MAX),
                     AtLeast(DIAMETER_MIN, f">= {DIAMETER_MIN:g} and <= {DIAMETER_MAX:g} m")]
#: a start time that may be .inf ("never starts", used to hold a wall still), but not NaN
StartTime = Annotated[float, Field(ge=0, allow_inf_nan=True), AfterValidator(_not_nan)]
#: a reference point may lie farther out than the geometry (the body's own check names it)
FarCoordinate = Annotated[float, Field(ge=-1.0e9, le=1.0e9)]
FarPosition = tuple[FarCoordinate, FarCoordinate, FarCoordinate]
#: an end time that may be .inf ("never"), but not NaN
EndTime = Annotated[float, Field(allow_inf_nan=True), AfterValidator(_not_nan)]
#: an axial limit that may be -.inf / .inf, but not NaN
OpenCoordinate = Annotated[float, Field(allow_inf_nan=True), AfterValidator(_not_nan)]
Seed = Annotated[int, Field(ge=0, le=2**32 - 1)]


# ---------------------------------------------------------------- the estimate
@dataclass
class MemoryEstimate:
    """Memory a case would allocate [bytes], with the particle and triangle counts behind it."""

    particles: float = 0.0
    pairs_per_particle: float = 0.0
    triangles: float = 0.0
    packing_cells: float = 0.0
    parts: dict[str, float] = field(default_factory=dict)

    @property
    def total_bytes(self) -> float:
        """Sum of the parts [bytes]."""
        return float(sum(self.parts.values()))

    def describe(self) -> str:
        """One line: the total and its parts."""
        parts = ", ".join(f"{k} {human_bytes(v)}" for k, v in self.parts.items() if v > 0)
        return (f"{human_bytes(self.total_bytes)} ({self.particles:.3g} particles, {self.pairs_per_particle:.3g} "
                f"neighbour pairs each, {self.triangles:.3g} triangles; {parts or 'nothing'})")


def human_bytes(n: float) -> str:
    """'1.5 GB' for 1.5e9 bytes."""
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def machine_memory_bytes() -> float:
    """Physical memory of this machine [bytes] (8 GB when the system does not say)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 8.0e9


def memory_cap(case) -> tuple[float, str]:
    """(cap [bytes], where it comes from): the case's limits.max_memory_bytes, else the environment
    variable DEMBODY_MAX_MEMORY_BYTES, else DEFAULT_MEMORY_FRACTION of the machine's RAM. A bad
    environment value raises ValueError naming it."""
    limits = getattr(case, "limits", None)
    if limits is not None and limits.max_memory_bytes is not None:
        return float(limits.max_memory_bytes), "limits.max_memory_bytes"
    env = os.environ.get(MEMORY_ENV)
    if env:
        try:
            value = float(env)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"environment variable {MEMORY_ENV} = {env!r} is invalid; allowed: a number of bytes > 0")
        return value, MEMORY_ENV
    return DEFAULT_MEMORY_FRACTION * machine_memory_bytes(), (
        f"{DEFAULT_MEMORY_FRACTION:.0%} of this machine's RAM; set limits.max_memory_bytes or {MEMORY_ENV}")


def _mesh_triangles(spec) -> float:
    """Triangles a mesh spec makes (an STL file: at most its size / 50 bytes)."""
    kind = spec.type
    if kind == "plate":
        return 2.0 * spec.divisions[0] * spec.divisions[1]
    if kind == "box":
        return 12.0
    if kind == "cylinder":
        return 2.0 * spec.segments * (2 if spec.caps else 1)
    if kind == "drum":
        return 4.0 * spec.segments + 2.0 * spec.lifters
    if kind == "chute":
        return 12.0
    if kind == "triangles":
        return float(len(spec.triangles))
    if kind == "stl":
        try:
            return max(Path(spec.path).stat().st_size - 84, 0) / 50.0
        except OSError:
            return 0.0  # a missing file is reported when the mesh is read
    return 0.0


def estimate_memory(case) -> MemoryEstimate:
    """The memory a validated case would allocate: particles (explicit spheres, carried spheres,
    packings by count, mass or fill height, rate insertions over the run) at `BYTES_PER_PARTICLE`
    (plus the mesh-contact slots with bodies), their Verlet pairs (neighbours within the largest
    diameter plus the skin, at a packing fraction of 0.64), the packing grids and the mesh
    triangles. An estimate meant to refuse the absurd, not to predict to the byte."""
    densities = {}
    for name, spec in case.materials.items():
        try:
            densities[name] = spec.build(name).density
        except ValueError:
            densities[name] = math.nan
    est = MemoryEstimate()
    n = float(len(case.spheres) + sum(len(b.spheres) for b in case.bodies))
    diameters = [s.diameter for s in case.spheres] + [s.diameter for b in case.bodies for s in b.spheres]
    mean_volumes = []
    cells = 0.0
    for ins in case.particles:
        dist = ins.size.build()
        volume = dist.mean_volume()
        mean_volumes.append(volume)
        diameters.append(dist.max_diameter)
        region = ins.region.build()
        if ins.count is not None:
            k = float(ins.count)
        elif ins.mass is not None:
            k = 1.1 * ins.mass / (densities[ins.material] * volume)
        else:
            k = 1.1 * ins.packing_fraction * region.base_area() * ins.fill_height / volume
        n += k
        lo, hi = region.bounds()
        cell = dist.max_diameter
        cells += math.prod(float(h - lo_) / cell + 3.0 for lo_, h in zip(lo, hi))
    for ins in case.insertions:
        dist = ins.size.build()
        volume = dist.mean_volume()
        mean_volumes.append(volume)
        diameters.append(dist.max_diameter)
        duration = max(0.0, min(ins.end, case.time.end) - ins.start)
        n += ins.mass_flow * duration / (densities[ins.material] * volume)
        lo, hi = ins.region.build().bounds()
        cells = max(cells, math.prod(float(h - lo_) / dist.max_diameter + 3.0 for lo_, h in zip(lo, hi)))
    if math.isnan(n):
        n = math.inf
    d_max = max(diameters, default=0.0)
    d_typical = (6.0 / math.pi * min(mean_volumes)) ** (1.0 / 3.0) if mean_volumes else d_max
    if n > 1 and d_typical > 0:
        skin = case.neighbour.skin if case.neighbour.skin is not None else 0.2 * d_max
        reach = (d_max + skin) / d_typical
        est.pairs_per_particle = min(n - 1.0, max(6.0, 0.5 * 0.64 * 8.0 * reach ** 3))
    est.particles = n
    est.packing_cells = cells
    est.triangles = sum(_mesh_triangles(m) for b in case.bodies for m in b.meshes)
    per_particle = BYTES_PER_PARTICLE + (BYTES_PER_MESH_PARTICLE if case.bodies else 0)
    est.parts = {"particles": n * per_particle, "neighbour pairs": n * est.pairs_per_particle * BYTES_PER_PAIR,
                 "packing grid": cells * BYTES_PER_PACKING_CELL, "triangles": est.triangles * BYTES_PER_TRIANGLE}
    return est


# ---------------------------------------------------------------- the problems of a case
def _steps(span: float, step: float) -> float:
    return span / step if step > 0 else math.inf


def _inside(lo, hi, domain) -> bool:
    return all(d0 <= a and b <= d1 for a, b, d0, d1 in zip(lo, hi, domain.min, domain.max))


def run_length_problems(case, until: float | None = None) -> list[str]:
    """Steps per run, per output interval and checkpoint interval, output frames and machine
    sub-steps beyond their maxima (one line each); `until` [s] replaces time.end."""
    problems = []
    dt = case.time.step
    end, end_name = (case.time.end, "time.end") if until is None else (until, "--until")
    steps = _steps(end, dt)
    if not steps <= MAX_STEPS_PER_RUN:
        problems.append(f"{end_name} = {end!r}: {end_name} / time.step = {steps:.3g} steps; allowed: at most "
                        f"{MAX_STEPS_PER_RUN:.3g} steps per run (a larger time.step or a shorter run)")
    for name, interval in (("output.interval", case.output.interval),
                           ("output.checkpoint_interval", case.output.checkpoint_interval)):
        if interval is not None and not _steps(interval, dt) <= MAX_STEPS_PER_RUN:
            problems.append(f"{name} = {interval!r}: {_steps(interval, dt):.3g} steps per interval; allowed: at "
                            f"most {MAX_STEPS_PER_RUN:.3g} steps")
    frames = end / max(case.output.interval, dt)
    if not frames <= MAX_OUTPUT_FRAMES:
        problems.append(f"output.interval = {case.output.interval!r}: {frames:.3g} output frames up to t = {end!r} s; "
                        f"allowed: at most {MAX_OUTPUT_FRAMES:.3g} frames")
    integrator = getattr(case.machine, "integrator", None) if case.machine is not None else None
    if integrator is not None:
        exchange = case.coupling.every * dt
        for name in ("step", "max_step"):
            value = getattr(integrator, name)
            if value is not None and not _steps(exchange, value) <= MAX_MACHINE_SUBSTEPS:
                problems.append(f"machine.integrator.{name} = {value!r}: coupling.every x time.step / "
                                f"{name} = {_steps(exchange, value):.3g} integrator steps per machine step; "
                                f"allowed: at most {MAX_MACHINE_SUBSTEPS:.3g}")
    return problems


def case_problems(case, until: float | None = None) -> list[str]:
    """Every problem of a validated case that the field ranges cannot see (one line each, naming
    the field, the value and what is allowed): run length, particles and regions outside the domain,
    and the memory estimate above the cap. Empty when the case may run."""
    problems = run_length_problems(case, until)
    domain = case.domain
    for k, sp in enumerate(case.spheres):
        if not _inside(sp.position, sp.position, domain):
            problems.append(f"spheres.{k}.position = {list(sp.position)}: outside the domain; allowed: inside "
                            f"domain.min {list(domain.min)} ... domain.max {list(domain.max)}")
    for section, entries in (("particles", case.particles), ("insertions", case.insertions)):
        for k, ins in enumerate(entries):
            lo, hi = ins.region.build().bounds()
            if not _inside(lo, hi, domain):
                problems.append(f"{section}.{k}.region: bounds {lo.tolist()} ... {hi.tolist()} reach outside the "
                                f"domain (particles there would be lost at once); allowed: inside domain.min "
                                f"{list(domain.min)} ... domain.max {list(domain.max)}")
    try:
        cap, source = memory_cap(case)
    except ValueError as err:
        return problems + [str(err)]
    est = estimate_memory(case)
    if not est.total_bytes <= cap:
        problems.append(f"the case would need about {est.describe()}; allowed: at most {human_bytes(cap)} "
                        f"(cap from {source})")
    if not est.particles <= MAX_PARTICLE_COUNT:
        problems.append(f"the case would hold about {est.particles:.3g} particles; allowed: at most "
                        f"{MAX_PARTICLE_COUNT:.3g}")
    return problems


__all__ = ["ACCELERATION_MAX", "ANGLE_MAX", "ANGULAR_SPEED_MAX", "BYTES_PER_PAIR", "BYTES_PER_PARTICLE",
           "BYTES_PER_TRIANGLE", "DEFAULT_MEMORY_FRACTION", "DIAMETER_MAX", "DIAMETER_MIN", "LENGTH_MAX",
           "MAX_MACHINE_SUBSTEPS", "MAX_OUTPUT_FRAMES", "MAX_PARTICLE_COUNT", "MAX_STEPS_PER_RUN", "MEMORY_ENV",
           "SPEED_MAX", "TIME_MAX", "AtLeast", "FarPosition", "MemoryEstimate", "case_problems", "estimate_memory",
           "human_bytes", "machine_memory_bytes", "memory_cap", "run_length_problems"]

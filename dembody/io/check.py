"""`check_case`: everything a run would build, without stepping - the function behind `dembody check`.

It reads and validates the case (every schema problem at once, the ranges, the run length, the
memory estimate), then builds section by section - walls, meshes and bodies, rate insertions - and,
where those hold, the whole simulation (materials, particles with their packing, the time-step
check), the machine with its variable map and the coupling (built, initialised and closed again).
Every problem found is collected, one line each naming the section; `CaseCheckError` (a
`CaseError`) carries them all.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

from dembody.engine.walls import build_wall_arrays
from dembody.io.build import build_coupled, build_machine, build_simulation
from dembody.io.case import Case, load_case
from dembody.io.limits import MemoryEstimate, estimate_memory
from dembody.io.schema import CaseError


class CaseCheckError(CaseError):
    """A case with problems; `problems` lists every one (one line each)."""

    def __init__(self, source: str, problems: list[str]):
        self.source = source
        self.problems = list(problems)
        count = f"{len(self.problems)} problem{'s' if len(self.problems) != 1 else ''}"
        super().__init__(f"{source}: {count}\n" + "\n".join(f"  - {p}" for p in self.problems))


@dataclass
class CheckReport:
    """What the check built: the case, the particle, wall and triangle counts, the time-step
    estimates (text), the memory estimate and the machine (class name, or None)."""

    case: Case
    particles: int
    wall_primitives: int
    triangles: int
    time_step: str
    memory: MemoryEstimate
    machine: str | None = None
    warnings: list[str] = field(default_factory=list)


def _lines(err: Exception) -> list[str]:
    """The problems of one error message: its indented lines, or the message itself."""
    text = str(err)
    head, _, rest = text.partition("\n")
    lines = [line.strip().removeprefix("- ") for line in rest.splitlines() if line.strip()]
    if lines and head.rstrip().endswith(("invalid case", "problems", "problem")):
        return lines
    return [text]


def _section_problems(case: Case) -> list[str]:
    """Problems of the parts a simulation is built from, each part on its own."""
    problems = []
    for k, wall in enumerate(case.walls):
        try:
            build_wall_arrays([wall.build()], lambda name: 0)  # the engine's own checks of one wall
        except ValueError as err:
            problems.append(f"walls.{k} ('{wall.name}'): {err}")
    for k, body in enumerate(case.bodies):
        ok = True
        for j, mesh in enumerate(body.meshes):
            try:
                mesh.build()
            except (ValueError, OSError) as err:
                problems.append(f"bodies.{k} ('{body.name}').meshes.{j}: {err}")
                ok = False
        if ok:
            try:
                body.build()
            except ValueError as err:
                problems.append(f"bodies.{k} ('{body.name}'): {err}")
    for k, ins in enumerate(case.insertions):
        try:
            ins.build()
        except ValueError as err:
            problems.append(f"insertions.{k} ('{ins.name}'): {err}")
    return problems


def check_case(path: str | Path) -> CheckReport:
    """Read, validate and build the case in `path` as `dembody run` would, without stepping; the
    machine and coupling are built, initialised and closed. Raises `CaseCheckError` listing every
    problem found."""
    source = str(path)
    try:
        case = load_case(path)
    except CaseError as err:
        raise CaseCheckError(source, _lines(err)) from None
    problems = _section_problems(case)
    sim = None
    if not problems:
        try:
            sim = build_simulation(case)
        except (CaseError, ValueError) as err:
            problems.extend(_lines(err))
    machine_name = None
    if case.machine is not None:
        if sim is not None:
            try:
                coupled = build_coupled(case, sim)
            except CaseError as err:
                problems.append(str(err))
            else:
                machine_name = type(coupled.machine).__name__
                try:
                    coupled.initialize()
                except (ValueError, KeyError, RuntimeError, OSError) as err:
                    problems.append(f"coupling: initialising the machine failed: {err}")
                finally:
                    coupled.close()
        else:  # the simulation did not build: check the machine and its variable map alone
            try:
                machine = build_machine(case.machine, bodies=case.bodies)
            except (ValueError, OSError, RuntimeError) as err:
                problems.append(f"machine: {err}")
            else:
                machine_name = type(machine).__name__
                machine.terminate()
    if problems:
        raise CaseCheckError(source, problems)
    with warnings.catch_warnings():  # build_simulation has warned already; here only the text
        warnings.simplefilter("ignore")
        time_step = sim.check_time_step()
    return CheckReport(case=case, particles=sim.particles.count, wall_primitives=sim.walls.count,
                       triangles=len(sim.meshes.tri_world), time_step=time_step,
                       memory=estimate_memory(case), machine=machine_name)


__all__ = ["CaseCheckError", "CheckReport", "check_case"]

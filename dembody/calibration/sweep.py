"""Parameter sweeps of the calibration tests on Dask (docs/reference_dissertation.md section 5, Fig. 4-16).

A sweep is a grid of (particle friction, rolling friction) points, each one independent run of a
study ('aor' cylinder lift, 'drawdown', or 'synthetic', a cheap closed-form stand-in for tests). The
points are submitted to a Dask scheduler: by default a `LocalCluster` of worker *processes* (2 x 1
thread here; each worker's Numba runs on one thread, NUMBA_NUM_THREADS=1), or an existing scheduler
given by address. The client writes each point's result as one JSON file in the sweep folder
(through a temporary file and a rename) as soon as it finishes, so a broken sweep started again on the
same folder runs only the points without a file (the final particle positions and radii of a study
point go to `<point>.npz` next to it, so the angles can be refitted). `sweep.json` in the folder holds the sweep's
definition; a folder holding a different sweep is refused.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from dembody.calibration.common import PARAMETER_MAX, BulkParameters
from dembody.io.files import atomic_write_text, ensure_writable_folder
from dembody.studies.tasks import SchedulerError, TaskBar, connect

STUDIES = ("aor", "drawdown", "synthetic")


class SweepError(RuntimeError):
    """A sweep cannot start or its folder holds another sweep."""


def parameter_grid(start: float, stop: float, step: float, name: str) -> list[float]:
    """Values start, start + step, ..., stop (inclusive, rounded to 1e-9) of the swept coefficient `name`;
    every value must lie in 0 ... 1.5."""
    for label, value in (("start", start), ("stop", stop)):
        if not (math.isfinite(value) and 0.0 <= value <= PARAMETER_MAX):
            raise ValueError(f"{name} range {label} = {value} is invalid; allowed: 0 ... {PARAMETER_MAX}")
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f"{name} range step = {step} is invalid; allowed: > 0")
    if stop < start:
        raise ValueError(f"{name} range stop = {stop} is invalid; allowed: >= start {start}")
    count = int(math.floor((stop - start) / step + 1e-9)) + 1
    return [round(start + k * step, 9) for k in range(count)]


def point_name(friction: float, rolling_friction: float) -> str:
    """File name of a grid point's result."""
    return f"mu{friction:.3f}_mur{rolling_friction:.3f}.json"


@dataclass
class SweepSpec:
    """What a sweep runs: `study`, its `mode`, the swept particle `frictions` and `rolling_frictions`,
    the fixed parameters `base` (BulkParameters fields except the swept two) and `config` changes of
    the study's mode preset."""

    study: str
    mode: str
    frictions: list[float]
    rolling_frictions: list[float]
    base: dict = field(default_factory=dict)
    config: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.study not in STUDIES:
            raise ValueError(f"study = {self.study!r} is unknown; allowed: {', '.join(STUDIES)}")
        for name, values in (("friction", self.frictions), ("rolling_friction", self.rolling_frictions)):
            if not values:
                raise ValueError(f"{name} values are empty; allowed: one or more values in 0 ... {PARAMETER_MAX}")
            for v in values:
                if not (0.0 <= v <= PARAMETER_MAX):
                    raise ValueError(f"{name} = {v} is invalid; allowed: 0 ... {PARAMETER_MAX}")
        BulkParameters(**self.base)  # checks the fixed values

    def points(self, first: tuple[float, float] | None = (0.3, 0.4)) -> list[tuple[float, float]]:
        """Grid points, nearest to `first` first (the calibrated point runs early)."""
        pts = [(mu, mur) for mu in self.frictions for mur in self.rolling_frictions]
        if first is not None:
            pts.sort(key=lambda p: (round((p[0] - first[0]) ** 2 + (p[1] - first[1]) ** 2, 9), p))
        return pts

    def to_dict(self) -> dict:
        """Plain dict (JSON)."""
        return asdict(self)


def run_point(study: str, mode: str, params: dict, config: dict) -> dict:
    """One sweep point (runs on a worker): the study's JSON summary plus worker facts."""
    t0 = time.perf_counter()
    p = BulkParameters(**params)
    if study == "aor":
        from dembody.calibration.cylinder_lift import config_for, run_cylinder_lift

        res = run_cylinder_lift(p, mode=mode, config=config_for(mode, **config))
        out = res.to_dict()
        out["_arrays"] = {"positions": res.positions, "radii": res.radii}
    elif study == "drawdown":
        from dembody.calibration.drawdown import config_for as dd_config
        from dembody.calibration.drawdown import run_drawdown

        res = run_drawdown(p, mode=mode, config=dd_config(mode, **config))
        out = res.to_dict()
        out["_arrays"] = {"positions": res.positions, "radii": res.radii}
    elif study == "synthetic":
        out = synthetic_point(p, **config)
    else:
        raise ValueError(f"study = {study!r} is unknown; allowed: {', '.join(STUDIES)}")
    import numba

    out["worker"] = {"pid": os.getpid(), "numba_threads": int(numba.get_num_threads()),
                     "seconds": time.perf_counter() - t0}
    return out


def synthetic_point(params: BulkParameters, counter_file: str | None = None, seconds: float = 0.0) -> dict:
    """A cheap, deterministic stand-in for a study (tests, dry runs): angles [deg] that grow with both
    coefficients, computed by a small seeded numpy calculation. `counter_file`: a line is appended per
    call (to count runs); `seconds`: sleep this long (to interrupt a sweep in flight)."""
    if counter_file:
        with open(counter_file, "a") as f:
            f.write(f"{params.friction} {params.rolling_friction}\n")
    if seconds:
        time.sleep(seconds)
    rng = np.random.default_rng(int(1000 * params.friction) * 7919 + int(1000 * params.rolling_friction))
    noise = float(rng.normal(0.0, 0.1, 64).mean())
    angle = math.degrees(math.atan(0.2 + 0.5 * params.friction * (1 - math.exp(-3 * params.rolling_friction))))
    return {"angle": angle + noise, "shear_angle": angle + 5 + noise, "lower_angle": angle + 1 + noise,
            "parameters": params.to_dict()}


def _check_folder(folder: Path, spec: SweepSpec) -> None:
    path = folder / "sweep.json"
    if path.exists():
        held = json.loads(path.read_text())
        mine = spec.to_dict()
        differs = [k for k in ("study", "mode", "base", "config") if held.get(k) != mine.get(k)]
        if differs:
            raise SweepError(f"sweep folder {str(folder)!r} holds another sweep (differs in {', '.join(differs)}); "
                             "use a new folder")
        mine["frictions"] = sorted(set(held["frictions"]) | set(mine["frictions"]))
        mine["rolling_frictions"] = sorted(set(held["rolling_frictions"]) | set(mine["rolling_frictions"]))
        atomic_write_text(path, json.dumps(mine, indent=2) + "\n")
    else:
        atomic_write_text(path, json.dumps(spec.to_dict(), indent=2) + "\n")


@dataclass
class SweepOutcome:
    """Which points ran now, which were found done, which failed (name -> error)."""

    ran: list[str]
    skipped: list[str]
    failed: dict[str, str]
    folder: Path


def run_sweep(spec: SweepSpec, folder: str | Path, scheduler: str | None = None, workers: int = 2,
              serial: bool = False, timeout: float = 10.0, max_runs: int | None = None, progress: bool = True,
              on_result: Callable[[str, dict], None] | None = None) -> SweepOutcome:
    """Run the points of `spec` without a result file in `folder`.

    scheduler: address of an existing Dask scheduler (tcp://host:port); None: a LocalCluster of
    `workers` processes x 1 thread; serial: run in this process (no Dask). timeout [s]: how long to
    wait for the scheduler. max_runs: stop after this many new results (the remaining points stay
    for the next start). Each result is written as `<point_name>` JSON as soon as it arrives."""
    if workers < 1:
        raise ValueError(f"workers = {workers} is invalid; allowed: >= 1")
    if not timeout > 0:
        raise ValueError(f"timeout = {timeout} is invalid; allowed: > 0 s")
    folder = ensure_writable_folder(folder)
    _check_folder(folder, spec)
    todo, skipped = [], []
    for mu, mur in spec.points():
        name = point_name(mu, mur)
        (skipped if (folder / name).exists() else todo).append((name, mu, mur))
    ran: list[str] = []
    failed: dict[str, str] = {}

    def params_of(mu, mur):
        return dict(spec.base, friction=mu, rolling_friction=mur)

    def store(name: str, mu: float, mur: float, result: dict) -> None:
        arrays = result.pop("_arrays", None)
        if arrays is not None:  # final particle state, for refitting later: <point>.npz, before the JSON
            import io

            from dembody.io.files import atomic_write_bytes

            buf = io.BytesIO()
            np.savez_compressed(buf, **arrays)
            atomic_write_bytes(folder / (name[:-5] + ".npz"), buf.getvalue())
        result = dict(result, point={"friction": mu, "rolling_friction": mur}, study=spec.study, mode=spec.mode,
                      finished_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
        atomic_write_text(folder / name, json.dumps(result, indent=2) + "\n")
        ran.append(name)
        if on_result:
            on_result(name, result)

    limit = len(todo) if max_runs is None else max(0, min(max_runs, len(todo)))
    bar = TaskBar(progress, len(todo) + len(skipped), len(skipped), f"{spec.study} sweep ({spec.mode})")
    with bar:
        if serial:
            for name, mu, mur in todo[:limit]:
                try:
                    store(name, mu, mur, run_point(spec.study, spec.mode, params_of(mu, mur), spec.config))
                except Exception as err:  # noqa: BLE001 - a failed point is reported, the others go on
                    failed[name] = f"{type(err).__name__}: {err}"
                bar.advance(name[:-5])
        elif todo and limit:
            from dask.distributed import as_completed

            try:
                client, cluster = connect(scheduler, workers, timeout)
            except SchedulerError as err:
                raise SweepError(str(err)) from None
            try:
                futures = {}
                for name, mu, mur in todo:
                    fut = client.submit(run_point, spec.study, spec.mode, params_of(mu, mur), spec.config,
                                        key=f"calibrate-{spec.study}-{spec.mode}-{name[:-5]}", pure=False)
                    futures[fut] = (name, mu, mur)
                pending = as_completed(list(futures))
                for fut in pending:
                    name, mu, mur = futures[fut]
                    try:
                        store(name, mu, mur, fut.result())
                    except Exception as err:  # noqa: BLE001
                        failed[name] = f"{type(err).__name__}: {err}"
                    bar.advance(name[:-5])
                    if len(ran) >= limit:
                        for other in futures:
                            other.cancel()
                        break
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    return SweepOutcome(ran=ran, skipped=[s for s, *_ in skipped], failed=failed, folder=folder)


def load_results(folder: str | Path) -> tuple[dict, dict[tuple[float, float], dict]]:
    """(sweep.json, {(friction, rolling_friction): result}) of a sweep folder."""
    folder = Path(folder)
    spec_path = folder / "sweep.json"
    if not spec_path.exists():
        raise SweepError(f"{str(folder)!r} holds no sweep (sweep.json missing)")
    spec = json.loads(spec_path.read_text())
    results = {}
    for path in sorted(folder.glob("mu*_mur*.json")):
        r = json.loads(path.read_text())
        results[(r["point"]["friction"], r["point"]["rolling_friction"])] = r
    return spec, results

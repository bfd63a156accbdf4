"""Progress on the terminal: the first-run compile notice, a rate over a recent window, an ETA that is
never NaN or infinite, and the progress line of long commands.

Cold-cache detection (`kernels_cache_cold`): the DEM kernels are compiled by numba with `cache=True`,
which stores one index file `<module>.<function>-<line>.py<ver>.nbi` per kernel in the folder numba
uses for that source file: `$NUMBA_CACHE_DIR/<folder>_<sha1 of the folder path>/` when
`NUMBA_CACHE_DIR` is set, else `__pycache__/` next to the source. The cache counts as cold when the
index file of any of the kernels every run uses (`CORE_KERNELS`) is missing; numba then compiles
(about a minute). A false "cold" (e.g. numba fell back to another cache folder) only costs the
notice line; a stale index (source changed) is not detected, numba then recompiles silently.
"""

from __future__ import annotations

import hashlib
import math
import os
import sys
import time
from collections import deque
from pathlib import Path

#: (module, function) of the kernels that every run compiles; their index files decide "cold".
CORE_KERNELS = (("dembody.engine.kernels", "kick_drift"), ("dembody.engine.kernels", "pair_forces"),
                ("dembody.engine.neighbours", "cell_indices"))
#: Kernels that runs with triangle meshes (bodies) compile in addition.
MESH_KERNELS = (("dembody.engine.mesh_contact", "mesh_forces"), ("dembody.engine.body_poses", "pose_triangles"))

COMPILE_NOTICE = "compiling kernels (about a minute, once per installation) ..."


def _numba_cache_folder(source: Path) -> Path:
    """The folder numba's cache locators pick for functions defined in `source` (see module docstring)."""
    import numba

    cache_dir = numba.config.CACHE_DIR
    if cache_dir:
        folder = os.path.dirname(os.path.abspath(source))
        sub = "_".join([os.path.split(folder)[-1], hashlib.sha1(folder.encode()).hexdigest()])
        return Path(cache_dir) / sub
    return Path(source).parent / "__pycache__"


def kernel_index_file_exists(module_name: str, function_name: str) -> bool:
    """True when numba's cache index (.nbi) of the cached kernel `module_name.function_name` exists."""
    import importlib

    module = importlib.import_module(module_name)
    dispatcher = getattr(module, function_name)
    func = dispatcher.py_func
    source = Path(func.__code__.co_filename)
    stem = f"{source.stem}.{func.__qualname__}-{func.__code__.co_firstlineno}".replace("<", "").replace(">", "")
    version = f".py{sys.version_info[0]}{sys.version_info[1]}"
    folder = _numba_cache_folder(source)
    return any(folder.glob(f"{stem}{version}*.nbi"))


def kernels_cache_cold(meshes: bool = False) -> bool:
    """True when the first step will compile the kernels: an index file of `CORE_KERNELS` (and with
    `meshes` of `MESH_KERNELS`) is missing."""
    kernels = CORE_KERNELS + (MESH_KERNELS if meshes else ())
    try:
        return not all(kernel_index_file_exists(m, f) for m, f in kernels)
    except (ImportError, AttributeError, OSError):
        return True


def print_compile_notice_if_cold(meshes: bool = False, file=None) -> bool:
    """Print `COMPILE_NOTICE` on stderr (or `file`) when the kernel cache is cold (`kernels_cache_cold`
    with `meshes`); True if printed."""
    if not kernels_cache_cold(meshes):
        return False
    print(COMPILE_NOTICE, file=file or sys.stderr, flush=True)
    return True


def format_eta(seconds: float | None) -> str:
    """`ETA 12 s` / `ETA 3 min 5 s` / `ETA 1 h 02 min`, or `ETA --` when no finite estimate exists."""
    if seconds is None or not math.isfinite(seconds) or seconds < 0:
        return "ETA --"
    s = int(round(seconds))
    if s < 60:
        return f"ETA {s} s"
    if s < 3600:
        return f"ETA {s // 60} min {s % 60} s"
    return f"ETA {s // 3600} h {(s % 3600) // 60:02d} min"


class RateWindow:
    """Rate of progress [units/s of wall time] over the recent samples (`window_s` seconds of wall
    time, at least the last two samples), so that a slow start (compilation, contacts building up)
    does not bias the estimate. `eta(remaining)` is None until a positive rate exists."""

    def __init__(self, window_s: float = 20.0) -> None:
        self.window_s = window_s
        self.samples: deque[tuple[float, float]] = deque()

    def add(self, done: float, wall: float | None = None) -> None:
        """Record that `done` units are finished at wall-clock time `wall` [s] (default: now)."""
        wall = time.perf_counter() if wall is None else wall
        self.samples.append((wall, done))
        while len(self.samples) > 2 and wall - self.samples[1][0] >= self.window_s:
            self.samples.popleft()

    def rate(self) -> float | None:
        """Units per second over the window, or None before two samples with time and progress between."""
        if len(self.samples) < 2:
            return None
        (w0, d0), (w1, d1) = self.samples[0], self.samples[-1]
        if w1 <= w0 or d1 <= d0:
            return None
        r = (d1 - d0) / (w1 - w0)
        return r if math.isfinite(r) and r > 0 else None

    def eta(self, remaining: float) -> float | None:
        """Seconds to finish `remaining` units at the window's rate; None without a rate."""
        r = self.rate()
        if r is None:
            return None
        eta = max(remaining, 0.0) / r
        return eta if math.isfinite(eta) else None


class Progress:
    """Progress of a DEM run: a rich bar on a terminal, periodic log lines elsewhere (CI, files, tests).
    `force_lines` prints log lines even on a terminal; `DEMBODY_PROGRESS=lines` in the environment does
    the same (for captured output)."""

    def __init__(self, end_time: float, enabled: bool = True, force_lines: bool | None = None) -> None:
        self.end_time = end_time
        self.enabled = enabled
        self.start_wall = time.perf_counter()
        self.last_line = -1.0
        self.window = RateWindow()
        self.steps_window = RateWindow()
        self._bar = None
        if force_lines is None:
            force_lines = os.environ.get("DEMBODY_PROGRESS", "") == "lines"
        if enabled and sys.stderr.isatty() and not force_lines:
            from rich.console import Console
            from rich.progress import BarColumn, TextColumn
            from rich.progress import Progress as RichProgress

            self._bar = RichProgress(TextColumn("t = {task.fields[t]:.4f} / {task.total:.4f} s"), BarColumn(),
                                     TextColumn("{task.fields[rate]} steps/s"), TextColumn("{task.fields[eta]}"),
                                     transient=False, console=Console(stderr=True))
            self._task = self._bar.add_task("run", total=end_time, t=0.0, rate="--", eta=format_eta(None))
            self._bar.start()

    def update(self, sim, steps_done: int) -> None:
        """Report the state of `sim` (time [s], particles) after `steps_done` steps of this session."""
        if not self.enabled:
            return
        now = time.perf_counter()
        self.window.add(sim.time, now)
        self.steps_window.add(float(steps_done), now)
        step_rate = self.steps_window.rate()
        rate_text = "--" if step_rate is None else f"{step_rate:.0f}"
        eta_text = format_eta(self.window.eta(self.end_time - sim.time))
        if self._bar is not None:
            self._bar.update(self._task, completed=sim.time, t=sim.time, rate=rate_text, eta=eta_text)
            return
        fraction = sim.time / self.end_time if self.end_time > 0 else 1.0
        if fraction - self.last_line >= 0.1 or fraction >= 1.0:
            self.last_line = fraction
            print(f"t = {sim.time:.4f} / {self.end_time:.4f} s ({fraction:4.0%}), {sim.particles.count} particles, "
                  f"{rate_text} steps/s, {eta_text}", file=sys.stderr, flush=True)

    def close(self) -> None:
        """Finish the display."""
        if self._bar is not None:
            self._bar.stop()


class ProgressLine:
    """Progress of a long command as lines on stderr: `label: 40 % (12 / 30 frames), ETA 8 s`, at
    most one line per `every_s` seconds of wall time (and always the last one)."""

    def __init__(self, label: str, total: float, unit: str = "", enabled: bool = True, every_s: float = 2.0,
                 file=None) -> None:
        self.label, self.total, self.unit = label, float(total), unit
        self.enabled, self.every_s = enabled, every_s
        self.file = file
        self.window = RateWindow()  # the first call starts it: set-up and compile time stay out of the rate
        self.last_print = -math.inf

    def __call__(self, done: float) -> None:
        """Record `done` of `total` units finished; print a line when due."""
        if not self.enabled:
            return
        now = time.perf_counter()
        self.window.add(float(done), now)
        finished = done >= self.total
        if not finished and now - self.last_print < self.every_s:
            return
        self.last_print = now
        fraction = done / self.total if self.total > 0 else 1.0
        unit = f" {self.unit}" if self.unit else ""
        print(f"  {self.label}: {fraction:4.0%} ({done:g} / {self.total:g}{unit}), "
              f"{format_eta(0.0 if finished else self.window.eta(self.total - done))}",
              file=self.file or sys.stderr, flush=True)

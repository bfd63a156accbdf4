"""Shared pieces of the dembody benchmarks: machine description, timing of a `Simulation` at a thread
count, memory accounting, compile time, and running the same case in LIGGGHTS for comparison.

A benchmark script (e.g. `settled_bed.py`) builds its case and calls these; results are plain dicts
(one per case, engine and setting) so the text report and the `--json` output come from the same data.
Nothing here is specific to one case: the LIGGGHTS deck is written from a `Simulation`'s materials,
contact settings, gravity, domain and axis-aligned plane walls.
"""

from __future__ import annotations

import gc
import json
import os
import platform
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import dembody  # noqa: F401  (selects the OpenMP threading layer before numba starts its pool)

# isort: split
import numba
import numpy as np

from dembody.io.output import read_checkpoint, write_checkpoint

# ---------------------------------------------------------------------------------------------- machine


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _physical_cores() -> int | None:
    """Distinct (physical id, core id) pairs in /proc/cpuinfo; None when not listed."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return None
    cores = set()
    for block in text.strip().split("\n\n"):
        fields = dict(line.split(":", 1) for line in block.splitlines() if ":" in line)
        fields = {k.strip(): v.strip() for k, v in fields.items()}
        if "core id" in fields:
            cores.add((fields.get("physical id", "0"), fields["core id"]))
    return len(cores) or None


def _memory_total() -> int | None:
    """Installed memory [bytes] from /proc/meminfo."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def threading_layer() -> str:
    """Numba's threading layer, after running one parallel function (numba only knows it then)."""
    try:
        return numba.threading_layer()
    except ValueError:
        @numba.njit(parallel=True)
        def _touch(a):
            for i in numba.prange(a.shape[0]):
                a[i] += 1.0
        _touch(np.zeros(4))
        return numba.threading_layer()


def machine_info() -> dict:
    """CPU, cores, memory and the software versions the numbers depend on."""
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {
        "cpu": _cpu_model(),
        "logical_cores": os.cpu_count(),
        "physical_cores": _physical_cores(),
        "usable_cores": usable,
        "memory_bytes": _memory_total(),
        "python": platform.python_version(),
        "numba": numba.__version__,
        "numpy": np.__version__,
        "dembody": getattr(dembody, "__version__", "?"),
        "numba_threading_layer": threading_layer(),
        "numba_max_threads": numba.config.NUMBA_NUM_THREADS,
        "platform": platform.platform(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "others_busy_cores": others_busy_cores(),
    }


def format_machine(m: dict) -> list[str]:
    """The machine as report lines."""
    mem = f"{m['memory_bytes'] / 2 ** 30:.1f} GiB" if m.get("memory_bytes") else "memory unknown"
    phys = f", {m['physical_cores']} physical" if m.get("physical_cores") else ""
    lines = [
        f"machine : {m['cpu']}",
        f"          {m['logical_cores']} logical cores{phys}, {m['usable_cores']} usable, {mem}, {m['platform']}",
        f"software: python {m['python']}, numba {m['numba']} (threading layer {m['numba_threading_layer']}, "
        f"max {m['numba_max_threads']} threads), numpy {m['numpy']}, dembody {m['dembody']}",
    ]
    if m.get("liggghts"):
        lines.append(f"          {m['liggghts']}; {m.get('mpirun', 'mpirun ?')}")
    if m.get("load_average"):
        la = m["load_average"]
        busy = m.get("others_busy_cores")
        now = f"; other processes busy on {busy:.1f} cores now" if busy is not None else ""
        warn = "  (timings unreliable while others compete for the cores)" if (busy or 0.0) > 0.2 else ""
        lines.append(f"load    : {la[0]:.2f} {la[1]:.2f} {la[2]:.2f} (1, 5, 15 min){now}{warn}")
    return lines


# ---------------------------------------------------------------------------------------------- cached case states


def cached_state(npz: Path, meta_path: Path, params: dict, build, log, label: str, again: str):
    """(simulation, state dict, record) from the checkpoint `npz` and its JSON record `meta_path` when
    the record's "parameters" equal `params`; None when they are missing, unreadable or made with other
    parameters (the reason logged, ending in `again`). `build(record)` makes the simulation without
    particles that the state loads into; `label` names the state in the log line."""
    if not (npz.exists() and meta_path.exists()):
        return None
    try:
        meta = json.loads(meta_path.read_text())
        if meta.get("parameters") == params:
            state = read_checkpoint(npz)
            sim = build(meta)
            sim.load_state_dict(state)
            root = Path(__file__).resolve().parent.parent
            log(f"  {label} from {npz.relative_to(root) if npz.is_relative_to(root) else npz}")
            return sim, state, meta
        log(f"  cached {npz.name} has other parameters: {again}")
    except (OSError, ValueError, KeyError) as err:
        log(f"  cached {npz.name} unreadable ({err}): {again}")
    return None


def store_state(sim, npz: Path, meta_path: Path, meta: dict, build):
    """Cache `sim`'s state in the checkpoint `npz` (folder made as needed) and `meta` in `meta_path`;
    return (a fresh `build()` holding the state read back, that state dict): exactly what a later run
    loads from the cache."""
    npz.parent.mkdir(parents=True, exist_ok=True)
    write_checkpoint(sim, npz)
    meta_path.write_text(json.dumps(meta, indent=2) + "\n")
    state = read_checkpoint(npz)
    sim = build()
    sim.load_state_dict(state)
    return sim, state


# ---------------------------------------------------------------------------------------------- memory


def rss_bytes() -> int:
    """Resident set size of this process now [bytes]."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return 0


def peak_rss_bytes() -> int:
    """Peak resident set size of this process so far [bytes] (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def simulation_arrays(sim) -> dict[str, np.ndarray]:
    """Every numpy array the simulation holds: particle fields (at their capacity), neighbour lists,
    pair loads and histories, wall arrays, mesh-contact slots, the pair table."""
    found: dict[str, np.ndarray] = {}
    for name, arr in sim.particles.arrays.items():
        found[f"particles.{name}"] = arr
    seen = {id(a) for a in found.values()}
    parts = {"state": sim.state, "meshes": sim.meshes, "walls": sim.walls, "model.triangles": sim.model.triangles}
    for part, holder in parts.items():
        for name, value in vars(holder).items():
            if isinstance(value, np.ndarray) and id(value) not in seen:  # shared arrays counted once
                found[f"{part}.{name}"] = value
                seen.add(id(value))
    found["model.table"] = sim.table
    for name, arr in sim.state.mesh_slots.arrays().items():  # per-particle mesh-contact slots (empty without bodies)
        found[f"mesh_slots.{name}"] = arr
    return found


def memory_report(sim) -> dict:
    """Bytes held in the simulation's arrays, per particle; neighbour pairs per particle."""
    n = sim.particles.count
    arrays = simulation_arrays(sim)
    total = int(sum(a.nbytes for a in arrays.values()))
    particle_part = int(sum(a.nbytes for k, a in arrays.items() if k.startswith("particles.")))
    pairs = len(sim.state.partners)
    return {
        "particles": n,
        "array_bytes": total,
        "bytes_per_particle": total / max(n, 1),
        "particle_field_bytes_per_particle": particle_part / max(n, 1),
        "pair_bytes_per_particle": (total - particle_part) / max(n, 1),
        "neighbour_pairs": pairs,
        "pairs_per_particle": pairs / max(n, 1),
    }


# ---------------------------------------------------------------------------------------------- timing


def _cpu_jiffies() -> tuple[int, int] | None:
    try:
        values = [int(v) for v in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    except (OSError, ValueError, IndexError):
        return None
    idle = values[3] + (values[4] if len(values) > 4 else 0)  # idle + iowait
    return sum(values[:8]), idle


def others_busy_cores(interval: float = 0.3) -> float | None:
    """Cores kept busy by other processes: the machine's CPU use over `interval` seconds while this
    process sleeps (others' work on the cores distorts the timings). None where /proc/stat is missing."""
    a = _cpu_jiffies()
    time.sleep(interval)
    b = _cpu_jiffies()
    if a is None or b is None or b[0] <= a[0]:
        return None
    busy = 1.0 - (b[1] - a[1]) / (b[0] - a[0])
    return max(0.0, busy) * (os.cpu_count() or 1)


def begin(args):
    """Shared start of a benchmark's `main`: (log, machine, liggghts binary, usable threads, refused
    threads). `log(line)` prints to stdout, or to stderr when `--json -` puts the JSON on stdout; the
    machine description includes the LIGGGHTS versions; the binary is None with `--no-liggghts` or
    when LIGGGHTS is not installed."""
    text_out = sys.stderr if args.json == "-" else sys.stdout

    def log(line: str = "") -> None:
        print(line, file=text_out, flush=True)

    machine = machine_info()
    binary = None if args.no_liggghts else liggghts_binary(args.liggghts)
    if binary:
        machine.update(liggghts_versions(binary))
    threads, refused = usable_threads(args.threads)
    return log, machine, binary, threads, refused


def parse_list(text: str) -> list[int]:
    """A comma-separated list of positive integers ("20000,1e5", underscores allowed), for argparse."""
    import argparse

    try:
        values = [int(float(v)) for v in text.replace("_", "").split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of integers")
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: give positive integers")
    return values


def parse_cases(text: str, allowed, ap, option: str) -> list[str]:
    """The comma-separated case names of `option` (e.g. "--cases"); an argparse error names the
    unknown ones and those allowed."""
    cases = [c.strip() for c in text.split(",") if c.strip()]
    unknown = [c for c in cases if c not in allowed]
    if unknown or not cases:
        ap.error(f"{option} {','.join(unknown) or '(none)'}: allowed {', '.join(allowed)}")
    return cases


def add_engine_arguments(ap) -> None:
    """The options `begin` reads, the same in every dembody-against-LIGGGHTS benchmark: --threads,
    --ranks, --json, --no-liggghts, --liggghts."""
    ap.add_argument("--threads", type=parse_list, default=[1, 2], help="dembody thread counts (default 1,2)")
    ap.add_argument("--ranks", type=parse_list, default=[1, 2], help="LIGGGHTS MPI ranks (default 1,2)")
    ap.add_argument("--json", nargs="?", const="-", default=None, metavar="PATH",
                    help="write the results as JSON to PATH, or to stdout without PATH (the text then goes to stderr)")
    ap.add_argument("--no-liggghts", action="store_true", help="skip LIGGGHTS even if installed")
    ap.add_argument("--liggghts", default=None, metavar="BIN", help="LIGGGHTS executable (default: liggghts on PATH)")


def add_quick_timing_arguments(ap, liggghts_files: str) -> None:
    """--steps, --warmup, --repeat, --quick, --liggghts-warmup, --liggghts-dir with the defaults that
    `finish_timing_arguments` fills in (smaller ones under --quick); `liggghts_files` says what
    --liggghts-dir keeps."""
    ap.add_argument("--steps", type=int, default=None, help="timed steps per setting (default 1000; --quick: 200)")
    ap.add_argument("--warmup", type=int, default=None,
                    help="untimed dembody steps before each timing (default 100; --quick: 20)")
    ap.add_argument("--repeat", type=int, default=1, help="tries per dembody setting, best kept (default 1)")
    ap.add_argument("--quick", action="store_true", help="smoke test: 3000 spheres, few steps")
    ap.add_argument("--liggghts-warmup", type=int, default=None,
                    help="untimed LIGGGHTS steps before the timed run (its contact history starts at zero; "
                         "default 200; --quick: 100)")
    ap.add_argument("--liggghts-dir", type=Path, default=None,
                    help=f"keep the LIGGGHTS {liggghts_files} here (one folder per run)")


def finish_timing_arguments(args, ap, full_particles: list[int] | None = None) -> None:
    """Fill the --quick-dependent defaults left None (particles: 3000 under --quick, else
    `full_particles`; steps 200/1000; warm-ups 20/100 and LIGGGHTS 100/200) and check the counts."""
    quick = getattr(args, "quick", False)
    if full_particles is not None and args.particles is None:
        args.particles = [3000] if quick else list(full_particles)
    for name, small, full in (("steps", 200, 1000), ("warmup", 20, 100), ("liggghts_warmup", 100, 200)):
        if getattr(args, name) is None:
            setattr(args, name, small if quick else full)
    if args.steps < 1 or args.warmup < 0 or args.liggghts_warmup < 0 or args.repeat < 1:
        ap.error("--steps and --repeat must be >= 1, the warm-ups >= 0")


def log_preamble(log, machine: dict, binary: str | None, refused: list[int], no_liggghts: bool,
                 extra: tuple[str, ...] = ()) -> None:
    """The report's head after the case title: the machine, `extra` lines, the thread counts numba
    refused, whether LIGGGHTS runs, then a blank line."""
    for line in (*format_machine(machine), *extra):
        log(line)
    if refused:
        log(f"note: thread counts {refused} skipped: numba allows at most {numba.config.NUMBA_NUM_THREADS} "
            "(NUMBA_NUM_THREADS)")
    if no_liggghts:
        log("LIGGGHTS: skipped (--no-liggghts)")
    elif not binary:
        log("LIGGGHTS: not installed (Debian package liggghts); no comparison")
    log()


def usable_threads(requested: list[int]) -> tuple[list[int], list[int]]:
    """(thread counts numba can run, those it cannot: above NUMBA_NUM_THREADS)."""
    limit = numba.config.NUMBA_NUM_THREADS
    return [k for k in requested if 1 <= k <= limit], [k for k in requested if not 1 <= k <= limit]


class CallTimer:
    """Wall time spent inside chosen callables while installed, by label: `wrap(owner, name, label)`
    replaces the attribute `name` of `owner` (a module, an object, a class) by a timing wrapper; used
    as a context manager it puts the originals back on exit. Several attributes may share a label
    (their times add up). The wrappers cost about a microsecond per call; time only callables whose
    calls take much longer (kernels, per-step bookkeeping)."""

    def __init__(self) -> None:
        self._installed: list[tuple[object, str, object, bool]] = []
        self.seconds: dict[str, float] = {}
        self.calls: dict[str, int] = {}

    def wrap(self, owner, name: str, label: str) -> None:
        original = getattr(owner, name)
        own = name in getattr(owner, "__dict__", {})
        seconds, calls = self.seconds, self.calls
        seconds.setdefault(label, 0.0)
        calls.setdefault(label, 0)
        clock = time.perf_counter

        def timed(*args, **kwargs):
            t0 = clock()
            try:
                return original(*args, **kwargs)
            finally:
                seconds[label] += clock() - t0
                calls[label] += 1

        timed.__wrapped__ = original
        setattr(owner, name, timed)
        self._installed.append((owner, name, original, own))

    def reset(self) -> None:
        for label in self.seconds:
            self.seconds[label] = 0.0
            self.calls[label] = 0

    def snapshot(self) -> dict:
        return {"seconds": dict(self.seconds), "calls": dict(self.calls)}

    def remove(self) -> None:
        while self._installed:
            owner, name, original, own = self._installed.pop()
            if own:
                setattr(owner, name, original)
            else:
                delattr(owner, name)  # the attribute came from the class: drop the instance's wrapper

    def __enter__(self) -> "CallTimer":
        return self

    def __exit__(self, *exc) -> None:
        self.remove()


def time_dembody(sim, state: dict, threads: int, steps: int, warmup: int, repeat: int = 1,
                 timer: CallTimer | None = None) -> dict:
    """Restore `state`, run `warmup` steps, then time `steps` steps at `threads` numba threads; the
    best of `repeat` tries (each from the restored state). Returns the timing and the neighbour-list
    rebuilds inside the timed steps; with an installed `timer`, also the time inside its wrapped
    callables during the timed steps of the best try (`breakdown`: seconds and calls by label)."""
    numba.set_num_threads(threads)
    others_busy = others_busy_cores()
    best = None
    for _ in range(max(1, repeat)):
        sim.load_state_dict(state)
        if warmup:
            sim.step(warmup)
        rebuilds0 = sim.rebuilds
        if timer is not None:
            timer.reset()
        gc.collect()
        gc.disable()
        try:
            t0 = time.perf_counter()
            sim.step(steps)
            seconds = time.perf_counter() - t0
        finally:
            gc.enable()
        if best is None or seconds < best[0]:
            best = (seconds, sim.rebuilds - rebuilds0, timer.snapshot() if timer is not None else None)
    seconds, rebuilds, breakdown = best
    n = sim.particles.count
    result = {"engine": "dembody", "particles": n, "threads": threads, "steps": steps,
              "seconds": seconds, "particle_steps_per_s": n * steps / seconds, "rebuilds": rebuilds,
              "warmup_steps": warmup, "repeat": repeat, "others_busy_cores": others_busy}
    if breakdown is not None:
        result["breakdown"] = breakdown
    return result


# ---------------------------------------------------------------------------------------------- compile time

_COMPILE_PROBE = textwrap.dedent("""
    import json, time
    t0 = time.perf_counter()
    import dembody
    from dembody.studies.settled_bed import build_settling_bed
    t_import = time.perf_counter() - t0
    t0 = time.perf_counter(); sim = build_settling_bed(count=300, seed=1); build1 = time.perf_counter() - t0
    t0 = time.perf_counter(); build_settling_bed(count=300, seed=2); build2 = time.perf_counter() - t0
    t0 = time.perf_counter(); sim.step(1); step1 = time.perf_counter() - t0
    t0 = time.perf_counter(); sim.step(1); step2 = time.perf_counter() - t0
    print("COMPILE_PROBE " + json.dumps({"import_s": t_import, "build1_s": build1, "build2_s": build2,
                                         "step1_s": step1, "step2_s": step2}))
""")


def _run_probe(cache_dir: str, timeout: float) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, "-c", _COMPILE_PROBE], env=env, capture_output=True, text=True,
                         timeout=timeout)
    for line in out.stdout.splitlines():
        if line.startswith("COMPILE_PROBE "):
            return json.loads(line.split(" ", 1)[1])
    raise RuntimeError(f"compile probe failed (rc {out.returncode}): {out.stderr.strip()[-2000:]}")


def compile_time(timeout: float = 1800.0) -> dict:
    """JIT compile time of the engine: a fresh process with an empty NUMBA_CACHE_DIR builds a tiny
    settling bed (the packing kernel compiles) and steps it (the neighbour and step kernels compile);
    compile = (first build - second build) + (first step - second step). A second process with the
    now filled cache gives the start-up cost when the cache is warm."""
    with tempfile.TemporaryDirectory(prefix="dembody_numba_cache_") as cache:
        cold = _run_probe(cache, timeout)
        warm = _run_probe(cache, timeout)

    def split(p: dict) -> dict:
        build = max(0.0, p["build1_s"] - p["build2_s"])
        step = max(0.0, p["step1_s"] - p["step2_s"])
        return {"total_s": build + step, "packing_s": build, "first_step_s": step, "import_s": p["import_s"]}

    return {"cold": split(cold), "cached": split(warm)}


# ---------------------------------------------------------------------------------------------- LIGGGHTS

LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
MEMORY_RE = re.compile(r"Memory usage per processor = ([0-9.eE+-]+) Mbytes")
BREAKDOWN_RE = re.compile(r"^(Pair|Neigh|Comm|Outpt|Modify|Other)\s+time \(%\) = ([0-9.eE+-]+) \(([0-9.eE+-]+)\)",
                          re.MULTILINE)


def liggghts_binary(explicit: str | None = None) -> str | None:
    """Path of the LIGGGHTS executable (`liggghts` on PATH, Debian package), or None."""
    if explicit:
        return explicit if (Path(explicit).exists() or shutil.which(explicit)) else None
    return shutil.which("liggghts")


def liggghts_versions(binary: str) -> dict:
    """Version banners of LIGGGHTS and mpirun (empty strings when they cannot be read)."""
    info = {"liggghts": "", "mpirun": ""}
    with tempfile.TemporaryDirectory(prefix="liggghts_version_") as tmp:
        try:
            out = subprocess.run([binary, "-log", "none"], input="", capture_output=True, text=True,
                                 timeout=60, cwd=tmp)
            m = re.search(r"LIGGGHTS \(Version ([^)]*)\)", out.stdout + out.stderr)
            info["liggghts"] = m.group(1) if m else "LIGGGHTS (version not printed)"
        except (OSError, subprocess.SubprocessError):
            pass
    mpirun = shutil.which("mpirun")
    if mpirun:
        try:
            out = subprocess.run([mpirun, "--version"], capture_output=True, text=True, timeout=60)
            info["mpirun"] = (out.stdout or out.stderr).strip().splitlines()[0]
        except (OSError, subprocess.SubprocessError, IndexError):
            pass
    return info


def _types_used(sim) -> int:
    return len(sim.materials.materials)


def peratomtype(values) -> str:
    """A LIGGGHTS `peratomtype` value list (one value per atom type, in material order)."""
    return " ".join(f"{v:.10g}" for v in values)


def peratomtypepair(sim, getter) -> str:
    """A LIGGGHTS `peratomtypepair` list: the type count, then getter(pair) for every pair of materials."""
    n = _types_used(sim)
    vals = [getter(sim.materials.pair(i, j)) for i in range(n) for j in range(n)]
    return f"{n} " + " ".join(f"{v:.10g}" for v in vals)


def liggghts_models(sim) -> str:
    """The `pair_style gran` / `wall/gran` model words of the simulation's contact model (Hertz with
    history, the rolling model); NotImplementedError for what LIGGGHTS' decks here do not translate."""
    c = sim.contact
    if c.normal != "hertz":
        raise NotImplementedError(f"LIGGGHTS deck: normal model {c.normal!r} is not translated (only hertz)")
    if c.limit_normal_force:
        raise NotImplementedError("LIGGGHTS deck: limit_normal_force is not translated")
    if any(m.cohesion_energy_density > 0 for m in sim.materials.materials):
        raise NotImplementedError("LIGGGHTS deck: cohesion (SJKR) is not translated")
    rolling = {"none": "", "cdt": " rolling_friction cdt", "epsd2": " rolling_friction epsd2"}
    if c.rolling not in rolling:
        raise NotImplementedError(f"LIGGGHTS deck: rolling model {c.rolling!r} is not translated")
    return "model hertz tangential history" + rolling[c.rolling]


def liggghts_walls(sim, models: str) -> list[str]:
    """One `fix wall/gran ... primitive` per axis-aligned plane wall of the simulation."""
    from dembody.engine.walls import G_NORMAL, G_POINT, WALL_PLANE

    w = sim.walls
    lines = []
    for k in range(w.count):
        if w.kind[k] != WALL_PLANE:
            raise NotImplementedError(f"LIGGGHTS deck: wall {w.names[k]!r} is not a plane")
        motion = w.motions[k]
        if np.any(np.asarray(motion.velocity, float) != 0.0) or motion.angular_velocity != 0.0:
            raise NotImplementedError(f"LIGGGHTS deck: wall {w.names[k]!r} moves")
        normal = w.geometry[k, G_NORMAL:G_NORMAL + 3]
        axis = int(np.argmax(np.abs(normal)))
        if abs(abs(normal[axis]) - 1.0) > 1e-12:
            raise NotImplementedError(f"LIGGGHTS deck: wall {w.names[k]!r} is not axis-aligned")
        pos = w.geometry[k, G_POINT + axis]
        name = re.sub(r"[^A-Za-z0-9_]", "_", w.names[k])
        lines.append(f"fix wall_{name} all wall/gran {models} primitive type {int(w.material[k]) + 1} "
                     f"{'xyz'[axis]}plane {pos:.10g}")
    return lines


def _liggghts_motion(body, t: float) -> str | None:
    """`fix move/mesh` arguments continuing the body's prescribed motion from time t (the mesh is
    written at its pose at t; LIGGGHTS moves it from the time the fix is defined). None: static."""
    from dembody.bodies import MotionLinear, MotionRotation, MotionSinusoid

    m = body.motion
    if m is None:
        return None
    if isinstance(m, MotionLinear):
        v = np.asarray(m.velocity, float)
        if not np.any(v):
            return None
        if m.start > t:
            raise NotImplementedError(f"LIGGGHTS deck: body {body.name!r} starts moving later (t = {m.start:g} s)")
        return "linear " + " ".join(f"{c:.10g}" for c in v)
    if isinstance(m, MotionRotation):
        if m.angular_speed == 0.0:
            return None
        if m.start > t:
            raise NotImplementedError(f"LIGGGHTS deck: body {body.name!r} starts turning later (t = {m.start:g} s)")
        axis = np.asarray(m.axis, float) / np.linalg.norm(m.axis) * np.sign(m.angular_speed) + 0.0  # no -0
        period = 2.0 * np.pi / abs(m.angular_speed)
        return ("rotate origin " + " ".join(f"{c:.10g}" for c in m.point) + " axis "
                + " ".join(f"{c:.10g}" for c in axis) + f" period {period:.10g}")
    if isinstance(m, MotionSinusoid):
        a = np.asarray(m.amplitude, float)
        if not np.any(a) or m.frequency == 0.0:
            return None
        # LIGGGHTS wiggle: X0 + A sin(omega (t - t_fix)); ours from t on: a (sin(omega t + phase) - ...),
        # the same only where the sine's argument is a multiple of pi at t.
        arg = (2.0 * np.pi * m.frequency * t + m.phase) % (2.0 * np.pi)
        if min(arg, 2.0 * np.pi - arg) < 1e-9:
            sign = 1.0
        elif abs(arg - np.pi) < 1e-9:
            sign = -1.0
        else:
            raise NotImplementedError(f"LIGGGHTS deck: body {body.name!r} oscillates with a phase LIGGGHTS' "
                                      "wiggle cannot start from")
        return ("wiggle amplitude " + " ".join(f"{c:.10g}" for c in sign * a)
                + f" period {1.0 / m.frequency:.10g}")
    raise NotImplementedError(f"LIGGGHTS deck: motion {type(m).__name__} of body {body.name!r} is not translated")


def _liggghts_meshes(sim, models: str, mesh_dir: Path | None) -> list[str]:
    """The bodies' meshes as ASCII STL files (world frame, current pose) in `mesh_dir`, one
    `fix mesh/surface/stress` each (type = body material + 1; torque about the body's reference
    point, `reference_point`), one `fix wall/gran ... mesh` for all of them, and a `fix move/mesh` per
    mesh of a moving body."""
    if not sim.bodies:
        return []
    if mesh_dir is None:
        raise ValueError("LIGGGHTS deck: a simulation with bodies needs a folder for the STL files")
    lo, hi = sim.domain
    ids, mesh_lines, move_lines = [], [], []
    for body in sim.bodies:
        motion = _liggghts_motion(body, sim.time)
        material = int(sim.materials.index(body.material)) + 1
        for mesh in body.meshes:
            world = mesh.transformed(body.rotation, body.position)
            if np.any(world.vertices <= lo) or np.any(world.vertices >= hi):
                raise ValueError(f"LIGGGHTS deck: mesh {mesh.name!r} of body {body.name!r} reaches the domain "
                                 "boundary; LIGGGHTS wants meshes strictly inside the box (enlarge the domain)")
            ident = f"mesh{len(ids) + 1}"
            world.save_stl(mesh_dir / f"{ident}.stl", binary=False)  # LIGGGHTS 3.x reads ASCII STL
            ids.append(ident)
            ref = " ".join(f"{c:.10g}" for c in body.reference_point_world())
            mesh_lines.append(f"fix {ident} all mesh/surface/stress file {ident}.stl type {material} "
                              f"reference_point {ref}")
            if motion:
                move_lines.append(f"fix move_{ident} all move/mesh mesh {ident} {motion}")
    return (mesh_lines + [f"fix mesh_walls all wall/gran {models} mesh n_meshes {len(ids)} meshes {' '.join(ids)}"]
            + move_lines)


def write_liggghts_data(sim, path: Path) -> None:
    """LIGGGHTS data file (atom_style granular): id type diameter density x y z, then velocities and
    angular velocities. Atom type = material index + 1."""
    p = sim.particles
    lo, hi = sim.domain
    # Particles that left the domain since the last neighbour build are still listed by dembody
    # (deleted at the next rebuild); LIGGGHTS refuses atoms outside its box: they are left out.
    inside = np.flatnonzero(np.all((p.position >= lo) & (p.position <= hi), axis=1))
    n = len(inside)
    density = np.array([m.density for m in sim.materials.materials])[p.material[inside]]
    head = [f"LIGGGHTS data written by dembody benchmarks ({n} spheres)", "",
            f"{n} atoms", f"{_types_used(sim)} atom types", "",
            f"{lo[0]:.10g} {hi[0]:.10g} xlo xhi", f"{lo[1]:.10g} {hi[1]:.10g} ylo yhi",
            f"{lo[2]:.10g} {hi[2]:.10g} zlo zhi", "", "Atoms", ""]
    ids = np.arange(1, n + 1)
    atoms = np.column_stack([ids, p.material[inside] + 1, 2.0 * p.radius[inside], density, p.position[inside]])
    vel = np.column_stack([ids, p.velocity[inside], p.angular_velocity[inside]])
    with open(path, "w") as f:
        f.write("\n".join(head) + "\n")
        np.savetxt(f, atoms, fmt=["%d", "%d", "%.17g", "%.17g", "%.17g", "%.17g", "%.17g"])
        f.write("\nVelocities\n\n")
        np.savetxt(f, vel, fmt=["%d"] + ["%.17g"] * 6)


def liggghts_deck(sim, data_file: str, warmup: int, steps: int, mesh_dir: Path | None = None,
                  mesh_loads_every: int = 0, wall_lines: list[str] | None = None, thermo_every: int = 0) -> str:
    """Input deck for the simulation's current state: same materials, contact model, walls, the
    bodies' meshes (written as STL files into `mesh_dir`) and their motions, gravity, time step and
    neighbour skin; `run warmup` (history builds up from zero) then `run steps` (timed). With
    `mesh_loads_every` > 0 the thermo output gives every that many steps each mesh's force [N] and
    torque [N m] about its body's reference point (`run_liggghts` averages them over the timed run)."""
    models = liggghts_models(sim)
    mats = sim.materials.materials
    g = np.asarray(sim.gravity, float)
    g_mag = float(np.linalg.norm(g))
    skin = sim.skin if sim.skin is not None else 0.4 * float(sim.particles.radius.max())
    lines = [
        "# generated by dembody benchmarks/harness.py",
        "atom_style granular",
        "atom_modify map array",
        "boundary f f f",
        "newton off",
        "communicate single vel yes",
        "units si",
        "processors * * 1",
        # LIGGGHTS refuses Young's moduli above 1e9 Pa in SI units (steel walls) unless told.
        "hard_particles yes" if max(m.young for m in mats) > 1e9 else "",
        f"read_data {data_file}",
        f"neighbor {skin:.10g} bin",
        "neigh_modify delay 0",
        f"fix m1 all property/global youngsModulus peratomtype {peratomtype(m.young for m in mats)}",
        f"fix m2 all property/global poissonsRatio peratomtype {peratomtype(m.poisson_ratio for m in mats)}",
        f"fix m3 all property/global coefficientRestitution peratomtypepair "
        f"{peratomtypepair(sim, lambda q: q.restitution)}",
        f"fix m4 all property/global coefficientFriction peratomtypepair {peratomtypepair(sim, lambda q: q.friction)}",
    ]
    if sim.contact.rolling != "none":
        lines.append(f"fix m5 all property/global coefficientRollingFriction peratomtypepair "
                     f"{peratomtypepair(sim, lambda q: q.rolling_friction)}")
    lines += [f"pair_style gran {models}", "pair_coeff * *", f"timestep {sim.dt:.10g}"]
    if g_mag > 0:
        d = g / g_mag
        lines.append(f"fix grav all gravity {g_mag:.10g} vector {d[0]:.10g} {d[1]:.10g} {d[2]:.10g}")
    lines += liggghts_walls(sim, models) if wall_lines is None else [w.replace("{models}", models) for w in wall_lines]
    lines += _liggghts_meshes(sim, models, mesh_dir)
    mesh_columns = ""
    if mesh_loads_every > 0 and sim.bodies:
        n_meshes = sum(len(b.meshes) for b in sim.bodies)
        mesh_columns = "".join(f" f_mesh{k + 1}[{c}]" for k in range(n_meshes) for c in range(1, 7))
    lines += [
        "fix integr all nve/sphere",
        "thermo_style custom step atoms ke" + mesh_columns,
        f"thermo {mesh_loads_every if mesh_columns else thermo_every or max(warmup, steps, 1) * 10}",
        "thermo_modify lost ignore norm no",
        f"run {warmup}" if warmup > 0 else "",
        f"run {steps}",
        "",
    ]
    return "\n".join(line for line in lines if line is not None)


def thermo_rows(text: str) -> list[list[float]]:
    """The thermo rows (numbers) of the last run in a LIGGGHTS log."""
    heads = list(re.finditer(r"^\s*Step\s+Atoms", text, re.MULTILINE))
    if not heads:
        return []
    head = heads[-1].start()
    end = text.find("Loop time", head)
    rows = []
    for line in text[head:end].splitlines()[1:]:
        try:
            rows.append([float(v) for v in line.split()])
        except ValueError:
            continue
    return rows


def run_liggghts(sim, ranks: int, steps: int, warmup: int, binary: str, keep_dir: Path | None = None,
                 timeout: float = 3600.0, mesh_loads_every: int = 0) -> dict:
    """Run the simulation's current state in LIGGGHTS on `ranks` MPI ranks and time the last run.
    With `mesh_loads_every` > 0 also the mean force and torque on each mesh over the timed run
    (`mesh_loads`: [force x, y, z, torque x, y, z] per mesh, torque about the body's reference point)."""
    mpirun = shutil.which("mpirun")
    others_busy = others_busy_cores()
    work = Path(tempfile.mkdtemp(prefix="dembody_liggghts_")) if keep_dir is None else keep_dir
    work.mkdir(parents=True, exist_ok=True)
    try:
        write_liggghts_data(sim, work / "bed.data")
        (work / "in.bench").write_text(liggghts_deck(sim, "bed.data", warmup, steps, mesh_dir=work,
                                                     mesh_loads_every=mesh_loads_every))
        if mpirun:
            cmd = [mpirun, "--oversubscribe", "-np", str(ranks)]
            if hasattr(os, "geteuid") and os.geteuid() == 0:
                cmd.insert(1, "--allow-run-as-root")
        elif ranks == 1:
            cmd = []
        else:
            raise RuntimeError("mpirun not found: LIGGGHTS can run on 1 rank only")
        cmd += [binary, "-in", "in.bench", "-log", "log.liggghts", "-echo", "none"]
        # Containers often forbid the cross-memory attach that Open MPI's shared-memory transport tries.
        env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_MCA_btl_vader_single_copy_mechanism="none")
        t0 = time.perf_counter()
        out = subprocess.run(cmd, cwd=work, capture_output=True, text=True, errors="replace",
                             timeout=timeout, env=env)
        wall = time.perf_counter() - t0
        text = out.stdout + "\n" + out.stderr
        (work / "stdout.txt").write_text(text)
        loops = LOOP_RE.findall(text)
        if out.returncode != 0 or not loops:
            tail = "\n".join(text.strip().splitlines()[-25:])
            raise RuntimeError(f"LIGGGHTS failed (rc {out.returncode}, files in {work}):\n{tail}")
        seconds, procs, nsteps, atoms = loops[-1]
        seconds, procs, nsteps, atoms = float(seconds), int(procs), int(nsteps), int(atoms)
        mem = MEMORY_RE.findall(text)
        last_loop = list(LOOP_RE.finditer(text))[-1].end()
        breakdown = {name.lower(): float(sec) for name, sec, _ in BREAKDOWN_RE.findall(text[last_loop:])}
        result = {"engine": "liggghts", "particles": atoms, "ranks": procs, "steps": nsteps,
                  "seconds": seconds, "particle_steps_per_s": atoms * nsteps / seconds,
                  "warmup_steps": warmup, "process_wall_s": wall,
                  "memory_mbytes_per_rank": float(mem[-1]) if mem else None,
                  "atoms_at_start": sim.particles.count, "others_busy_cores": others_busy}
        if breakdown:
            result["breakdown"] = breakdown  # seconds by LIGGGHTS' own loop categories (pair, modify, ...)
        if mesh_loads_every > 0 and sim.bodies:
            rows = np.array([r for r in thermo_rows(text) if len(r) > 3][1:])  # the first: the run's start
            if len(rows):
                loads = rows[:, 3:].mean(axis=0).reshape(-1, 6)
                result["mesh_loads"] = loads.tolist()
                result["mesh_loads_samples"] = len(rows)
        if "not located in any whitelist" in text:
            result["unoptimized_contact_model"] = True  # LIGGGHTS runs a generic, slower template
        if atoms != sim.particles.count:
            result["warning"] = f"LIGGGHTS ended with {atoms} of {sim.particles.count} atoms (some lost)"
        return result
    finally:
        if keep_dir is None:
            shutil.rmtree(work, ignore_errors=True)


# ---------------------------------------------------------------------------------------------- output


def time_liggghts_ranks(sim, state: dict, case: str, count: int, args, binary: str, rows: list, report: dict,
                        log, annotate=None) -> None:
    """Run the state `state` of `sim` in LIGGGHTS on each of `args.ranks` MPI ranks (`args.steps`
    after `args.liggghts_warmup` steps; decks kept under `args.liggghts_dir` when given), append each
    timing to `rows` and `report["results"]` and log it; `annotate(row)` may add fields. A failed
    run is logged and recorded with its error, the other rank counts go on."""
    n = int(sim.particles.count)
    sim.load_state_dict(state)
    for ranks in args.ranks:
        keep = None
        if args.liggghts_dir is not None:
            keep = args.liggghts_dir / f"{case}_{count}_np{ranks}"
        try:
            r = {"case": case, **run_liggghts(sim, ranks, args.steps, args.liggghts_warmup, binary, keep_dir=keep)}
        except Exception as err:  # noqa: BLE001 - one failed rank count must not end the benchmark
            log(f"  liggghts  {ranks} rank(s): failed: {err}")
            report["results"].append({"case": case, "engine": "liggghts", "particles": n, "ranks": ranks,
                                      "error": str(err)})
            continue
        if annotate is not None:
            annotate(r)
        rows.append(r)
        report["results"].append(r)
        log(result_table([r])[1] if len(rows) > 1 else "\n".join(result_table([r])))


def format_rate(x: float) -> str:
    return f"{x:,.0f}"


def result_table(rows: list[dict]) -> list[str]:
    """Timing rows as aligned text."""
    out = [f"  {'engine':<9} {'setting':<10} {'particles':>9} {'steps':>6} {'seconds':>9} "
           f"{'particle-steps/s':>17}  notes"]
    for r in rows:
        setting = (f"{r['threads']} thread{'s' if r['threads'] != 1 else ''}" if "threads" in r
                   else f"{r['ranks']} rank{'s' if r['ranks'] != 1 else ''}")
        notes = []
        if (r.get("others_busy_cores") or 0.0) > 0.2:
            notes.append(f"other processes busy on {r['others_busy_cores']:.1f} cores: unreliable")
        if "rebuilds" in r:
            notes.append(f"{r['rebuilds']} list rebuilds")
        if r.get("mesh_share") is not None:
            notes.append(f"mesh work {100 * r['mesh_share']:.0f} % of the step")
        if r.get("fix_share") is not None:
            notes.append(f"fixes (walls, meshes, integration) {100 * r['fix_share']:.0f} % of the loop")
        if r.get("memory_mbytes_per_rank"):
            notes.append(f"{r['memory_mbytes_per_rank']:.1f} MB/rank")
        if r.get("unoptimized_contact_model"):
            notes.append("contact model not whitelisted (unoptimized build)")
        if r.get("warning"):
            notes.append(r["warning"])
        out.append(f"  {r['engine']:<9} {setting:<10} {r['particles']:>9,} {r['steps']:>6} {r['seconds']:>9.2f} "
                   f"{format_rate(r['particle_steps_per_s']):>17}  {'; '.join(notes)}")
    return out


def report_ratios(rows: list[dict], case: str, particles: int, report: dict, log) -> None:
    """Append and print dembody / LIGGGHTS ratios for equal thread and rank counts."""
    ours = {r["threads"]: r for r in rows if r["engine"] == "dembody"}
    theirs = {r["ranks"]: r for r in rows if r["engine"] == "liggghts" and "error" not in r}
    for k in sorted(set(ours) & set(theirs)):
        ratio = ours[k]["particle_steps_per_s"] / theirs[k]["particle_steps_per_s"]
        report["ratios"].append({"case": case, "particles": particles, "threads": k, "ranks": k,
                                 "dembody_over_liggghts": ratio})
        log(f"  ratio dembody {k} thread{'s' if k != 1 else ''} / LIGGGHTS {k} rank{'s' if k != 1 else ''}: "
            f"{ratio:.2f} (particle-steps/s; > 1 means dembody is faster)")


def end_case(rows: list[dict], case: str, particles: int, record: dict, report: dict, log) -> None:
    """Close one case of a timing benchmark: print and append the dembody / LIGGGHTS ratios, append the
    case's record to the report, collect the garbage (the caller has dropped its simulation first)
    and end the case's block with a blank line."""
    report_ratios(rows, case, particles, report, log)
    report["cases"].append(record)
    gc.collect()
    log()


def write_report(report: dict, destination: str | None, log) -> None:
    """The JSON report to stdout ('-') or a file (its folder made as needed); nothing when
    `destination` is None or empty."""
    if destination == "-":
        json.dump(report, sys.stdout, indent=2)
        sys.stdout.write("\n")
    elif destination:
        Path(destination).parent.mkdir(parents=True, exist_ok=True)
        Path(destination).write_text(json.dumps(report, indent=2) + "\n")
        log(f"results written to {destination}")

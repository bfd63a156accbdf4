"""Benchmark: particles on triangle meshes (issue 2).

Two cases, both on the settled beds of `settled_bed.py` (PVC spheres 2.5-6 mm, Hertz-Mindlin with
tangential history + EPSD2 rolling resistance, dt 5e-5 s; the same cached beds):

  mesh_floor     the bed (100,000 spheres) rests on a floor of 49,928 triangles (158 x 158 squares, a
                 static steel mesh) instead of the analytic floor; the four sides stay analytic planes.
  moving_bodies  100 small steel paddles (box meshes of 12 triangles, one body each) on a 10 x 10
                 array cut into the top of the bed (100,000 spheres): the even ones turn about their
                 vertical axis at 120 rpm, the odd ones oscillate across their blade at 4 Hz.

For each case and thread count it prints particle-steps per second and the share of the step spent in
mesh work: the particle-triangle contact kernel (`mesh_contact.mesh_forces`), the triangle grid
rebuilt whenever a body moved, the world triangles and body arrays updated from the poses, the
prescribed body motions and the body loads. If LIGGGHTS is installed (Debian package `liggghts`) the
same state runs there (`fix mesh/surface/stress`, `fix wall/gran ... mesh`, `fix move/mesh`) on 1 and
2 MPI ranks and the ratio dembody / LIGGGHTS is printed (> 1: dembody is faster).

    .venv/bin/python benchmarks/mesh_cases.py                  # 100,000 spheres; 1000 steps
    .venv/bin/python benchmarks/mesh_cases.py --quick          # 3,000 spheres, 200 steps, ~1 min
    .venv/bin/python benchmarks/mesh_cases.py --cases moving_bodies --threads 2 --json out.json

The mesh states (the settled bed moved onto the mesh floor or cut around the paddles, then relaxed)
are cached in benchmarks/.cache/<case>_<N>_<T or B>.npz with their parameters in the .json beside.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import harness  # noqa: E402  (imports dembody first: it selects the threading layer)
import numba  # noqa: E402
import numpy as np  # noqa: E402
import settled_bed as bed  # noqa: E402  (its cached beds, settling rules and argument helpers)

from dembody.engine import mesh_contact  # noqa: E402
from dembody.engine.simulation import Simulation  # noqa: E402
from dembody.geometry.mesh import cylinder  # noqa: E402
from dembody.io.build import build_simulation  # noqa: E402
from dembody.io.case import Case, parse_case  # noqa: E402
from dembody.studies.common import mesh_entry, pvc_steel_case_part  # noqa: E402
from dembody.studies.settled_bed import settle  # noqa: E402

BENCHMARK = "mesh_cases"
CASES = ("mesh_floor", "moving_bodies", "drum")
CACHE_DIR = HERE / ".cache"

REFERENCE_PARTICLES = 100_000  # the case: 100,000 spheres, 50,000 triangles, 100 bodies
REFERENCE_DIVISIONS = 158      # floor squares per side at the reference size: 2 x 158^2 = 49,928 triangles
REFERENCE_ARRAY = 10           # paddles per side at the reference size: 100 bodies
MARGIN = 0.01                  # m: the domain reaches this far beyond the container (LIGGGHTS wants meshes
                               # strictly inside its box)

# Paddles, in units of the array pitch P = bed side / paddles per side: a blade 0.6 P long (x) and
# 0.15 P thick (y), reaching IMMERSION below the bed surface (at most half the bed) and FREEBOARD above.
BLADE_LENGTH = 0.60
BLADE_THICKNESS = 0.15
IMMERSION = 0.020              # m
FREEBOARD = 0.010              # m
SPIN = 4.0 * math.pi           # rad/s (120 rpm), even paddles, alternating sense
WIGGLE_AMPLITUDE = 0.10        # x P, odd paddles, across the blade (y)
WIGGLE_FREQUENCY = 4.0         # Hz

# Drum (issue 7): a closed steel cylinder mesh (48 segments, end caps) with its axis along x, DRUM_LENGTH
# x the box side long, radius DRUM_RADIUS x the bed height, its axis DRUM_DEPTH x its radius below the bed
# surface, turning at DRUM_SPEED about its axis.
DRUM_RADIUS = 0.25
DRUM_LENGTH = 0.80
DRUM_DEPTH = 0.50
DRUM_SEGMENTS = 48
DRUM_SPEED = 2.0 * math.pi     # rad/s (60 rpm)

# After the settled bed is moved into a case (re-inserted: contact history starts at zero) it relaxes
# RELAX_TIME, then CHUNK_TIME more at a time (at most EXTRA_TIME) until the rms speed < QUIET_SPEED.
RELAX_TIME = 0.05              # s
CHUNK_TIME = 0.05              # s
EXTRA_TIME = 0.15              # s
QUIET_SPEED = 0.01             # m/s
CASE_RULE = 1                  # bump when a case's construction changes (invalidates the cache)

TIMED = {  # the mesh work timed inside each step: label -> (short name, what is wrapped)
    "contacts": ("contact kernel", "mesh_contact.mesh_forces"),
    "grid": ("triangle grid", "Simulation._ensure_triangle_grid"),
    "poses": ("mesh poses", "Simulation._update_meshes"),
    "motions": ("body motions", "RigidBody.apply_motion"),
    "loads": ("body loads", "mesh_contact.body_loads"),
}


# ---------------------------------------------------------------------------------------------- cases


def case_dict(name: str, domain, walls: list[dict], bodies: list[dict]) -> dict:
    """A mesh case's dict: the settled bed's materials (PVC 0, steel 1) and contact model (Hertz-Mindlin,
    EPSD2), its dt, gravity, `domain` ((min, max) [m]), `walls` and `bodies`; `time.end` is nominal (the
    benchmark steps)."""
    return {"name": name, "domain": {"min": domain[0], "max": domain[1]}, "gravity": (0.0, 0.0, -9.81),
            **pvc_steel_case_part(), "walls": walls, "bodies": bodies, "time": {"step": bed.BED["dt"], "end": 1.0}}


def _plane(name: str, point, normal) -> dict:
    return {"type": "plane", "name": name, "material": "steel", "point": point, "normal": normal}


def _open_box(side: float, top: float) -> dict:
    return {"type": "box", "name": "box", "material": "steel", "min": (0.0, 0.0, 0.0), "max": (side, side, top),
            "open_top": True}


def default_divisions(count: int) -> int:
    """Floor squares per side: the reference triangle size (49,928 triangles under 100,000 spheres)."""
    return max(1, round(REFERENCE_DIVISIONS * (count / REFERENCE_PARTICLES) ** (1.0 / 3.0)))


def default_bodies(count: int) -> int:
    """Paddles: the reference array pitch (100 paddles over 100,000 spheres), a square array."""
    return max(1, round(REFERENCE_ARRAY * (count / REFERENCE_PARTICLES) ** (1.0 / 3.0))) ** 2


def _domain(side: float, top: float):
    return ((-MARGIN, -MARGIN, -MARGIN), (side + MARGIN, side + MARGIN, top + MARGIN))


def mesh_floor_case(geometry: dict) -> Case:
    """Square box of side `side`: a steel floor mesh of 2 x divisions^2 triangles at z = 0 and four
    analytic steel side planes; no particles."""
    side, top, n = geometry["side"], geometry["top"], geometry["divisions"]
    walls = [_plane("side_xmin", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)), _plane("side_xmax", (side, 0.0, 0.0), (-1.0, 0.0, 0.0)),
             _plane("side_ymin", (0.0, 0.0, 0.0), (0.0, 1.0, 0.0)), _plane("side_ymax", (0.0, side, 0.0), (0.0, -1.0, 0.0))]
    floor = {"type": "plate", "size": (side, side), "divisions": (n, n), "offset": (side / 2, side / 2, 0.0)}
    return parse_case(case_dict("mesh_floor", _domain(side, top), walls,
                                [{"name": "floor", "material": "steel", "meshes": [floor]}]), "mesh_floor")


def build_mesh_floor(geometry: dict) -> Simulation:
    """The simulation of `mesh_floor_case`."""
    return build_simulation(mesh_floor_case(geometry))


def paddle_layout(geometry: dict) -> list[dict]:
    """Centre, size and motion of each paddle: row-major on an m x m array (m = ceil(sqrt(B)))."""
    side, h, count = geometry["side"], geometry["bed_height"], geometry["bodies"]
    m = math.ceil(math.sqrt(count))
    pitch = side / m
    depth = min(IMMERSION, 0.5 * h)
    height = depth + FREEBOARD
    out = []
    for k in range(count):
        i, j = k % m, k // m
        centre = ((i + 0.5) * pitch, (j + 0.5) * pitch, h - depth + 0.5 * height)
        out.append({"name": f"paddle{k:03d}", "centre": centre,
                    "size": (BLADE_LENGTH * pitch, BLADE_THICKNESS * pitch, height),
                    "kind": "spin" if k % 2 == 0 else "wiggle",
                    "sense": 1.0 if (k // 2) % 2 == 0 else -1.0})
    return out


def moving_bodies_case(geometry: dict, moving: bool = True) -> Case:
    """The settled bed's steel box (analytic, open top) with the paddles; `moving=False`: at rest (for
    relaxing the bed around them). Motions start at t = 0 from the paddles' initial poses."""
    side, top = geometry["side"], geometry["top"]
    bodies = []
    for p in paddle_layout(geometry):
        body = {"name": p["name"], "material": "steel", "meshes": [{"type": "box", "size": p["size"]}],
                "position": p["centre"]}
        if moving and p["kind"] == "spin":
            body["motion"] = {"type": "rotation", "axis": (0.0, 0.0, 1.0), "point": p["centre"],
                              "angular_speed": p["sense"] * SPIN}
        elif moving:
            pitch = p["size"][0] / BLADE_LENGTH
            body["motion"] = {"type": "sinusoid", "amplitude": (0.0, p["sense"] * WIGGLE_AMPLITUDE * pitch, 0.0),
                              "frequency": WIGGLE_FREQUENCY}
        bodies.append(body)
    return parse_case(case_dict("moving_bodies", _domain(side, top), [_open_box(side, top)], bodies), "moving_bodies")


def build_moving_bodies(geometry: dict, moving: bool = True) -> Simulation:
    """The simulation of `moving_bodies_case`."""
    return build_simulation(moving_bodies_case(geometry, moving))


def drum_layout(geometry: dict) -> dict:
    """Centre [m], radius [m] and length [m] of the drum in the bed."""
    side, h = geometry["side"], geometry["bed_height"]
    radius = DRUM_RADIUS * h
    return {"centre": (0.5 * side, 0.5 * side, h - DRUM_DEPTH * radius), "radius": radius,
            "length": DRUM_LENGTH * side}


def drum_case(geometry: dict, moving: bool = True) -> Case:
    """The settled bed's steel box (analytic, open top) with a closed cylinder mesh turning about its
    axis (along x) in the bed; the torque about the axis is the drum's reference-point torque."""
    side, top = geometry["side"], geometry["top"]
    d = drum_layout(geometry)
    to_x = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # mesh z axis -> world x
    mesh = cylinder(d["radius"], d["length"], segments=DRUM_SEGMENTS, caps=True, name="drum").transformed(to_x)
    body = {"name": "drum", "material": "steel", "meshes": [mesh_entry(mesh)], "position": d["centre"]}
    if moving:
        body["motion"] = {"type": "rotation", "axis": (1.0, 0.0, 0.0), "point": d["centre"], "angular_speed": DRUM_SPEED}
    return parse_case(case_dict("drum", _domain(side, top), [_open_box(side, top)], [body]), "drum")


def build_drum(geometry: dict, moving: bool = True) -> Simulation:
    """The simulation of `drum_case`."""
    return build_simulation(drum_case(geometry, moving))


def outside_drum(x: np.ndarray, r: np.ndarray, geometry: dict) -> np.ndarray:
    """Mask of spheres that do not overlap the drum (a solid cylinder along x)."""
    d = drum_layout(geometry)
    c = np.asarray(d["centre"])
    radial = np.hypot(x[:, 1] - c[1], x[:, 2] - c[2])
    axial = np.abs(x[:, 0] - c[0])
    gap_r = np.maximum(radial - d["radius"], 0.0)
    gap_a = np.maximum(axial - 0.5 * d["length"], 0.0)
    return gap_r * gap_r + gap_a * gap_a >= r * r


def outside_paddles(x: np.ndarray, r: np.ndarray, geometry: dict) -> np.ndarray:
    """Mask of spheres that do not overlap any paddle (paddles axis-aligned at rest)."""
    keep = np.ones(len(r), bool)
    for p in paddle_layout(geometry):
        gap = np.maximum(np.abs(x - np.asarray(p["centre"])) - 0.5 * np.asarray(p["size"]), 0.0)
        keep &= np.sum(gap * gap, axis=1) >= r * r
    return keep


def case_geometry(case: str, settled_sim, count: int, divisions: int, bodies: int, bed_height: float) -> dict:
    side = float(settled_sim.domain[1][0])
    top = float(settled_sim.domain[1][2])
    if case == "mesh_floor":
        return {"side": side, "top": top, "divisions": divisions, "triangles": 2 * divisions ** 2}
    if case == "drum":
        geometry = {"side": side, "bed_height": bed_height}
        d = drum_layout(geometry)
        return {**geometry, "top": max(top, d["centre"][2] + d["radius"] + MARGIN)}
    geometry = {"side": side, "bed_height": bed_height, "bodies": bodies}
    top = max(top, max(p["centre"][2] + 0.5 * p["size"][2] for p in paddle_layout({**geometry, "top": top})))
    return {**geometry, "top": top}


def build_case(case: str, geometry: dict, moving: bool = True) -> Simulation:
    if case == "drum":
        return build_drum(geometry, moving)
    return build_mesh_floor(geometry) if case == "mesh_floor" else build_moving_bodies(geometry, moving)


def relax(sim, log) -> dict:
    """Relax a re-inserted bed; returns what happened."""
    t0 = time.perf_counter()
    start = sim.time
    settle(sim, RELAX_TIME)
    extra = 0.0
    while bed.rms_speed(sim) > QUIET_SPEED and extra < EXTRA_TIME - 1e-12:
        settle(sim, CHUNK_TIME)
        extra += CHUNK_TIME
    d = sim.diagnostics()
    info = {"simulated_s": sim.time - start, "wall_s": time.perf_counter() - t0, "rms_speed": bed.rms_speed(sim),
            "quiet": bed.rms_speed(sim) <= QUIET_SPEED, "max_overlap_ratio": d.max_overlap_ratio,
            "mesh_contacts": int(np.asarray(sim.state.mesh_contacts).sum())}
    log(f"  relaxed in {info['wall_s']:.1f} s wall ({info['simulated_s']:.3f} s simulated, rms speed "
        f"{info['rms_speed'] * 1e3:.2f} mm/s{'' if info['quiet'] else ', NOT quiet'}, "
        f"{info['mesh_contacts']:,} mesh contacts)")
    return info


def case_parameters(case: str, count: int, size: int) -> dict:
    """What determines a cached case state (the bed's own parameters included)."""
    constants = {"margin": MARGIN, "relax_time": RELAX_TIME, "chunk_time": CHUNK_TIME, "extra_time": EXTRA_TIME,
                 "quiet_speed": QUIET_SPEED, "case_rule": CASE_RULE}
    if case == "mesh_floor":
        constants["divisions"] = size
    elif case == "drum":
        constants.update(drum_radius=DRUM_RADIUS, drum_length=DRUM_LENGTH, drum_depth=DRUM_DEPTH,
                         drum_segments=DRUM_SEGMENTS)
    else:
        constants.update(bodies=size, blade_length=BLADE_LENGTH, blade_thickness=BLADE_THICKNESS,
                         immersion=IMMERSION, freeboard=FREEBOARD)
    return {"case": case, "bed": bed.bed_parameters(count), **constants}


def case_state(case: str, count: int, size: int, args, threads: int, log):
    """(simulation, state dict, record) of a case; from the cache when it matches, else made from the
    settled bed of `settled_bed.py` (itself cached) and cached."""
    tag = f"{case}_{count}" if case == "drum" else f"{case}_{count}_{2 * size ** 2 if case == 'mesh_floor' else size}"
    npz, meta_path = args.cache_dir / f"{tag}.npz", args.cache_dir / f"{tag}.json"
    params = case_parameters(case, count, size)
    cached = None if args.resettle else harness.cached_state(
        npz, meta_path, params, lambda meta: build_case(case, meta["geometry"]), log, "case state", "building it again")
    if cached:
        sim, state, meta = cached
        return sim, state, {**meta, "from_cache": True}
    settled, _, settling = bed.settled_bed(count, args.cache_dir, args.resettle, threads, log)
    p = settled.particles
    if np.any(p.material != p.material[0]):
        raise RuntimeError("the settled bed holds more than one material")
    height = settling.get("bed_height") or float(np.percentile(p.position[:, 2] + p.radius, 99.0))
    geometry = case_geometry(case, settled, count, size, size, height)
    x, r = p.position.copy(), p.radius.copy()
    del settled
    if case == "drum":
        keep = outside_drum(x, r, geometry)
    else:
        keep = np.ones(len(r), bool) if case == "mesh_floor" else outside_paddles(x, r, geometry)
    numba.set_num_threads(threads)
    sim = build_case(case, geometry, moving=False)
    sim.insert_spheres(x[keep], 2.0 * r[keep], "pvc", np.zeros((int(keep.sum()), 3)))
    what = (f"onto a floor of {geometry['triangles']:,} triangles" if case == "mesh_floor"
            else f"around the drum ({int((~keep).sum()):,} spheres in its way removed)" if case == "drum"
            else f"around {size} paddles ({int((~keep).sum()):,} spheres in their way removed)")
    log(f"  {int(keep.sum()):,} spheres of the settled bed moved {what}; relaxing ...")
    info = relax(sim, log)
    sim.time, sim.step_count = 0.0, 0  # the clock of the timed runs: motions start at t = 0
    meta = {"parameters": params, "geometry": geometry, "settling": settling, "relax": info,
            "removed": int((~keep).sum())}
    sim, state = harness.store_state(sim, npz, meta_path, meta, lambda: build_case(case, geometry))
    return sim, state, {**meta, "from_cache": False}


# ---------------------------------------------------------------------------------------------- measuring


def mesh_timer(sim) -> harness.CallTimer:
    """Timing wrappers around the mesh work of `sim` (TIMED; remove with .remove() or a with block)."""
    t = harness.CallTimer()
    for label, (_, target) in TIMED.items():
        owner, name = target.split(".")
        if owner == "mesh_contact":
            t.wrap(mesh_contact, name, label)
        elif owner == "Simulation":
            t.wrap(sim, name, label)
        else:
            for b in sim.bodies:
                t.wrap(b, name, label)
    return t


def broad_phase(sim) -> dict | None:
    """What the mesh kernel's broad phase looks at in the current state: per particle, the triangle
    entries in the grid cells its box overlaps, with the kernel's clamping of cells to the grid (a
    particle outside the triangles' bounds scans the nearest boundary cells) and without it (only
    particles whose box reaches the grid). From the simulation's triangle grid; None if absent."""
    grid = sim.meshes.grid
    if grid is None:
        return None
    origin, cell, dims, start, _ = grid
    p = sim.particles
    x, r = p.position[: p.count], p.radius[: p.count]
    per_cell = np.diff(start)

    def scanned(clamp: bool) -> np.ndarray:
        lo, hi, reach = [], [], np.ones(len(r), bool)
        for a in range(3):
            l_raw = np.trunc((x[:, a] - r - origin[a]) / cell).astype(np.int64)  # int() as in the kernel
            h_raw = np.trunc((x[:, a] + r - origin[a]) / cell).astype(np.int64)
            reach &= (x[:, a] + r >= origin[a]) & (x[:, a] - r <= origin[a] + dims[a] * cell)
            lo.append(np.clip(l_raw, 0, dims[a] - 1))
            hi.append(np.clip(h_raw, 0, dims[a] - 1))
        total = np.zeros(len(r), np.int64)
        span = max(int(np.max(hi[a] - lo[a], initial=0)) for a in range(3)) + 1
        for dz in range(span):
            for dy in range(span):
                for dx in range(span):
                    cz, cy, cx = lo[2] + dz, lo[1] + dy, lo[0] + dx
                    ok = (cz <= hi[2]) & (cy <= hi[1]) & (cx <= hi[0])
                    c = (np.minimum(cz, dims[2] - 1) * dims[1] + np.minimum(cy, dims[1] - 1)) * dims[0] \
                        + np.minimum(cx, dims[0] - 1)
                    total += np.where(ok, per_cell[c], 0)
        return total if clamp else np.where(reach, total, 0)

    clamped, reaching = scanned(True), scanned(False)
    contacts = np.asarray(sim.state.mesh_contacts)
    return {"grid_cells": [int(d) for d in dims], "cell_size": float(cell),
            "particles_scanning": int(np.count_nonzero(clamped)),
            "entries_per_scanning_particle": float(clamped.sum() / max(np.count_nonzero(clamped), 1)),
            "max_entries": int(clamped.max(initial=0)),
            "particles_reaching_grid": int(np.count_nonzero(reaching)),
            "entries_if_not_clamped": int(reaching.sum()), "entries": int(clamped.sum()),
            "particles_in_contact": int(np.count_nonzero(contacts)),
            "max_candidates": mesh_contact.MAX_CANDIDATES}


def mesh_shares(r: dict) -> dict:
    seconds = r["breakdown"]["seconds"]
    shares = {k: v / r["seconds"] for k, v in seconds.items()}
    shares["total"] = sum(seconds.values()) / r["seconds"]
    return shares


def describe_case(case: str, sim, meta: dict) -> list[str]:
    g = meta["geometry"]
    n = sim.particles.count
    if case == "mesh_floor":
        return [f"{n:,} spheres in a {g['side'] * 1e3:.0f} mm square box on a floor mesh of {g['triangles']:,} "
                f"triangles ({g['divisions']} x {g['divisions']} squares of {g['side'] / g['divisions'] * 1e3:.2f} mm); "
                "sides: analytic planes"]
    if case == "drum":
        d = drum_layout(g)
        return [f"{n:,} spheres in a {g['side'] * 1e3:.0f} mm square box (bed {g['bed_height'] * 1e3:.0f} mm deep) "
                f"with a closed drum mesh ({DRUM_SEGMENTS} segments, {4 * DRUM_SEGMENTS} triangles), radius "
                f"{d['radius'] * 1e3:.1f} mm, length {d['length'] * 1e3:.0f} mm, axis along x "
                f"{DRUM_DEPTH * d['radius'] * 1e3:.1f} mm below the surface, turning at {DRUM_SPEED * 30 / math.pi:.0f} rpm"]
    layout = paddle_layout(g)
    size = layout[0]["size"]
    m = math.ceil(math.sqrt(len(layout)))
    return [f"{n:,} spheres in a {g['side'] * 1e3:.0f} mm square box (bed {g['bed_height'] * 1e3:.0f} mm deep) "
            f"with {len(layout)} paddles on a {m} x {m} array ({len(layout) * 12:,} triangles)",
            f"  paddles {size[0] * 1e3:.1f} x {size[1] * 1e3:.1f} x {size[2] * 1e3:.1f} mm, "
            f"{min(IMMERSION, 0.5 * g['bed_height']) * 1e3:.0f} mm deep in the bed; even ones turn at "
            f"{SPIN * 30 / math.pi:.0f} rpm, odd ones oscillate {WIGGLE_AMPLITUDE * size[0] / BLADE_LENGTH * 1e3:.1f} mm "
            f"at {WIGGLE_FREQUENCY:g} Hz"]


# ---------------------------------------------------------------------------------------------- main


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", default=",".join(CASES), help=f"comma-separated, of {', '.join(CASES)} (default both)")
    ap.add_argument("--particles", type=bed.parse_list, default=None,
                    help="bed sizes, comma-separated (default 100000; --quick: 3000)")
    ap.add_argument("--triangles", type=int, default=None,
                    help="floor triangles of mesh_floor (default: the triangle size of 50,000 under 100,000 "
                         "spheres, i.e. 49,928 there; rounded to 2 n^2)")
    ap.add_argument("--bodies", type=int, default=None,
                    help="paddles of moving_bodies (default: the pitch of 100 over 100,000 spheres, a square number)")
    harness.add_engine_arguments(ap)
    harness.add_quick_timing_arguments(ap, "decks, STL and data files and logs")
    ap.add_argument("--cache-dir", type=Path, default=CACHE_DIR, help=f"settled beds and case states (default {CACHE_DIR})")
    ap.add_argument("--resettle", action="store_true", help="settle the beds and build the case states again")
    args = ap.parse_args(argv)
    args.cases = harness.parse_cases(args.cases, CASES, ap, "--cases")
    harness.finish_timing_arguments(args, ap, full_particles=[REFERENCE_PARTICLES])
    if (args.triangles is not None and args.triangles < 2) or (args.bodies is not None and args.bodies < 1):
        ap.error("--triangles must be >= 2, --bodies >= 1")
    return args


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    log, machine, binary, threads, refused = harness.begin(args)
    report = {"benchmark": BENCHMARK, "machine": machine,
              "settings": {"cases": args.cases, "particles": args.particles, "triangles": args.triangles,
                           "bodies": args.bodies, "steps": args.steps, "warmup": args.warmup,
                           "liggghts_warmup": args.liggghts_warmup, "threads": threads, "ranks": args.ranks,
                           "repeat": args.repeat, "quick": args.quick, "bed": bed.BED},
              "cases": [], "results": [], "ratios": []}

    log("dembody benchmark: settled PVC beds (2.5-6 mm) on triangle meshes: a fine static floor, moving paddles")
    log(f"  Hertz-Mindlin + tangential history + EPSD2 rolling resistance, dt {bed.BED['dt']:g} s")
    harness.log_preamble(log, machine, binary, refused, args.no_liggghts)

    # Load (or compile) the kernels in this process before any timing, mesh kernels included.
    warm = build_mesh_floor({"side": 0.05, "top": 0.05, "divisions": 4})
    warm.insert_spheres([[0.025, 0.025, 0.0029]], [0.006], "pvc")
    warm.step(2)
    del warm

    settle_threads = max(threads) if threads else 1
    for case in args.cases:
        for count in args.particles:
            if case == "mesh_floor":
                size = (max(1, round(math.sqrt(args.triangles / 2))) if args.triangles is not None
                        else default_divisions(count))
            else:
                size = args.bodies if args.bodies is not None else default_bodies(count)
            log(f"{case}: bed of {count:,} spheres")
            try:
                sim, state, meta = case_state(case, count, size, args, settle_threads, log)
            except Exception as err:  # noqa: BLE001  (report and go on with the next case)
                log(f"  could not build the case: {type(err).__name__}: {err}")
                report["cases"].append({"case": case, "particles": count, "error": str(err)})
                log()
                continue
            n = sim.particles.count
            for line in describe_case(case, sim, meta):
                log(f"  {line}")
            record = {"case": case, "particles": n, "geometry": meta["geometry"], "relax": meta.get("relax"),
                      "settling": meta.get("settling"), "removed": meta.get("removed", 0),
                      "from_cache": meta["from_cache"]}
            rows = []
            timer = mesh_timer(sim)
            try:
                for k in threads:
                    try:
                        r = {"case": case, **harness.time_dembody(sim, state, k, args.steps, args.warmup,
                                                                  args.repeat, timer=timer)}
                    except RuntimeError as err:  # e.g. more candidate triangles than the kernel holds
                        log(f"  dembody   {k} thread(s): failed: {err}")
                        report["results"].append({"case": case, "engine": "dembody", "particles": n,
                                                  "threads": k, "error": str(err)})
                        continue
                    r["mesh_shares"] = mesh_shares(r)
                    r["mesh_share"] = r["mesh_shares"]["total"]
                    rows.append(r)
                    report["results"].append(r)
                    log(harness.result_table([r])[1] if len(rows) > 1 else "\n".join(harness.result_table([r])))
                    s = r["mesh_shares"]
                    log("            mesh work: " + ", ".join(f"{name} {100 * s[label]:.1f} %"
                                                        for label, (name, _) in TIMED.items())
                        + f" of the step ({r['seconds'] / r['steps'] * 1e3:.2f} ms)")
            finally:
                timer.remove()
            record["broad_phase"] = broad_phase(sim)
            if binary:
                def fix_share(r):
                    # LIGGGHTS 3.8 books its fixes (walls, meshes and their motion, integration,
                    # gravity) under "Other" (older versions: "Modify"): an upper bound of its mesh work.
                    if r.get("breakdown"):
                        b = r["breakdown"]
                        r["fix_share"] = (b.get("modify", 0.0) + b.get("other", 0.0)) / r["seconds"]

                harness.time_liggghts_ranks(sim, state, case, count, args, binary, rows, report, log, fix_share)
            bp = record["broad_phase"]
            if bp:
                log(f"  mesh broad phase: {bp['particles_scanning']:,} of {n:,} particles scan triangles "
                    f"({bp['entries_per_scanning_particle']:.0f} grid entries each on average, at most "
                    f"{bp['max_entries']}; the kernel holds {bp['max_candidates']} candidates); "
                    f"{bp['particles_reaching_grid']:,} reach the triangles' grid, "
                    f"{bp['particles_in_contact']:,} touch a mesh")
                if bp["entries"] > 1.5 * bp["entries_if_not_clamped"]:
                    log(f"    {bp['entries'] - bp['entries_if_not_clamped']:,} of the {bp['entries']:,} entries "
                        "scanned come from particles outside the grid, clamped to its boundary cells")
            del sim, state
            harness.end_case(rows, case, n, record, report, log)

    harness.write_report(report, args.json, log)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark case: discharge of a square hopper (issue 7), a flowing case where neighbour lists change often.

PVC spheres 2.5-6 mm (the settled bed's material and contact model: Hertz-Mindlin with tangential
history + EPSD2, dt 5e-5 s) fill a square bin of side W (four analytic steel planes) above a steel
funnel mesh (four trapezoids, 8 triangles, walls 60 deg from the horizontal) that ends in a square
outlet of side OUTLET at z = 0. Spheres falling below z = -DROP leave the domain and are deleted
(lost), in LIGGGHTS as in dembody (`boundary f f f`, lost atoms ignored).

The state: the spheres are packed at random (solid fraction 0.27) in the bin above the funnel and
fall into it with the outlet open; after the fall time plus FLOW_TIME the discharge is steady and the
state is cached in benchmarks/.cache/hopper_<N>.npz (parameters in hopper_<N>.json). Timed runs
continue the discharge from there. `run_all.py` times it; this module only builds the case.

W follows from N: the settled column (solid fraction 0.6) is 1.5 W high (W = 100 mm for 20,000 spheres).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import harness  # noqa: E402  (imports dembody first: it selects the threading layer)
import numba  # noqa: E402
import numpy as np  # noqa: E402
import settled_bed as bed  # noqa: E402  (the bed's dt and cache folder)
from mesh_cases import case_dict  # noqa: E402  (PVC and steel, as the other mesh cases)

from dembody.engine.simulation import Simulation  # noqa: E402
from dembody.geometry.mesh import TriangleMesh  # noqa: E402
from dembody.io.build import build_simulation  # noqa: E402
from dembody.io.case import Case, parse_case  # noqa: E402
from dembody.particles.distributions import SizeUniform  # noqa: E402
from dembody.studies.common import mesh_entry  # noqa: E402
from dembody.studies.settled_bed import settle  # noqa: E402

CASE = "hopper"
MIN_D, MAX_D = 0.0025, 0.006   # m, the settled bed's sizes
OUTLET = 0.030                 # m, square outlet side (5 largest diameters)
WALL_ANGLE = 60.0              # deg from the horizontal
COLUMN = 1.5                   # settled column height / W
FILL_FRACTION = 0.27           # solid fraction of the initial random packing
DROP = 0.05                    # m below the outlet: spheres are deleted there
FLOW_TIME = 0.15               # s of discharge after the fall before the state is taken
MARGIN = 0.01                  # m beyond the bin (LIGGGHTS wants meshes strictly inside its box)
CASE_RULE = 2                  # bump when the construction changes (invalidates the cache)


def geometry_for(count: int) -> dict:
    """Bin side W [m], funnel height [m], fill height [m] and domain top [m] for `count` spheres."""
    solid = count * SizeUniform(MIN_D, MAX_D).mean_volume()
    side = (solid / 0.6 / COLUMN) ** (1.0 / 3.0)
    funnel = 0.5 * (side - OUTLET) * math.tan(math.radians(WALL_ANGLE))
    fill = solid / FILL_FRACTION / side ** 2
    return {"count": int(count), "side": side, "funnel_height": funnel, "fill_height": fill,
            "top": funnel + fill + 2.0 * MAX_D}


def funnel_mesh(g: dict) -> TriangleMesh:
    """Four trapezoids from the bin's square (side W at the funnel height) to the outlet at z = 0."""
    w, h, half = g["side"], g["funnel_height"], 0.5 * OUTLET
    c = 0.5 * w
    top = [(0.0, 0.0, h), (w, 0.0, h), (w, w, h), (0.0, w, h)]
    bottom = [(c - half, c - half, 0.0), (c + half, c - half, 0.0), (c + half, c + half, 0.0), (c - half, c + half, 0.0)]
    vertices = np.array(top + bottom, float)
    triangles = []
    for k in range(4):
        k1 = (k + 1) % 4
        triangles += [(k, k1, 4 + k1), (k, 4 + k1, 4 + k)]
    return TriangleMesh(vertices, np.array(triangles, np.int64), "funnel")


def hopper_case(g: dict, fill: bool = False) -> Case:
    """The hopper (four steel bin planes, the funnel mesh, the settled bed's materials and dt); with
    `fill` the `count` spheres packed at random in the bin above the funnel (seed of the bed)."""
    w = g["side"]
    planes = [("bin_xmin", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)), ("bin_xmax", (w, 0.0, 0.0), (-1.0, 0.0, 0.0)),
              ("bin_ymin", (0.0, 0.0, 0.0), (0.0, 1.0, 0.0)), ("bin_ymax", (0.0, w, 0.0), (0.0, -1.0, 0.0))]
    domain = ((-MARGIN, -MARGIN, -DROP), (w + MARGIN, w + MARGIN, g["top"] + MARGIN))
    data = case_dict(CASE, domain, [{"type": "plane", "name": n, "material": "steel", "point": x, "normal": v}
                                    for n, x, v in planes],
                     [{"name": "funnel", "material": "steel", "meshes": [mesh_entry(funnel_mesh(g))]}])
    if fill:
        data["particles"] = [{"material": "pvc",
                              "size": {"distribution": "uniform", "min_diameter": MIN_D, "max_diameter": MAX_D},
                              "region": {"type": "box", "min": (0.0, 0.0, g["funnel_height"]),
                                         "max": (w, w, g["funnel_height"] + g["fill_height"])},
                              "count": g["count"], "seed": bed.BED["seed"]}]
    return parse_case(data, CASE)


def build(g: dict) -> Simulation:
    """The hopper without particles (`hopper_case`)."""
    return build_simulation(hopper_case(g))


def parameters(count: int) -> dict:
    return {"case": CASE, "count": int(count), "dt": bed.BED["dt"], "seed": bed.BED["seed"], "outlet": OUTLET,
            "wall_angle": WALL_ANGLE, "column": COLUMN, "fill_fraction": FILL_FRACTION, "drop": DROP,
            "flow_time": FLOW_TIME, "margin": MARGIN, "case_rule": CASE_RULE}


def describe(sim, meta: dict) -> list[str]:
    g = meta["geometry"]
    return [f"{sim.particles.count:,} spheres discharging from a {g['side'] * 1e3:.0f} mm square bin through a "
            f"funnel mesh (8 triangles, walls {WALL_ANGLE:g} deg) with a {OUTLET * 1e3:.0f} mm square outlet; "
            f"{meta['flow']['discharged']:,} spheres had left when the state was taken "
            f"({meta['flow']['rate_per_s']:,.0f} per second)"]


def case_state(count: int, cache_dir: Path, rebuild: bool, threads: int, log):
    """(simulation, state dict, record) of the discharging hopper; cached in `cache_dir`."""
    npz, meta_path = cache_dir / f"{CASE}_{count}.npz", cache_dir / f"{CASE}_{count}.json"
    params = parameters(count)
    cached = None if rebuild else harness.cached_state(npz, meta_path, params, lambda meta: build(meta["geometry"]),
                                                       log, "case state", "building it again")
    if cached:
        sim, state, meta = cached
        return sim, state, {**meta, "from_cache": True}
    g = geometry_for(count)
    sim = build_simulation(hopper_case(g, fill=True))
    numba.set_num_threads(threads)
    fall = math.sqrt(2.0 * (g["funnel_height"] + g["fill_height"]) / 9.81)
    log(f"  {sim.particles.count:,} spheres packed in the bin; falling and discharging for {fall + FLOW_TIME:.2f} s ...")
    t0 = time.perf_counter()
    settle(sim, fall)
    n0, t_start = sim.particles.count, sim.time
    settle(sim, FLOW_TIME)
    flow = {"discharged": int(count - sim.particles.count),
            "rate_per_s": (n0 - sim.particles.count) / (sim.time - t_start),
            "simulated_s": sim.time, "wall_s": time.perf_counter() - t0, "rebuilds": sim.rebuilds}
    log(f"  done in {flow['wall_s']:.0f} s wall; {flow['discharged']:,} spheres out, "
        f"{flow['rate_per_s']:,.0f} per second at the end")
    sim.force_rebuild()  # spheres that left the domain since the last list build are deleted now
    meta = {"parameters": params, "geometry": g, "flow": flow}
    sim, state = harness.store_state(sim, npz, meta_path, meta, lambda: build(g))
    return sim, state, {**meta, "from_cache": False}

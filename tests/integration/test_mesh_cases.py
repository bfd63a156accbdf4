"""Meshes and bodies from case files: a rotating drum's torque, rate insertion, STL input, bad input."""


import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dembody.cli import app
from dembody.geometry.mesh import MeshError, box, load_stl, plate
from dembody.io.build import build_simulation
from dembody.io.case import CaseError, load_case, parse_case

CASES = __import__("pathlib").Path(__file__).resolve().parents[2] / "cases"


def drum_case(particles=500, end=1.2):
    case = yaml.safe_load((CASES / "rotating_drum.yaml").read_text())
    case["particles"][0].update(count=particles)
    case["bodies"][0]["motion"].update(rpm=30.0, start=0.2)
    case["time"]["end"] = end
    return case


def bed_angular_momentum(p) -> np.ndarray:
    """Angular momentum [kg m^2/s] of all particles about the origin: sum r x m v + I omega."""
    n = p.count
    return (np.sum(np.cross(p.position[:n], p.mass[:n, None] * p.velocity[:n]), axis=0)
            + np.sum(p.inertia[:n, None] * p.angular_velocity[:n], axis=0))


def external_moments(p, drum, gravity) -> tuple[np.ndarray, np.ndarray]:
    """Moments [N m] about the origin on the bed: of its weight, sum r x m g, and of the drum's contact
    loads (the reaction of the force and torque the bed puts on the drum about its reference point)."""
    n = p.count
    weight = np.sum(np.cross(p.position[:n], p.mass[:n, None] * gravity), axis=0)
    from_drum = -(drum.torque + np.cross(drum.reference_point_world(), drum.force))
    return weight, from_drum


def test_drum_torque_balances_bed_angular_momentum():
    """Angular-momentum balance of the tumbling bed over the averaging window (Newton-Euler for the
    bed, no other walls in this case): L(t1) - L(t0) = integral of (moment of the weight + moment of
    the drum's contact loads) dt. Velocity Verlet makes the discrete balance exact: per step
    L_{n+1} - L_n = dt/2 (M_n + M_{n+1}) with pair loads cancelling and the drum receiving exactly the
    reaction of every mesh contact (force, lever arm and rolling torque). So it holds to round-off
    (1e-9 of the integrated moments) on any host, however the bed's paths differ between
    floating-point paths. The physical claim of the old test follows: the mean drum torque balances
    the mean moment of the bed's weight up to the change of the bed's angular momentum over the window."""
    case = parse_case(drum_case())
    sim = build_simulation(case)
    drum = sim.body("drum")
    g = np.asarray(case.gravity)
    sim.step(int(0.7 / sim.dt))
    p = sim.particles
    count, l0 = p.count, bed_angular_momentum(p)
    previous = external_moments(p, drum, g)
    weight_impulse, drum_impulse = np.zeros(3), np.zeros(3)
    for _ in range(int(0.5 / sim.dt)):
        sim.step(1)
        current = external_moments(sim.particles, drum, g)
        weight_impulse += 0.5 * sim.dt * (previous[0] + current[0])
        drum_impulse += 0.5 * sim.dt * (previous[1] + current[1])
        previous = current
    assert sim.particles.count == count  # no particle left the drum
    change = bed_angular_momentum(sim.particles) - l0
    scale = np.abs(weight_impulse).max() + np.abs(drum_impulse).max()
    assert abs(weight_impulse[1]) > 0.01 * 0.5  # N m s: the bed is lifted off-centre (mean moment > 0.01 N m)
    np.testing.assert_allclose(change, weight_impulse + drum_impulse, rtol=0, atol=1e-9 * scale)


def test_drum_case_writes_mesh_series_and_body_loads(tmp_path):
    """`dembody run` of a drum case writes meshes.pvd (moving drum) and bodies.csv with the torque."""
    case = drum_case(particles=200, end=0.3)
    case["output"] = {"interval": 0.1, "vtk": True}
    path = tmp_path / "drum.yaml"
    path.write_text(yaml.safe_dump(case))
    result = CliRunner().invoke(app, ["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    assert result.exit_code == 0, result.output
    import meshio

    from dembody.io.output import read_collection

    frames = read_collection(tmp_path / "out" / "meshes.pvd")
    assert len(frames) == 4
    first = meshio.read(tmp_path / "out" / frames[0][1])
    last = meshio.read(tmp_path / "out" / frames[-1][1])
    assert len(first.cells_dict["triangle"]) == len(last.cells_dict["triangle"]) > 100
    assert not np.allclose(first.points, last.points)  # the drum has turned
    rows = (tmp_path / "out" / "bodies.csv").read_text().splitlines()
    assert rows[0].split(",")[:9] == ["time_s", "step", "body", "fx_N", "fy_N", "fz_N", "tx_N_m", "ty_N_m", "tz_N_m"]
    assert len(rows) == 1 + 4


def test_rate_insertion_mass_flow_within_two_percent():
    """0.5 kg/s of PVC through a 100 x 100 mm face at 1 m/s: the mass inserted over one simulated
    second is 0.5 kg within 2 %."""
    case = parse_case({
        "domain": {"min": [-0.1, -0.1, -0.5], "max": [0.1, 0.1, 0.05]},
        "materials": {"pvc": {"preset": "pvc"}},
        "insertions": [{"material": "pvc", "size": {"distribution": "uniform", "min_diameter": 0.003,
                                                    "max_diameter": 0.005},
                        "region": {"type": "box", "min": [-0.05, -0.05, 0.0], "max": [0.05, 0.05, 0.01]},
                        "mass_flow": 0.5, "velocity": [0.0, 0.0, -1.0]}],
        "time": {"step": 5e-5, "end": 1.0, "max_impact_speed": 3.0},
    })
    sim = build_simulation(case)
    sim.step(int(round(1.0 / sim.dt)))
    inserted = sim.insertions[0].inserted_mass
    assert inserted == pytest.approx(0.5, rel=0.02)
    assert sim.particles.count + sim.lost_count == sim.insertions[0].inserted_count
    assert sim.diagnostics().inserted_mass == inserted


def test_stl_binary_and_ascii_round_trip_with_unit_scale(tmp_path):
    """A mesh saved as binary and as ASCII STL in mm reads back in metres with the same triangles."""
    m = box((100.0, 50.0, 20.0))  # "mm"
    for binary in (True, False):
        path = tmp_path / f"box_{binary}.stl"
        m.save_stl(path, binary=binary)
        back = load_stl(path, scale=0.001)
        assert back.triangle_count == 12 and len(back.vertices) == 8
        lo, hi = back.bounds()
        np.testing.assert_allclose(hi - lo, [0.1, 0.05, 0.02], rtol=1e-6)


def test_stl_body_from_case_file(tmp_path):
    """A body whose mesh is an STL file next to the case."""
    plate(0.1, 0.1, (4, 4)).save_stl(tmp_path / "floor.stl")
    case = {"domain": {"min": [-0.1, -0.1, -0.1], "max": [0.1, 0.1, 0.1]},
            "materials": {"pvc": {"preset": "pvc"}, "steel": {"preset": "steel"}},
            "bodies": [{"name": "floor", "material": "steel", "meshes": [{"type": "stl", "path": "floor.stl"}]}],
            "time": {"step": 5e-5, "end": 0.01}}
    (tmp_path / "case.yaml").write_text(yaml.safe_dump(case))
    sim = build_simulation(load_case(tmp_path / "case.yaml"))
    assert len(sim.meshes.tri_world) == 32


def test_stl_with_nan_vertex_is_refused(tmp_path):
    path = tmp_path / "nan.stl"
    path.write_text("solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n"
                    "   vertex nan 1 0\n  endloop\n endfacet\nendsolid x\n")
    with pytest.raises(MeshError, match="non-finite"):
        load_stl(path)


def test_file_that_is_not_stl_is_refused(tmp_path):
    path = tmp_path / "notes.stl"
    path.write_text("this is a shopping list, not a mesh\n")
    with pytest.raises(MeshError, match="not a readable STL|holds no triangles"):
        load_stl(path)


def test_empty_and_degenerate_meshes_are_refused(tmp_path):
    empty = tmp_path / "empty.stl"
    empty.write_bytes(b"")
    with pytest.raises(MeshError, match="is empty"):
        load_stl(empty)
    from dembody.geometry.mesh import TriangleMesh

    with pytest.raises(MeshError, match="degenerate"):
        TriangleMesh(np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], float), np.array([[0, 1, 2]]))
    with pytest.raises(MeshError, match="size .* outside"):
        box((1.0, 1.0, 1.0)).transformed(np.eye(3) * 1e5)  # a 100 km box: surely the wrong unit


def test_unknown_motion_kind_is_named():
    case = drum_case()
    case["bodies"][0]["motion"] = {"type": "wobble", "amplitude": 1.0}
    with pytest.raises(CaseError) as err:
        parse_case(case)
    assert "bodies.0.motion" in str(err.value) and "wobble" in str(err.value)
    assert "linear" in str(err.value) and "rotation" in str(err.value)


def test_reference_point_far_away_is_refused():
    case = drum_case()
    case["bodies"][0]["reference_point"] = [1e6, 0.0, 0.0]
    with pytest.raises(CaseError, match=r"bodies.0 \('drum'\): .*reference_point"):
        build_simulation(parse_case(case))

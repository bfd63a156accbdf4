"""Every study result follows one contract (dembody.studies.result): `to_dict()` is JSON-safe and
`save(folder, command)` writes result.json holding the command, with its figure and data files.

Results of long runs are built from small synthetic values; the quick ones (elevator design,
bucket-belt kinematics) are computed."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass

import numpy as np
import pytest
import yaml

from dembody.studies.result import StudyResult, StudyResultProtocol, json_safe

COMMAND = "dembody test --contract 'quoted arg'"


def _cylinder_lift():
    from dembody.calibration.cylinder_lift import CylinderLiftResult
    from dembody.calibration.heap import HeapFit

    rng = np.random.default_rng(0)
    radii = np.linspace(0.0, 0.04, 20)
    heights = np.tile(0.03 - 0.6 * radii, (4, 1))
    fit = HeapFit(angle=31.0, angle_std=0.5, angles=[30.5, 31.0, 31.2, 31.3], windows=[(0.005, 0.03)] * 4,
                  heap_height=0.03, directions=4, bin_width=0.002, radii=radii, heights=heights,
                  fits=[(0.03, 0.6)] * 4)
    return CylinderLiftResult(
        angle=31.0, angle_std=0.5, particles=50, particles_lost=0, column_height=0.05, column_packing=0.58,
        heap_height=0.03, heap_foot_radius=0.05, lift_time=0.5, simulated_time=1.0, wall_seconds=2.5,
        parameters={"friction": 0.3, "rolling_friction": 0.4}, config={"dt": 5e-5}, mode="quick", fit=fit,
        positions=rng.random((50, 3)) * 0.04, radii=np.full(50, 0.002), dt_attempts=[{"dt": 5e-5, "unstable": None}],
        column_at_rest=True, heap_at_rest=np.bool_(True))


def _drawdown():
    from dembody.calibration.drawdown import DrawdownResult

    rng = np.random.default_rng(1)
    return DrawdownResult(
        shear_angle=np.float64(70.0), shear_angles=[69.0, 71.0], lower_angle=33.0, lower_angles=[32.0, 34.0],
        mass_flow=0.5, mass_lower=0.2, mass_initial=0.4, mass_left_upper=0.2, particles=40, particles_lost=0,
        simulated_time=1.0, wall_seconds=3.0, parameters={"friction": 0.3}, config={"dt": 5e-5}, mode="quick",
        history=[(0.0, 0.4), (1.0, 0.2)], positions=rng.random((40, 3)) * 0.05, radii=np.full(40, 0.002))


def _trough():
    from dembody.calibration.trough import TroughResult, TroughSpeedResult

    speeds = [TroughSpeedResult(rpm=r, blade_force=0.1 * r, blade_force_magnitude=0.12 * r, angle=30 + r,
                                angle_std=0.3, pile_height=0.02, samples=5, particles_lost=0, wall_seconds=1.0)
              for r in (1.0, 2.0)]
    return TroughResult(speeds=speeds, force_fit=(0.1, 0.0), angle_fit=(1.0, 30.0), parameters={"friction": 0.3},
                        config={"speeds": [1.0, 2.0]}, mode="quick")


def _impact():
    from dembody.studies.pendulum_impact import ImpactResult

    t = np.linspace(0.0, 0.7, 8)
    return ImpactResult(machine="builtin", youngs_modulus=1e7, dt=5e-5, potential_energy=630.1,
                        kinetic_energy_before=630.0, kinetic_energy_after=629.9, struck_speed=4.43,
                        struck_energy=629.8, pendulum_speed_before=4.43, pendulum_speed_after=0.01, impact_time=0.6,
                        energy_error=-1.6e-4,
                        series={"time": t, "pendulum_energy": np.full(8, 630.0), "struck_energy": np.zeros(8),
                                "pendulum_speed": t.tolist(), "struck_speed": np.zeros(8)})


def _paddle():
    from dembody.studies.paddle_stability import PaddleResult

    return PaddleResult(reading="young", youngs_modulus=1e7, dt=5e-5, rayleigh_fraction=0.39, paddle_speed=1.0,
                        max_overlap_ratio=0.01, max_particle_speed=np.float64(1.5), lost_particles=0,
                        stable=np.bool_(True))


def _bed():
    from dembody.studies.settled_bed import BedMeasures

    return BedMeasures(max_overlap_ratio=np.float64(0.004), packing_fraction=0.6, bed_height=0.04,
                       kinetic_energy=1e-7)


def _design():
    from dembody.elevator import DesignInputs, ElevatorDescription, design_elevator

    return design_elevator(ElevatorDescription(), DesignInputs())


def _kinematics():
    from dembody.elevator.bucket_belt import BucketBeltParams
    from dembody.elevator.kinematics_report import kinematics_summary

    summary, _ = kinematics_summary(BucketBeltParams(belt_speed_m_per_s=1.0))
    return summary


def _drive():
    from dembody.rig.drive import DriveRun

    t = np.linspace(0.0, 2.0, 21)
    return DriveRun(frequency=10.0, t=t, frequency_Hz=np.minimum(t * 10.0, 10.0), cross_speed_rpm=t * 20.0,
                    motor_speed_rpm=t * 96.0, motor_torque_N_m=np.full(21, 5.0), power_W=np.full(21, 100.0),
                    angle_rad=t * 4.0)


def _scoop():
    from dembody.rig.scoop import ScoopRun

    t = list(np.linspace(0.0, 1.0, 11))
    return ScoopRun(frequency=10.0, machine="builtin", particles=100, particle_scale=2.0, bed_mass=10.0, t=t,
                    frequency_Hz=[10.0] * 11, cross_speed_rpm=[20.0] * 11, motor_torque_N_m=[5.0] * 11,
                    power_W=[100.0] * 11, bucket_torque_N_m=[1.0] * 11, bucket_fill_kg=[0.1] * 11,
                    angle_rad=list(np.linspace(0.0, 2.0, 11)),
                    scoops=[{"scoop": 1, "peak_power_W": 120.0, "fill_leaving_kg": 0.1, "time_leaving_s": 0.5}],
                    snapshots=[{"angle_deg": 0.0, "x": [0.0]}], wall_seconds=4.0)


# (builder, figure save() writes or None, data file save() writes or None)
RESULTS = {
    "CylinderLiftResult": (_cylinder_lift, "heap.png", "heap.npz"),
    "DrawdownResult": (_drawdown, "drawdown.png", "state.npz"),
    "TroughResult": (_trough, "trough.png", None),
    "ImpactResult": (_impact, "pendulum_impact.png", None),
    "PaddleResult": (_paddle, None, None),
    "BedMeasures": (_bed, None, None),
    "DesignResult": (_design, "design.png", None),
    "KinematicsSummary": (_kinematics, None, None),
    "DriveRun": (_drive, "drive.png", None),
    "ScoopRun": (_scoop, "scoop.png", None),
}


@pytest.mark.parametrize("name", sorted(RESULTS))
def test_to_dict_is_json_safe(name):
    """to_dict() survives a strict JSON round trip (numbers stay numbers, no numpy types)."""
    result = RESULTS[name][0]()
    assert type(result).__name__ == name
    assert isinstance(result, StudyResult) and isinstance(result, StudyResultProtocol)
    d = result.to_dict()
    assert isinstance(d, dict) and d
    text = json.dumps(d)  # raises TypeError on numpy scalars, arrays, paths
    assert json.loads(text) == json.loads(json.dumps(json_safe(d)))


@pytest.mark.parametrize("name", sorted(RESULTS))
def test_save_writes_result_json_with_command_and_files(name, tmp_path):
    builder, figure, data_file = RESULTS[name]
    result = builder()
    folder = result.save(tmp_path / "out", command=COMMAND)
    assert folder == tmp_path / "out"
    stored = json.loads((folder / "result.json").read_text())
    assert stored["command"] == COMMAND
    assert "commit" in stored
    expected = json.loads(json.dumps(result.to_dict()))
    assert {k: v for k, v in stored.items() if k not in ("command", "commit")} == expected
    umask = os.umask(0)
    os.umask(umask)
    assert (folder / "result.json").stat().st_mode & 0o777 == 0o666 & ~umask
    if figure:
        assert (folder / figure).stat().st_size > 1000
        assert (folder / figure).stat().st_mode & 0o777 == 0o666 & ~umask  # not mkstemp's 0600
    if data_file:
        arrays = np.load(folder / data_file)
        np.testing.assert_array_equal(arrays["positions"], result.positions)
        np.testing.assert_array_equal(arrays["radii"], result.radii)
    assert not (folder / "case.yaml").exists()
    leftovers = [p.name for p in folder.iterdir() if p.name.startswith(".")]
    assert leftovers == []


def test_calibration_result_json_keeps_its_layout(tmp_path):
    """The stored cylinder-lift result keeps the keys the sweep, the report and `refit` read."""
    result = _cylinder_lift()
    stored = json.loads((result.save(tmp_path) / "result.json").read_text())
    assert "command" not in stored  # no command given, none written
    assert stored["angle"] == 31.0 and stored["fit"]["angle_deg"] == 31.0
    assert "positions" not in stored and "radii" not in stored
    assert stored["heap_at_rest"] is True and stored["dt_attempts"] == [{"dt": 5e-5, "unstable": None}]


def test_wall_time_is_written_when_known(tmp_path):
    """A result without its own wall time gets the one save() is given; one with it keeps its own."""
    stored = json.loads((_paddle().save(tmp_path / "a", "c", wall_seconds=12.5) / "result.json").read_text())
    assert stored["wall_seconds"] == 12.5
    stored = json.loads((_drawdown().save(tmp_path / "b", "c", wall_seconds=99.0) / "result.json").read_text())
    assert stored["wall_seconds"] == 3.0


def test_impact_series_only_when_asked():
    result = _impact()
    assert "series" not in result.to_dict()
    assert result.to_dict(with_series=True)["series"]["time"] == pytest.approx(np.linspace(0.0, 0.7, 8))


def test_results_without_a_figure_say_so(tmp_path):
    with pytest.raises(NotImplementedError, match="PaddleResult has no figure"):
        _paddle().plot(tmp_path / "x.png")


@dataclass
class _CaseResult(StudyResult):
    value: float
    case: object = None

    dict_excluded = ("case",)


def test_a_result_with_a_case_writes_case_yaml(tmp_path):
    from pathlib import Path

    from dembody.io.case import load_case

    case = load_case(Path(__file__).resolve().parents[2] / "cases" / "settling_bed.yaml")
    folder = _CaseResult(value=1.0, case=case).save(tmp_path, command=COMMAND)
    assert yaml.safe_load((folder / "case.yaml").read_text()) == case.model_dump(mode="json")
    assert json.loads((folder / "result.json").read_text())["value"] == 1.0


def test_json_safe_keeps_floats_bit_for_bit_and_refuses_objects():
    x = np.array([0.1, 1.0 / 3.0, 2.0 ** -1074])
    assert json_safe(x) == x.tolist()
    assert json_safe(np.float64(0.1)).hex() == (0.1).hex()
    assert math.isnan(json_safe(np.float64("nan")))
    with pytest.raises(TypeError, match="object has no JSON form"):
        json_safe(object())

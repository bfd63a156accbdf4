"""Input models: units in names, clear errors (field, value, what is allowed), curve files."""

import pytest
from pydantic import ValidationError

from dembody.elevator.case import CaseError, parse_case
from dembody.elevator.curves import K_COLUMNS, WSS_COLUMNS, parse_curve_csv
from dembody.elevator.description import ElevatorDescription
from dembody.elevator.design import design_elevator
from dembody.elevator.design_inputs import DesignInputs
from dembody.elevator.simulated import load_simulated_wss


def _msg(exc_info) -> str:
    return str(exc_info.value)


def test_default_description_is_the_test_elevator():
    """Chapter 5.1: 5.5 m, 400 mm drums, r_T = 0.2 + 0.005 = 0.205 m, l_T = 0.138 m, 89 buckets
    125 x 106 - C with e1 = 0.106 m and V_b = 0.56 dm^3 (Table 2-6)."""
    d = ElevatorDescription()
    assert d.axis_distance_m == 5.5 and d.head_drum_diameter_m == 0.4
    assert d.head_pitch_radius_m == pytest.approx(0.205)
    assert d.bucket_pitch_m == 0.138 and d.resolved_bucket_count == 89
    assert d.bucket.projection_m == pytest.approx(0.106)
    assert d.bucket.volume_m3 == pytest.approx(0.56e-3)
    assert d.bucket_com_offset_m == 0.053
    assert d.belt_speed == pytest.approx(4.22)


def test_negative_height_is_refused_with_field_and_value():
    with pytest.raises(ValidationError) as e:
        ElevatorDescription(axis_distance_m=-5.5)
    m = _msg(e)
    assert "axis_distance_m" in m and "-5.5" in m and "greater than 0" in m


def test_fill_grade_above_1_5_is_refused():
    with pytest.raises(ValidationError) as e:
        DesignInputs(fill_grade=1.6)
    m = _msg(e)
    assert "fill_grade" in m and "1.6" in m and "less than or equal to 1.5" in m
    assert DesignInputs(fill_grade=1.5).fill_grade == 1.5  # overfilled but allowed


def test_unknown_bucket_without_dimensions_is_refused():
    with pytest.raises(ValidationError) as e:
        ElevatorDescription(bucket={"designation": "999x99"})
    m = _msg(e)
    assert "'999x99' is not in Tables 2-4 to 2-7" in m
    assert "width_m, projection_m, volume_m3" in m


def test_unknown_bucket_with_explicit_dimensions_is_accepted():
    d = ElevatorDescription(bucket={"designation": "999x99", "width_m": 0.999, "projection_m": 0.099,
                                    "volume_m3": 0.01})
    assert d.bucket.projection_m == 0.099 and d.bucket.table_row() is None


def test_ambiguous_bucket_size_needs_series_or_volume():
    with pytest.raises(ValidationError, match="ambiguous"):
        ElevatorDescription(bucket={"designation": "125x106"})
    d = ElevatorDescription(bucket={"designation": "125x106", "series": "T2-7"})
    assert d.bucket.volume_m3 == pytest.approx(0.52e-3)
    assert d.bucket.table_row() == "Table 2-7 row 3"


def test_unknown_fields_are_refused():
    with pytest.raises(ValidationError, match="axis_distance"):
        ElevatorDescription(axis_distance=5.5)  # unit suffix missing
    with pytest.raises(ValidationError, match="Extra inputs are not permitted"):
        DesignInputs(fill=0.5)


def test_speed_given_twice_and_bucket_count_off_are_refused():
    with pytest.raises(ValidationError, match="not both"):
        ElevatorDescription(belt_speed_m_per_s=4.22, drum_speed_rpm=191)
    with pytest.raises(ValidationError, match="does not fit the belt"):
        ElevatorDescription(bucket_count=70)


def test_case_errors_name_section_field_and_value():
    with pytest.raises(CaseError) as e:
        parse_case({"elevator": {"axis_distance_m": -1}, "design": {"fill_grade": 2.0}})
    m = _msg(e)
    assert "elevator.axis_distance_m = -1" in m
    assert "design.fill_grade = 2.0" in m
    with pytest.raises(CaseError, match="unknown case section"):
        parse_case({"elevatr": {}})


def test_curve_csv_header_must_carry_units():
    with pytest.raises(ValueError, match="expected exactly 'belt_speed_m_per_s,specific"):
        parse_curve_csv("v,wss\n1,2\n2,3\n", "W_SS(v)", WSS_COLUMNS)


def test_curve_csv_must_increase_and_is_not_extrapolated():
    with pytest.raises(ValueError, match="must increase strictly"):
        parse_curve_csv("relative_bucket_sequence_time_s,reduction_factor\n0.1,1\n0.1,0.9\n",
                        "K(t_F)", K_COLUMNS)
    c = parse_curve_csv("# source: test curve\nbelt_speed_m_per_s,specific_scooping_work_J_per_kg\n"
                        "1.0,10\n3.0,30\n", "W_SS(v)", WSS_COLUMNS)
    assert c(2.0) == pytest.approx(20.0)       # linear interpolation
    assert c.source == "test curve"
    with pytest.raises(ValueError, match="outside the curve's range"):
        c(4.22)


def test_design_refuses_curve_that_does_not_reach_the_speed():
    """W_SS given for 1-3 m/s only: the design at 4.22 m/s stops with a clear message."""
    inputs = DesignInputs(scooping={"wss_curve": {"points": [[1.0, 10.0], [3.0, 30.0]]}})
    with pytest.raises(ValueError, match="v_Z|belt_speed_m_per_s = 4.22"):
        design_elevator(ElevatorDescription(), inputs)


def test_simulated_wss_file_errors(tmp_path):
    p = tmp_path / "sim.json"
    p.write_text('{"specific_scooping_work_J_per_kg": -3, "belt_speed_m_per_s": 4.22}')
    with pytest.raises(ValueError, match="specific_scooping_work_J_per_kg = -3"):
        load_simulated_wss(p)
    p.write_text('{"specific_scooping_work_J_per_kg": 50}')
    with pytest.raises(ValueError, match="belt_speed_m_per_s: Field required"):
        load_simulated_wss(p)
    p.write_text('{"specific_scooping_work_J_per_kg": 50, "belt_speed_m_per_s": 4.22}')
    s = load_simulated_wss(p)
    assert s.specific_scooping_work_J_per_kg == 50 and s.source == "sim.json"

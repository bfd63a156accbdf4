"""Bucket-belt model (docs/reference_dissertation.md section 7, Figs. 5-3 to 5-5, 5-20): kinematics and pitching."""

import math

import numpy as np
import pytest

from dembody.elevator.bucket_belt import (
    DEFAULT_BUCKET_MASS_KG,
    BucketBeltParams,
    MachineBucketBelt,
    revolution_kinematics,
)
from dembody.mbs.protocol import BodyLoad, MachineModel, quaternion_to_matrix

R, H = 0.205, 5.5


def stadium_distance(p, r=R, h=H):
    """Distance of points (x, z) to the belt line, independent of the trajectory code."""
    x, z = p[..., 0], p[..., 1]
    d = np.full(x.shape, np.inf)
    d = np.where((z >= 0) & (z <= h), np.minimum(d, np.abs(np.abs(x) - r)), d)
    d = np.where(z <= 0, np.minimum(d, np.abs(np.hypot(x, z) - r)), d)
    d = np.where(z >= h, np.minimum(d, np.abs(np.hypot(x, z - h) - r)), d)
    return d


def soft(**kw):
    """A soft, lightly damped bucket (k = 50 N m/rad) at 1 m/s, so the pitching is large."""
    values = dict(stiffness_n_m_per_rad=50.0, belt_speed_m_per_s=1.0)
    values.update(kw)
    return BucketBeltParams(**values)


def first_extremum(kin, t_c, span):
    """Signed largest |theta - theta(t_c)| within span [s] after t_c."""
    sel = (kin.time_s >= t_c) & (kin.time_s <= t_c + span)
    dev = kin.deviation_angle_rad[sel] - kin.deviation_angle_rad[sel][0]
    return dev[np.argmax(np.abs(dev))]


def test_default_mass_and_inertia_from_the_parametric_bucket():
    """Default m_B and I = the sheet (1 mm steel) of the parametric 125 x 106 - C bucket
    (docs/bucket.md): J = m_B r_B^2 + I about the joint; I scales with a given m_B."""
    from dembody.geometry.bucket import BucketGeometry, bucket_mass_properties

    mp = bucket_mass_properties(BucketGeometry(), 7850.0)
    assert DEFAULT_BUCKET_MASS_KG == pytest.approx(mp.mass, rel=1e-12)
    assert DEFAULT_BUCKET_MASS_KG == pytest.approx(0.3612, abs=1e-4)
    p = BucketBeltParams()
    assert p.bucket_inertia_kg_m2 == pytest.approx(mp.inertia_com[1, 1], rel=1e-12)
    assert p.inertia == pytest.approx(mp.mass * 0.053 ** 2 + mp.inertia_com[1, 1], rel=1e-12)
    doubled = BucketBeltParams(bucket_mass_kg=2 * mp.mass)
    assert doubled.bucket_inertia_kg_m2 == pytest.approx(2 * mp.inertia_com[1, 1], rel=1e-12)
    assert BucketBeltParams(bucket_inertia_kg_m2=0.0).inertia == pytest.approx(mp.mass * 0.053 ** 2)


def test_protocol_belt_points_on_trajectory_at_belt_speed():
    """MachineModel protocol; every joint stays on the belt line (< 1e-12 m), moves at v along
    the tangent, advances s by v dt; the quaternion's body z axis is the joint -> centre of mass
    direction, at theta = 0 the bucket-side belt normal."""
    m = MachineBucketBelt()
    assert isinstance(m, MachineModel)
    names = m.body_names()
    assert names[0] == "bucket_000" and names[-1] == "bucket_088" and len(names) == 89
    m.initialize(0.0)
    v, dt = 4.22, 1e-3
    for i in range(50):
        s_before = m.belt_position()
        m.step(m.t, dt)
        ds = np.mod(m.belt_position() - s_before, m.trajectory.length)
        assert np.allclose(ds, v * dt, rtol=1e-9)
        st = m.body_states()
        pos = np.array([st[n].position for n in names])
        vel = np.array([st[n].velocity for n in names])
        assert np.max(stadium_distance(pos[:, [0, 2]])) < 1e-12
        assert np.allclose(pos[:, 1], 0.0)
        assert np.allclose(np.linalg.norm(vel, axis=1), v, rtol=1e-12)
        assert np.allclose(vel[:, [0, 2]], v * m.trajectory.tangent(m.belt_position()), atol=1e-12)
    s = m.belt_position()
    rot_z = np.array([quaternion_to_matrix(m.body_states()[n].quaternion)[:, 2] for n in names])
    beta = m.trajectory.angle(s) + m.theta
    assert np.allclose(rot_z[:, [0, 2]], np.stack([np.sin(beta), np.cos(beta)], -1), atol=1e-12)
    assert np.max(np.abs(m.theta)) < 1e-3   # nearly along the normal


def test_com_velocity_is_derivative_of_com_position():
    """com_velocity = d/dt (joint + r_B e(beta)) by central differences (soft bucket, on the drum)."""
    m = MachineBucketBelt(soft(), theta0_rad=0.02)
    m.advance(0.1)

    def com(model):
        st = model.body_states()["bucket_000"]
        return st.position[[0, 2]] + 0.053 * quaternion_to_matrix(st.quaternion)[[0, 2], 2]

    v_model = m.com_velocity()[0]
    a = MachineBucketBelt(soft(), theta0_rad=0.02)
    a.advance(0.1 - 1e-6)
    b = MachineBucketBelt(soft(), theta0_rad=0.02)
    b.advance(0.1 + 1e-6)
    fd = (com(b) - com(a)) / 2e-6
    assert np.allclose(v_model, fd, rtol=1e-5, atol=1e-6)


def test_stiff_spring_follows_the_belt_within_001_deg():
    """k = 4e5 (default, d = 200) and a very stiff k = 4e7: |theta| < 0.01 deg over a revolution;
    the peak after a tangent point matches the closed-form overdamped response of
    J th'' + d th' + k th = 0, th(0) = 0, th'(0) = -v / r_T (gravity off) within 0.5 %."""
    for k, laps in ((4e5, 1.0), (4e7, 0.3)):        # 0.3 laps: through the tail drum
        kin = revolution_kinematics(BucketBeltParams(stiffness_n_m_per_rad=k), revolutions=laps)
        assert np.max(np.abs(np.degrees(kin.deviation_angle_rad))) < 0.01
    p = BucketBeltParams(gravity_m_per_s2=0.0)
    kin = revolution_kinematics(p, revolutions=0.3)
    J, d, kk, w = p.inertia, p.damping_n_m_s_per_rad, p.stiffness_n_m_per_rad, 4.22 / R
    root = math.sqrt(d * d - 4 * kk * J)
    l1, l2 = (-d + root) / (2 * J), (-d - root) / (2 * J)
    t_star = math.log(l2 / l1) / (l1 - l2)
    peak = w / (l1 - l2) * (math.exp(l1 * t_star) - math.exp(l2 * t_star))
    # hand value at the defaults J = 0.3612 * 0.053^2 + 7.560e-4 = 1.7705e-3 kg m^2: 0.00987 deg
    assert peak == pytest.approx(1.7221e-4, rel=1e-3)
    assert np.max(kin.deviation_angle_rad) == pytest.approx(peak, rel=5e-3)
    assert -np.min(kin.deviation_angle_rad) == pytest.approx(peak, rel=5e-3)


def test_soft_spring_lags_entering_and_overshoots_leaving():
    """Soft spring: right after entering a drum the bucket lags (theta < 0), right after leaving
    it overshoots (theta > 0), at both drums; amplitude about (v / r_T) / omega_d."""
    p = soft(damping_n_m_s_per_rad=0.2 * 2 * math.sqrt(50.0 * BucketBeltParams().inertia))
    kin = revolution_kinematics(p)
    period = 2 * math.pi / p.natural_frequency
    signs = [np.sign(first_extremum(kin, t, 0.5 * period)) for t in kin.jump_time_s]
    # jumps: entering tail drum, leaving it, entering head drum, leaving it
    assert np.allclose(kin.jump_delta_omega_rad_per_s, [1 / R, -1 / R, 1 / R, -1 / R])
    assert signs == [-1, 1, -1, 1]
    amp = abs(first_extremum(kin, kin.jump_time_s[0], 0.5 * period))
    z = p.damping_ratio
    # first peak of the damped free response (v / r_T) / w_d e^{-z w t} sin(w_d t): at
    # tan(w_d t) = sqrt(1 - z^2) / z of e^{-z w t} sin(w_d t) at tan(w_d t) = sqrt(1 - z^2) / z
    t_pk = math.atan2(math.sqrt(1 - z * z), z) / (p.natural_frequency * math.sqrt(1 - z * z))
    free = (1 / R) / (p.natural_frequency * math.sqrt(1 - z * z)) * math.exp(
        -z * p.natural_frequency * t_pk) * math.sin(math.sqrt(1 - z * z) * p.natural_frequency * t_pk)
    assert amp == pytest.approx(free, rel=0.02)


def test_free_oscillation_log_decrement():
    """After leaving the tail drum the bucket swings freely on the up straight; successive maxima
    of theta' fall by delta = 2 pi zeta / sqrt(1 - zeta^2), zeta = d / (2 sqrt(k J)), within 5 %."""
    J = BucketBeltParams().inertia
    p = soft(damping_n_m_s_per_rad=0.05 * 2 * math.sqrt(50.0 * J))
    assert p.damping_ratio == pytest.approx(0.05)
    kin = revolution_kinematics(p, revolutions=0.4)   # through the tail drum, 1 m up
    t_exit = kin.jump_time_s[1]                      # tail arc -> up straight
    sel = (kin.time_s > t_exit + 1e-9) & (kin.time_s < t_exit + 0.6)
    om = kin.bucket_angular_velocity_rad_per_s[sel]  # = theta' on the straight
    i = np.where((om[1:-1] > om[:-2]) & (om[1:-1] >= om[2:]))[0] + 1
    peaks = om[i]
    assert len(peaks) >= 8
    n = 8
    delta = math.log(peaks[0] / peaks[n]) / n
    assert delta == pytest.approx(p.log_decrement, rel=0.05)


def test_torque_about_the_joint_deflects_by_t_over_k():
    """A constant torque T about the joint (protocol load) on the up straight, gravity off,
    gives theta -> T / k; a force at the reference point alone gives no deflection."""
    p = BucketBeltParams(bucket_count=1, s0_m=math.pi * R + 1.0, gravity_m_per_s2=0.0)
    m = MachineBucketBelt(p)
    m.initialize(0.0)
    m.apply_loads({"bucket_000": BodyLoad(force=[50.0, 0, 0], torque=[0, 100.0, 0])})
    for _ in range(20):
        m.step(m.t, 1e-3)
    assert m.theta[0] == pytest.approx(100.0 / 4e5, rel=1e-6)
    m.apply_loads({"bucket_000": BodyLoad(force=[50.0, 0, 0])})
    for _ in range(20):
        m.step(m.t, 1e-3)
    assert abs(m.theta[0]) < 1e-12
    m.set_com_loads(force_n=[[10.0, 0.0, 0.0]])     # 10 N along x at r_B: moment r_B cos(beta) F_x
    for _ in range(20):
        m.step(m.t, 1e-3)
    beta = m.trajectory.angle(m.belt_position())[0]
    assert m.theta[0] == pytest.approx(0.053 * math.cos(beta) * 10.0 / 4e5, rel=1e-3, abs=1e-12)
    with pytest.raises(KeyError, match="bucket_001"):
        m.apply_loads({"bucket_001": BodyLoad()})


def test_bad_input_names_field_value_and_range():
    """Negative stiffness, zero speed, a pitch larger than belt length / bucket count: errors that
    name the field, the value and the allowed range."""
    with pytest.raises(ValueError, match=r"stiffness_n_m_per_rad = -1.0 .*allowed: finite, > 0"):
        BucketBeltParams(stiffness_n_m_per_rad=-1.0)
    with pytest.raises(ValueError, match=r"belt_speed_m_per_s = 0.0 .*allowed: finite, > 0, <= 50"):
        BucketBeltParams(belt_speed_m_per_s=0.0)
    with pytest.raises(ValueError, match=r"pitch_m = 0.2 .*0 < pitch_m <= belt length / bucket_count "
                                         r"= 12.2881 m / 89 = 0.138068 m"):
        MachineBucketBelt(BucketBeltParams(pitch_m=0.2))
    with pytest.raises(ValueError, match=r"bucket_count = 0 .*integer >= 1"):
        BucketBeltParams(bucket_count=0)
    with pytest.raises(ValueError, match=r"damping_n_m_s_per_rad = -2.0 .*>= 0"):
        BucketBeltParams(damping_n_m_s_per_rad=-2.0)


def test_undamped_first_swing_is_belt_rate_over_natural_frequency():
    """d = 0, gravity off: entering the tail drum the bucket swings to -(v / r_T) / omega_n
    (free response to the jump of the belt direction's angular velocity), within 1 %."""
    p = soft(damping_n_m_s_per_rad=0.0, gravity_m_per_s2=0.0)
    kin = revolution_kinematics(p, revolutions=0.3)   # passes the tail-drum entry
    amp = first_extremum(kin, kin.jump_time_s[0], 0.5 * 2 * math.pi / p.natural_frequency)
    assert amp == pytest.approx(-(1.0 / R) / p.natural_frequency, rel=0.01)


def test_clothoid_transition_reduces_pitching():
    """With clothoid transitions (0.1 m) the belt direction's angular acceleration is finite
    (v^2 kappa', no Dirac pulses) and the soft bucket's deviation is well below the circular
    stadium's (v / r_T) / omega_n swing (gravity off): less than 20 % of it."""
    from dembody.elevator.trajectory import smoothed_elevator_trajectory
    p = soft(damping_n_m_s_per_rad=0.05 * 2 * math.sqrt(50.0 * BucketBeltParams().inertia),
             gravity_m_per_s2=0.0)
    circ = revolution_kinematics(p, revolutions=0.3)   # through the tail drum
    smooth = revolution_kinematics(p, smoothed_elevator_trajectory(R, H, 0.1), revolutions=0.3)
    assert smooth.jump_time_s.size == 0 and circ.jump_time_s.size == 2
    assert np.max(np.abs(smooth.belt_angular_acceleration_rad_per_s2)) == pytest.approx(1.0 / R / 0.1)
    ratio = np.max(np.abs(smooth.deviation_angle_rad)) / np.max(np.abs(circ.deviation_angle_rad))
    assert ratio < 0.2


def test_result_does_not_depend_on_the_coupling_step():
    """The exact spring-damper propagator and the impulse at the crossing time make the state
    independent of the caller's dt: 50 steps of 10 ms vs 5000 of 0.1 ms through the tail drum
    (soft bucket, all 89 buckets) agree to 1e-3 of the swing (measured 1.4e-4; holding the moment
    at its start value instead gives 2.7e-3)."""
    p = soft(damping_n_m_s_per_rad=0.02)
    a, b = MachineBucketBelt(p), MachineBucketBelt(p)
    for _ in range(50):
        a.step(a.t, 1e-2)
    for _ in range(5000):
        b.step(b.t, 1e-4)
    assert a.t == pytest.approx(b.t)
    swing = np.max(np.abs(b.theta))
    assert swing > 0.01
    assert np.max(np.abs(a.theta - b.theta)) < 1e-3 * swing
    assert np.max(np.abs(a.omega - b.omega)) < 1e-3 * np.max(np.abs(b.omega))


def test_params_from_the_elevator_description():
    """BucketBeltParams.from_description takes H, r_T, pitch, bucket count, speed, m_B and r_B of
    the test elevator; keywords override."""
    from dembody.elevator.description import ElevatorDescription
    p = BucketBeltParams.from_description(ElevatorDescription(), stiffness_n_m_per_rad=5e4)
    assert (p.axis_distance_m, p.pitch_m, p.bucket_count) == (5.5, 0.138, 89)
    assert p.pitch_radius_m == pytest.approx(0.205, rel=1e-14)
    assert p.belt_speed_m_per_s == 4.22 and p.bucket_mass_kg == DEFAULT_BUCKET_MASS_KG
    assert p.com_offset_m == 0.053 and p.stiffness_n_m_per_rad == 5e4


def _arc_samples(kin, skip_s=0.01):
    """Samples on the drum arcs at least skip_s after the tangent point (transient over)."""
    on_arc = np.isin(np.array(kin.segment_names)[kin.segment], ["tail_arc", "head_arc"])
    since = np.full(kin.time_s.shape, np.inf)
    for tj in kin.jump_time_s:
        d = kin.time_s - tj
        since = np.where((d >= 0) & (d < since), d, since)
    return on_arc & (since > skip_s), ~on_arc & (since > skip_s)


@pytest.mark.parametrize("v, pos", [(4.22, None), (1.19, (0.03, 0.04)), (0.53, (-0.02, 0.09))])
def test_logger_specific_force_closed_form(v, pos):
    """Bucket-fixed accelerometer (section 5.2.2.1): with the stiff default spring the bucket moves
    rigidly with the belt away from the tangent points. On a drum the sensor point P turns at
    omega = v / r_T about the drum centre C: f = -omega^2 (P - C) + g z (so along Z, out of the back,
    -v^2 (r_T + z_L) / r_T^2 + g cos(beta) for a sensor on the normal); on the straights only
    gravity: Y = -g on the up strand, +g down, Z = 0. Tolerance 1e-3 of v^2 / r_T plus 1e-3 g
    (the static deflection theta ~ 1e-6 rad and the decayed transient) plus, for the tangential
    part, |p| times the bound of the bucket's angular acceleration evaluated from the sampled state:
    the integrator holds the gravity moment over a sub-step h, so (M(t) - M_held) / J can reach
    m g r_B omega h / (2 J) (0.27 rad/s^2 at 0.53 m/s; the state itself is exact to ~1e-9 rad)."""
    from dembody.elevator.bucket_belt import logger_specific_force

    p = BucketBeltParams(belt_speed_m_per_s=v)
    kin = revolution_kinematics(p)
    f = logger_specific_force(kin, pos)
    px, pz = (0.0, p.com_offset_m) if pos is None else pos
    g, r_t = p.gravity_m_per_s2, p.pitch_radius_m
    beta = kin.bucket_angle_rad
    t_b = np.stack([np.cos(beta), -np.sin(beta)], -1)
    n_b = np.stack([np.sin(beta), np.cos(beta)], -1)
    tr = MachineBucketBelt(p).trajectory
    joint = tr.point(kin.belt_position_m)
    sensor = joint + px * t_b + pz * n_b
    centre = np.where((joint[:, 1] > 2.75)[:, None], [[0.0, p.axis_distance_m]], [[0.0, 0.0]])
    arc, straight = _arc_samples(kin)
    assert arc.sum() > 100 and straight.sum() > 100
    fc = -(v / r_t) ** 2 * (sensor - centre) + np.array([0.0, g])
    tol = 1e-3 * v * v / r_t + 1e-3 * g
    hold = p.bucket_mass_kg * g * p.com_offset_m * (v / r_t) * MachineBucketBelt(p).h_max / (2 * p.inertia)
    tol_t = tol + math.hypot(px, pz) * hold
    assert np.allclose(f[arc, 1], -np.einsum("ij,ij->i", fc, t_b)[arc], atol=tol_t)
    assert np.allclose(f[arc, 2], np.einsum("ij,ij->i", fc, n_b)[arc], atol=tol_t)
    if pos is None:   # on the normal: the radial component in the closed form of the issue
        assert np.allclose(f[arc, 2], (-v * v * (r_t + pz) / r_t ** 2 + g * np.cos(beta))[arc], atol=tol_t)
    up = straight & (joint[:, 0] < 0)
    down = straight & (joint[:, 0] > 0)
    assert np.allclose(f[up, 1], -g, atol=1e-3 * g) and np.allclose(f[down, 1], g, atol=1e-3 * g)
    assert np.allclose(f[straight, 2], 0.0, atol=1e-3 * g)
    assert np.all(f[:, 0] == 0.0)


def test_bucket_bodies_carry_the_parametric_mesh_on_the_belt():
    """One RigidBody per bucket with the bucket mesh in the body frame: the back plate's outer face
    on the belt (body z = 0 plane, through the joint), projection e1 along the belt normal, opening
    along the travel (on the up strand: up); the sheet's centre of mass on the body z axis at
    x_S = 0.040 m (the model's point mass sits at r_B = 0.053 m)."""
    from dembody.elevator.bucket_belt import bucket_body_mesh
    from dembody.geometry.bucket import BucketGeometry, water_fill_volume
    from dembody.geometry.mass_properties import mesh_mass_properties

    mesh = bucket_body_mesh()
    lo, hi = mesh.bounds()
    assert lo[2] == pytest.approx(0.0, abs=1e-12) and hi[2] == pytest.approx(0.106, abs=1e-12)
    mp = mesh_mass_properties(mesh, 7850.0)
    assert np.allclose(mp.centre_of_mass[:2], 0.0, atol=1e-12)
    assert mp.centre_of_mass[2] == pytest.approx(0.0400, abs=2e-4)
    m = MachineBucketBelt()
    bodies = m.bucket_bodies()
    assert [b.name for b in bodies] == m.body_names()
    k = int(np.flatnonzero(np.isin(m.trajectory.segment_at(m.belt_position()), [1]))[3])   # up straight
    b = bodies[k]
    world = mesh.vertices @ b.rotation.T + b.position
    assert np.allclose(world[:, 0].max(), -0.205, atol=1e-6)            # back plate on the belt x = -r_T
    assert world[:, 0].min() == pytest.approx(-0.205 - 0.106, abs=1e-6)
    # opening up: the cavity's fill (water volume) sits above the bottom; the rim is the top
    rim = world[:, 2].max()
    assert rim - world[:, 2].min() == pytest.approx(BucketGeometry().height_m, abs=1e-9)
    assert water_fill_volume(BucketGeometry()) > 0
    assert np.allclose(m.posed_vertices(mesh.vertices)[k], world, atol=1e-12)


def test_bucket_that_does_not_fit_the_belt_is_refused():
    """A bucket taller than the pitch: neighbours would overlap on the straights (on the drums they
    fan out; see check_bucket_fit): a clear error before any run. The default (h = 0.100 m,
    pitch 0.138 m) fits."""
    from dembody.elevator.bucket_belt import check_bucket_fit
    from dembody.geometry.bucket import BucketGeometry

    check_bucket_fit(BucketBeltParams())
    with pytest.raises(ValueError, match=r"bucket height_m = 0.15 .*< pitch_m = 0.138 m"):
        MachineBucketBelt().bucket_bodies(BucketGeometry(height_m=0.15, front_angle_deg=15.0))

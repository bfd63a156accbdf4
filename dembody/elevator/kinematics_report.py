"""Kinematics summary, figure and VTK export of the bucket belt (issue 5; Figs. 5-20 to 5-23).

`kinematics_summary(params)` runs `revolution_kinematics` for one bucket over one lap and reduces it
to the numbers of section 5.2.2.3: the extreme deviation angle after entering / leaving a drum, the
peak angular velocities and accelerations of the bucket and of the belt direction, the centre-of-mass
speed range, Fr^2 = v^2 / (g r_T) (Eq. 9) and the discharge class of Table 2-2.
`plot_kinematics` draws the four quantities against the belt position; `export_vtk` writes the whole
belt (belt line, 89 buckets as points with their angles, joint -> centre-of-mass glyphs) over one
revolution of `MachineBucketBelt` as a ParaView series.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dembody.elevator.bucket_belt import (
    BucketBeltParams,
    MachineBucketBelt,
    RevolutionKinematics,
    bucket_body_mesh,
    logger_specific_force,
    revolution_kinematics,
)
from dembody.geometry.bucket import BucketGeometry
from dembody.studies.result import StudyResult


@dataclass
class KinematicsSummary(StudyResult):
    """One bucket over one lap (`kinematics_summary`): the belt and joint parameters, Fr^2 and the
    discharge class, extreme deviation angles [deg], angular velocities [rad/s] and accelerations
    [rad/s^2], centre-of-mass speeds [m/s], the logger's specific force [m/s^2]. No figure of its own
    (`plot_kinematics` needs the time series); `save` writes result.json."""

    belt_speed_m_per_s: float
    stiffness_n_m_per_rad: float
    damping_n_m_s_per_rad: float
    bucket_mass_kg: float
    pitch_radius_m: float
    com_offset_m: float
    natural_frequency_rad_per_s: float
    damping_ratio: float
    froude_squared: float
    rT_over_ra: float | None
    discharge: str | None
    max_deviation_deg: float
    min_deviation_deg: float
    max_abs_deviation_deg: float
    max_lag_entering_drum_deg: float          # most negative theta after a straight -> drum point
    max_lead_leaving_drum_deg: float          # most positive theta after a drum -> straight point
    max_bucket_angular_velocity_rad_per_s: float
    max_belt_angular_velocity_rad_per_s: float
    max_bucket_angular_acceleration_rad_per_s2: float
    max_belt_angular_acceleration_finite_rad_per_s2: float
    belt_angular_velocity_jump_rad_per_s: float   # weight of the Dirac pulses at the tangent points
    max_com_speed_m_per_s: float
    min_com_speed_m_per_s: float
    com_speed_on_drum_m_per_s: float          # v (1 + r_B / r_T)
    revolution_time_s: float
    samples: int
    drum_speed_rpm: float = 0.0               # v / r_T * 60 / (2 pi)
    froude_squared_table_5_1_radius: float = 0.0   # v^2 / (g 0.18713 m): the radius Table 5-1's Fr^2 imply
    logger_position_body_m: tuple[float, float] = (0.0, 0.0)   # (x, z) of the accelerometer
    logger_y_min_m_per_s2: float = 0.0        # specific force along the logger's Y (down the back wall)
    logger_y_max_m_per_s2: float = 0.0
    logger_z_min_m_per_s2: float = 0.0        # ... along Z (out of the bucket back)
    logger_z_max_m_per_s2: float = 0.0
    logger_z_drum_centripetal_m_per_s2: float = 0.0   # -v^2 (r_T + z_L) / r_T^2 (stiff bucket on a drum)
    notes: list[str] = field(default_factory=list)

    def to_text(self) -> str:
        s = self
        cls = f"{s.discharge} (r_T/r_a = {s.rT_over_ra:.3f})" if s.discharge else "n/a"
        lines = [
            f"Bucket-belt kinematics, one bucket, one lap (T = {s.revolution_time_s:.3f} s, {s.samples} samples)",
            f"  v = {s.belt_speed_m_per_s:g} m/s, k = {s.stiffness_n_m_per_rad:g} N m/rad, "
            f"d = {s.damping_n_m_s_per_rad:g} N m s/rad, m_B = {s.bucket_mass_kg:g} kg, "
            f"r_T = {s.pitch_radius_m:g} m, r_B = {s.com_offset_m:g} m",
            f"  omega_n = {s.natural_frequency_rad_per_s:.4g} rad/s, zeta = {s.damping_ratio:.3g}",
            f"  Fr^2 = v^2/(g r_T)                 {s.froude_squared:.4f}   discharge: {cls}",
            f"  drum speed v/r_T                   {s.drum_speed_rpm:.2f} 1/min; Table 5-1's Fr^2 convention "
            f"(r = 0.18713 m, not a machine radius) would print {s.froude_squared_table_5_1_radius:.3f}",
            f"  deviation theta min / max [deg]    {s.min_deviation_deg:+.5f} / {s.max_deviation_deg:+.5f}",
            f"  entering a drum (lag) [deg]        {s.max_lag_entering_drum_deg:+.5f}",
            f"  leaving a drum (lead) [deg]        {s.max_lead_leaving_drum_deg:+.5f}",
            f"  max angular velocity [rad/s]       bucket {s.max_bucket_angular_velocity_rad_per_s:.4g}, "
            f"belt direction {s.max_belt_angular_velocity_rad_per_s:.4g}",
            f"  max angular acceleration [rad/s^2] bucket {s.max_bucket_angular_acceleration_rad_per_s2:.4g}, "
            f"belt direction {s.max_belt_angular_acceleration_finite_rad_per_s2:.4g} finite + Dirac pulses "
            f"of {s.belt_angular_velocity_jump_rad_per_s:.4g} rad/s at the tangent points",
            f"  centre-of-mass speed [m/s]         {s.min_com_speed_m_per_s:.4f} ... {s.max_com_speed_m_per_s:.4f} "
            f"(v (1 + r_B/r_T) = {s.com_speed_on_drum_m_per_s:.4f})",
            f"  logger at body (x, z) = ({s.logger_position_body_m[0]:g}, {s.logger_position_body_m[1]:g}) m, "
            f"specific force a - g [m/s^2]:",
            f"    Y (down the back wall)           {s.logger_y_min_m_per_s2:.4g} ... {s.logger_y_max_m_per_s2:.4g} "
            f"(straights: -g up, +g down)",
            f"    Z (out of the bucket back)       {s.logger_z_min_m_per_s2:.4g} ... {s.logger_z_max_m_per_s2:.4g} "
            f"(drum: {s.logger_z_drum_centripetal_m_per_s2:.4g} + g cos(beta))",
        ]
        lines += [f"  note: {n}" for n in s.notes]
        return "\n".join(lines)


def _discharge(params: BucketBeltParams, fr2: float) -> tuple[float | None, str | None]:
    try:
        from dembody.elevator.description import ElevatorDescription
        from dembody.elevator.equations import discharge_from_froude, tip_radius_ratio
        ratio = tip_radius_ratio(params.pitch_radius_m, ElevatorDescription().bucket.projection_m)
        return ratio, str(discharge_from_froude(fr2, ratio))
    except Exception:  # pragma: no cover - design helpers missing
        return None, None


def _drum_extremes(kin: RevolutionKinematics) -> tuple[float, float]:
    """(most negative theta after entering a drum, most positive after leaving one) [deg]."""
    s, th = kin.belt_position_m, kin.deviation_angle_rad
    js, jw = kin.jump_belt_position_m, kin.jump_delta_omega_rad_per_s
    lag, lead = 0.0, 0.0
    for i, (s0, w) in enumerate(zip(js, jw)):
        s1 = js[i + 1] if i + 1 < len(js) else s[-1]
        sel = (s >= s0) & (s <= s1)
        if not np.any(sel):
            continue
        if w > 0.0:      # straight -> drum (curvature up): the bucket lags
            lag = min(lag, float(np.min(th[sel])))
        else:            # drum -> straight: the bucket overshoots
            lead = max(lead, float(np.max(th[sel])))
    return math.degrees(lag), math.degrees(lead)


def kinematics_summary(params: BucketBeltParams | None = None,
                       kin: RevolutionKinematics | None = None,
                       logger_position_body_m=None) -> tuple[KinematicsSummary, RevolutionKinematics]:
    """One bucket over one lap reduced to the numbers of section 5.2.2 (see `KinematicsSummary`);
    logger_position_body_m: (x, z) of the accelerometer in the body frame [m], default (0, r_B)."""
    from dembody.elevator.speeds import TABLE_5_1_FROUDE_RADIUS_M

    p = params if params is not None else BucketBeltParams()
    kin = kin if kin is not None else revolution_kinematics(p)
    lpos = (0.0, p.com_offset_m) if logger_position_body_m is None else tuple(float(x) for x in logger_position_body_m)
    f_log = logger_specific_force(kin, lpos)
    v, r_t, r_b = p.belt_speed_m_per_s, p.pitch_radius_m, p.com_offset_m
    fr2 = v * v / (p.gravity_m_per_s2 * r_t)
    ratio, cls = _discharge(p, fr2)
    lag, lead = _drum_extremes(kin)
    th = np.degrees(kin.deviation_angle_rad)
    jumps = np.abs(kin.jump_delta_omega_rad_per_s)
    summary = KinematicsSummary(
        belt_speed_m_per_s=v, stiffness_n_m_per_rad=p.stiffness_n_m_per_rad,
        damping_n_m_s_per_rad=p.damping_n_m_s_per_rad, bucket_mass_kg=p.bucket_mass_kg,
        pitch_radius_m=r_t, com_offset_m=r_b, natural_frequency_rad_per_s=p.natural_frequency,
        damping_ratio=p.damping_ratio, froude_squared=fr2, rT_over_ra=ratio, discharge=cls,
        max_deviation_deg=float(th.max()), min_deviation_deg=float(th.min()),
        max_abs_deviation_deg=float(np.abs(th).max()),
        max_lag_entering_drum_deg=lag, max_lead_leaving_drum_deg=lead,
        max_bucket_angular_velocity_rad_per_s=float(np.abs(kin.bucket_angular_velocity_rad_per_s).max()),
        max_belt_angular_velocity_rad_per_s=float(np.abs(kin.belt_angular_velocity_rad_per_s).max()),
        max_bucket_angular_acceleration_rad_per_s2=float(np.abs(kin.bucket_angular_acceleration_rad_per_s2).max()),
        max_belt_angular_acceleration_finite_rad_per_s2=float(np.abs(kin.belt_angular_acceleration_rad_per_s2).max()),
        belt_angular_velocity_jump_rad_per_s=float(jumps.max()) if jumps.size else 0.0,
        max_com_speed_m_per_s=float(kin.com_speed_m_per_s.max()),
        min_com_speed_m_per_s=float(kin.com_speed_m_per_s.min()),
        com_speed_on_drum_m_per_s=v * (1.0 + r_b / r_t),
        revolution_time_s=float(kin.time_s[-1]), samples=int(kin.time_s.size),
        drum_speed_rpm=v / r_t * 60.0 / (2.0 * math.pi),
        froude_squared_table_5_1_radius=v * v / (p.gravity_m_per_s2 * TABLE_5_1_FROUDE_RADIUS_M),
        logger_position_body_m=lpos,
        logger_y_min_m_per_s2=float(f_log[:, 1].min()), logger_y_max_m_per_s2=float(f_log[:, 1].max()),
        logger_z_min_m_per_s2=float(f_log[:, 2].min()), logger_z_max_m_per_s2=float(f_log[:, 2].max()),
        logger_z_drum_centripetal_m_per_s2=-v * v * (r_t + lpos[1]) / r_t ** 2,
        notes=["the belt direction's angular acceleration is infinite (Dirac pulse) at the tangent "
               "points of the line/arc trajectory (Fig. 5-22); the finite part is reported"])
    return summary, kin


def _positions_from_tail_bottom(kin: RevolutionKinematics) -> np.ndarray:
    """Belt position measured from the start of the lap [m]."""
    return kin.belt_position_m - kin.belt_position_m[0]


def plot_kinematics(kin: RevolutionKinematics, path: str | Path, summary: KinematicsSummary | None = None) -> None:
    """Figs. 5-20 to 5-23 in one page: theta, angular velocities, accelerations, com speed vs s."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = _positions_from_tail_bottom(kin)
    js = kin.jump_belt_position_m - kin.belt_position_m[0]
    fig, axes = plt.subplots(4, 1, figsize=(9, 11), sharex=True, constrained_layout=True)
    p = kin.params
    fig.suptitle(f"Bucket-belt kinematics: v = {p.belt_speed_m_per_s:g} m/s, k = {p.stiffness_n_m_per_rad:g} N m/rad, "
                 f"d = {p.damping_n_m_s_per_rad:g} N m s/rad, m_B = {p.bucket_mass_kg:g} kg")
    ax = axes[0]
    ax.plot(s, np.degrees(kin.deviation_angle_rad), color="C0", lw=1.0)
    ax.set_ylabel("deviation angle θ [deg]")
    ax.set_title("deviation angle (Fig. 5-20)", fontsize=10, loc="left")
    ax = axes[1]
    ax.plot(s, kin.bucket_angular_velocity_rad_per_s, color="C1", lw=1.5, label="bucket β'")
    ax.plot(s, kin.belt_angular_velocity_rad_per_s, color="k", lw=0.8, ls="--", label="belt direction φ'")
    ax.set_ylabel("angular velocity [rad/s]")
    ax.set_title("angular velocities (Fig. 5-21)", fontsize=10, loc="left")
    ax.legend(loc="upper right", fontsize=8)
    ax = axes[2]
    acc = kin.bucket_angular_acceleration_rad_per_s2
    ax.plot(s, acc, color="C2", lw=1.0, label="bucket β''")
    ax.plot(s, kin.belt_angular_acceleration_rad_per_s2, color="k", lw=0.8, ls="--",
            label="belt direction φ'' (finite part)")
    ax.set_yscale("symlog", linthresh=max(1.0, 1e-2 * float(np.abs(acc).max())))
    ax.set_ylabel("angular acceleration [rad/s²]")
    ax.set_title("angular accelerations (Fig. 5-22; φ'' has Dirac pulses at the dotted tangent points)",
                 fontsize=10, loc="left")
    ax.legend(loc="upper right", fontsize=8)
    ax = axes[3]
    ax.plot(s, kin.com_speed_m_per_s, color="C3", lw=1.5)
    ax.axhline(p.belt_speed_m_per_s, color="grey", lw=0.6, ls=":")
    ax.set_ylabel("centre-of-mass speed [m/s]")
    ax.set_xlabel("belt position from the start of the lap (middle of the down straight) [m]")
    ax.set_title("centre-of-mass speed (Fig. 5-23)", fontsize=10, loc="left")
    for ax in axes:
        for x in js:
            ax.axvline(x, color="grey", lw=0.6, ls=":")
        ax.grid(alpha=0.3)
    names = kin.segment_names
    seg = kin.segment
    # label the segments once at the top axis
    starts = np.flatnonzero(np.concatenate([[True], np.diff(seg) != 0]))
    ends = np.concatenate([starts[1:], [len(s) - 1]])
    for a, b in zip(starts, ends):
        axes[0].text(0.5 * (s[a] + s[b]), 0.8, names[seg[a]].replace("_", " "), ha="center", va="center",
                     fontsize=8, color="grey", rotation=90 if s[b] - s[a] < 1.5 else 0,
                     transform=axes[0].get_xaxis_transform())
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_speed_profiles(kins: list[RevolutionKinematics], path: str | Path) -> None:
    """Centre-of-mass speed against belt position for several belt speeds (Fig. 5-23)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 5), constrained_layout=True)
    for i, kin in enumerate(kins):
        s = _positions_from_tail_bottom(kin)
        v = kin.params.belt_speed_m_per_s
        ax.plot(s, kin.com_speed_m_per_s, lw=1.5, color=f"C{i}", label=f"v = {v:g} m/s")
        ax.axhline(v, color=f"C{i}", lw=0.5, ls=":")
    for x in kins[0].jump_belt_position_m - kins[0].belt_position_m[0]:
        ax.axvline(x, color="grey", lw=0.6, ls=":")
    ax.set_xlabel("belt position from the start of the lap (middle of the down straight) [m]")
    ax.set_ylabel("centre-of-mass speed [m/s]")
    p = kins[0].params
    ax.set_title(f"Bucket centre-of-mass speed over one lap (cf. Fig. 5-23)\n"
                 f"k = {p.stiffness_n_m_per_rad:g} N m/rad, r_B = {p.com_offset_m:g} m, "
                 f"r_T = {p.pitch_radius_m:g} m; on the drums v (1 + r_B/r_T); dotted: tangent points",
                 fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc="center left")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_logger(kins: list[RevolutionKinematics], path: str | Path, logger_position_body_m=None) -> None:
    """Specific force of the bucket-fixed logger (Y and Z axes, section 5.2.2.1) over one lap, one
    panel per belt speed (cf. Figs. 5-9 to 5-13); symmetric-log y axis (linear within +-2 g) because
    the bucket's finite angular acceleration at the tangent points gives short, large Y peaks."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(kins)
    cols = 2 if n > 1 else 1
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(6.5 * cols, 2.6 * rows + 0.8), constrained_layout=True,
                             squeeze=False)
    for ax, kin in zip(axes.ravel(), kins):
        p = kin.params
        f = logger_specific_force(kin, logger_position_body_m)
        t = kin.time_s
        g = p.gravity_m_per_s2
        ax.plot(t, f[:, 1], color="C0", lw=0.9, label="Y (down the back wall)")
        ax.plot(t, f[:, 2], color="C3", lw=0.9, label="Z (out of the bucket back)")
        for tj in kin.jump_time_s:
            ax.axvline(tj, color="grey", lw=0.5, ls=":")
        ax.set_yscale("symlog", linthresh=2.0 * g)
        ax.set_title(f"v = {p.belt_speed_m_per_s:g} m/s (Fr² = {p.belt_speed_m_per_s ** 2 / (g * p.pitch_radius_m):.3g} "
                     f"with r_T); peaks Y {f[:, 1].min():.3g} ... {f[:, 1].max():.3g}", fontsize=9)
        ax.set_xlabel("time from the middle of the down straight [s]")
        ax.set_ylabel("a - g [m/s²]")
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    axes.ravel()[0].legend(loc="lower left", fontsize=8)
    p = kins[0].params
    pos = (0.0, p.com_offset_m) if logger_position_body_m is None else logger_position_body_m
    fig.suptitle(f"Bucket-fixed 3-axis logger, specific force over one lap (model; cf. Figs. 5-9 ... 5-13); "
                 f"sensor at body (x, z) = ({pos[0]:g}, {pos[1]:g}) m, k = {p.stiffness_n_m_per_rad:g} N m/rad, "
                 f"m_B = {p.bucket_mass_kg:.3g} kg; dotted: tangent points", fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------------------------- VTK
def _xyz(xz: np.ndarray) -> np.ndarray:
    out = np.zeros((xz.shape[0], 3))
    out[:, 0], out[:, 2] = xz[:, 0], xz[:, 1]
    return out


#: Bucket shape of the VTK export: the default bucket, coarser (512 triangles instead of 2372).
VTK_BUCKET_GEOMETRY = BucketGeometry(element_size_m=0.03, arc_segments=4)


def export_vtk(params: BucketBeltParams, out_dir: str | Path, frames: int = 60, dt: float = 5e-5,
               belt_points: int = 600, bucket_geometry: BucketGeometry | None = VTK_BUCKET_GEOMETRY,
               progress=None) -> dict:
    """Write the belt line, buckets and glyphs over one revolution to out_dir (ParaView series).

    Files: belt.vtu (closed polyline, static), buckets_NNNN.vtu (one vertex per bucket: joint
    position, point data bucket_angle_deg, deviation_angle_deg, angular_velocity, orientation
    (unit joint -> centre-of-mass vector), com_velocity), glyphs_NNNN.vtu (a line cell per bucket
    from the joint to its centre of mass), meshes_NNNN.vtu (the parametric bucket mesh of every
    bucket as mounted, `bucket_body_mesh(bucket_geometry)`; cell data bucket_id; None: no meshes)
    and buckets.pvd / glyphs.pvd / meshes.pvd. The machine model is stepped at dt [s]; frames are
    equally spaced in time over one revolution (frame 0 = t = 0). `progress`, if given, is called
    with the number of frames written after each frame.
    """
    import meshio

    from dembody.io.output import write_collection

    if not (isinstance(frames, int) and frames >= 1):
        raise ValueError(f"frames = {frames!r} is not allowed (allowed: integer >= 1)")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt = {dt!r} is not allowed (allowed: finite, > 0)")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    model = MachineBucketBelt(params)
    tr = model.trajectory
    # static belt line: closed polyline
    s_line = np.linspace(0.0, tr.length, belt_points, endpoint=False)
    pts = _xyz(tr.point(s_line))
    idx = np.arange(belt_points)
    meshio.write(out / "belt.vtu", meshio.Mesh(pts, [("line", np.stack([idx, np.roll(idx, -1)], axis=1))],
                                               point_data={"belt_position_m": s_line}), file_format="vtu")
    period = tr.length / params.belt_speed_m_per_s
    steps_total = int(round(period / dt))
    frame_steps = np.round(np.linspace(0, steps_total, frames + 1)[:-1]).astype(int) if frames > 1 else np.array([0])
    r_b = params.com_offset_m
    n = model.n
    entries_b, entries_g, entries_m = [], [], []
    body_mesh = bucket_body_mesh(bucket_geometry) if bucket_geometry is not None else None
    step = 0

    def write_frame(i: int) -> None:
        s = model.belt_position()
        joint = _xyz(tr.point(s))
        beta = tr.angle(s) + model.theta
        e = np.zeros((n, 3))
        e[:, 0], e[:, 2] = np.sin(beta), np.cos(beta)
        com = joint + r_b * e
        vel = model.com_velocity()
        cv = np.zeros((n, 3))
        cv[:, 0], cv[:, 2] = vel[:, 0], vel[:, 1]
        data = {"bucket_angle_deg": np.degrees(np.mod(beta, 2 * math.pi)),
                "deviation_angle_deg": np.degrees(model.theta),
                "angular_velocity_rad_per_s": params.belt_speed_m_per_s * tr.curvature(s) + model.omega,
                "orientation": e, "com_velocity": cv, "com_speed": np.linalg.norm(cv, axis=1),
                "belt_position_m": s, "bucket_id": np.arange(n, dtype=np.int64)}
        fb, fg = f"buckets_{i:04d}.vtu", f"glyphs_{i:04d}.vtu"
        meshio.write(out / fb, meshio.Mesh(joint, [("vertex", np.arange(n).reshape(-1, 1))], point_data=data),
                     file_format="vtu")
        gp = np.concatenate([joint, com])
        meshio.write(out / fg, meshio.Mesh(gp, [("line", np.stack([np.arange(n), n + np.arange(n)], axis=1))],
                                           point_data={"bucket_id": np.concatenate([np.arange(n)] * 2),
                                                       "is_com": np.repeat([0, 1], n).astype(np.int32)}),
                     file_format="vtu")
        entries_b.append((model.t, fb))
        entries_g.append((model.t, fg))
        if body_mesh is not None:
            fm = f"meshes_{i:04d}.vtu"
            nv, nt = len(body_mesh.vertices), body_mesh.triangle_count
            pts = model.posed_vertices(body_mesh.vertices).reshape(-1, 3)
            tris = (body_mesh.triangles[None, :, :] + nv * np.arange(n)[:, None, None]).reshape(-1, 3)
            meshio.write(out / fm, meshio.Mesh(pts, [("triangle", tris)],
                                               cell_data={"bucket_id": [np.repeat(np.arange(n), nt).astype(np.int32)]}),
                         file_format="vtu")
            entries_m.append((model.t, fm))

    for i, target in enumerate(frame_steps):
        while step < target:
            model.advance(dt)
            step += 1
        write_frame(i)
        if progress is not None:
            progress(i + 1)
    write_collection(out / "buckets.pvd", entries_b)
    write_collection(out / "glyphs.pvd", entries_g)
    files = ["belt.vtu", "buckets.pvd", "glyphs.pvd"]
    if body_mesh is not None:
        write_collection(out / "meshes.pvd", entries_m)
        files.append("meshes.pvd")
    return {"dir": str(out), "frames": frames, "dt_s": dt, "steps": int(step), "buckets": n,
            "revolution_time_s": period, "files": files,
            "bucket_mesh_triangles": 0 if body_mesh is None else body_mesh.triangle_count}


# ---------------------------------------------------------------------------------- stored result
STORED_SPEEDS = (0.53, 1.19, 2.12, 4.22)


def plot_bucket_meshes(params: BucketBeltParams, path: str | Path,
                       bucket_geometry: BucketGeometry | None = VTK_BUCKET_GEOMETRY) -> None:
    """Side view (x-z) of the bucket meshes as mounted on the belt around the tail and head drums
    at t = 0 (what `export_vtk` writes as meshes_0000.vtu)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    model = MachineBucketBelt(params)
    mesh = bucket_body_mesh(bucket_geometry)
    tri = model.posed_vertices(mesh.vertices)[:, mesh.triangles].reshape(-1, 3, 3)
    tr = model.trajectory
    line = tr.point(np.linspace(0.0, tr.length, 800))
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.5), constrained_layout=True)
    r_t = params.pitch_radius_m
    for ax, zc, title in zip(axes, (0.0, params.axis_distance_m), ("tail drum (boot)", "head drum")):
        sel = np.abs(tri[:, :, 2].mean(axis=1) - zc) < 0.6
        ax.add_collection(PolyCollection(tri[sel][:, :, [0, 2]], facecolor="lightsteelblue", edgecolor="k",
                                         linewidths=0.1))
        ax.plot(line[:, 0], line[:, 1], "r-", lw=0.8, label=f"belt line r_T = {r_t:g} m")
        th = np.linspace(0.0, 2 * math.pi, 200)
        ax.plot((r_t - 0.005) * np.cos(th), zc + (r_t - 0.005) * np.sin(th), "g-", lw=0.8, label="drum")
        ax.set_xlim(-0.55, 0.55)
        ax.set_ylim(zc - 0.55, zc + 0.55)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
        ax.set_title(f"{title}: up-going strand at x = -r_T (openings up), t = 0", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper center", fontsize=8)
    fig.suptitle(f"{model.n} parametric buckets ({mesh.triangle_count} triangles each) on the belt, "
                 f"pitch {params.pitch_m:g} m", fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def stored_results(out_dir: str | Path, speeds=STORED_SPEEDS) -> dict:
    """docs/results/elevator_kinematics: kinematics.json, com_speed_profiles.png (the `speeds`),
    logger_specific_force.png (all speeds of Table 5-1) and bucket_meshes.png, at the defaults."""
    from dembody.elevator.buckets import printed_test_elevator_tables
    from dembody.elevator.speeds import TABLE_5_1_FROUDE_RADIUS_M
    from dembody.io.provenance import git_commit, source_tree_dirty

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = printed_test_elevator_tables()["table_5_1"]["rows"]
    all_speeds = sorted({float(r[2]) for r in table} | set(speeds))
    rows, kins, logger_rows, logger_kins = [], [], [], []
    for v in all_speeds:
        summary, kin = kinematics_summary(BucketBeltParams(belt_speed_m_per_s=v))
        printed = next((r for r in table if float(r[2]) == v), None)
        logger_kins.append(kin)
        logger_rows.append({"belt_speed_m_per_s": v,
                            "table_5_1_series": printed[0] if printed else None,
                            "table_5_1_rpm": float(printed[1]) if printed else None,
                            "table_5_1_froude_squared_printed": printed[3] if printed else None,
                            "drum_speed_rpm_with_r_T": summary.drum_speed_rpm,
                            "froude_squared_eq9_r_T": summary.froude_squared,
                            "froude_squared_with_0_18713_m": summary.froude_squared_table_5_1_radius,
                            "discharge": summary.discharge,
                            "logger_y_min_m_per_s2": summary.logger_y_min_m_per_s2,
                            "logger_y_max_m_per_s2": summary.logger_y_max_m_per_s2,
                            "logger_z_min_m_per_s2": summary.logger_z_min_m_per_s2,
                            "logger_z_max_m_per_s2": summary.logger_z_max_m_per_s2,
                            "logger_z_drum_centripetal_m_per_s2": summary.logger_z_drum_centripetal_m_per_s2})
        if v not in speeds:
            continue
        kins.append(kin)
        rows.append({"belt_speed_m_per_s": v, "froude_squared": summary.froude_squared,
                     "discharge": summary.discharge,
                     "max_abs_deviation_deg": summary.max_abs_deviation_deg,
                     "max_lag_entering_drum_deg": summary.max_lag_entering_drum_deg,
                     "max_lead_leaving_drum_deg": summary.max_lead_leaving_drum_deg,
                     "max_bucket_angular_acceleration_rad_per_s2": summary.max_bucket_angular_acceleration_rad_per_s2,
                     "max_bucket_angular_velocity_rad_per_s": summary.max_bucket_angular_velocity_rad_per_s,
                     "belt_angular_velocity_jump_rad_per_s": summary.belt_angular_velocity_jump_rad_per_s,
                     "min_com_speed_m_per_s": summary.min_com_speed_m_per_s,
                     "max_com_speed_m_per_s": summary.max_com_speed_m_per_s,
                     "com_speed_on_drum_m_per_s": summary.com_speed_on_drum_m_per_s})
    commit, dirty = git_commit(short=False) or "unknown", bool(source_tree_dirty())
    p = BucketBeltParams()
    result = {
        "command": f".venv/bin/python -m dembody.elevator.kinematics_report {out_dir}",
        "git_commit": commit, "dembody_tree_dirty": dirty,
        "parameters": {"stiffness_n_m_per_rad": p.stiffness_n_m_per_rad,
                       "damping_n_m_s_per_rad": p.damping_n_m_s_per_rad, "bucket_mass_kg": p.bucket_mass_kg,
                       "bucket_inertia_kg_m2": p.bucket_inertia_kg_m2, "joint_inertia_kg_m2": p.inertia,
                       "com_offset_m": p.com_offset_m, "pitch_radius_m": p.pitch_radius_m,
                       "axis_distance_m": p.axis_distance_m, "gravity_m_per_s2": p.gravity_m_per_s2,
                       "bucket": "parametric 125 x 106 - C, 1 mm steel (docs/bucket.md)",
                       "logger_position_body_m": [0.0, p.com_offset_m],
                       "table_5_1_froude_radius_m": TABLE_5_1_FROUDE_RADIUS_M},
        "model": "one bucket, one lap from the middle of the down straight, line/arc trajectory, "
                 "revolution_kinematics (exact spring-damper propagator)",
        "rows": rows, "logger_rows": logger_rows,
        "figures": ["com_speed_profiles.png", "logger_specific_force.png", "bucket_meshes.png"]}
    (out / "kinematics.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    plot_speed_profiles(kins, out / "com_speed_profiles.png")
    plot_logger(logger_kins, out / "logger_specific_force.png")
    plot_bucket_meshes(p, out / "bucket_meshes.png")
    return result


if __name__ == "__main__":  # pragma: no cover
    import sys

    res = stored_results(sys.argv[1] if len(sys.argv) > 1 else "docs/results/elevator_kinematics")
    for r in res["rows"]:
        print(f"v = {r['belt_speed_m_per_s']:5.2f} m/s  Fr^2 = {r['froude_squared']:.4f} ({r['discharge']})  "
              f"max |theta| = {r['max_abs_deviation_deg']:.5f} deg  max beta'' = "
              f"{r['max_bucket_angular_acceleration_rad_per_s2']:.3g} rad/s^2  com speed "
              f"{r['min_com_speed_m_per_s']:.4f} ... {r['max_com_speed_m_per_s']:.4f} m/s")
    for r in res["logger_rows"]:
        print(f"v = {r['belt_speed_m_per_s']:5.2f} m/s  N(r_T) = {r['drum_speed_rpm_with_r_T']:.1f} "
              f"(Table 5-1: {r['table_5_1_rpm']})  Fr^2 r_T {r['froude_squared_eq9_r_T']:.3f}, 0.18713 m "
              f"{r['froude_squared_with_0_18713_m']:.3f} (print {r['table_5_1_froude_squared_printed']})  "
              f"logger Y {r['logger_y_min_m_per_s2']:.4g} ... {r['logger_y_max_m_per_s2']:.4g}, Z "
              f"{r['logger_z_min_m_per_s2']:.4g} ... {r['logger_z_max_m_per_s2']:.4g} m/s^2")

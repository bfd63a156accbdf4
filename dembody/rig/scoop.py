"""Series III of the test rig: the bucket on the motor-driven cross scoops PVC granulate (coupled).

The bed is made as in the thesis (section 4.4.3.5): particles are generated above the floor with the
drive off (the bucket arm pointing up), settle under gravity, and the bed is cut at the fill height
(115 mm). Then the drive starts: the machine (built-in Kloss model or its FMU) turns the cross, the
bucket scoops, and the torque of the particles on cross and bucket goes back to the machine every DEM
step (`CoupledSimulation`).

Particle size: the rig's bin holds about 3e5 PVC grains of 2.5-6 mm; `particle_scale` multiplies the
diameters (coarse graining, same bulk density and contact parameters) so that the series fits this
machine. docs/rig.md states the scale each stored result used.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dembody.coupling import CoupledSimulation
from dembody.engine.simulation import DeletionRegion, Simulation
from dembody.io.build import build_simulation
from dembody.io.case import Case, parse_case
from dembody.particles.distributions import SizeUniform
from dembody.particles.insertion import RegionBox
from dembody.rig.drive import RIG_BODY, RigDrive, check_frequency, machine_signals, rig_machine
from dembody.rig.geometry import RigGeometry, rotation_about_y
from dembody.studies.common import mesh_entry, pvc_steel_case_part
from dembody.studies.result import StudyResult
from dembody.studies.settled_bed import settle


@dataclass(frozen=True)
class ScoopSettings:
    """DEM settings of series III (SI).

    particle_scale [-] multiplies the PVC diameters min_diameter..max_diameter [m] (uniform in d);
    dt [s]; overfill [-]: the bed is generated this much above the fill height before the cut;
    settle_time [s] before and after the cut; revolutions of the cross after the drive starts;
    record_every [steps] for the time series; seed of the packing; youngs_modulus [Pa] of PVC
    (docs/reference_dissertation.md section 5: 1e7 Pa read as Young's modulus).
    """

    particle_scale: float = 4.0
    min_diameter: float = 0.0025
    max_diameter: float = 0.006
    dt: float = 5e-5
    overfill: float = 1.15
    settle_time: float = 0.5
    resettle_time: float = 0.1
    revolutions: float = 3.0
    record_every: int = 20
    seed: int = 1
    youngs_modulus: float = 1.0e7

    def __post_init__(self) -> None:
        for name in ("particle_scale", "min_diameter", "max_diameter", "dt", "overfill", "revolutions"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"rig scoop: {name} = {v!r} is invalid; allowed: a number > 0")
        if self.max_diameter < self.min_diameter:
            raise ValueError(f"rig scoop: max_diameter = {self.max_diameter!r} m is below min_diameter = "
                             f"{self.min_diameter!r} m")
        if not self.overfill >= 1.0:
            raise ValueError(f"rig scoop: overfill = {self.overfill!r} is invalid; allowed: >= 1")
        if not (isinstance(self.record_every, int) and self.record_every >= 1):
            raise ValueError(f"rig scoop: record_every = {self.record_every!r} is invalid; allowed: integer >= 1")


STALL_TIME = 0.3  # s below 2 % of the synchronous speed after the ramp: the cross has stalled
# A check, not a result: coarse grains, just past the first scoop (the rising bucket at horizontal).
QUICK_SETTINGS = ScoopSettings(particle_scale=4.0, settle_time=0.35, resettle_time=0.05, revolutions=0.55)


PARK_LIFT = 1.0  # m: the cross waits this far above its axis while the bed is made


def scoop_case(geometry: RigGeometry, settings: ScoopSettings, bed: bool = False) -> Case:
    """The rig's case: PVC and steel, the bin as an open steel box, the cross (bucket, arms, plates)
    as one body `cross`, parked PARK_LIFT above its axis (the drive puts it on the axis when it
    starts): the plates of the lower arms would otherwise stand in the poured bed. With `bed` the
    particles are generated loosely (random sequential packing, about 0.3 solid fraction) in the bin,
    to `overfill` x the fill height when settled (thesis section 4.4.3.5); `time.end` is the
    making of the bed (settle and resettle times). The time step is not refused (the study never
    refused one: `allow_unsafe_step`)."""
    hw, hd = 0.5 * geometry.bin_width, 0.5 * geometry.bin_depth
    top = max(geometry.bin_height, geometry.resolved_axis_height() + geometry.outer_radius) + 0.05
    position = geometry.center + np.array([0.0, 0.0, PARK_LIFT])
    meshes = [geometry.bucket_mesh_on_cross(), *geometry.cross_meshes()]
    data = {
        "name": "rig_scoop",
        "description": "test rig series III: the bucket on the motor-driven cross scooping PVC granulate",
        "domain": {"min": (-hw, -hd, -0.01), "max": (hw, hd, top)},
        **pvc_steel_case_part({"youngs_modulus": settings.youngs_modulus}),
        "walls": [{"type": "box", "name": "bin", "material": "steel", "min": (-hw, -hd, 0.0),
                   "max": (hw, hd, geometry.bin_height), "open_top": True}],
        "bodies": [{"name": RIG_BODY, "material": "steel", "meshes": [mesh_entry(m) for m in meshes],
                    "position": position.tolist(), "quaternion": _quaternion_y(math.pi).tolist()}],
        "time": {"step": settings.dt, "end": settings.settle_time + settings.resettle_time,
                 "allow_unsafe_step": True},
    }
    if bed:
        dist = distribution(settings)
        target = geometry.fill_height * settings.overfill
        data["particles"] = [{"material": "pvc",
                              "size": {"distribution": "uniform", "min_diameter": dist.min_diameter,
                                       "max_diameter": dist.max_diameter},
                              "region": {"type": "box", "min": (-hw, -hd, 0.0),
                                         "max": (hw, hd, min(geometry.bin_height, 2.2 * target))},
                              "fill_height": target, "packing_fraction": 0.6, "seed": settings.seed}]
    return parse_case(data, "rig scoop")


def new_simulation(geometry: RigGeometry, settings: ScoopSettings) -> Simulation:
    """An empty rig simulation (`scoop_case` without the bed)."""
    return build_simulation(scoop_case(geometry, settings))


def _quaternion_y(theta: float) -> np.ndarray:
    return np.array([math.cos(0.5 * theta), 0.0, math.sin(0.5 * theta), 0.0])


def distribution(settings: ScoopSettings) -> SizeUniform:
    """The (scaled) PVC size distribution."""
    s = settings.particle_scale
    return SizeUniform(settings.min_diameter * s, settings.max_diameter * s)


def make_bed(geometry: RigGeometry, settings: ScoopSettings, progress=None) -> Simulation:
    """Pour, settle, cut at the fill height, settle again (thesis section 4.4.3.5); the cross is parked
    above the bin meanwhile. `progress(text)` gets status lines. Its case: `scoop_case(..., bed=True)`."""
    return _make_bed(geometry, settings, progress)[0]


def _make_bed(geometry: RigGeometry, settings: ScoopSettings, progress=None) -> tuple[Simulation, Case]:
    case = scoop_case(geometry, settings, bed=True)
    sim = build_simulation(case)
    hw, hd = 0.5 * geometry.bin_width, 0.5 * geometry.bin_depth
    if progress:
        dist = distribution(settings)
        progress(f"bed: {sim.particles.count} particles of {dist.min_diameter * 1e3:.2f}-"
                 f"{dist.max_diameter * 1e3:.2f} mm generated")
    settle(sim, settings.settle_time)
    cut = DeletionRegion(RegionBox((-hw - 1.0, -hd - 1.0, geometry.fill_height), (hw + 1.0, hd + 1.0, 10.0)), name="cut")
    sim.deletion_regions.append(cut)
    sim.force_rebuild()
    sim.step(1)
    sim.deletion_regions.remove(cut)
    sim.force_rebuild()
    if progress:
        progress(f"bed: cut at {geometry.fill_height * 1e3:.0f} mm, {cut.deleted_count} particles removed, "
                 f"{sim.particles.count} left ({sim.particles.mass.sum():.2f} kg)")
    settle(sim, settings.resettle_time)
    return sim, case


def bed_surface_height(sim: Simulation, geometry: RigGeometry) -> float:
    """Median height of the top of the particles in 2 cm x 2 cm columns away from the walls [m]."""
    p = sim.particles
    x, top = p.position, p.position[:, 2] + p.radius
    hw, hd = 0.5 * geometry.bin_width - 0.05, 0.5 * geometry.bin_depth - 0.05
    ix = np.floor((x[:, 0] + hw) / 0.02).astype(int)
    iy = np.floor((x[:, 1] + hd) / 0.02).astype(int)
    ok = (np.abs(x[:, 0]) < hw) & (np.abs(x[:, 1]) < hd)
    keys = ix[ok] * 1000 + iy[ok]
    order = np.argsort(keys)
    k, t = keys[order], top[ok][order]
    starts = np.r_[0, np.nonzero(np.diff(k))[0] + 1]
    return float(np.median(np.maximum.reduceat(t, starts)))


@dataclass
class ScoopRun(StudyResult):
    """Result of one series-III run: time series (t [s], frequency [Hz], cross speed [rpm], motor
    torque [N m], power [W], torque of the particles on the cross about the axis [N m] (bucket torque),
    bucket fill [kg], cross angle [rad]), the scoop events and snapshots for section views.
    `save` writes result.json (without the snapshots) and scoop.png."""

    plot_file = "scoop.png"

    frequency: float
    machine: str
    particles: int
    particle_scale: float
    bed_mass: float
    t: list = field(default_factory=list)
    frequency_Hz: list = field(default_factory=list)
    cross_speed_rpm: list = field(default_factory=list)
    motor_torque_N_m: list = field(default_factory=list)
    power_W: list = field(default_factory=list)
    bucket_torque_N_m: list = field(default_factory=list)
    bucket_fill_kg: list = field(default_factory=list)
    angle_rad: list = field(default_factory=list)
    scoops: list = field(default_factory=list)
    snapshots: list = field(default_factory=list)
    wall_seconds: float = 0.0
    stalled: bool = False
    # The case the run was built from (with the bed's particles when the bed was made here; a bed
    # given as a state dict brings its particles with it).
    case: Case | None = field(default=None, repr=False)

    def to_dict(self, with_snapshots: bool = False) -> dict:
        """JSON-ready dict (snapshots only if asked: they are large)."""
        return self._dict_keeping("snapshots", with_snapshots)

    def plot(self, path: str | Path) -> Path:
        """Speed, power, bucket torque and bucket fill over time (Fig. 4-31/4-32)."""
        return plot_scoop(self, Path(path))


def scoop_events(run: ScoopRun, geometry: RigGeometry) -> list[dict]:
    """Per revolution: peak power [W] and peak bucket torque [N m] while the bucket is low (within
    +-90 deg of the bottom), and the fill [kg] when the rising bucket passes horizontal (theta = pi/2)."""
    theta = np.asarray(run.angle_rad)
    power, torque, fill = (np.asarray(v) for v in (run.power_W, run.bucket_torque_N_m, run.bucket_fill_kg))
    events = []
    k = 1
    while True:
        bottom = 2.0 * math.pi * k
        low = (theta > bottom - 0.5 * math.pi) & (theta < bottom + 0.5 * math.pi)
        if not low.any() or theta[-1] < bottom + 0.5 * math.pi:
            break
        leave = int(np.argmax(theta >= bottom + 0.5 * math.pi))
        events.append({"scoop": k, "peak_power_W": float(power[low].max()),
                       "peak_bucket_torque_N_m": float(np.abs(torque[low]).max()),
                       "fill_leaving_kg": float(fill[leave]), "time_leaving_s": float(run.t[leave])})
        k += 1
    return events


def run_scoop(frequency: float, geometry: RigGeometry | None = None, drive: RigDrive | None = None,
              settings: ScoopSettings | None = None, machine: str = "builtin", bed: dict | None = None,
              snapshot_angles_deg=(-60.0, -30.0, 0.0, 30.0, 60.0, 90.0), progress=None, fmu_dir=None,
              allow_above_rated: bool = False) -> ScoopRun:
    """Series III at `frequency` [Hz]: start the drive on a settled, cut bed (`bed`: a state_dict from
    `make_bed`, made here when None) and run the coupled simulation for `settings.revolutions`.
    `snapshot_angles_deg`: cross angles relative to the bottom of the first scoop at which particle
    slices are kept for section views."""
    frequency = check_frequency(frequency, allow_above_rated)
    geometry = geometry or RigGeometry()
    drive = drive or RigDrive()
    settings = settings or ScoopSettings()
    if bed is None:
        sim, case = _make_bed(geometry, settings, progress)
    else:
        case = scoop_case(geometry, settings)
        sim = build_simulation(case)
        sim.load_state_dict(bed)
    t0 = sim.time
    # The machine starts at the DEM time of the bed; its ramp starts then.
    m = rig_machine(drive, frequency, machine, center=geometry.center, theta0=geometry.start_angle, fmu_dir=fmu_dir,
                    t_start=t0)
    coupled = CoupledSimulation(sim, m)
    run = ScoopRun(frequency, machine, sim.particles.count, settings.particle_scale, float(sim.particles.mass.sum()),
                   case=case)
    end_angle = geometry.start_angle + 2.0 * math.pi * settings.revolutions
    snaps = sorted(2.0 * math.pi + math.radians(a) for a in snapshot_angles_deg)
    start_wall = _time.perf_counter()
    last_report = start_wall
    sync_rpm = drive.synchronous_cross_speed(frequency) * 30.0 / math.pi
    ramp_end = frequency / drive.ramp_rate + 0.1
    stalled_since = None
    try:
        coupled.initialize()
        theta = geometry.start_angle
        unwrapped = theta
        while unwrapped < end_angle:
            coupled.step(settings.record_every)
            body = sim.body(RIG_BODY)
            q = body.quaternion
            theta_raw = 2.0 * math.atan2(q[2], q[0])
            unwrapped += (theta_raw - unwrapped + math.pi) % (2.0 * math.pi) - math.pi
            sig = machine_signals(m)
            fill = geometry.points_in_bucket(sim.particles.position, unwrapped)
            run.t.append(sim.time - t0)
            run.frequency_Hz.append(sig["frequency_Hz"])
            run.cross_speed_rpm.append(sig["cross_speed_rpm"])
            run.motor_torque_N_m.append(sig["motor_torque_N_m"])
            run.power_W.append(sig["power_W"])
            run.bucket_torque_N_m.append(float(body.torque[1]))
            run.bucket_fill_kg.append(float(sim.particles.mass[fill].sum()))
            run.angle_rad.append(unwrapped)
            while snaps and unwrapped >= snaps[0]:
                run.snapshots.append(_snapshot(sim, geometry, unwrapped, snaps.pop(0), t0))
            if sig["cross_speed_rpm"] < 0.02 * sync_rpm and sim.time - t0 > ramp_end:
                stalled_since = stalled_since if stalled_since is not None else sim.time
                if sim.time - stalled_since > STALL_TIME:
                    run.stalled = True
                    if progress:
                        progress(f"{frequency:g} Hz: the cross stalled at {math.degrees(unwrapped) % 360:.0f} deg "
                                 f"(t = {sim.time - t0:.2f} s); stopping")
                    break
            else:
                stalled_since = None
            now = _time.perf_counter()
            if progress and now - last_report > 10.0:
                last_report = now
                done = (unwrapped - geometry.start_angle) / (end_angle - geometry.start_angle)
                progress(f"{frequency:g} Hz: t = {sim.time - t0:.3f} s, {100 * done:.0f} %, "
                         f"{sig['cross_speed_rpm']:.1f} rpm, {sig['power_W']:.0f} W, fill {run.bucket_fill_kg[-1]:.3f} kg")
    finally:
        coupled.close()
    run.wall_seconds = _time.perf_counter() - start_wall
    run.scoops = scoop_events(run, geometry)
    return run


def _snapshot(sim: Simulation, geometry: RigGeometry, theta: float, target: float, t0: float,
              half_thickness: float = 0.03) -> dict:
    """Particles in the mid slice |y| < half_thickness [m]: x, z, radius, speed; and the bucket outline;
    time [s] since the drive start (t0: DEM time of the start)."""
    p = sim.particles
    sl = np.abs(p.position[:, 1]) < half_thickness
    rot = rotation_about_y(theta)
    outline = geometry.inner_polygon()
    rot_b, shift = geometry.bucket_to_cross()
    pts = np.c_[outline[:, 0], np.zeros(len(outline)), outline[:, 1]] @ rot_b.T + shift
    world = pts @ rot.T + geometry.center
    return {"time": sim.time - t0, "angle_deg": math.degrees(theta - 2.0 * math.pi), "target_deg": math.degrees(target - 2.0 * math.pi),
            "x": p.position[sl, 0].tolist(), "z": p.position[sl, 2].tolist(), "r": p.radius[sl].tolist(),
            "speed": np.linalg.norm(p.velocity[sl], axis=1).tolist(),
            "bucket_x": world[:, 0].tolist(), "bucket_z": world[:, 2].tolist()}


def plot_scoop(run: ScoopRun, path: Path) -> Path:
    """Speed, power, bucket torque and bucket fill over time of one series-III run (Fig. 4-31/4-32)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    ax[0].plot(run.t, run.cross_speed_rpm, lw=1.0)
    ax[0].set_ylabel("cross speed [rpm]")
    ax[1].plot(run.t, run.power_W, lw=1.0, color="C3")
    ax[1].set_ylabel("motor power [W]")
    ax[2].plot(run.t, run.bucket_torque_N_m, lw=0.8, color="C2")
    ax[2].set_ylabel("torque of the bulk\non the cross [N m]")
    ax[3].plot(run.t, run.bucket_fill_kg, lw=1.0, color="C1")
    ax[3].set_ylabel("bulk in the bucket [kg]")
    ax[3].set_xlabel("time since drive start [s]")
    for e in run.scoops:
        for a in ax:
            a.axvline(e["time_leaving_s"], color="0.6", lw=0.6, ls="--")
    for a in ax:
        a.grid(alpha=0.3)
    ax[0].set_title(f"series III, {run.frequency:g} Hz ({run.machine} machine), {run.particles} particles "
                    f"(PVC x {run.particle_scale:g}), {run.bed_mass:.1f} kg bed")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path

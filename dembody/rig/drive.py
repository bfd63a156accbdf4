"""The drive of the simplified test rig (thesis section 4.4.3.4, docs/reference_dissertation.md section 6).

Inverter -> induction motor (Kloss, Table 4-6) -> belt (ratio i = w_motor / w_cross, 1:4.8 by default,
1:4.48 the Simulink figure's alternative) -> cross with the bucket, bearing and belt friction at the
cross. The same equations run as the built-in `MachineMotorRotor` or as the `motor_rotor` FMU compiled
from `dembody/fmi/sources/motor_rotor.c` (`rig_machine(..., kind="fmu")`).

The text does not give the inverter ramp, the inertias or the friction (they were fitted to series I);
our choices (docs/rig.md):
- the inertia of the cross side comes from the geometry (`dembody.rig.geometry`), plus the belt pulleys;
- bearing and belt friction is Coulomb (a torque independent of speed, so the no-load power grows
  linearly with f as Fig. 4-23 shows), 1 N m at the cross (assumed: about 8 % of the motor's rated
  torque at the motor shaft, 33 W at 50 Hz);
- the inverter ramps at a fixed rate (how inverter ramps are set; it keeps the acceleration power at
  the end of the ramp proportional to f, so the peak power is linear in f), fitted by `fit_no_load`
  so that the no-load peak power at 50 Hz is 400 W: 180.7 Hz/s (0 -> 50 Hz in 0.28 s).
The other reading (all of the 400 W as friction: 9.585 N m at a 50 Hz/s ramp) leaves the motor
0.7 N m of starting torque above friction and the scooping bucket stalls; docs/rig.md compares both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from dembody.mbs.integrators import IntegratorRK4
from dembody.mbs.motor import FrequencyRamp, MotorKloss
from dembody.mbs.motor_rotor import BREAKDOWN_SCALINGS, MachineMotorRotor
from dembody.mbs.protocol import BodyLoad
from dembody.studies.result import StudyResult

RIG_BODY = "cross"
MACHINE_KINDS = ("builtin", "fmu")


def fmu_variable_map(center=(0.0, 0.0, 0.0)) -> dict:
    """Variable map of the motor_rotor FMU for the rig: its z axis is the rig's +y axis; the cross
    stays at `center` [m] (constant outputs)."""
    c = [float(v) for v in center]
    return {"bodies": {RIG_BODY: {"inputs": {"torque_y": "torque_z"},
                                  "outputs": {"position_x": {"offset": c[0]}, "position_y": {"offset": c[1]},
                                              "position_z": {"offset": c[2]}, "angle_y": "theta",
                                              "angular_velocity_y": "omega"}}},
            "signals": ["motor_torque", "motor_speed", "power", "frequency"]}

# Fitted with `fit_no_load(RigDrive(), 400 W, parameter="ramp_rate")` on the default geometry and friction
# (docs/rig.md shows the fit); a test re-fits and checks this value.
FITTED_RAMP_RATE = 180.72


@dataclass(frozen=True)
class RigDrive:
    """Drive parameters of the rig (SI units).

    motor: Kloss data (Table 4-6); ratio i = w_motor / w_cross [-]; cross_inertia [kg m^2] about the
    axis (cross, plates, bucket; from the geometry); pulley inertias [kg m^2] on the motor and on the
    cross shaft; coulomb_friction [N m] and viscous_friction [N m s/rad] at the cross; ramp_rate [Hz/s]
    of the inverter; eccentric_mass [kg] at eccentric_radius [m] (series II); breakdown_scaling
    'constant' (M_k independent of f) or 'frequency' (M_k f / 50 Hz); integrator_step [s] (RK4).
    """

    motor: MotorKloss = field(default_factory=MotorKloss)
    ratio: float = 4.8
    cross_inertia: float = 0.0722   # RigGeometry().cross_inertia(): steel cross + 1 mm bucket (a test checks)
    motor_pulley_inertia: float = 1.0e-4   # 50 mm, 0.3 kg pulley
    cross_pulley_inertia: float = 1.44e-2  # 240 mm, 2 kg pulley: 0.5 m r^2
    coulomb_friction: float = 1.0
    viscous_friction: float = 0.0
    friction_speed: float = 0.05
    ramp_rate: float = FITTED_RAMP_RATE
    eccentric_mass: float = 0.0
    eccentric_radius: float = 0.129
    breakdown_scaling: str = "constant"
    integrator_step: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("ratio", "cross_inertia", "ramp_rate", "friction_speed", "integrator_step"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"rig drive: {name} = {v!r} is invalid; allowed: a number > 0")
        for name in ("motor_pulley_inertia", "cross_pulley_inertia", "coulomb_friction", "viscous_friction",
                     "eccentric_mass", "eccentric_radius"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"rig drive: {name} = {v!r} is invalid; allowed: a number >= 0")
        if self.breakdown_scaling not in BREAKDOWN_SCALINGS:
            raise ValueError(f"rig drive: breakdown_scaling = {self.breakdown_scaling!r} is unknown; allowed: "
                             f"{', '.join(BREAKDOWN_SCALINGS)}")

    @property
    def rotor_inertia(self) -> float:
        """Inertia about the cross axis without the motor [kg m^2]: cross + its pulley + the motor pulley
        reflected through the belt (i^2 J)."""
        return self.cross_inertia + self.cross_pulley_inertia + self.ratio ** 2 * self.motor_pulley_inertia

    def ramp(self, frequency: float, t_start: float = 0.0) -> FrequencyRamp:
        """The inverter ramp 0 -> `frequency` [Hz] at `ramp_rate`, starting at `t_start` [s]."""
        return FrequencyRamp(f_end=frequency, ramp_time=frequency / self.ramp_rate, t_start=t_start)

    def synchronous_cross_speed(self, frequency: float) -> float:
        """Cross speed [rad/s] at the field speed: 2 pi f / (p i) (Eq. 133 through the belt)."""
        return self.motor.field_speed(frequency) / self.ratio

    def steady_slip(self, frequency: float, load_torque: float = 0.0) -> float:
        """Slip [-] where the Kloss torque (Eq. 131) balances the friction plus `load_torque` [N m] at the
        cross (reflected to the motor by 1/i): the stable branch s = s_k (a - sqrt(a^2 - 1)),
        a = M_k / M. Raises if the torque exceeds the breakdown torque (the motor stalls)."""
        mk = self.motor.breakdown_torque * (frequency / 50.0 if self.breakdown_scaling == "frequency" else 1.0)
        w_guess = self.synchronous_cross_speed(frequency)
        m = (self.coulomb_friction * math.tanh(w_guess / self.friction_speed) + self.viscous_friction * w_guess
             + load_torque) / self.ratio
        if m <= 0.0:
            return 0.0
        a = mk / m
        if a < 1.0:
            raise ValueError(f"rig drive: the torque {m:.4g} N m at the motor exceeds the breakdown torque "
                             f"{mk:.4g} N m at {frequency} Hz; the motor stalls")
        s = self.motor.breakdown_slip * (a - math.sqrt(a * a - 1.0))
        if self.viscous_friction > 0.0:  # viscous part depends on the speed: fixed-point refinement
            for _ in range(50):
                w = w_guess * (1.0 - s)
                m = (self.coulomb_friction * math.tanh(w / self.friction_speed) + self.viscous_friction * w
                     + load_torque) / self.ratio
                a = mk / m
                s = self.motor.breakdown_slip * (a - math.sqrt(a * a - 1.0))
        return s

    def steady_cross_speed(self, frequency: float, load_torque: float = 0.0) -> float:
        """No-load (or constant-load) steady cross speed [rad/s]: synchronous speed reduced by the slip."""
        return self.synchronous_cross_speed(frequency) * (1.0 - self.steady_slip(frequency, load_torque))


def check_frequency(frequency: float, allow_above_rated: bool = False) -> float:
    """Inverter frequency [Hz]: > 0 and <= 50 Hz (the rated frequency) unless `allow_above_rated`."""
    if not (isinstance(frequency, (int, float)) and math.isfinite(frequency) and frequency > 0):
        raise ValueError(f"rig: frequency = {frequency!r} Hz is invalid; allowed: 0 < f <= 50 Hz")
    if frequency > 50.0 and not allow_above_rated:
        raise ValueError(f"rig: frequency = {frequency!r} Hz is above the motor's rated 50 Hz (the Kloss model "
                         f"with constant breakdown torque does not hold in field weakening); allowed: "
                         f"0 < f <= 50 Hz, or pass the explicit override (--allow-above-rated)")
    return float(frequency)


def rig_machine(drive: RigDrive, frequency: float, kind: str = "builtin", center=(0.0, 0.0, 0.0),
                fmu_dir: Path | str | None = None, eccentric_phase: float = 0.0, theta0: float = 0.0,
                t_start: float = 0.0):
    """The rig drive as a machine model for body `cross` turning about +y through `center` [m] from the
    angle `theta0` [rad]: `kind` 'builtin' (MachineMotorRotor) or 'fmu' (the motor_rotor FMU built from
    its C source into `fmu_dir`, co-simulation, same parameters). The eccentric mass hangs straight
    down at theta = -eccentric_phase. The inverter ramp starts at `t_start` [s]."""
    if kind not in MACHINE_KINDS:
        raise ValueError(f"rig: machine = {kind!r} is unknown; allowed: {', '.join(MACHINE_KINDS)}")
    ramp = drive.ramp(frequency, t_start)
    if kind == "builtin":
        return MachineMotorRotor(motor=drive.motor, ramp=ramp, ratio=drive.ratio, rotor_inertia=drive.rotor_inertia,
                                 viscous_friction=drive.viscous_friction, coulomb_friction=drive.coulomb_friction,
                                 friction_speed=drive.friction_speed, center=center, axis=(0.0, 1.0, 0.0),
                                 body=RIG_BODY, integrator=IntegratorRK4(step=drive.integrator_step), theta0=theta0,
                                 eccentric_mass=drive.eccentric_mass, eccentric_radius=drive.eccentric_radius,
                                 eccentric_phase=eccentric_phase, breakdown_scaling=drive.breakdown_scaling)
    import tempfile

    from dembody.fmi.build import build_fmu
    from dembody.fmi.machine import MachineFmu

    out = Path(fmu_dir) if fmu_dir is not None else Path(tempfile.gettempdir()) / "dembody_fmus"
    path = build_fmu("motor_rotor", out)
    m = drive.motor
    params = {"rated_power": m.rated_power, "rated_speed_rpm": m.rated_speed_rpm, "pole_pairs": float(m.pole_pairs),
              "breakdown_factor": m.breakdown_factor, "breakdown_slip": m.breakdown_slip, "motor_inertia": m.inertia,
              "ratio": drive.ratio, "rotor_inertia": drive.rotor_inertia, "viscous_friction": drive.viscous_friction,
              "coulomb_friction": drive.coulomb_friction, "friction_speed": drive.friction_speed,
              "f_start": ramp.f_start, "f_end": ramp.f_end, "ramp_time": ramp.ramp_time, "t_ramp_start": ramp.t_start,
              "eccentric_mass": drive.eccentric_mass, "eccentric_radius": drive.eccentric_radius,
              "eccentric_phase": eccentric_phase, "breakdown_scaling": 1.0 if drive.breakdown_scaling == "frequency" else 0.0,
              "cs_step": drive.integrator_step, "theta0": theta0}
    return MachineFmu(path, fmu_variable_map(center), "co-simulation", params)


def machine_signals(machine) -> dict[str, float]:
    """Rig signals with one naming for both machine kinds: frequency_Hz, cross_speed_rpm, motor_speed_rpm,
    motor_torque_N_m, power_W (mechanical motor power M w_motor)."""
    s = machine.signals()
    if "power_W" in s:
        return {"frequency_Hz": s["frequency_Hz"], "cross_speed_rpm": s["rotor_speed_rpm"],
                "motor_speed_rpm": s["motor_speed_rpm"], "motor_torque_N_m": s["motor_torque_N_m"],
                "power_W": s["power_W"]}
    w = machine.body_states()[RIG_BODY].angular_velocity[1]
    return {"frequency_Hz": s["frequency"], "cross_speed_rpm": w * 30.0 / math.pi,
            "motor_speed_rpm": s["motor_speed"] * 30.0 / math.pi, "motor_torque_N_m": s["motor_torque"],
            "power_W": s["power"]}


@dataclass
class DriveRun(StudyResult):
    """Time series of an uncoupled drive run: t [s], frequency [Hz], cross speed [rpm], motor speed [rpm],
    motor torque [N m], power [W], cross angle [rad]. `save` writes result.json and drive.png."""

    plot_file = "drive.png"

    frequency: float
    t: np.ndarray
    frequency_Hz: np.ndarray
    cross_speed_rpm: np.ndarray
    motor_speed_rpm: np.ndarray
    motor_torque_N_m: np.ndarray
    power_W: np.ndarray
    angle_rad: np.ndarray

    @property
    def peak_power(self) -> float:
        """Largest power [W] of the run."""
        return float(np.max(self.power_W))

    @property
    def started(self) -> bool:
        """True when the cross made at least one full revolution."""
        return bool(np.max(np.abs(self.angle_rad)) >= 2.0 * math.pi)

    def to_dict(self, stride: int = 1) -> dict:
        """Plain lists for JSON (every `stride`-th sample)."""
        return {k: (v[::stride].tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}

    def plot(self, path: str | Path, title: str | None = None) -> Path:
        """Motor power and cross speed over time."""

        return plot_drive_curves([self], title or f"drive at {self.frequency:g} Hz", Path(path))


def run_drive(drive: RigDrive, frequency: float, duration: float, kind: str = "builtin", dt: float = 1e-3,
              load_torque=None, fmu_dir=None, eccentric_phase: float = 0.0) -> DriveRun:
    """Run the drive alone (series I, or II with `drive.eccentric_mass`) for `duration` [s] in steps of
    `dt` [s]; `load_torque(t, theta, omega)` [N m] about +y may add a load (tests)."""
    m = rig_machine(drive, frequency, kind, fmu_dir=fmu_dir, eccentric_phase=eccentric_phase)
    n = int(round(duration / dt))
    rows = np.zeros((n + 1, 7))
    try:
        m.initialize(0.0)
        for k in range(n + 1):
            st = m.body_states()[RIG_BODY]
            theta = 2.0 * math.atan2(st.quaternion[2], st.quaternion[0])
            if k:
                theta = rows[k - 1, 6] + _wrap(theta - rows[k - 1, 6])
            sig = machine_signals(m)
            rows[k] = (k * dt, sig["frequency_Hz"], sig["cross_speed_rpm"], sig["motor_speed_rpm"],
                       sig["motor_torque_N_m"], sig["power_W"], theta)
            if k == n:
                break
            if load_torque is not None:
                m.apply_loads({RIG_BODY: BodyLoad(torque=[0.0, load_torque(k * dt, theta, st.angular_velocity[1]), 0.0])})
            m.step(k * dt, dt)
    finally:
        m.terminate()
    return DriveRun(frequency, *rows.T)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def fit_no_load(drive: RigDrive, target_peak_power: float = 400.0, frequency: float = 50.0,
                parameter: str = "ramp_rate") -> float:
    """Value of `parameter` ('ramp_rate' [Hz/s] or 'coulomb_friction' [N m]) that makes the no-load peak
    power at `frequency` [Hz] equal `target_peak_power` [W] (series I: about 400 W at 50 Hz), by
    bisection on `run_drive` (the peak power grows with either)."""
    bounds = {"ramp_rate": (1.0, 2000.0), "coulomb_friction": (0.0, drive.ratio * drive.motor.breakdown_torque * 0.95)}
    if parameter not in bounds:
        raise ValueError(f"rig fit: parameter = {parameter!r} is unknown; allowed: {', '.join(bounds)}")
    lo, hi = bounds[parameter]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        d = replace(drive, **{parameter: mid})
        try:
            p = run_drive(d, frequency, frequency / d.ramp_rate + 1.0, dt=1e-3).peak_power
        except FloatingPointError:
            p = math.inf
        if p > target_peak_power:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def plot_drive_curves(runs: list, title: str, path: Path, with_speed: bool = True) -> Path:
    """Motor power [W] (and, with `with_speed`, the cross speed [rpm]) over time [s] of the drive runs
    `runs` (`DriveRun`s, one colour per frequency) in one figure at `path`; returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2 if with_speed else 1, 1, figsize=(8, 6.5 if with_speed else 4), sharex=True, squeeze=False)
    axes = axes[:, 0]
    cmap = plt.get_cmap("viridis")
    for k, r in enumerate(runs):
        c = cmap(k / max(1, len(runs) - 1))
        axes[0].plot(r.t, r.power_W, color=c, lw=1.0, label=f"{r.frequency:g} Hz")
        if with_speed:
            axes[1].plot(r.t, r.cross_speed_rpm, color=c, lw=1.0)
    axes[0].set_ylabel("motor power M w [W]")
    axes[0].set_title(title)
    axes[0].legend(fontsize=7, ncol=5)
    axes[0].grid(alpha=0.3)
    if with_speed:
        axes[1].set_ylabel("cross speed [rpm]")
        axes[1].grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path

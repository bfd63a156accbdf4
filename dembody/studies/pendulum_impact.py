"""Verification of the coupling by the pendulum impact (docs/reference_dissertation.md section 4, section 4.4.2 of the
text): an MBS pendulum (L = 1 m, from horizontal) carries a DEM steel sphere (r = 0.125 m,
64.23 kg); at the bottom it hits a resting sphere of equal mass; no damping, no friction. All of the
pendulum's energy m g L = 630.1 J (Eq. 130) must pass through the DEM contact to the struck sphere,
which leaves at sqrt(2 g L) = 4.43 m/s while the pendulum comes to rest.
"""

from __future__ import annotations

import json
import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dembody.coupling import CoupledSimulation
from dembody.io.build import build_simulation
from dembody.io.case import Case, parse_case
from dembody.studies.result import StudyResult

LENGTH = 1.0         # m
RADIUS = 0.125       # m
DENSITY = 7850.0     # kg/m^3 (steel)
G = 9.81             # m/s^2
MASS = DENSITY * 4.0 / 3.0 * math.pi * RADIUS ** 3  # 64.23 kg
MACHINES = ("builtin", "fmu-cs", "fmu-me", "fmu3-cs", "fmu3-me")  # fmu3: the FMI 3.0 build of the same FMU


@dataclass
class ImpactResult(StudyResult):
    """Energies [J], speeds [m/s], times [s] of one pendulum-impact run; `save` writes result.json
    (without the time series) and pendulum_impact.png (energies and speeds over time)."""

    plot_file = "pendulum_impact.png"

    machine: str
    youngs_modulus: float
    dt: float
    potential_energy: float
    kinetic_energy_before: float
    kinetic_energy_after: float
    struck_speed: float
    struck_energy: float
    pendulum_speed_before: float
    pendulum_speed_after: float
    impact_time: float
    energy_error: float          # (kinetic energy after) / (kinetic energy before) - 1
    series: dict = field(default_factory=dict, repr=False)
    case: Case | None = field(default=None, repr=False)  # the case of the run

    def to_dict(self, with_series: bool = False) -> dict:
        """Plain data (the time series only if asked)."""
        return self._dict_keeping("series", with_series)

    def plot(self, path: str | Path) -> Path:
        """Energy over time (like Fig. 4-11) and speeds (like Fig. 4-12)."""
        return plot_impact([self], path)


def _pendulum_fmu(interface: str, work_dir: Path, fmi_version: int = 2):
    from dembody.fmi.build import build_fmu
    from dembody.fmi.machine3 import open_fmu_machine  # MachineFmu (FMI 2.0) or MachineFmu3 (FMI 3.0)

    fmu = build_fmu("pendulum", work_dir, fmi_version=fmi_version)
    variables = {"bodies": {"bob": {
        "inputs": {"force_x": "force_x", "force_y": "force_y", "torque_z": "torque_z"},
        "outputs": {"position_x": "x", "position_y": "y", "position_z": {"offset": 0.0},
                    "velocity_x": "vx", "velocity_y": "vy", "angular_velocity_z": "omega"}}}}
    params = {"L": LENGTH, "m": MASS, "g": G, "phi0": math.pi / 2, "omega0": 0.0}
    if interface == "co-simulation":
        params["cs_step"] = 1e-5
        return open_fmu_machine(fmu, variables, interface="co-simulation", parameters=params)
    from dembody.mbs.integrators import make_integrator

    return open_fmu_machine(fmu, variables, interface="model-exchange", parameters=params,
                            integrator=make_integrator("rk4", step=1e-5))


def hertz_max_overlap(youngs_modulus: float, poisson_ratio: float = 0.3) -> float:
    """Largest overlap [m] of the elastic Hertz impact of the two spheres at sqrt(2 g L):
    delta = (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5)."""
    y_eff = youngs_modulus / (2.0 * (1.0 - poisson_ratio ** 2))
    v = math.sqrt(2.0 * G * LENGTH)
    return (15.0 * (MASS / 2) * v ** 2 / (16.0 * y_eff * math.sqrt(RADIUS / 2))) ** 0.4


def make_machine(machine: str, work_dir: Path):
    """The pendulum as built-in model or FMU (FMI 2.0 or 3.0, co-simulation or model exchange). Angle phi from the
    downward vertical (-y), positive about +z: it starts at phi = 90 deg, bob at (1, 0, 0) m... for
    the FMU (L sin phi, -L cos phi); the built-in model uses the same convention."""
    if machine == "builtin":
        from dembody.mbs.integrators import make_integrator
        from dembody.mbs.pendulum import MachinePendulum

        return MachinePendulum(length=LENGTH, mass=MASS, gravity=G, phi0=math.pi / 2, omega0=0.0, pivot=(0, 0, 0),
                               axis=(0, 0, 1), down=(0, -1, 0), integrator=make_integrator("rk4", step=1e-5))
    if machine == "fmu-cs":
        return _pendulum_fmu("co-simulation", work_dir)
    if machine == "fmu-me":
        return _pendulum_fmu("model-exchange", work_dir)
    if machine == "fmu3-cs":
        return _pendulum_fmu("co-simulation", work_dir, fmi_version=3)
    if machine == "fmu3-me":
        return _pendulum_fmu("model-exchange", work_dir, fmi_version=3)
    raise ValueError(f"machine = {machine!r} is unknown; allowed: {', '.join(MACHINES)}")


def impact_case(start, youngs_modulus: float = 1e7, dt: float = 5e-5, end: float = 1.0,
                contact_lead: float = 0.0) -> Case:
    """The case of the pendulum impact: frictionless, undamped steel (`youngs_modulus` [Pa]) without
    gravity (the machine has it), the bob `bob` carrying one sphere at the pendulum's initial
    position `start` [m], the struck sphere resting where the bob passes the bottom, `contact_lead`
    [m] closer than touching (see `run_impact`)."""
    return parse_case({
        "name": "pendulum_impact",
        "description": "coupling verification: an MBS pendulum's sphere strikes a resting sphere",
        "domain": {"min": (-3, -3, -1), "max": (3, 3, 1)},
        "gravity": (0, 0, 0),
        "materials": {"steel": {"density": DENSITY, "poisson_ratio": 0.3, "youngs_modulus": youngs_modulus,
                                "restitution": 1.0, "friction": 0.0, "rolling_friction": 0.0}},
        "contact": {"rolling": "none"},
        "bodies": [{"name": "bob", "material": "steel", "position": np.asarray(start, float).tolist(),
                    "spheres": [{"diameter": 2 * RADIUS}]}],
        "spheres": [{"material": "steel", "position": (-2 * RADIUS + contact_lead, -LENGTH, 0.0),
                     "diameter": 2 * RADIUS}],
        "time": {"step": dt, "end": end, "allow_unsafe_step": True},
    }, "pendulum impact")


def run_impact(machine: str = "builtin", youngs_modulus: float = 1e7, dt: float = 5e-5, end: float = 1.0,
               work_dir: str | Path | None = None, record_every: int = 20,
               contact_lead: float | None = None) -> ImpactResult:
    """Run the pendulum impact; returns energies before/after, speeds and the time series.

    `contact_lead` [m]: the struck sphere sits that much closer than touching at the bottom, so the
    contact begins before the bob passes the bottom. Default: half the Hertz maximum overlap at the
    impact speed, which centres the contact on the bottom (at 1e7 Pa the spheres overlap up to 45 mm,
    and the bob travels about that far while it stops). Values "after" are taken when the contact
    has ended."""
    if contact_lead is None:
        contact_lead = 0.5 * hertz_max_overlap(youngs_modulus)
    own_dir = None
    if work_dir is None:
        own_dir = tempfile.TemporaryDirectory(prefix="dembody-impact-")
        work_dir = own_dir.name
    m = make_machine(machine, Path(work_dir))
    try:
        m.initialize(0.0)
        start = m.body_states()["bob"].position.copy()
        case = impact_case(start, youngs_modulus, dt, end, contact_lead)
        sim = build_simulation(case)
        struck_id = int(sim.particles.ids[1])  # the bob's sphere is the first (its body inserts it)
        coupled = CoupledSimulation(sim, m)
        coupled.initialize()
        times, e_pend, e_struck, v_pend, v_struck, touching = [], [], [], [], [], []
        steps = int(round(end / dt))
        for k in range(steps // record_every):
            coupled.step(record_every)
            st = coupled.machine.body_states()["bob"]
            rows = {int(i): r for r, i in enumerate(sim.particles.ids)}
            vs = sim.particles.velocity[rows[struck_id]]
            v_b = float(np.linalg.norm(st.velocity))
            times.append(sim.time)
            v_pend.append(v_b)
            v_struck.append(float(np.linalg.norm(vs)))
            e_pend.append(0.5 * MASS * v_b ** 2 + MASS * G * (st.position[1] + LENGTH))
            e_struck.append(0.5 * MASS * float(vs @ vs))
            touching.append(sim.pair_contact_count() > 0)
    finally:
        m.terminate()
        if own_dir is not None:
            own_dir.cleanup()
    times = np.array(times)
    v_pend = np.array(v_pend)
    v_struck = np.array(v_struck)
    touching = np.array(touching)
    if not touching.any():
        raise RuntimeError("pendulum impact: the spheres never touched; check the set-up")
    hit = int(np.argmax(touching))
    if touching[-1]:
        raise RuntimeError("pendulum impact: the contact has not ended by the end time; run longer")
    after = hit + int(np.argmax(~touching[hit:]))
    before = max(hit - 1, 0)
    e_pot = MASS * G * LENGTH
    ke_before = 0.5 * MASS * v_pend[before] ** 2
    ke_after = 0.5 * MASS * (v_pend[after] ** 2 + v_struck[after] ** 2)
    return ImpactResult(machine=machine, youngs_modulus=youngs_modulus, dt=dt, potential_energy=e_pot,
                        kinetic_energy_before=ke_before, kinetic_energy_after=ke_after,
                        struck_speed=float(v_struck[after]), struck_energy=0.5 * MASS * float(v_struck[after]) ** 2,
                        pendulum_speed_before=float(v_pend[before]), pendulum_speed_after=float(v_pend[after]),
                        impact_time=float(times[hit]), energy_error=ke_after / ke_before - 1.0,
                        series={"time": times.tolist(), "pendulum_energy": e_pend, "struck_energy": e_struck,
                                "pendulum_speed": v_pend.tolist(), "struck_speed": v_struck.tolist()}, case=case)


def plot_impact(results: list[ImpactResult], path: str | Path) -> Path:
    """Energy over time (like Fig. 4-11) and speeds (like Fig. 4-12) for each machine."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for r in results:
        s = r.series
        a1.plot(s["time"], s["pendulum_energy"], label=f"pendulum ({r.machine})")
        a1.plot(s["time"], s["struck_energy"], "--", label=f"struck sphere ({r.machine})")
        a2.plot(s["time"], s["pendulum_speed"], label=f"pendulum ({r.machine})")
        a2.plot(s["time"], s["struck_speed"], "--", label=f"struck sphere ({r.machine})")
    a1.axhline(MASS * G * LENGTH, color="k", lw=0.6, ls=":")
    _style(a1, "time [s]", "energy [J]", "energy (pendulum: kinetic + potential)")
    a2.axhline(math.sqrt(2 * G * LENGTH), color="k", lw=0.6, ls=":")
    _style(a2, "time [s]", "speed [m/s]", "speeds")
    return _write(fig, path)


def _style(ax, xlabel: str, ylabel: str, title: str | None = None, legend_size: float = 7) -> None:
    """Axis labels, the title (if any), a light grid and the legend."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title is not None:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=legend_size)


def _write(fig, path: str | Path) -> Path:
    """Lay the figure out, write it to `path` (110 dpi), close it and return the path."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def sweep(moduli=(1e4, 1e5, 1e6, 5e6, 1e7, 1e8, 1e9, 1e10), steps=(1e-4, 1e-5, 1e-6, 1e-7),
          machine: str = "builtin", progress=None) -> list[dict]:
    """Struck-sphere energy over Young's modulus x DEM step (like Fig. 4-13); each entry holds the
    modulus, the step, the struck energy [J] and whether the run was finished."""
    out = []
    for y in moduli:
        for dt in steps:
            try:
                r = run_impact(machine, youngs_modulus=y, dt=dt, end=1.2, record_every=max(1, int(1e-3 / dt)))
                out.append({"youngs_modulus": y, "dt": dt, "struck_energy": r.struck_energy,
                            "energy_error": r.energy_error, "pendulum_speed_after": r.pendulum_speed_after,
                            "note": ""})
            except RuntimeError as err:  # e.g. the contact never ends: the spheres stick or pass through
                out.append({"youngs_modulus": y, "dt": dt, "struck_energy": float("nan"), "energy_error": float("nan"),
                            "pendulum_speed_after": float("nan"), "note": str(err)})
            if progress:
                progress(out[-1])
    return out


if __name__ == "__main__":
    print(json.dumps(run_impact().to_dict(), indent=2))


def impact_checks(results: list[ImpactResult]) -> dict[str, bool]:
    """The checks of the issue: E_pot = 630.1 J within 0.1 %, struck sphere 4.43 m/s and its energy
    within 0.5 % of E_pot, pendulum below 1 % of its impact speed, impact at about 0.6 s, and the
    machines agreeing within 0.1 %."""
    e_ref = 630.1
    checks = {}
    for r in results:
        checks[f"{r.machine}: E_pot = 630.1 J within 0.1 %"] = abs(r.potential_energy / e_ref - 1) < 1e-3
        checks[f"{r.machine}: struck sphere 4.43 m/s within 0.5 %"] = abs(r.struck_speed / 4.43 - 1) < 5e-3
        checks[f"{r.machine}: struck energy within 0.5 % of E_pot"] = abs(r.struck_energy / r.potential_energy - 1) < 5e-3
        checks[f"{r.machine}: pendulum after below 1 % of impact speed"] = r.pendulum_speed_after < 0.01 * r.pendulum_speed_before
        checks[f"{r.machine}: impact at about 0.6 s (0.55-0.65 s)"] = 0.55 <= r.impact_time <= 0.65
    if len(results) > 1:
        ref = results[0].struck_energy
        checks["machines agree within 0.1 %"] = all(abs(r.struck_energy / ref - 1) < 1e-3 for r in results)
    return checks


def plot_sweep(rows: list[dict], potential_energy: float, path: str | Path) -> Path:
    """Struck-sphere energy over Young's modulus for each DEM step (like Fig. 4-13)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for dt in sorted({r["dt"] for r in rows}):
        sel = sorted((r for r in rows if r["dt"] == dt), key=lambda r: r["youngs_modulus"])
        ax.semilogx([r["youngs_modulus"] for r in sel], [r["struck_energy"] for r in sel], "o-", label=f"dt = {dt:g} s")
    ax.axhline(potential_energy, color="k", lw=0.6, ls=":", label="m g L")
    ax.axvline(5e6, color="gray", lw=0.6, ls="--", label="stable from 5e6 Pa (dissertation)")
    _style(ax, "Young's modulus [Pa]", "struck-sphere energy after impact [J]", legend_size=8)
    return _write(fig, path)

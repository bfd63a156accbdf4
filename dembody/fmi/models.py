"""Specs of the example FMUs whose C sources ship in `dembody/fmi/sources/`.

One spec per model is the single source of truth for its variables: `dembody.fmi.build` writes the
C header `model_vars.h` (value references, start values, kinds) and `modelDescription.xml` from it,
so the binary and its description cannot disagree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

PARAMETER, INPUT, STATE, DERIVATIVE, OUTPUT = "parameter", "input", "state", "derivative", "output"


@dataclass(frozen=True)
class FmuVar:
    """One Real variable: kind (parameter, input, state, derivative, output), start value (parameters
    and inputs), unit, description; `of` names the state of a derivative."""

    name: str
    kind: str
    start: float | None = None
    unit: str = ""
    description: str = ""
    of: str | None = None


@dataclass(frozen=True)
class FmuModelSpec:
    """An example FMU: model identifier, C source file, description, variables (value reference =
    position in the list), default experiment."""

    identifier: str
    source: str
    description: str
    variables: tuple[FmuVar, ...]
    stop_time: float = 10.0
    step_size: float = 1e-3
    extra: dict = field(default_factory=dict)

    def states(self) -> list[FmuVar]:
        return [v for v in self.variables if v.kind == STATE]

    def derivative_of(self, state: str) -> FmuVar:
        for v in self.variables:
            if v.kind == DERIVATIVE and v.of == state:
                return v
        raise KeyError(state)


def _states_and_derivatives(*states: tuple[str, str, str, str]) -> tuple[FmuVar, ...]:
    """State variables from (name, unit, unit of its derivative, description), then their
    derivatives "der_<name>" in the same order (value references follow the list position)."""
    return (*(FmuVar(name, STATE, None, unit, text) for name, unit, _, text in states),
            *(FmuVar(f"der_{name}", DERIVATIVE, None, rate, f"derivative of {name}", of=name)
              for name, _, rate, _ in states))


_COMMON = (
    FmuVar("cs_step", PARAMETER, 1e-4, "s", "co-simulation: largest RK4 sub-step inside doStep"),
    FmuVar("fail_at_time", PARAMETER, 1e300, "s",
           "test switch: doStep/getDerivatives return fmi2Error once the time reaches this value"),
)

PENDULUM = FmuModelSpec(
    identifier="dembody_pendulum",
    source="pendulum.c",
    description="Plane pendulum (point mass on a massless rod, pivot at the origin, plane x-y, gravity -y) "
                "with an external force and torque at the bob",
    stop_time=20.0,
    variables=(
        FmuVar("L", PARAMETER, 1.0, "m", "rod length"),
        FmuVar("m", PARAMETER, 1.0, "kg", "bob mass"),
        FmuVar("g", PARAMETER, 9.81, "m/s2", "gravity (along -y)"),
        FmuVar("damping", PARAMETER, 0.0, "N.m.s/rad", "viscous damping at the pivot"),
        FmuVar("phi0", PARAMETER, math.pi / 2, "rad", "initial angle from the downward vertical"),
        FmuVar("omega0", PARAMETER, 0.0, "rad/s", "initial angular velocity"),
        *_COMMON,
        FmuVar("force_x", INPUT, 0.0, "N", "external force on the bob, x"),
        FmuVar("force_y", INPUT, 0.0, "N", "external force on the bob, y"),
        FmuVar("torque_z", INPUT, 0.0, "N.m", "external torque on the bob about +z"),
        *_states_and_derivatives(("phi", "rad", "rad/s", "angle from the downward vertical (about +z)"),
                                 ("omega", "rad/s", "rad/s2", "angular velocity about +z")),
        FmuVar("x", OUTPUT, None, "m", "bob position x"),
        FmuVar("y", OUTPUT, None, "m", "bob position y"),
        FmuVar("vx", OUTPUT, None, "m/s", "bob velocity x"),
        FmuVar("vy", OUTPUT, None, "m/s", "bob velocity y"),
        FmuVar("energy", OUTPUT, None, "J", "mechanical energy (zero at rest at the bottom)"),
    ),
)

MOTOR_ROTOR = FmuModelSpec(
    identifier="dembody_motor_rotor",
    source="motor_rotor.c",
    description="Induction motor by the Kloss formula (Eq. 131-133, Table 4-6) with an inverter frequency ramp, "
                "driving a rotor with friction through a belt ratio; external torque input on the rotor",
    stop_time=3.0,
    variables=(
        FmuVar("rated_power", PARAMETER, 380.0, "W", "rated power P_N (Table 4-6)"),
        FmuVar("rated_speed_rpm", PARAMETER, 1428.6, "1/min", "rated speed N_N (Fig. 4-25)"),
        FmuVar("pole_pairs", PARAMETER, 2.0, "1", "pole pairs p"),
        FmuVar("breakdown_factor", PARAMETER, 2.2, "1", "M_k / M_N"),
        FmuVar("breakdown_slip", PARAMETER, 0.2, "1", "breakdown slip s_k"),
        FmuVar("motor_inertia", PARAMETER, 0.00075, "kg.m2", "motor rotor inertia"),
        FmuVar("ratio", PARAMETER, 4.8, "1", "belt ratio w_motor / w_rotor"),
        FmuVar("rotor_inertia", PARAMETER, 0.1, "kg.m2", "rotor inertia about its axis"),
        FmuVar("viscous_friction", PARAMETER, 0.02, "N.m.s/rad", "viscous friction at the rotor"),
        FmuVar("coulomb_friction", PARAMETER, 0.2, "N.m", "Coulomb friction at the rotor (tanh-smoothed)"),
        FmuVar("friction_speed", PARAMETER, 0.05, "rad/s", "smoothing speed of the Coulomb friction"),
        FmuVar("f_start", PARAMETER, 0.0, "Hz", "inverter frequency before the ramp"),
        FmuVar("f_end", PARAMETER, 50.0, "Hz", "inverter frequency after the ramp"),
        FmuVar("ramp_time", PARAMETER, 1.0, "s", "duration of the frequency ramp"),
        FmuVar("t_ramp_start", PARAMETER, 0.0, "s", "start of the frequency ramp"),
        FmuVar("theta0", PARAMETER, 0.0, "rad", "initial rotor angle"),
        FmuVar("omega0", PARAMETER, 0.0, "rad/s", "initial rotor speed"),
        FmuVar("eccentric_mass", PARAMETER, 0.0, "kg", "eccentric point mass on the rotor (series II: 4 kg)"),
        FmuVar("eccentric_radius", PARAMETER, 0.129, "m", "radius of the eccentric mass"),
        FmuVar("eccentric_phase", PARAMETER, 0.0, "rad", "angle of the eccentric mass from hanging down at theta = 0"),
        FmuVar("gravity", PARAMETER, 9.81, "m/s2", "gravity acting on the eccentric mass (horizontal axis)"),
        FmuVar("breakdown_scaling", PARAMETER, 0.0, "1", "0: constant breakdown torque; 1: M_k * f / rated_frequency"),
        FmuVar("rated_frequency", PARAMETER, 50.0, "Hz", "rated inverter frequency"),
        *_COMMON,
        FmuVar("torque_z", INPUT, 0.0, "N.m", "external torque on the rotor about its axis (+z)"),
        *_states_and_derivatives(("theta", "rad", "rad/s", "rotor angle about +z"),
                                 ("omega", "rad/s", "rad/s2", "rotor speed about +z")),
        FmuVar("frequency", OUTPUT, None, "Hz", "inverter frequency"),
        FmuVar("motor_speed", OUTPUT, None, "rad/s", "motor shaft speed"),
        FmuVar("motor_torque", OUTPUT, None, "N.m", "motor shaft torque (Kloss)"),
        FmuVar("power", OUTPUT, None, "W", "mechanical motor power"),
    ),
)

MODELS: dict[str, FmuModelSpec] = {"pendulum": PENDULUM, "motor_rotor": MOTOR_ROTOR}

"""Case-file schema of a machine model (built into a `MachineModel` by `dembody.io.build.build_machine`).

A case's `machine:` section (embedded by the case schema of `dembody.io.case`) is one of

    type: pendulum      -> MachinePendulum        (PendulumSpec)
    type: motor_rotor   -> MachineMotorRotor      (MotorRotorSpec)
    type: fmu           -> dembody.fmi.MachineFmu or MachineFmu3 by the FMU's fmiVersion (FmuMachineSpec;
                           path relative to the case file)
    type: free_body     -> MachineFreeBodies      (FreeBodiesSpec: case bodies moved by their loads, 6-DOF)

`parse_machine(data)` validates a dict and raises `MachineSpecError` naming field, value and what is
allowed; `dembody.io.build.build_machine(spec, base_dir)` returns the model. Examples in
docs/machine_models.md. (It lives in io, not in mbs, because it knows every machine kind, FMUs
included: fmi is a floor above mbs.)
"""

from __future__ import annotations

import math
from typing import Annotated, Literal, Union

from pydantic import Field, TypeAdapter, ValidationError, model_validator

from dembody.fmi.variable_map import FmuVariableMap
from dembody.io.limits import (
    ACCELERATION_MAX,
    LENGTH_MAX,
    TIME_MAX,
    Angle,
    AngularComponent,
    Direction,
    Position,
)
from dembody.io.schema import CaseError, Strict, format_validation_error
from dembody.mbs.integrators import ADAPTIVE_METHODS, FIXED_METHODS, make_integrator

Vector = Position
MASS_MAX = 1.0e9       # kg
INERTIA_MAX = 1.0e9    # kg m^2
DAMPING_MAX = 1.0e9    # N m s/rad, N m
FREQUENCY_MAX = 1.0e4  # Hz


MACHINE_TYPES = ("pendulum", "motor_rotor", "fmu")


class MachineSpecError(CaseError):
    """A machine section that cannot be used; the message names the field, the value and what is
    allowed."""


class IntegratorSpec(Strict):
    """Integrator: method (euler, heun, rk4, implicit_euler, rk23, rk45, bdf); `step` [s] (largest
    sub-step) for fixed-step methods; rtol, atol, max_step [s] for adaptive ones."""

    method: Literal["euler", "heun", "rk4", "implicit_euler", "rk23", "rk45", "bdf"] = "rk4"
    step: float | None = Field(None, ge=1.0e-12, le=TIME_MAX, description="s")
    rtol: float | None = Field(None, ge=1.0e-14, le=1.0)
    atol: float | None = Field(None, gt=0, le=1.0e6)
    max_step: float | None = Field(None, ge=1.0e-12, le=TIME_MAX, description="s")

    @model_validator(mode="after")
    def _fits(self):
        if self.method in FIXED_METHODS and (self.rtol is not None or self.atol is not None or self.max_step is not None):
            raise ValueError(f"method {self.method!r} is fixed-step: give 'step' [s], not rtol/atol/max_step "
                             f"(adaptive methods: {', '.join(ADAPTIVE_METHODS)})")
        if self.method in ADAPTIVE_METHODS and self.step is not None:
            raise ValueError(f"method {self.method!r} is adaptive: give rtol/atol/max_step, not 'step' "
                             f"(fixed-step methods: {', '.join(FIXED_METHODS)})")
        return self

    def build(self):
        """The integrator object."""
        return make_integrator(self.method, step=self.step, rtol=self.rtol, atol=self.atol, max_step=self.max_step)


class PendulumSpec(Strict):
    """`MachinePendulum` (units: m, kg, m/s^2, N m s/rad, rad, rad/s, kg m^2)."""

    type: Literal["pendulum"]
    body: str = "bob"
    length: float = Field(1.0, gt=0, le=LENGTH_MAX)
    mass: float = Field(1.0, gt=0, le=MASS_MAX)
    gravity: float = Field(9.81, ge=0, le=ACCELERATION_MAX)
    damping: float = Field(0.0, ge=0, le=DAMPING_MAX)
    phi0: Angle = math.pi / 2
    omega0: AngularComponent = 0.0
    pivot: Vector = (0.0, 0.0, 0.0)
    axis: Direction = (0.0, 0.0, 1.0)
    down: Direction = (0.0, -1.0, 0.0)
    bob_inertia: float = Field(0.0, ge=0, le=INERTIA_MAX)
    integrator: IntegratorSpec = Field(default_factory=lambda: IntegratorSpec(method="rk4", step=1e-3))


class MotorSpec(Strict):
    """`MotorKloss` data (defaults: Table 4-6, Fig. 4-25)."""

    rated_power: float = Field(380.0, gt=0, le=1.0e9, description="W")
    rated_speed_rpm: float = Field(1428.6, gt=0, le=1.0e6, description="1/min")
    pole_pairs: int = Field(2, ge=1, le=1000)
    breakdown_factor: float = Field(2.2, gt=0, le=1000.0)
    breakdown_slip: float = Field(0.2, gt=0, lt=1)
    inertia: float = Field(0.00075, gt=0, le=INERTIA_MAX, description="kg m^2")


class RampSpec(Strict):
    """`FrequencyRamp`: f_start -> f_end [Hz] over ramp_time [s] from t_start [s]."""

    f_end: float = Field(50.0, ge=0, le=FREQUENCY_MAX)
    ramp_time: float = Field(1.0, ge=0, le=TIME_MAX)
    f_start: float = Field(0.0, ge=0, le=FREQUENCY_MAX)
    t_start: float = Field(0.0, ge=-TIME_MAX, le=TIME_MAX)


class MotorRotorSpec(Strict):
    """`MachineMotorRotor` (ratio = w_motor / w_rotor; inertia kg m^2; friction N m s/rad and N m)."""

    type: Literal["motor_rotor"]
    body: str = "rotor"
    motor: MotorSpec = Field(default_factory=MotorSpec)
    ramp: RampSpec = Field(default_factory=RampSpec)
    ratio: float = Field(4.8, gt=0, le=1.0e4)
    rotor_inertia: float = Field(0.1, gt=0, le=INERTIA_MAX)
    viscous_friction: float = Field(0.02, ge=0, le=DAMPING_MAX)
    coulomb_friction: float = Field(0.2, ge=0, le=DAMPING_MAX)
    friction_speed: float = Field(0.05, gt=0, le=1.0e5)
    theta0: Angle = 0.0
    omega0: AngularComponent = 0.0
    center: Vector = (0.0, 0.0, 0.0)
    axis: Direction = (0.0, 0.0, 1.0)
    eccentric_mass: float = Field(0.0, ge=0, le=MASS_MAX, description="kg")
    eccentric_radius: float = Field(0.129, ge=0, le=LENGTH_MAX, description="m")
    eccentric_phase: Angle = Field(0.0, description="rad from hanging down at theta = 0")
    gravity: float = Field(9.81, ge=0, le=ACCELERATION_MAX, description="m/s^2")
    breakdown_scaling: Literal["constant", "frequency"] = "constant"
    rated_frequency: float = Field(50.0, gt=0, le=FREQUENCY_MAX, description="Hz")
    integrator: IntegratorSpec = Field(default_factory=lambda: IntegratorSpec(method="rk4", step=1e-4))


class FmuMachineSpec(Strict):
    """An FMU machine: the .fmu path (relative to the case file), interface, parameters, the
    variable map, and for model exchange the integrator."""

    type: Literal["fmu"]
    fmu: str = Field(..., min_length=1)
    interface: Literal["co-simulation", "model-exchange"] = "co-simulation"
    parameters: dict[str, float | int | bool | str] = Field(default_factory=dict)
    variables: FmuVariableMap
    integrator: IntegratorSpec | None = None
    tolerance: float | None = Field(None, gt=0, le=1.0)
    logging_on: bool = False
    instance_name: str | None = None

    @model_validator(mode="after")
    def _integrator_only_for_me(self):
        if self.integrator is not None and self.interface == "co-simulation":
            raise ValueError("integrator: a co-simulation FMU integrates itself; give an integrator only with "
                             "interface: model-exchange")
        return self


STIFFNESS_MAX = 1.0e12  # N/m, N m/rad


class FreeBodyEntrySpec(Strict):
    """One case body moved by its loads (`dembody.mbs.free_body.FreeBody`): its mass properties from
    its closed meshes at `density` [kg/m^3], or given as `mass` [kg], `inertia` [kg m^2] (about the
    centre of mass, body frame: the diagonal or the 3 x 3 tensor) and `centre_of_mass` [m] (body
    frame); gravity [m/s^2]; world axes whose force / torque is off; springs to its start pose
    (N/m, N s/m, N m/rad, N m s/rad). Its start pose and velocities are the case body's."""

    name: str = Field(..., min_length=1)
    density: float | None = Field(None, gt=0, le=1.0e6)
    mass: float | None = Field(None, gt=0, le=MASS_MAX)
    inertia: list[float] | list[list[float]] | None = None
    centre_of_mass: Vector | None = None
    gravity: Vector = (0.0, 0.0, -9.81)
    lock_force: tuple[bool, bool, bool] = (False, False, False)
    lock_torque: tuple[bool, bool, bool] = (False, False, False)
    spring_stiffness: float = Field(0.0, ge=0, le=STIFFNESS_MAX)
    spring_damping: float = Field(0.0, ge=0, le=DAMPING_MAX)
    torsion_stiffness: float = Field(0.0, ge=0, le=STIFFNESS_MAX)
    torsion_damping: float = Field(0.0, ge=0, le=DAMPING_MAX)

    @model_validator(mode="after")
    def _mass_from_one_source(self):
        given = self.mass is not None and self.inertia is not None
        if (self.density is None) == (not given):
            raise ValueError(f"free body {self.name!r}: give either density (mass properties from its meshes) or "
                             "mass and inertia (and centre_of_mass), not both and not neither")
        return self


class FreeBodiesSpec(Strict):
    """`MachineFreeBodies`: the named case bodies integrated from gravity, contact loads and springs."""

    type: Literal["free_body"]
    bodies: list[FreeBodyEntrySpec] = Field(..., min_length=1)


MachineSpec = Annotated[Union[PendulumSpec, MotorRotorSpec, FmuMachineSpec, FreeBodiesSpec], Field(discriminator="type")]
_ADAPTER = TypeAdapter(MachineSpec)


def parse_machine(data: dict, prefix: str = "machine") -> PendulumSpec | MotorRotorSpec | FmuMachineSpec | FreeBodiesSpec:
    """Validate a machine section; raises `MachineSpecError` naming field, value and what is allowed."""
    allowed = ", ".join(MACHINE_TYPES)
    if not isinstance(data, dict):
        raise MachineSpecError(f"{prefix}: must be a mapping with a 'type' ({allowed}), got {type(data).__name__}")
    if "type" not in data:
        raise MachineSpecError(f"{prefix}: missing 'type'; allowed: {allowed}")
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as err:
        raise MachineSpecError(format_validation_error(err, prefix, skip_tags=MACHINE_TYPES, model=MachineSpec)) from None


__all__ = ["MACHINE_TYPES", "FmuMachineSpec", "IntegratorSpec", "MachineSpec", "MachineSpecError", "MotorRotorSpec",
           "MotorSpec", "PendulumSpec", "RampSpec", "parse_machine"]

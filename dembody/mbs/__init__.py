"""Machine models (multibody side) behind one small protocol (`MachineModel`).

Built-in: `MachinePendulum`, `MachineMotorRotor`, `MachineAssembly` (rigid bodies, revolute and
prismatic joints, gears/belts, spring-dampers, friction, Kloss drives, prescribed motion); FMUs come
through `dembody.fmi.MachineFmu`. See docs/machine_models.md.
"""

from dembody.mbs.assembly import (
                                  Body,
                                  DriveKloss,
                                  GearRatio,
                                  JointFixed,
                                  JointFriction,
                                  JointPrismatic,
                                  JointRevolute,
                                  MachineAssembly,
                                  SpringDamperLinear,
                                  SpringDamperTorsional,
)
from dembody.mbs.integrators import METHODS, IntegrationError, make_integrator
from dembody.mbs.motor import FrequencyRamp, MotorKloss, kloss_torque, kloss_torque_speed
from dembody.mbs.motor_rotor import MachineMotorRotor
from dembody.mbs.pendulum import MachinePendulum
from dembody.mbs.profiles import ProfileConstant, ProfileConstantSpeed, ProfileRampSpeed, ProfileSine, ProfileSum
from dembody.mbs.protocol import (
    BodyLoad,
    BodyState,
    MachineCheckpoint,
    MachineModel,
    MachineSignals,
    MachineStateError,
)

__all__ = [
    "Body", "BodyLoad", "BodyState", "DriveKloss", "FrequencyRamp", "GearRatio", "IntegrationError", "JointFixed",
    "JointFriction", "JointPrismatic", "JointRevolute", "METHODS", "MachineAssembly", "MachineCheckpoint",
    "MachineModel", "MachineMotorRotor", "MachinePendulum", "MachineSignals", "MachineStateError", "MotorKloss",
    "ProfileConstant", "ProfileConstantSpeed", "ProfileRampSpeed", "ProfileSine", "ProfileSum", "SpringDamperLinear",
    "SpringDamperTorsional", "kloss_torque", "kloss_torque_speed", "make_integrator",
]

"""The variable map of an FMU machine: which FMU inputs take which body loads and which FMU outputs
give which body states. Part of a case file (YAML example in docs/machine_models.md):

    variables:
      bodies:
        bob:
          inputs:  {force_x: force_x, force_y: force_y, torque_z: torque_z}
          outputs: {position_x: x, position_y: y, angle_z: phi, velocity_x: vx, velocity_y: vy,
                    angular_velocity_z: omega}
      signals: [energy]          # optional: FMU variables reported as signals (default: all outputs)

An entry is an FMU variable name or {variable: NAME, scale: S, offset: O}: an input receives
scale * load + offset, a body-state component is scale * value + offset; an output entry with only
`offset` is a constant. Orientation comes from one `angle_x|y|z` (rotation about that world axis) or
from all four `quaternion_w|x|y|z`; without either it is the identity. Unmapped components are 0.

`FmuVariableMap.resolve(model_description)` checks every name against the FMU (exists, causality,
type) and returns the value references; every problem is reported in one `FmuVariableMapError`.
The same map serves FMI 2.0 and FMI 3.0 FMUs: mapped variables are scalar Real (FMI 2) or Float64
(FMI 3) variables.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

INPUT_KEYS = ("force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z")
OUTPUT_KEYS = ("position_x", "position_y", "position_z", "quaternion_w", "quaternion_x", "quaternion_y",
               "quaternion_z", "angle_x", "angle_y", "angle_z", "velocity_x", "velocity_y", "velocity_z",
               "angular_velocity_x", "angular_velocity_y", "angular_velocity_z")
# offsets of the components in a body's flat state (position 0..2, quaternion 3..6, velocity 7..9,
# angular velocity 10..12)
STATE_SLOT = {"position_x": 0, "position_y": 1, "position_z": 2, "quaternion_w": 3, "quaternion_x": 4,
              "quaternion_y": 5, "quaternion_z": 6, "velocity_x": 7, "velocity_y": 8, "velocity_z": 9,
              "angular_velocity_x": 10, "angular_velocity_y": 11, "angular_velocity_z": 12}
STATE_SIZE = 13
MAPPABLE_TYPES = ("Real", "Float64")  # FMI 2.0 Real, FMI 3.0 Float64: C double on both sides


class FmuVariableMapError(ValueError):
    """The variable map does not fit the FMU; the message lists every problem."""


SCALE_MAX = 1.0e12  # |scale| and |offset| of a mapped variable


class _Strict(BaseModel):
    # finite floats only: an infinite scale or offset would carry inf into the body states
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class FmuVariable(_Strict):
    """One mapped FMU variable: name, and value = scale * x + offset (see module docstring)."""

    variable: str | None = Field(None, min_length=1)
    scale: float = Field(1.0, ge=-SCALE_MAX, le=SCALE_MAX)
    offset: float = Field(0.0, ge=-SCALE_MAX, le=SCALE_MAX)

    @model_validator(mode="before")
    @classmethod
    def _shorthand(cls, v):
        return {"variable": v} if isinstance(v, str) else v

    @field_validator("scale", "offset", mode="before")
    @classmethod
    def _not_a_boolean(cls, v):
        if isinstance(v, bool):
            raise ValueError(f"a boolean ({v}) is not a number; give a number")
        return v

    @field_validator("scale")
    @classmethod
    def _non_zero_scale(cls, v: float) -> float:
        if v == 0.0:
            raise ValueError("a scale of 0 maps every value to the offset; allowed: a non-zero number "
                             "(for a constant give only `offset`)")
        return v


class FmuBodyInputs(_Strict):
    """FMU inputs that take the body's load: force [N] and torque [N m] about the reference point,
    world frame."""

    force_x: FmuVariable | None = None
    force_y: FmuVariable | None = None
    force_z: FmuVariable | None = None
    torque_x: FmuVariable | None = None
    torque_y: FmuVariable | None = None
    torque_z: FmuVariable | None = None

    @model_validator(mode="after")
    def _named(self):
        for k in INPUT_KEYS:
            e = getattr(self, k)
            if e is not None and e.variable is None:
                raise ValueError(f"inputs.{k}: an input needs an FMU variable name ('variable')")
        return self


class FmuBodyOutputs(_Strict):
    """FMU outputs that give the body's state: position [m], orientation (angle [rad] about one world
    axis, or quaternion w, x, y, z), velocity [m/s], angular velocity [rad/s], world frame."""

    position_x: FmuVariable | None = None
    position_y: FmuVariable | None = None
    position_z: FmuVariable | None = None
    quaternion_w: FmuVariable | None = None
    quaternion_x: FmuVariable | None = None
    quaternion_y: FmuVariable | None = None
    quaternion_z: FmuVariable | None = None
    angle_x: FmuVariable | None = None
    angle_y: FmuVariable | None = None
    angle_z: FmuVariable | None = None
    velocity_x: FmuVariable | None = None
    velocity_y: FmuVariable | None = None
    velocity_z: FmuVariable | None = None
    angular_velocity_x: FmuVariable | None = None
    angular_velocity_y: FmuVariable | None = None
    angular_velocity_z: FmuVariable | None = None

    @model_validator(mode="after")
    def _orientation(self):
        angles = [k for k in ("angle_x", "angle_y", "angle_z") if getattr(self, k) is not None]
        quats = [k for k in ("quaternion_w", "quaternion_x", "quaternion_y", "quaternion_z") if getattr(self, k) is not None]
        if len(angles) > 1:
            raise ValueError(f"outputs: give at most one of angle_x, angle_y, angle_z, got {', '.join(angles)}")
        if angles and quats:
            raise ValueError(f"outputs: give the orientation as {angles[0]} or as a quaternion, not both")
        if quats and len(quats) != 4:
            raise ValueError(f"outputs: a quaternion needs all of quaternion_w, _x, _y, _z; got {', '.join(quats)}")
        return self


class FmuBodyMap(_Strict):
    """Inputs and outputs of one body."""

    inputs: FmuBodyInputs = Field(default_factory=FmuBodyInputs)
    outputs: FmuBodyOutputs = Field(default_factory=FmuBodyOutputs)


class FmuVariableMap(_Strict):
    """Bodies of an FMU machine and their FMU variables (see module docstring)."""

    bodies: dict[str, FmuBodyMap] = Field(..., min_length=1)
    signals: list[str] | None = None

    def resolve(self, model_description, fmu_label: str = "the FMU") -> "ResolvedMap":
        """Check the map against an FMPy `ModelDescription`; returns value references or raises
        `FmuVariableMapError` naming every bad entry."""
        by_name = {v.name: v for v in model_description.modelVariables}
        problems: list[str] = []
        inputs, outputs, angles, constants = [], [], [], []
        used_inputs: dict[str, str] = {}

        def names_with(causalities) -> str:
            names = [v.name for v in model_description.modelVariables
                     if v.causality in causalities and v.type in MAPPABLE_TYPES]
            return ", ".join(names) if names else "(none)"

        def check(where: str, name: str, allowed: tuple[str, ...], role: str):
            var = by_name.get(name)
            if var is None:
                close = difflib.get_close_matches(name, list(by_name), n=3)
                hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
                problems.append(f"{where} = {name!r}: {fmu_label} has no variable of that name{hint} "
                                f"({role} there: {names_with(allowed)})")
                return None
            if var.causality not in allowed:
                problems.append(f"{where} = {name!r}: that variable has causality {var.causality!r}; "
                                f"{'body loads go to' if role == 'inputs' else 'body states come from'} variables "
                                f"of causality {' or '.join(repr(a) for a in allowed)} ({role} there: {names_with(allowed)})")
                return None
            if var.type not in MAPPABLE_TYPES:
                problems.append(f"{where} = {name!r}: that variable is of type {var.type}; only Real (FMI 2) or "
                                "Float64 (FMI 3) variables can be mapped")
                return None
            if getattr(var, "shape", ()):
                problems.append(f"{where} = {name!r}: that variable is an array of shape {tuple(var.shape)}; only "
                                "scalar variables can be mapped")
                return None
            return var

        for body, bm in self.bodies.items():
            for key in INPUT_KEYS:
                e = getattr(bm.inputs, key)
                if e is None:
                    continue
                where = f"variables.bodies.{body}.inputs.{key}"
                var = check(where, e.variable, ("input",), "inputs")
                if var is None:
                    continue
                if e.variable in used_inputs:
                    problems.append(f"{where} = {e.variable!r}: that input is already mapped at {used_inputs[e.variable]}")
                    continue
                used_inputs[e.variable] = where
                kind, comp = key.split("_")
                inputs.append((var.valueReference, body, kind, "xyz".index(comp), e.scale, e.offset))
            for key in OUTPUT_KEYS:
                e = getattr(bm.outputs, key)
                if e is None:
                    continue
                where = f"variables.bodies.{body}.outputs.{key}"
                if e.variable is None:
                    if key.startswith("angle_"):
                        angles.append((None, body, "xyz".index(key[-1]), e.scale, e.offset))
                    else:
                        constants.append((body, STATE_SLOT[key], e.offset))
                    continue
                var = check(where, e.variable, ("output", "local"), "outputs")
                if var is None:
                    continue
                if key.startswith("angle_"):
                    angles.append((var.valueReference, body, "xyz".index(key[-1]), e.scale, e.offset))
                else:
                    outputs.append((var.valueReference, body, STATE_SLOT[key], e.scale, e.offset))
        signals = []
        if self.signals is None:
            signals = [(v.name, v.valueReference) for v in model_description.modelVariables
                       if v.causality == "output" and v.type in MAPPABLE_TYPES and not getattr(v, "shape", ())]
        else:
            for i, name in enumerate(self.signals):
                var = check(f"variables.signals[{i}]", name, ("output", "local", "parameter", "input",
                                                              "calculatedParameter"), "variables")
                if var is not None:
                    signals.append((name, var.valueReference))
        if problems:
            raise FmuVariableMapError(f"variable map does not fit {fmu_label}:\n  - " + "\n  - ".join(problems))
        return ResolvedMap(list(self.bodies), inputs, outputs, angles, constants, signals)


@dataclass
class ResolvedMap:
    """Value references of a checked map. inputs: (vr, body, 'force'|'torque', component, scale,
    offset); outputs: (vr, body, slot, scale, offset); angles: (vr or None, body, axis, scale, offset);
    constants: (body, slot, value); signals: (name, vr)."""

    bodies: list[str]
    inputs: list[tuple]
    outputs: list[tuple]
    angles: list[tuple]
    constants: list[tuple]
    signals: list[tuple]


def parse_variable_map(data, prefix: str = "variables") -> FmuVariableMap:
    """Validate a variable map given as a dict; raises `FmuVariableMapError` naming each bad field
    (unknown keys list the allowed ones)."""
    from pydantic import ValidationError

    if isinstance(data, FmuVariableMap):
        return data
    try:
        return FmuVariableMap.model_validate(data)
    except ValidationError as err:
        lines = []
        for e in err.errors():
            loc = ".".join(str(p) for p in (prefix, *e["loc"]))
            msg = e["msg"]
            if e["type"] == "extra_forbidden":
                parent = e["loc"][-2] if len(e["loc"]) >= 2 else ""
                allowed = INPUT_KEYS if parent == "inputs" else OUTPUT_KEYS if parent == "outputs" else None
                msg = "unknown field" + (f"; allowed: {', '.join(allowed)}" if allowed else "")
            elif e["type"] in ("finite_number", "greater_than_equal", "less_than_equal"):
                msg += f"; allowed: a finite number >= {-SCALE_MAX:g} and <= {SCALE_MAX:g}"
            lines.append(f"field '{loc}' = {e.get('input')!r}: {msg}")
        raise FmuVariableMapError("variable map is not valid:\n  - " + "\n  - ".join(lines)) from None

"""`MachineFmu3`: an FMI 3.0 FMU as a machine model, behind the same protocol and variable map as the
FMI 2.0 `MachineFmu` (docs/machine_models.md section 4).

- co-simulation: each `step(t, dt)` is one `fmi3DoStep(t, dt)` (the FMU integrates itself);
- model exchange: our integrators integrate `fmi3GetContinuousStateDerivatives` over [t, t + dt]
  with the inputs held; events are handled at the end of the coupling step, as for FMI 2.

What does not depend on the FMI version (checks of the file, the variable map and the parameters,
the load and state buffers, `body_states`, `apply_loads`, `signals`, freeing on every exit path)
is inherited from `MachineFmu`; this class supplies the FMI 3 calls: instantiation and
initialization through FMPy (`FMU3Slave`, `FMU3Model`), and a lean ctypes binding with explicit
argtypes for the calls made every step (`fmi3SetFloat64`, `fmi3DoStep`, `fmi3GetFloat64`, ...).
Mapped variables are scalar Float64 variables.

`open_fmu_machine(path, ...)` reads the FMU's fmiVersion and returns a `MachineFmu` (FMI 2.0) or a
`MachineFmu3` (FMI 3.0); the case type `fmu` goes through it.
"""

from __future__ import annotations

import math
import tempfile
import weakref
from ctypes import POINTER, byref, c_bool, c_double, c_int, c_size_t, c_uint32, c_void_p
from pathlib import Path

from dembody.fmi.machine import (
    FmuError,
    MachineFmu,
    _buffer,
    _cleanup_dir,
    _log_message,
    log,
    open_model_description,
)
from dembody.fmi.variable_map import FmuVariableMap


class _Fast3:
    """Direct ctypes entry points of one loaded FMI 3 library (explicit argtypes/restype)."""

    def __init__(self, dll, interface: str) -> None:
        def fn(name, *argtypes):
            f = dll[name]  # a new function object, independent of FMPy's
            f.argtypes = list(argtypes)
            f.restype = c_int
            return f

        vrs, values = POINTER(c_uint32), POINTER(c_double)
        self.set_float64 = fn("fmi3SetFloat64", c_void_p, vrs, c_size_t, values, c_size_t)
        self.get_float64 = fn("fmi3GetFloat64", c_void_p, vrs, c_size_t, values, c_size_t)
        if interface == "co-simulation":
            flag = POINTER(c_bool)
            self.do_step = fn("fmi3DoStep", c_void_p, c_double, c_double, c_bool, flag, flag, flag, values)
        else:
            self.set_time = fn("fmi3SetTime", c_void_p, c_double)
            self.set_states = fn("fmi3SetContinuousStates", c_void_p, values, c_size_t)
            self.get_derivatives = fn("fmi3GetContinuousStateDerivatives", c_void_p, values, c_size_t)
            self.get_indicators = fn("fmi3GetEventIndicators", c_void_p, values, c_size_t)
            self.completed = fn("fmi3CompletedIntegratorStep", c_void_p, c_bool, POINTER(c_bool), POINTER(c_bool))


def _log_callback(key: int, instance_name: str):
    """A python fmi3LogMessageCallback for one instance. FMI 3 messages come formatted and without the
    instance name (FMPy passes no instance environment), so the key and the name are bound here;
    the callback holds no reference to the machine (it stays collectable)."""
    name = instance_name.encode("utf-8", "replace")

    def log_message(_env, status, category, message) -> None:
        _log_message(key, name, status, category, message)

    return log_message


class MachineFmu3(MachineFmu):
    """An FMI 3.0 FMU as a machine model; arguments as `MachineFmu` (fmu path, variable map,
    interface "co-simulation" or "model-exchange", parameters checked against the model
    description, integrator for model exchange, tolerance passed to fmi3EnterInitializationMode,
    logging_on for the FMU's debug logging)."""

    _API = "fmi3"
    _DERIVATIVES = "GetContinuousStateDerivatives"

    fmi_version = "3"

    def __init__(self, fmu: Path | str, variables: FmuVariableMap | dict, interface: str = "co-simulation",
                 parameters: dict | None = None, integrator=None, instance_name: str | None = None,
                 tolerance: float | None = None, logging_on: bool = False) -> None:
        super().__init__(fmu, variables, interface, parameters, integrator, instance_name, tolerance, logging_on)
        self._do_step_flags = (c_bool(False), c_bool(False), c_bool(False))
        self._last_time = c_double(0.0)
        self._do_step_out = tuple(byref(x) for x in (*self._do_step_flags, self._last_time))

    # --------------------------------------------------------------------------------- set-up
    def initialize(self, t0: float = 0.0) -> None:
        """Extract and instantiate the FMU, set parameters and zero loads, initialize at t0 [s]."""
        import fmpy
        from fmpy.fmi3 import FMU3Model, FMU3Slave

        if self._fmu is not None:
            self.terminate()
        self._failed = False
        self.messages.clear()
        self._unzip = tempfile.mkdtemp(prefix=f"dembody_fmu3_{self.identifier}_")
        self._finalizer.detach()
        self._finalizer = weakref.finalize(self, _cleanup_dir, self._unzip)
        try:
            fmpy.extract(str(self.path), unzipdir=self._unzip)
            cls = FMU3Slave if self._cs else FMU3Model
            fmu = cls(guid=self.md.guid, unzipDirectory=self._unzip, modelIdentifier=self.identifier,
                      instanceName=self.instance_name)
            self._fmu = fmu
            callback = _log_callback(self._key, self.instance_name)
            if self._cs:
                self._call("fmi3InstantiateCoSimulation", fmu.instantiate, False, self.logging_on, False, False,
                           callback)
            else:
                self._call("fmi3InstantiateModelExchange", fmu.instantiate, False, self.logging_on, callback)
            self._comp = c_void_p(fmu.component)
            self._fast = _Fast3(fmu.dll, self.interface)
            for var, value in self.parameters:
                self._call(f"setting parameter {var.name} = {value!r}", self._setter(var.type),
                           [var.valueReference], [value])
            self._set_inputs("fmi3SetFloat64 (inputs)")
            self._call("fmi3EnterInitializationMode", fmu.enterInitializationMode, self.tolerance, float(t0))
            self._call("fmi3ExitInitializationMode", fmu.exitInitializationMode)
            self.t = self.t0 = float(t0)
            if self.interface == "model-exchange":
                self._init_me()
            self._get_outputs(self._n_all)
        except BaseException:
            self.terminate()
            raise

    def _setter(self, fmi_type: str):
        """FMPy's setter for an FMI 3 type (Enumeration values are Int64)."""
        fmu = self._fmu
        if fmi_type == "Enumeration":
            return fmu.setInt64
        return getattr(fmu, "set" + fmi_type)

    def _init_me(self) -> None:
        fmu = self._fmu
        self._nx = len(self.md.derivatives)
        self._nz = int(self.md.numberOfEventIndicators or 0)
        self._x_buf, self._x_np = _buffer(self._nx)
        self._dx_buf, self._dx_np = _buffer(self._nx)
        self._z_buf, self._z_np = _buffer(self._nz)
        self._event_iteration()
        self._call("fmi3EnterContinuousTimeMode", fmu.enterContinuousTimeMode)
        self._call("fmi3GetContinuousStates", fmu.getContinuousStates, self._x_buf, self._nx)
        self.x = self._x_np.copy()
        if self._nz:
            self._check(self._fast.get_indicators(self._comp, self._z_buf, self._nz), "fmi3GetEventIndicators")
        self._z_prev = self._z_np.copy()
        if hasattr(self.integrator, "reset"):
            self.integrator.reset()
        self._enter = c_bool(False)
        self._term = c_bool(False)

    def _event_iteration(self) -> None:
        fmu = self._fmu
        while True:
            need_update, terminate, _nominals, _values, defined, t_next = self._call(
                "fmi3UpdateDiscreteStates", fmu.updateDiscreteStates)
            if terminate:
                self._failed = True
                raise self._error("fmi3UpdateDiscreteStates", None, ": the FMU asked to terminate the simulation")
            if not need_update:
                break
        self._next_event = t_next if defined else math.inf

    def _set_inputs(self, call: str) -> None:
        if self._n_in:
            self._check(self._fast.set_float64(self._comp, self._in_vr, self._n_in, self._in_buf, self._n_in), call)

    def _get_outputs(self, n: int) -> None:
        if n:
            self._check(self._fast.get_float64(self._comp, self._out_vr, n, self._out_buf, n),
                        "fmi3GetFloat64 (outputs)")
        self._dirty = True

    # ------------------------------------------------------------------------------- protocol
    def step(self, t: float, dt: float) -> None:
        """Advance from t [s] to t + dt [s]: co-simulation fmi3DoStep(t, dt); model exchange: the
        integrator over [t, t + dt] with the inputs held. Pass t = t0 + n dt, not a running sum."""
        if self._fast is None or self._failed or not dt > 0:
            self._refuse_step(dt)
        fast, comp = self._fast, self._comp
        if self._n_in:
            st = fast.set_float64(comp, self._in_vr, self._n_in, self._in_buf, self._n_in)
            if st:
                self._check(st, "fmi3SetFloat64 (inputs)")
        if self._cs:
            st = fast.do_step(comp, t, dt, True, *self._do_step_out)
            if st:
                if st == 1:
                    log.warning("%s: fmi3DoStep(%.9g, %.9g) returned fmi3Warning", self.label, t, dt)
                else:
                    self._failed = True
                    raise self._error(f"fmi3DoStep from t = {t:.9g} s by dt = {dt:.9g} s", st)
            _event, terminate, early = (f.value for f in self._do_step_flags)
            if terminate or early:
                self._failed = True
                why = "asked to terminate" if terminate else f"returned early at t = {self._last_time.value:.9g} s"
                raise self._error(f"fmi3DoStep from t = {t:.9g} s by dt = {dt:.9g} s", None,
                                  f": the FMU {why}")
        else:
            self._step_me(t, dt)
        self.t = t + dt
        if self._n_out:
            st = fast.get_float64(comp, self._out_vr, self._n_out, self._out_buf, self._n_out)
            if st:
                self._check(st, "fmi3GetFloat64 (outputs)")
        self._dirty = True

    def get_real(self, names: list[str]) -> list[float]:
        """Current values of any scalar Float64 FMU variables by name."""
        by = {v.name: v for v in self.md.modelVariables}
        missing = [n for n in names if n not in by]
        if missing:
            raise FmuError(f"{self.label} has no variables {', '.join(map(repr, missing))}")
        other = [f"{n} ({by[n].type})" for n in names if by[n].type != "Float64"]
        if other:
            raise FmuError(f"{self.label}: get_real reads Float64 variables; not Float64: {', '.join(other)}")
        return self._call("fmi3GetFloat64", self._fmu.getFloat64, [by[n].valueReference for n in names])


    # ------------------------------------------------------------------------------- FMU state
    def _check_state_flags(self, call: str) -> None:
        kind = self.md.coSimulation if self._cs else self.md.modelExchange
        missing = [f for f in ("canGetAndSetFMUstate", "canSerializeFMUstate") if not getattr(kind, f, False)]
        if missing:
            raise FmuError(f"{self.label}: {call}: the FMU does not declare {' and '.join(missing)} "
                           f"({self.interface}), so its state cannot be saved or restored")
        if self._fmu is None:
            raise FmuError(f"{self.label}: {call} before initialize() or after terminate()")

    def fmu_state_bytes(self) -> bytes:
        """The FMU's own state, serialized (fmi3GetFMUState + fmi3SerializeFMUState; the handle is
        freed). Our side (time, held inputs; model exchange: states, integrator) is not in it."""
        self._check_state_flags("fmu_state_bytes")
        fmu = self._fmu
        handle = self._call("fmi3GetFMUState", fmu.getFMUState)
        try:
            return bytes(self._call("fmi3SerializeFMUState", fmu.serializeFMUState, handle))
        finally:
            self._free_fmu_state(handle)

    def set_fmu_state_bytes(self, data: bytes) -> None:
        """Set the FMU's state from `fmu_state_bytes()` of this FMU (this or another instance, in this or
        another process): fmi3DeserializeFMUState + fmi3SetFMUState; the outputs are read anew."""
        self._check_state_flags("set_fmu_state_bytes")
        fmu = self._fmu
        handle = self._call("fmi3DeserializeFMUState", fmu.deserializeFMUState, bytes(data))
        try:
            self._call("fmi3SetFMUState", fmu.setFMUState, handle)
        finally:
            self._free_fmu_state(handle)
        self._failed = False
        self._get_outputs(self._n_all)

    # The coupled checkpoints of `MachineFmu` (machine_state / restore_machine_state) with FMI 3 calls
    # (FMPy reads FMI 3's canGetAndSetFMUState flags into the FMI 2 attribute names: the check is shared).
    def _serialized_fmu_state(self) -> bytes:
        return self.fmu_state_bytes()

    def _set_serialized_fmu_state(self, data: bytes) -> None:
        self.set_fmu_state_bytes(data)

    def _free_fmu_state(self, handle) -> None:
        try:
            self._fmu.freeFMUState(handle)
        except Exception as err:  # a leak at worst; the state itself was handled
            log.warning("%s: fmi3FreeFMUState failed: %s", self.label, err)


def open_fmu_machine(fmu: Path | str, variables: FmuVariableMap | dict, interface: str = "co-simulation",
                     **options) -> MachineFmu:
    """The machine of an FMU file: `MachineFmu` for FMI 2.0, `MachineFmu3` for FMI 3.0, picked by the
    fmiVersion of its modelDescription.xml; `options` as `MachineFmu` (parameters, integrator,
    instance_name, tolerance, logging_on)."""
    md = open_model_description(fmu)
    cls = MachineFmu3 if str(md.fmiVersion).startswith("3.") else MachineFmu
    return cls(fmu, variables, interface, **options)

"""`MachineFmu`: an FMI 2.0 FMU as a machine model (protocol of `dembody.mbs.protocol`).

- co-simulation: the FMU integrates itself; each `step(t, dt)` is one `fmi2DoStep(t, dt)`;
- model exchange: our integrators (`dembody.mbs.integrators`) integrate the FMU's derivatives.

The FMU is opened, extracted and instantiated through FMPy; the calls made every step (set inputs,
doStep or setTime/setContinuousStates/getDerivatives, get outputs) go through a lean ctypes binding
with preallocated buffers (explicit argtypes, so the 64-bit instance handle is never truncated).
FMU log messages go to the python logger "dembody.fmi" and the last ones are quoted in errors.
The instance is freed on every exit path: use `with MachineFmu(...) as m:` or call `terminate()`
(idempotent) in a `finally`.

Coupled checkpoints (`MachineCheckpoint`): `machine_state` gets the FMU state through
fmi2GetFMUstate / fmi2SerializeFMUstate, `restore_machine_state` sets it in this (or a new, in
another process) instance through fmi2DeSerializeFMUstate / fmi2SetFMUstate, together with our side
(time, held inputs; for model exchange our states, event indicators and integrator). Both refuse an
FMU that does not declare canGetAndSetFMUstate and canSerializeFMUstate (`FmuStateError`).

Event handling (model exchange): step events (`fmi2CompletedIntegratorStep`), time events and
state events (sign change of an event indicator over a coupling step) are handled at the end of the
coupling step in which they occur, without locating them inside the step.
"""

from __future__ import annotations

import collections
import itertools
import logging
import math
import shutil
import tempfile
import weakref
import zipfile
from ctypes import POINTER, byref, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path

import numpy as np

from dembody.fmi.variable_map import STATE_SIZE, FmuVariableMap, parse_variable_map
from dembody.mbs.integrators import integrator_state, restore_integrator_state
from dembody.mbs.protocol import (
    BodyLoad,
    BodyState,
    MachineArraysFromDicts,
    MachineStateError,
    check_load_names,
    check_state_text,
    state_scalar,
)

log = logging.getLogger("dembody.fmi")

INTERFACES = ("co-simulation", "model-exchange")
FLOAT_TYPES = ("Real", "Float32", "Float64")  # FMI 2, FMI 3
INTEGER_TYPES = ("Integer", "Enumeration", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")
_STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
_LEVEL = [logging.INFO, logging.WARNING, logging.WARNING, logging.ERROR, logging.ERROR, logging.INFO]


class FmuError(RuntimeError):
    """An FMU could not be opened, used or stepped; the message names the FMU, the call and the FMU's
    own log messages."""


class FmuStateError(FmuError, MachineStateError):
    """An FMU's state cannot be saved or restored for a coupled checkpoint (the FMU does not declare
    canGetAndSetFMUstate / canSerializeFMUstate, or the saved state is of another FMU)."""


# ------------------------------------------------------------------------------------- logging
_instances: dict[int, "weakref.ReferenceType[MachineFmu]"] = {}
_keys = itertools.count(1)


def _log_message(env, instance_name, status, category, message) -> None:
    try:
        text = message.decode("utf-8", "replace") if message else ""
        name = instance_name.decode("utf-8", "replace") if instance_name else "?"
        cat = category.decode("utf-8", "replace") if category else ""
        st = status if 0 <= status < len(_STATUS) else 3
        log.log(_LEVEL[st], "FMU %s [%s] %s: %s", name, _STATUS[st], cat, text)
        ref = _instances.get(env or 0)
        inst = ref() if ref is not None else None
        if inst is not None:
            inst.messages.append(f"[{_STATUS[st]}] {text}")
    except Exception:  # never raise into C
        pass


def _callbacks(key: int):
    """fmi2CallbackFunctions whose logger formats the variadic message (FMPy's native proxy) and
    forwards it to `_log_message`."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    global _LOGGER
    if _LOGGER is None:
        _LOGGER = fmi2CallbackLoggerTYPE(_log_message)
    cb = fmi2CallbackFunctions()
    cb.logger = _LOGGER
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.componentEnvironment = c_void_p(key)
    try:
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(byref(cb))
    except Exception as err:  # pragma: no cover - depends on the FMPy build
        log.warning("FMPy's logger proxy is not available (%s); FMU messages with arguments may be garbled", err)
    return cb


_LOGGER = None


# ----------------------------------------------------------------------------------- FMU checks
def open_model_description(path: Path | str):
    """Read and check an FMU file: exists, is a zip with modelDescription.xml, FMI 2.0 or 3.0.
    Returns FMPy's `ModelDescription`; raises `FmuError` saying what is wrong."""
    import fmpy

    p = Path(path)
    if not p.exists():
        raise FmuError(f"FMU file {str(p)!r} does not exist")
    if p.is_dir():
        raise FmuError(f"FMU file {str(p)!r} is a folder, not an .fmu archive")
    if not zipfile.is_zipfile(p):
        raise FmuError(f"{str(p)!r} is not an FMU: not a zip archive (an FMU is a zip with modelDescription.xml "
                       "and binaries/)")
    with zipfile.ZipFile(p) as z:
        names = z.namelist()
    if "modelDescription.xml" not in names:
        raise FmuError(f"{str(p)!r} is not an FMU: the archive has no modelDescription.xml")
    try:
        md = fmpy.read_model_description(str(p), validate=True)
    except Exception as err:
        raise FmuError(f"FMU {str(p)!r}: modelDescription.xml is not valid: {err}") from err
    if not str(md.fmiVersion).startswith(("2.", "3.")):
        raise FmuError(f"FMU {str(p)!r} is FMI {md.fmiVersion}; dembody supports FMI 2.0 (MachineFmu) and 3.0 "
                       "(MachineFmu3)")
    return md


def _interfaces(md) -> list[str]:
    return [n for n, ok in (("co-simulation", md.coSimulation), ("model-exchange", md.modelExchange)) if ok]


def _binary(path: Path, md, interface: str) -> str:
    import fmpy

    ident = (md.coSimulation if interface == "co-simulation" else md.modelExchange).modelIdentifier
    platform = fmpy.platform_tuple if str(md.fmiVersion).startswith("3.") else fmpy.platform  # FMI 3: x86_64-linux
    want = f"binaries/{platform}/{ident}{fmpy.sharedLibraryExtension}"
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
    if want not in names:
        have = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2})
        raise FmuError(f"FMU {str(path)!r} has no binary for this platform ({want} missing; platforms in the "
                       f"archive: {', '.join(have) or 'none'})")
    return ident


class _Fast:
    """Direct ctypes entry points of one loaded FMU library (explicit argtypes/restype)."""

    def __init__(self, dll, interface: str) -> None:
        def fn(name, *argtypes):
            f = dll[name]  # a new function object, independent of FMPy's
            f.argtypes = list(argtypes)
            f.restype = c_int
            return f

        self.set_real = fn("fmi2SetReal", c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double))
        self.get_real = fn("fmi2GetReal", c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double))
        if interface == "co-simulation":
            self.do_step = fn("fmi2DoStep", c_void_p, c_double, c_double, c_int)
        else:
            self.set_time = fn("fmi2SetTime", c_void_p, c_double)
            self.set_states = fn("fmi2SetContinuousStates", c_void_p, POINTER(c_double), c_size_t)
            self.get_derivatives = fn("fmi2GetDerivatives", c_void_p, POINTER(c_double), c_size_t)
            self.get_indicators = fn("fmi2GetEventIndicators", c_void_p, POINTER(c_double), c_size_t)
            self.completed = fn("fmi2CompletedIntegratorStep", c_void_p, c_int, POINTER(c_int), POINTER(c_int))


def _buffer(n: int):
    """A ctypes double array and a numpy view of its first n elements."""
    buf = (c_double * max(n, 1))()
    return buf, np.frombuffer(buf, dtype=np.float64)[:n]


# ----------------------------------------------------------------------------------- MachineFmu
class MachineFmu(MachineArraysFromDicts):
    """An FMU as a machine model.

    fmu: path of the .fmu; variables: `FmuVariableMap` (or its dict form); interface:
    "co-simulation" or "model-exchange"; parameters: {name: value} set before initialization
    (checked: exists, causality parameter, type); integrator: for model exchange (default RK4,
    sub-steps <= 1e-4 s); tolerance: passed to fmi2SetupExperiment; logging_on: FMU debug logging.
    FMI 2.0 only; FMI 3.0 FMUs go to `dembody.fmi.machine3.MachineFmu3` (`open_fmu_machine` picks).
    """

    # The API prefix and the derivatives call in the messages of the shared model-exchange step.
    _API = "fmi2"
    _DERIVATIVES = "GetDerivatives"

    fmi_version = "2"  # the FMI major version this class drives

    def __init__(self, fmu: Path | str, variables: FmuVariableMap | dict, interface: str = "co-simulation",
                 parameters: dict | None = None, integrator=None, instance_name: str | None = None,
                 tolerance: float | None = None, logging_on: bool = False) -> None:
        if interface not in INTERFACES:
            raise FmuError(f"interface {interface!r} is not known; allowed: {', '.join(INTERFACES)}")
        self.path = Path(fmu)
        self.interface = interface
        self._cs = interface == "co-simulation"
        self.md = open_model_description(self.path)
        if not str(self.md.fmiVersion).startswith(self.fmi_version + "."):
            raise FmuError(f"FMU {str(self.path)!r} is FMI {self.md.fmiVersion}; {type(self).__name__} takes FMI "
                           f"{self.fmi_version}.0 FMUs (open_fmu_machine and the case type 'fmu' pick by fmiVersion)")
        self.label = f"FMU {self.md.modelName!r} ({self.path.name})"
        have = _interfaces(self.md)
        if interface not in have:
            raise FmuError(f"{self.label} has no {interface} interface; it offers: {', '.join(have) or 'none'}")
        self.identifier = _binary(self.path, self.md, interface)
        vm = parse_variable_map(variables)
        self.variable_map = vm
        self.resolved = vm.resolve(self.md, self.label)
        self.parameters = self._check_parameters(parameters or {})
        if interface == "model-exchange" and integrator is None:
            from dembody.mbs.integrators import IntegratorRK4

            integrator = IntegratorRK4(step=1e-4)
        self.integrator = integrator
        self.instance_name = instance_name or self.identifier
        self.tolerance = tolerance
        self.logging_on = bool(logging_on)
        self.messages: collections.deque[str] = collections.deque(maxlen=20)
        self._fmu = None
        self._fast = None
        self._unzip: str | None = None
        self._key = next(_keys)
        _instances[self._key] = weakref.ref(self)
        weakref.finalize(self, _instances.pop, self._key, None)
        self._finalizer = weakref.finalize(self, _cleanup_dir, None)
        self._setup_buffers()
        self.t = math.nan
        self.t0 = math.nan
        self._failed = False

    # --------------------------------------------------------------------------------- set-up
    def _check_parameters(self, params: dict) -> list[tuple]:
        by_name = {v.name: v for v in self.md.modelVariables}
        out, problems = [], []
        for name, value in params.items():
            var = by_name.get(name)
            if var is None:
                names = [v.name for v in self.md.modelVariables if v.causality == "parameter"]
                problems.append(f"parameters.{name}: {self.label} has no variable of that name (parameters there: "
                                f"{', '.join(names) or 'none'})")
                continue
            if var.causality != "parameter":
                problems.append(f"parameters.{name}: that variable has causality {var.causality!r}, not 'parameter'")
                continue
            if var.type in FLOAT_TYPES:
                ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
                value = float(value) if ok else value
            elif var.type in INTEGER_TYPES:
                ok = isinstance(value, int) and not isinstance(value, bool)
            elif var.type == "Boolean":
                ok = isinstance(value, bool)
            elif var.type == "String":
                ok = isinstance(value, str)
            else:  # FMI 3 Binary, Clock
                problems.append(f"parameters.{name}: variables of type {var.type} cannot be set from a case")
                continue
            if not ok:
                problems.append(f"parameters.{name} = {value!r}: the FMU variable is of type {var.type}")
                continue
            out.append((var, value))
        if problems:
            raise FmuError(f"parameters do not fit {self.label}:\n  - " + "\n  - ".join(problems))
        return out

    def _setup_buffers(self) -> None:
        r = self.resolved
        self._bodies = list(r.bodies)
        nb = len(self._bodies)
        self._flat = np.zeros(nb * STATE_SIZE)
        self._bidx = {b: i for i, b in enumerate(self._bodies)}
        self._states = {}
        for i, b in enumerate(self._bodies):
            o = i * STATE_SIZE
            self._states[b] = BodyState(self._flat[o:o + 3], self._flat[o + 3:o + 7], self._flat[o + 7:o + 10],
                                        self._flat[o + 10:o + 13])
        self._base = np.zeros(nb * STATE_SIZE)
        for i in range(nb):
            self._base[i * STATE_SIZE + 3] = 1.0  # identity quaternion
        for body, slot, value in r.constants:
            self._base[self._bidx[body] * STATE_SIZE + slot] = value
        # inputs
        self._in_vr = (c_uint * max(len(r.inputs), 1))(*[i[0] for i in r.inputs])
        self._in_buf, self._in_np = _buffer(len(r.inputs))
        plan: dict[str, list] = {}
        for k, (_vr, body, kind, comp, scale, offset) in enumerate(r.inputs):
            plan.setdefault(body, []).append((k, kind == "force", comp, float(scale), float(offset)))
        self._in_plan = list(plan.items())
        self._in_np[:] = [offset for (*_a, offset) in r.inputs]
        self._n_in = len(r.inputs)
        # outputs: body-state components, angles, signals in one getReal
        out_vrs = [o[0] for o in r.outputs] + [a[0] for a in r.angles if a[0] is not None]
        self._n_state_out = len(r.outputs)
        sig_vrs = [vr for _n, vr in r.signals]
        all_vrs = out_vrs + sig_vrs
        self._out_vr = (c_uint * max(len(all_vrs), 1))(*all_vrs)
        self._out_buf, self._out_np = _buffer(len(all_vrs))
        self._n_out = len(out_vrs)  # fetched every step
        self._n_all = len(all_vrs)
        self._dst = np.array([self._bidx[o[1]] * STATE_SIZE + o[2] for o in r.outputs], dtype=np.intp)
        self._scale = np.array([o[3] for o in r.outputs])
        self._offset = np.array([o[4] for o in r.outputs])
        self._plain = bool(np.all(self._scale == 1.0) and np.all(self._offset == 0.0))
        self._angles = []
        k = self._n_state_out
        for vr, body, axis, scale, offset in r.angles:
            if vr is None:
                self._angles.append((None, self._bidx[body] * STATE_SIZE + 3, axis, scale, offset))
            else:
                self._angles.append((k, self._bidx[body] * STATE_SIZE + 3, axis, scale, offset))
                k += 1
        self._signal_names = [n for n, _vr in r.signals]
        self._out_state = self._out_np[:self._n_state_out]
        self._flat[:] = self._base  # identity quaternions and constants; mapped slots are overwritten
        self._dirty = True

    def _error(self, call: str, status: int | None = None, detail: str = "") -> FmuError:
        ok = status is not None and 0 <= status < 6
        st = f" returned fmi{self.fmi_version}{_STATUS[status]}" if ok else " failed"
        msgs = "; ".join(self.messages) if self.messages else "(no log message)"
        return FmuError(f"{self.label}: {call}{st}{detail}; FMU log: {msgs}")

    def _call(self, what: str, fn, *args):
        """A call through FMPy's high-level API with FMI errors turned into `FmuError`."""
        from fmpy.fmi1 import FMICallException

        try:
            return fn(*args)
        except FMICallException as err:
            self._failed = True
            raise self._error(what, err.status) from err
        except Exception as err:
            self._failed = True
            raise self._error(what, None, f": {err}") from err

    # ------------------------------------------------------------------------------- protocol
    def body_names(self) -> list[str]:
        """Bodies named in the variable map."""
        return list(self._bodies)

    def initialize(self, t0: float = 0.0) -> None:
        """Extract and instantiate the FMU, set parameters and zero loads, initialize at t0 [s]."""
        import fmpy
        from fmpy.fmi2 import FMU2Model, FMU2Slave

        if self._fmu is not None:
            self.terminate()
        self._failed = False
        self.messages.clear()
        self._unzip = tempfile.mkdtemp(prefix=f"dembody_fmu_{self.identifier}_")
        self._finalizer.detach()
        self._finalizer = weakref.finalize(self, _cleanup_dir, self._unzip)
        try:
            fmpy.extract(str(self.path), unzipdir=self._unzip)
            cls = FMU2Slave if self.interface == "co-simulation" else FMU2Model
            fmu = cls(guid=self.md.guid, unzipDirectory=self._unzip, modelIdentifier=self.identifier,
                      instanceName=self.instance_name)
            self._fmu = fmu
            self._cb = _callbacks(self._key)
            self._call("fmi2Instantiate", fmu.instantiate, False, self._cb, self.logging_on)
            self._comp = c_void_p(fmu.component)
            self._fast = _Fast(fmu.dll, self.interface)
            self._call("fmi2SetupExperiment", fmu.setupExperiment, self.tolerance, float(t0))
            for var, value in self.parameters:
                setter = {"Real": fmu.setReal, "Integer": fmu.setInteger, "Enumeration": fmu.setInteger,
                          "Boolean": fmu.setBoolean, "String": fmu.setString}[var.type]
                self._call(f"setting parameter {var.name} = {value!r}", setter, [var.valueReference], [value])
            self._set_inputs("fmi2SetReal (inputs)")
            self._call("fmi2EnterInitializationMode", fmu.enterInitializationMode)
            self._call("fmi2ExitInitializationMode", fmu.exitInitializationMode)
            self.t = self.t0 = float(t0)
            if self.interface == "model-exchange":
                self._init_me()
            self._get_outputs(self._n_all)
        except BaseException:
            self.terminate()
            raise

    def _init_me(self) -> None:
        fmu = self._fmu
        self._nx = len(self.md.derivatives)
        self._nz = int(self.md.numberOfEventIndicators or 0)
        self._x_buf, self._x_np = _buffer(self._nx)
        self._dx_buf, self._dx_np = _buffer(self._nx)
        self._z_buf, self._z_np = _buffer(self._nz)
        self._event_iteration()
        self._call("fmi2EnterContinuousTimeMode", fmu.enterContinuousTimeMode)
        self._call("fmi2GetContinuousStates", fmu.getContinuousStates, self._x_buf, self._nx)
        self.x = self._x_np.copy()
        if self._nz:
            self._check(self._fast.get_indicators(self._comp, self._z_buf, self._nz), "fmi2GetEventIndicators")
        self._z_prev = self._z_np.copy()
        if hasattr(self.integrator, "reset"):
            self.integrator.reset()
        self._enter = c_int(0)
        self._term = c_int(0)

    def _event_iteration(self) -> None:
        fmu = self._fmu
        while True:
            info = self._call("fmi2NewDiscreteStates", fmu.newDiscreteStates)
            new_needed, terminate, _nominals, _values, defined, t_next = info
            if terminate:
                self._failed = True
                raise self._error("fmi2NewDiscreteStates", None, ": the FMU asked to terminate the simulation")
            if not new_needed:
                break
        self._next_event = t_next if defined else math.inf

    def _check(self, status: int, call: str) -> None:
        if status == 0:
            return
        if status == 1:
            log.warning("%s: %s returned fmi2Warning", self.label, call)
            return
        self._failed = True
        raise self._error(call, status)

    def _set_inputs(self, call: str) -> None:
        if self._n_in:
            self._check(self._fast.set_real(self._comp, self._in_vr, self._n_in, self._in_buf), call)

    def _get_outputs(self, n: int) -> None:
        if n:
            self._check(self._fast.get_real(self._comp, self._out_vr, n, self._out_buf), "fmi2GetReal (outputs)")
        self._dirty = True

    def apply_loads(self, loads: dict[str, BodyLoad]) -> None:
        """Loads (world frame, about each body's reference point) for the next step; bodies not
        named get zero load."""
        if not loads.keys() <= self._bidx.keys():
            check_load_names(self.label, loads, self._bodies)
        buf = self._in_buf
        for body, entries in self._in_plan:
            load = loads.get(body)
            if load is None:
                for k, _f, _c, _s, offset in entries:
                    buf[k] = offset
            else:
                f, tq = load.force.tolist(), load.torque.tolist()
                for k, is_force, comp, scale, offset in entries:
                    buf[k] = (f if is_force else tq)[comp] * scale + offset

    def step(self, t: float, dt: float) -> None:
        """Advance from t [s] to t + dt [s]: co-simulation fmi2DoStep(t, dt); model exchange: the
        integrator over [t, t + dt] with the inputs held. Pass t = t0 + n dt, not a running sum."""
        if self._fast is None or self._failed or not dt > 0:
            self._refuse_step(dt)
        fast, comp = self._fast, self._comp
        if self._n_in:
            st = fast.set_real(comp, self._in_vr, self._n_in, self._in_buf)
            if st:
                self._check(st, "fmi2SetReal (inputs)")
        if self._cs:
            st = fast.do_step(comp, t, dt, 1)
            if st:
                if st == 1:
                    log.warning("%s: fmi2DoStep(%.9g, %.9g) returned fmi2Warning", self.label, t, dt)
                else:
                    self._failed = True
                    raise self._error(f"fmi2DoStep from t = {t:.9g} s by dt = {dt:.9g} s", st)
        else:
            self._step_me(t, dt)
        self.t = t + dt
        if self._n_out:
            st = fast.get_real(comp, self._out_vr, self._n_out, self._out_buf)
            if st:
                self._check(st, "fmi2GetReal (outputs)")
        self._dirty = True

    def _refuse_step(self, dt) -> None:
        if self._fast is None:
            raise FmuError(f"{self.label}: step called before initialize() or after terminate()")
        if self._failed:
            raise FmuError(f"{self.label}: the FMU failed earlier and cannot continue; initialize() again")
        raise ValueError(f"{self.label}: step dt must be > 0 s, got {dt!r}")

    def _rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        fast, comp = self._fast, self._comp
        st = fast.set_time(comp, t)
        if st:
            self._check(st, f"{self._API}SetTime({t:.9g})")
        self._x_np[:] = y
        st = fast.set_states(comp, self._x_buf, self._nx)
        if st:
            self._check(st, f"{self._API}SetContinuousStates")
        st = fast.get_derivatives(comp, self._dx_buf, self._nx)
        if st:
            self._failed = True
            raise self._error(f"{self._API}{self._DERIVATIVES} at t = {t:.9g} s", st)
        return self._dx_np.copy()

    def _step_me(self, t: float, dt: float) -> None:
        fast, comp = self._fast, self._comp
        y = self.integrator.advance(self._rhs, t, self.x, dt) if self._nx else self.x
        t1 = t + dt
        self._check(fast.set_time(comp, t1), f"{self._API}SetTime({t1:.9g})")
        if self._nx:
            self._x_np[:] = y
            self._check(fast.set_states(comp, self._x_buf, self._nx), f"{self._API}SetContinuousStates")
        self.x = np.array(y, dtype=np.float64)
        self._check(fast.completed(comp, 1, byref(self._enter), byref(self._term)), f"{self._API}CompletedIntegratorStep")
        if self._term.value:
            self._failed = True
            raise self._error(f"{self._API}CompletedIntegratorStep", None, f": the FMU asked to terminate at t = {t1:.9g} s")
        event = bool(self._enter.value) or t1 >= self._next_event
        if self._nz:
            self._check(fast.get_indicators(comp, self._z_buf, self._nz), f"{self._API}GetEventIndicators")
            z0, z1 = self._z_prev, self._z_np
            event = event or bool(np.any((z0 < 0) & (z1 >= 0)) or np.any((z0 > 0) & (z1 <= 0)))
        if event:
            fmu = self._fmu
            self._call(f"{self._API}EnterEventMode", fmu.enterEventMode)
            self._event_iteration()
            self._call(f"{self._API}EnterContinuousTimeMode", fmu.enterContinuousTimeMode)
            self._call(f"{self._API}GetContinuousStates", fmu.getContinuousStates, self._x_buf, self._nx)
            self.x = self._x_np.copy()
            if self._nz:
                self._check(fast.get_indicators(comp, self._z_buf, self._nz), f"{self._API}GetEventIndicators")
            if hasattr(self.integrator, "reset"):
                self.integrator.reset()
        if self._nz:
            self._z_prev[:] = self._z_np

    def body_states(self) -> dict[str, BodyState]:
        """Body states from the FMU outputs at the current time (arrays reused; copy to keep)."""
        if self._dirty:
            flat = self._flat
            if self._n_state_out:
                vals = self._out_state
                flat[self._dst] = vals if self._plain else vals * self._scale + self._offset
            out = self._out_buf
            for k, slot, axis, scale, offset in self._angles:
                h = 0.5 * (offset + (scale * out[k] if k is not None else 0.0))
                flat[slot] = math.cos(h)
                flat[slot + 1 + axis] = math.sin(h)
            self._dirty = False
        return self._states

    def signals(self) -> dict[str, float]:
        """FMU variables named in the map's `signals` (default: all Real outputs) at the current time."""
        if self._fmu is None:
            raise FmuError(f"{self.label}: signals asked before initialize() or after terminate()")
        self._get_outputs(self._n_all)
        vals = self._out_np[self._n_out:self._n_all]
        return {n: float(v) for n, v in zip(self._signal_names, vals)}

    def get_real(self, names: list[str]) -> list[float]:
        """Current values of any Real FMU variables by name."""
        by = {v.name: v for v in self.md.modelVariables}
        missing = [n for n in names if n not in by]
        if missing:
            raise FmuError(f"{self.label} has no variables {', '.join(map(repr, missing))}")
        return self._call("fmi2GetReal", self._fmu.getReal, [by[n].valueReference for n in names])

    # ------------------------------------------------------------------------ coupled checkpoints
    def check_state_capability(self) -> None:
        """Refuse (`FmuStateError`) unless the model description declares canGetAndSetFMUstate and
        canSerializeFMUstate for the interface in use: coupled checkpoints need both."""
        kind = self.md.coSimulation if self._cs else self.md.modelExchange
        missing = [flag for flag in ("canGetAndSetFMUstate", "canSerializeFMUstate") if not getattr(kind, flag, False)]
        if missing:
            raise FmuStateError(f"{self.label} does not declare {' and '.join(missing)} ({self.interface}): "
                                "coupled checkpoints need it")

    def machine_state(self) -> dict[str, np.ndarray]:
        """`MachineCheckpoint.machine_state`: the serialized FMU state (`fmu_state`, bytes), the GUID,
        interface, start time t0 [s], time t [s] and the held inputs; for model exchange also our
        continuous states, the last event indicators, the next time event [s] and the integrator's
        state (`integrator/...`)."""
        self.check_state_capability()
        if self._fmu is None:
            raise FmuStateError(f"{self.label}: machine_state asked before initialize() or after terminate()")
        if self._failed:
            raise FmuStateError(f"{self.label}: the FMU failed earlier; its state cannot be saved")
        data = self._serialized_fmu_state()
        state = {"kind": np.array("MachineFmu"), "guid": np.array(self.md.guid), "interface": np.array(self.interface),
                 "initial_time": np.array(self.t0), "time": np.array(self.t), "inputs": self._in_np.copy(),
                 "fmu_state": np.frombuffer(data, dtype=np.uint8).copy()}
        if not self._cs:
            state.update({"x": self.x.copy(), "event_indicators": self._z_prev.copy(),
                          "next_event_time": np.array(self._next_event)})
            for key, value in integrator_state(self.integrator, self.label).items():
                state[f"integrator/{key}"] = value
        return state

    def restore_machine_state(self, state: dict[str, np.ndarray]) -> None:
        """`MachineCheckpoint.restore_machine_state`: instantiates the FMU at the saved start time when
        no healthy instance is held, de-serializes the FMU state and sets it, then takes our side
        (time, inputs; model exchange: states, event indicators, integrator)."""
        who = self.label
        self.check_state_capability()
        check_state_text(state, "kind", "MachineFmu", who)
        check_state_text(state, "guid", str(self.md.guid), who)
        check_state_text(state, "interface", self.interface, who)
        inputs = np.asarray(state_scalar(state, "inputs", who), dtype=np.float64)
        if inputs.shape != self._in_np.shape:
            raise FmuStateError(f"{who}: the saved state holds {inputs.size} inputs; the variable map has {self._n_in}")
        t0 = float(state_scalar(state, "initial_time", who))
        if self._fmu is None or self._failed:
            self.initialize(t0)
        data = np.asarray(state_scalar(state, "fmu_state", who), dtype=np.uint8).tobytes()
        try:
            self._set_serialized_fmu_state(data)
        except FmuError as err:
            raise FmuStateError(f"the saved FMU state could not be restored: {err}") from err
        self._failed = False
        self.t0, self.t = t0, float(state_scalar(state, "time", who))
        self._in_np[:] = inputs
        if not self._cs:
            x = np.asarray(state_scalar(state, "x", who), dtype=np.float64)
            z = np.asarray(state_scalar(state, "event_indicators", who), dtype=np.float64)
            if x.shape != (self._nx,) or z.shape != (self._nz,):
                raise FmuStateError(f"{who}: the saved state has {x.size} states and {z.size} event indicators; "
                                    f"the FMU has {self._nx} and {self._nz}")
            restore_integrator_state(self.integrator, {k[len("integrator/"):]: v for k, v in state.items()
                                                       if k.startswith("integrator/")}, who)
            self.x = x.copy()
            self._x_np[:] = x
            self._z_prev[:] = z
            self._next_event = float(state_scalar(state, "next_event_time", who))
        self._get_outputs(self._n_all)

    def _serialized_fmu_state(self) -> bytes:
        """The FMU's own state as bytes (fmi2GetFMUstate + fmi2SerializeFMUstate; FMI 3 overrides)."""
        fmu = self._fmu
        handle = self._call("fmi2GetFMUstate", fmu.getFMUstate)
        try:
            return bytes(self._call("fmi2SerializeFMUstate", fmu.serializeFMUstate, handle))
        finally:
            self._free_state(handle)

    def _set_serialized_fmu_state(self, data: bytes) -> None:
        """Set the FMU's own state from bytes (fmi2DeSerializeFMUstate + fmi2SetFMUstate)."""
        fmu = self._fmu
        handle = self._call("fmi2DeSerializeFMUstate", fmu.deSerializeFMUstate, data)
        try:
            self._call("fmi2SetFMUstate", fmu.setFMUstate, handle)
        finally:
            self._free_state(handle)

    def _free_state(self, handle) -> None:
        try:
            self._fmu.freeFMUstate(handle)
        except Exception as err:  # a leak at worst; the state itself was handled
            log.warning("%s: fmi2FreeFMUstate failed: %s", self.label, err)

    @property
    def extracted_folder(self) -> str | None:
        """Folder the FMU is extracted to while an instance exists (None before `initialize` and after
        `terminate`, when it is removed)."""
        return self._unzip

    @property
    def instantiated(self) -> bool:
        """Whether an FMU instance is held (from `initialize` until `terminate` or a failed start)."""
        return self._fmu is not None

    def terminate(self) -> None:
        """Terminate and free the FMU instance and remove the extracted files (idempotent)."""
        fmu, self._fmu = self._fmu, None
        self._fast = None
        try:
            if fmu is not None and getattr(fmu, "component", None) is not None:
                if not self._failed:
                    try:
                        fmu.terminate()
                    except Exception as err:
                        log.warning("%s: fmi2Terminate failed: %s", self.label, err)
                try:
                    fmu.freeInstance()
                except Exception as err:
                    log.warning("%s: fmi2FreeInstance failed: %s", self.label, err)
            elif fmu is not None:
                try:
                    fmu.freeLibrary()
                except Exception:
                    pass
        finally:
            if self._unzip is not None:
                self._finalizer()
                self._unzip = None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.terminate()

    def __del__(self):
        try:
            self.terminate()
        except Exception:
            pass


def _cleanup_dir(path: str | None) -> None:
    if path:
        shutil.rmtree(path, ignore_errors=True)

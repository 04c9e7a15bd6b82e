"""The plant layer: the only code in servolab that opens and drives an FMU.

A :class:`Plant` is one instance of an FMI 2.0 FMU, Co-Simulation or Model
Exchange.  It

* extracts the FMU once per process (cached by the file's content, hashed again
  when its stat signature changes; removed at exit, also in pool workers, and
  at once when extraction or opening fails; the directories of processes that
  ended without cleaning up, such as terminated pool workers, are removed by
  the next servolab process that extracts or exits);
* instantiates it with logger callbacks that collect the FMU's messages
  (the last :data:`LOG_LINES`), so every failing FMI call becomes an
  :class:`~servolab.errors.FMUError` that names the function, the time and
  includes the log;
* sets and gets variables by name with their declared type: a value that does
  not fit the type (a fraction for an Integer, 2 for a Boolean, a number
  beyond 32 bits, a non-finite Real) is a
  :class:`~servolab.errors.ConfigurationError`, never a silent wrap;
* steps (:meth:`Plant.step_to`), resets through ``fmi2Reset`` (so a sweep
  worker reuses one instance) and frees itself as a context manager.

Lifecycle::

    with Plant("fmus/VoltageDrive.fmu") as plant:     # instantiated
        plant.initialize({"R": 1.2})                  # setup, start values, init
        plant.step_to(0.1)
        plant.get(["w_l", "i"])
        plant.reset()                                 # back to instantiated
        plant.initialize({"R": 1.5})
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import functools
import glob
import hashlib
import itertools
import math
import multiprocessing.util
import os
import shutil
import struct
import tempfile
import time
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigurationError, FMUError

__all__ = ["Plant", "VariableInfo", "RealVector", "LOG_LINES"]

#: FMU log messages kept for error reports.
LOG_LINES = 200

_STATUS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")
_WARNING = 1    # fmi2Warning: a status above it fails the call (fmpy's rule, kept)
_INT_MIN, _INT_MAX = -2**31, 2**31 - 1
_MAX_EVENT_ITERATIONS = 100


@dataclass(frozen=True)
class VariableInfo:
    """What the model description says about one variable.

    Attributes
    ----------
    name, type, causality, variability : str
        As declared (type ``"Real"``, ``"Integer"``, ``"Boolean"``, ...).
    initial : str or None
        ``"exact"``, ``"approx"``, ``"calculated"`` or None.
    unit : str or None
        The unit of a Real (from its declared type when it has none itself).
    description : str or None
        The variable's description string.
    start : str or None
        The declared start value, as written in the model description.
    nominal : float or None
        The declared nominal value of a Real.
    value_reference : int
        The FMI value reference.
    """

    name: str
    type: str
    causality: str
    variability: str
    initial: str | None
    unit: str | None
    description: str | None
    start: str | None
    nominal: float | None
    value_reference: int

    @property
    def settable_before_initialization(self) -> bool:
        """True if a start value may be set before initialization."""
        if self.variability == "constant":
            return False
        return self.causality in ("parameter", "input") or self.initial in ("exact", "approx")


# ---- extraction, once per process ------------------------------------------------------

class _Extracted:
    """FMUs extracted by this process, keyed by the SHA-256 of the file.

    Each directory holds a lock file (``.servolab-lock``) that the extracting
    process keeps locked (``flock``) while it lives: a process that ends
    without its clean-up running (a pool worker killed by ``Pool.terminate``,
    ``kill -9``) leaves an unlocked directory, which the next extraction or
    clean-up of any servolab process removes.
    """

    def __init__(self):
        self._dirs = {}         # digest -> (model description, directory)
        self._owned = []        # (pid, directory) created here, removed at exit
        self._locks = {}        # directory -> file descriptor holding its lock
        self._digests = {}      # resolved path -> (stat signature, digest) of settled files

    def get(self, fmu):
        """(model description, directory, True if extracted by this call)."""
        import fmpy

        path = Path(fmu)
        if not path.exists():
            raise ConfigurationError(f"FMU {str(path)!r} not found", name=str(path))
        if path.is_dir():
            return _read_model_description(path), str(path), False
        digest = self._digest(path)
        if digest in self._dirs:
            return (*self._dirs[digest], False)
        md = _read_model_description(path)
        _reap_orphans()
        unzip = tempfile.mkdtemp(prefix=_PREFIX)
        try:
            self._locks[unzip] = _lock(unzip)
            fmpy.extract(str(path), unzip)
        except Exception as exc:
            self._remove(unzip)
            raise ConfigurationError(f"cannot extract {str(path)!r}: {exc}",
                                     name=str(path)) from exc
        self._owned.append((os.getpid(), unzip))
        self._dirs[digest] = (md, unzip)
        return md, unzip, True

    def _digest(self, path):
        """The SHA-256 of the file, hashed again only when its inode, size or times changed
        (as ``git`` does, a file modified in the last seconds is hashed each time: a rewrite
        within the clock's resolution would keep its times)."""
        st = path.stat()
        key, signature = str(path.resolve()), (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns,
                                                st.st_ctime_ns)
        known = self._digests.get(key)
        if known is not None and known[0] == signature:
            return known[1]
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        if time.time_ns() - max(st.st_mtime_ns, st.st_ctime_ns) > _SETTLED_NS:
            self._digests[key] = (signature, digest)
        return digest

    def release(self, unzip):
        """Remove an extraction of this process at once (its FMU could not be opened)."""
        self._dirs = {k: v for k, v in self._dirs.items() if v[1] != unzip}
        self._owned = [(o, d) for o, d in self._owned if d != unzip]
        self._remove(unzip)

    def _remove(self, unzip):
        _remove_extraction(unzip)
        fd = self._locks.pop(unzip, None)
        if fd is not None:
            os.close(fd)

    def cleanup(self):
        """Remove the directories this process extracted (not a parent's, after fork),
        and those of servolab processes that ended without cleaning up."""
        pid = os.getpid()
        for owner, unzip in self._owned:
            if owner == pid:
                self._remove(unzip)
        self._owned = [(o, d) for o, d in self._owned if o != pid]
        self._dirs = {k: v for k, v in self._dirs.items() if os.path.isdir(v[1])}
        _reap_orphans()


_PREFIX = "servolab_fmu_"
#: a file unchanged for this long [ns] keeps its digest while its stat signature does
_SETTLED_NS = 2_000_000_000
_LOCK_NAME = ".servolab-lock"


def _lock(unzip):
    """A descriptor holding the lock of the extraction directory `unzip` (None without flock).

    The lock file is locked under a temporary name and then renamed, so that
    no other process ever sees it unlocked while this one lives.
    """
    try:
        import fcntl
    except ImportError:     # Windows: no reaping of orphans
        return None
    tmp = os.path.join(unzip, _LOCK_NAME + ".new")
    fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_RDWR, 0o600)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    os.replace(tmp, os.path.join(unzip, _LOCK_NAME))
    return fd


def _remove_extraction(unzip):
    """Remove an extraction directory, its lock file last: a process killed midway (a pool
    worker cleaning up at its exit when terminate() strikes) leaves a directory the next
    reaper still recognizes, not one without a lock, which no reaper judges."""
    try:
        entries = list(os.scandir(unzip))
    except OSError:
        entries = []
    for entry in entries:
        if entry.name == _LOCK_NAME:
            continue
        if entry.is_dir(follow_symlinks=False):
            shutil.rmtree(entry.path, ignore_errors=True)
        else:
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
    shutil.rmtree(unzip, ignore_errors=True)


def _reap_orphans():
    """Remove extraction directories whose owner has ended (their lock is free)."""
    try:
        import fcntl
    except ImportError:
        return
    for unzip in glob.glob(os.path.join(tempfile.gettempdir(), _PREFIX + "*")):
        try:
            fd = os.open(os.path.join(unzip, _LOCK_NAME), os.O_RDWR)
        except OSError:         # no lock (yet, or an older servolab's): not ours to judge
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:         # locked: its process lives (a forked child shares the lock)
            os.close(fd)
            continue
        _remove_extraction(unzip)
        os.close(fd)


def _read_model_description(path):
    import fmpy

    try:
        return fmpy.read_model_description(str(path))
    except Exception as exc:
        raise ConfigurationError(f"cannot read the model description of {str(path)!r}: {exc}",
                                 name=str(path)) from exc


def _register_cleanup(extracted):
    # multiprocessing workers leave through os._exit, which skips atexit, but run
    # their finalizers; a forked child starts with none, hence the after-fork hook
    multiprocessing.util.Finalize(None, extracted.cleanup, exitpriority=10)


_EXTRACTED = _Extracted()
atexit.register(_EXTRACTED.cleanup)
_register_cleanup(_EXTRACTED)
multiprocessing.util.register_after_fork(_EXTRACTED, _register_cleanup)


# ---- logger callbacks ------------------------------------------------------------------

class _Logger:
    """fmi2 callback functions whose logger collects one instance's messages.

    fmpy's printf proxy (``addLoggerProxy``) keeps one Python logger per process,
    so every instance is given the same process-wide callback, kept alive for the
    life of the process, and its own ``componentEnvironment`` number, by which the
    callback routes each message to the instance's deque.
    """

    _routes: dict[int, deque] = {}
    _numbers = itertools.count(1)
    _dispatch = None

    def __init__(self):
        from fmpy import calloc, free
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        if _Logger._dispatch is None:
            _Logger._dispatch = fmi2CallbackLoggerTYPE(_Logger._log)
        self.number = next(_Logger._numbers)
        self.messages = deque(maxlen=LOG_LINES)
        _Logger._routes[self.number] = self.messages
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = _Logger._dispatch
        self.callbacks.componentEnvironment = self.number
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(ctypes.byref(self.callbacks))   # formats printf-style messages
        except Exception:  # pragma: no cover - proxy not available on this platform
            pass

    def close(self):
        """Stop routing messages (after the instance is freed)."""
        _Logger._routes.pop(self.number, None)

    @staticmethod
    def _log(env, instance, status, category, message):
        messages = _Logger._routes.get(env or 0)
        if messages is None:
            return
        label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
        text = message.decode("utf-8", "replace") if message else ""
        cat = category.decode("utf-8", "replace") if category else ""
        messages.append(f"[{label}] {cat}: {text}" if cat else f"[{label}] {text}")


def _fmu_error(exc, t, log, what):
    """The :class:`FMUError` for an exception `exc` of an FMI call at time `t`."""
    from fmpy.fmi1 import FMICallException

    log = list(log)
    if isinstance(exc, FMICallException):
        function, status = exc.function, exc.status
        label = (_STATUS[status] if 0 <= status < len(_STATUS) else str(status)).lower()
        head = f"{function} failed with status {status} ({label}) at t = {t:.9g} s{what}"
    else:
        function, status = None, None
        head = f"FMU call failed at t = {t:.9g} s{what}: {exc}"
    body = ("; FMU log:\n  " + "\n  ".join(log)) if log else " (the FMU logged nothing)"
    return FMUError(head + body, time=t, function=function, status=status, log=log)


def _raw_function(dll, name, *argtypes):
    """A new ctypes function object for the FMI function `name` of the library `dll`.

    The co-simulation loop calls these, not fmpy's wrappers, which cost more than a
    small FMU's step (a dict look-up, a call-logger test and a status test in
    Python per call).  Plant never sets fmpy's ``fmiCallLogger``, so no logging is
    bypassed; the caller tests the returned fmi2Status as fmpy does (see
    :data:`_WARNING`).  Without `argtypes` the arguments must be ctypes objects of
    the parameters' types, passed unconverted (converting costs as much as the call).
    """
    function = dll[name]        # a new object: fmpy's own, dll.<name>, keeps its argtypes
    function.restype = ctypes.c_int
    if argtypes:
        function.argtypes = argtypes
    return function


#: The message context of a failing raw FMI call, by function (`t`: the time stepped to).
_CALL_CONTEXT = {"fmi2DoStep": " (step to t = {t:.9g} s)", "fmi2GetReal": " (fmi2GetReal)",
                 "fmi2SetReal": " (setting inputs)"}


def _not_cosimulation(*args):
    raise ConfigurationError("step_to needs a Co-Simulation instance; this Plant is "
                             "Model Exchange", name="interface")


# ---- typed values ----------------------------------------------------------------------

def _typed(info, value):
    """`value` converted to the declared type of `info`, or a ConfigurationError."""
    kind = info.type
    if kind == "String":
        return str(value)
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{info.name!r} ({kind}) must be a number, got {value!r}",
                                 name=info.name) from None
    if not math.isfinite(number):
        raise ConfigurationError(f"{info.name!r} ({kind}) must be finite, got {value!r}",
                                 name=info.name)
    if kind == "Real":
        return number
    if number != round(number):
        raise ConfigurationError(f"{info.name!r} is {kind}; {value!r} is not a whole number",
                                 name=info.name)
    if kind == "Boolean":
        if number not in (0.0, 1.0):
            raise ConfigurationError(f"{info.name!r} is Boolean; {value!r} is neither 0/False "
                                     f"nor 1/True", name=info.name)
        return bool(number)
    if not _INT_MIN <= number <= _INT_MAX:
        raise ConfigurationError(f"{info.name!r} is {kind}; {value!r} is outside the 32-bit "
                                 f"range [{_INT_MIN}, {_INT_MAX}]", name=info.name)
    return int(number)


class RealVector:
    """Repeated access to a fixed list of Real variables through one buffer.

    ``values`` is a numpy view of the buffer: :meth:`read` fills it with
    ``fmi2GetReal``, :meth:`write` sends it with ``fmi2SetReal``.  Made by
    :meth:`Plant.real_vector`; used in the co-simulation loop where a call per
    name would cost more than the FMU's step.

    Parameters
    ----------
    plant : Plant
        The instance.
    names : sequence of str
        Real variables.
    """

    def __init__(self, plant: Plant, names: Sequence[str]):
        from fmpy.fmi2 import fmi2Real, fmi2ValueReference

        infos = [plant.info(n) for n in names]
        for info in infos:
            if info.type != "Real":
                raise ConfigurationError(f"{info.name!r} is {info.type}, not Real",
                                         name=info.name)
        self.names = tuple(names)
        self._plant = plant
        self._get, self._set = plant._get_real, plant._set_real
        self._n = len(infos)
        self._vr = (fmi2ValueReference * self._n)(*[i.value_reference for i in infos])
        self._buf = (fmi2Real * self._n)()
        # the arguments of fmi2GetReal and fmi2SetReal, as they are passed (see _raw_function)
        self._args = (plant._handle, self._vr, ctypes.c_size_t(self._n), self._buf)
        self.values = np.ctypeslib.as_array(self._buf) if self._n else np.zeros(0)

    @property
    def _raw_references(self) -> tuple[int, int]:
        """The address of the value-reference array and its length (for the C loop)."""
        return ctypes.addressof(self._vr), self._n

    def read(self) -> np.ndarray:
        """Fill :attr:`values` from the FMU and return it (the same array each time)."""
        if self._n:
            status = self._get(*self._args)
            if status > _WARNING:
                self._plant._fail_call("fmi2GetReal", status)
        return self.values

    def write(self, values: Iterable[float] | None = None) -> None:
        """Send values to the FMU.

        Parameters
        ----------
        values : iterable of float, optional
            Copied into :attr:`values` first; default: send :attr:`values` as it is.
        """
        if values is not None:
            self.values[:] = values
        if self._n:
            status = self._set(*self._args)
            if status > _WARNING:
                self._plant._fail_call("fmi2SetReal", status)


# ---- the plant -------------------------------------------------------------------------

class Plant:
    """One instance of an FMI 2.0 FMU (Co-Simulation or Model Exchange).

    Parameters
    ----------
    fmu : str or pathlib.Path
        The ``.fmu`` file or an extracted FMU directory.
    interface : {"CoSimulation", "ModelExchange"}
        Which interface to instantiate.
    instance_name : str, optional
        Default ``servolab_<pid>``.

    Attributes
    ----------
    model_name : str
        The model's name.
    variables : dict of str to VariableInfo
        Every variable of the model description, in its order.
    time : float
        The instance's current time [s].
    log : collections.deque of str
        The FMU's last log messages.

    Raises
    ------
    ConfigurationError
        The file is missing, is not an FMU or lacks the interface.
    FMUError
        ``fmi2Instantiate`` failed.
    """

    def __init__(self, fmu: str | os.PathLike, interface: str = "CoSimulation",
                 instance_name: str | None = None):
        if interface not in ("CoSimulation", "ModelExchange"):
            raise ConfigurationError(f"interface must be 'CoSimulation' or 'ModelExchange', "
                                     f"got {interface!r}", name="interface")
        self.path = Path(fmu)
        md, unzip, extracted = _EXTRACTED.get(fmu)
        try:
            self._open(md, unzip, interface, instance_name)
        except BaseException:
            if extracted:       # nothing else uses it: do not keep it until exit
                _EXTRACTED.release(unzip)
            raise

    def _open(self, md, unzip, interface, instance_name):
        from fmpy.fmi2 import FMU2Model, FMU2Slave

        side = md.coSimulation if interface == "CoSimulation" else md.modelExchange
        if side is None:
            raise ConfigurationError(f"{str(self.path)!r} has no {interface} interface",
                                     name=str(self.path))
        self.interface = interface
        self.model_description = md
        self.model_name = md.modelName
        self.guid = md.guid
        self.variables = dict(_variables(md))
        self.provides_directional_derivative = bool(side.providesDirectionalDerivative)
        self.time = 0.0
        self._logger = _Logger()
        self.log = self._logger.messages
        cls = _fmpy_class(FMU2Slave if interface == "CoSimulation" else FMU2Model)
        cwd = os.getcwd()
        try:
            self._fmu = cls(guid=md.guid, unzipDirectory=unzip, modelIdentifier=side.modelIdentifier,
                            instanceName=instance_name or f"servolab_{os.getpid()}")
        except Exception as exc:    # fmpy: OSError or a bare Exception for a missing or bad binary
            os.chdir(cwd)           # fmpy loads from the binaries folder and stays there on failure
            raise ConfigurationError(f"cannot load the binary of {str(self.path)!r}: {exc}",
                                     name=str(self.path)) from exc
        self._instantiated = self._initialized = False
        self._call("instantiation", self._fmu.instantiate, callbacks=self._logger.callbacks)
        self._instantiated = True
        self._handle = ctypes.c_void_p(self._fmu.component)   # fmi2Component, for the raw calls
        dll = self._fmu.dll
        self._get_real = _raw_function(dll, "fmi2GetReal")
        self._set_real = _raw_function(dll, "fmi2SetReal")
        self._do_step = (_raw_function(dll, "fmi2DoStep", ctypes.c_void_p, ctypes.c_double,
                                       ctypes.c_double, ctypes.c_int)
                         if interface == "CoSimulation" else _not_cosimulation)

    @classmethod
    def open(cls, fmu: str | os.PathLike, start_values: Mapping[str, Any] | None = None, *,
             tolerance: float | None = None, interface: str = "CoSimulation",
             instance_name: str | None = None) -> Plant:
        """A new instance, initialized with `start_values` (freed again if that fails).

        Parameters
        ----------
        fmu : str or pathlib.Path
            The ``.fmu`` file or an extracted FMU directory.
        start_values : dict, optional
            Set before initialization (see :meth:`initialize`).
        tolerance : float, optional
            Relative tolerance of the FMU's integrator.
        interface : {"CoSimulation", "ModelExchange"}
        instance_name : str, optional

        Returns
        -------
        Plant
        """
        plant = cls(fmu, interface, instance_name)
        try:
            plant.initialize(start_values, tolerance=tolerance)
        except BaseException:
            plant.free()
            raise
        return plant

    # ---- description ---------------------------------------------------------------

    def info(self, name: str) -> VariableInfo:
        """The :class:`VariableInfo` of a variable.

        Parameters
        ----------
        name : str
            The variable's name in the model description.

        Returns
        -------
        VariableInfo

        Raises
        ------
        ConfigurationError
            The model has no variable `name`.
        """
        try:
            return self.variables[name]
        except KeyError:
            raise ConfigurationError(f"unknown variable {name!r} (not in {self.model_name})",
                                     name=name) from None

    def names(self, causality: str, type: str | None = None) -> list[str]:
        """Names of the variables of a causality (and type), in model-description order.

        Parameters
        ----------
        causality : str
            ``"parameter"``, ``"input"``, ``"output"``, ``"local"``, ...
        type : str, optional
            ``"Real"``, ``"Integer"``, ``"Boolean"``, ...; default: any.

        Returns
        -------
        list of str
        """
        return [v.name for v in self.variables.values()
                if v.causality == causality and (type is None or v.type == type)]

    @property
    def state_names(self) -> list[str]:
        """The continuous states, in the order of ``ModelStructure/Derivatives``."""
        return [d.variable.derivative.name for d in self.model_description.derivatives]

    # ---- lifecycle -----------------------------------------------------------------

    def initialize(self, start_values: Mapping[str, Any] | None = None, *,
                   tolerance: float | None = None, start_time: float = 0.0,
                   before_initialization: Mapping[str, Any] | None = None) -> None:
        """Set up the experiment, set start values and run the initialization.

        Parameters
        ----------
        start_values : dict, optional
            Parameters, inputs and states with a settable start value, set
            before initialization with their declared types.
        tolerance : float, optional
            Relative tolerance for the FMU's integrator; default its own.
        start_time : float
            The experiment's start time [s].
        before_initialization : dict, optional
            More values set after `start_values` (e.g. inputs of an operating
            point); the same rules apply.

        Raises
        ------
        ConfigurationError
            An unknown name, a variable without a settable start value, or a
            value that does not fit the variable's type.
        FMUError
            An FMI call failed (e.g. a parameter rejected at initialization).
        """
        values = [*(start_values or {}).items(), *(before_initialization or {}).items()]
        checked = [(self._settable(name), value) for name, value in values]
        typed = [(info, _typed(info, value)) for info, value in checked]
        self.time = float(start_time)
        self._call("setup", self._fmu.setupExperiment, tolerance=tolerance, startTime=self.time)
        for info, value in typed:
            self._set_typed(info, value, "setting start values")
        self._call("initialization", self._fmu.enterInitializationMode)
        self._call("initialization", self._fmu.exitInitializationMode)
        self._initialized = True
        if self.interface == "ModelExchange":
            self._event_iteration()
            self._call("initialization", self._fmu.enterContinuousTimeMode)

    @property
    def initialized(self) -> bool:
        """True between :meth:`initialize` and :meth:`reset` (or :meth:`free`)."""
        return self._initialized

    def reset(self) -> None:
        """``fmi2Reset``: back to the instantiated state; call :meth:`initialize` again."""
        self._call("reset", self._fmu.reset)
        self._initialized = False
        self.time = 0.0

    def free(self) -> None:
        """Terminate (if initialized) and free the instance; safe to call twice."""
        if getattr(self, "_instantiated", False):
            try:
                if self._initialized:
                    self._fmu.terminate()
            except Exception:
                pass        # freeing must go on; the instance is gone either way
            try:
                self._fmu.freeInstance()
            except Exception:
                pass
            self._instantiated = self._initialized = False
        if getattr(self, "_logger", None) is not None:
            self._logger.close()

    def __enter__(self) -> Plant:
        return self

    def __exit__(self, *exc) -> None:
        self.free()

    def __del__(self):
        self.free()

    # ---- values ----------------------------------------------------------------------

    def set(self, name: str, value: Any) -> None:
        """Set one variable (an input, or a start value before initialization).

        Parameters
        ----------
        name : str
            The variable.
        value : float, int, bool or str
            Converted to the variable's declared type (see the module docstring).

        Raises
        ------
        ConfigurationError
            Unknown name, or a value that does not fit the type.
        FMUError
            The FMU refused the value.
        """
        info = self.info(name)
        self._set_typed(info, _typed(info, value), f"setting {name}")

    def set_values(self, values: Mapping[str, Any]) -> None:
        """Set several variables; every value is checked before any is set.

        Parameters
        ----------
        values : dict of str to value
            Variable names and values, set in this order.

        Raises
        ------
        ConfigurationError
            Unknown name, or a value that does not fit its type (nothing is set).
        FMUError
            The FMU refused a value.
        """
        typed = [(self.info(n), v) for n, v in values.items()]
        typed = [(info, _typed(info, v)) for info, v in typed]
        for info, value in typed:
            self._set_typed(info, value, f"setting {info.name}")

    def typed(self, name: str, value: Any) -> float | int | bool | str:
        """A value converted to the declared type of a variable.

        Parameters
        ----------
        name : str
            The variable.
        value : float, int, bool or str
            The value to convert.

        Returns
        -------
        float, int, bool or str

        Raises
        ------
        ConfigurationError
            The value does not fit: a fraction or a number beyond 32 bits for an
            Integer, anything but 0/1 for a Boolean, a non-finite Real.
        """
        return _typed(self.info(name), value)

    def get(self, names: Sequence[str]) -> np.ndarray:
        """Current values of Real variables.

        Parameters
        ----------
        names : sequence of str
            Real variables.

        Returns
        -------
        numpy.ndarray
            One float per name.
        """
        infos = [self.info(n) for n in names]
        for info in infos:
            if info.type != "Real":
                raise ConfigurationError(f"{info.name!r} is {info.type}; use get_value",
                                         name=info.name)
        vr = [i.value_reference for i in infos]
        return np.array(self._call(f"reading {', '.join(names)}", self._fmu.getReal, vr),
                        dtype=float)

    def get_value(self, name: str) -> float | int | bool | str:
        """Current value of one variable with its declared type.

        Parameters
        ----------
        name : str
            Any variable.

        Returns
        -------
        float, int, bool or str
        """
        info = self.info(name)
        getter = {"Real": self._fmu.getReal, "Integer": self._fmu.getInteger,
                  "Enumeration": self._fmu.getInteger, "Boolean": self._fmu.getBoolean,
                  "String": self._fmu.getString}[info.type]
        value = self._call(f"reading {name}", getter, [info.value_reference])[0]
        return bool(value) if info.type == "Boolean" else value

    def real_vector(self, names: Sequence[str]) -> RealVector:
        """A :class:`RealVector` over Real variables, for repeated reads or writes.

        Parameters
        ----------
        names : sequence of str
            Real variables.

        Returns
        -------
        RealVector
        """
        return RealVector(self, names)

    # ---- Co-Simulation ---------------------------------------------------------------

    def step_to(self, t: float) -> None:
        """One ``fmi2DoStep`` from :attr:`time` to `t` (nothing if `t` is not later).

        Parameters
        ----------
        t : float
            The communication point to step to [s].

        Raises
        ------
        FMUError
            The step failed (the message names the time and includes the log).
        ConfigurationError
            A Model Exchange instance.
        """
        if t > self.time:
            status = self._do_step(self._handle, self.time, t - self.time, 1)
            if status > _WARNING:
                self._fail_call("fmi2DoStep", status, t)
            self.time = t

    def _raw_ports(self, outputs: RealVector, inputs: RealVector) -> tuple[int, ...]:
        """The addresses the C co-simulation loop calls this instance with.

        Parameters
        ----------
        outputs, inputs : RealVector
            The variables it reads after each step and sets as inputs.

        Returns
        -------
        tuple of int
            The fmi2Component, fmi2DoStep, fmi2GetReal, fmi2SetReal, then the value
            references and number of `outputs` and of `inputs`.  Valid while the
            instance and the vectors are.

        Raises
        ------
        ConfigurationError
            A Model Exchange instance.
        """
        if self.interface != "CoSimulation":
            _not_cosimulation()

        def address(function):
            return ctypes.cast(function, ctypes.c_void_p).value

        return (self._handle.value, address(self._do_step), address(self._get_real),
                address(self._set_real), *outputs._raw_references, *inputs._raw_references)

    def sample(self, times: Iterable[float], names: Sequence[str]) -> np.ndarray:
        """Step to every time in `times` and read Real variables there.

        Parameters
        ----------
        times : iterable of float
            Increasing communication points [s]; one ``fmi2DoStep`` to each.
        names : sequence of str
            Real variables to read.

        Returns
        -------
        numpy.ndarray
            Shape ``(len(times), len(names))``.
        """
        times = [float(t) for t in times]
        vector = self.real_vector(names)
        out = np.empty((len(times), len(names)))
        for k, t in enumerate(times):
            self.step_to(t)
            out[k] = vector.read()
        return out

    def get_fmu_state(self) -> Any:
        """``fmi2GetFMUstate``: a snapshot to return to with :meth:`set_fmu_state`."""
        return self._call("fmi2GetFMUstate", self._fmu.getFMUstate), self.time

    def set_fmu_state(self, state: Any) -> None:
        """``fmi2SetFMUstate``: return to a snapshot (and its time).

        Parameters
        ----------
        state : object
            A snapshot from :meth:`get_fmu_state`.
        """
        self._call("fmi2SetFMUstate", self._fmu.setFMUstate, state[0])
        self.time = state[1]

    def free_fmu_state(self, state: Any) -> None:
        """``fmi2FreeFMUstate`` of a snapshot.

        Parameters
        ----------
        state : object
            A snapshot from :meth:`get_fmu_state`.
        """
        self._call("fmi2FreeFMUstate", self._fmu.freeFMUstate, state[0])

    def serialize_fmu_state(self, state: Any) -> bytes:
        """``fmi2SerializeFMUstate``: a snapshot as bytes (with its time), to store or send.

        Parameters
        ----------
        state : object
            A snapshot from :meth:`get_fmu_state`.

        Returns
        -------
        bytes
            The FMU's serialized state, prefixed with the time as 8 bytes.
        """
        data = self._call("fmi2SerializeFMUstate", self._fmu.serializeFMUstate, state[0])
        return struct.pack("<d", state[1]) + data

    def deserialize_fmu_state(self, data: bytes) -> Any:
        """``fmi2DeSerializeFMUstate``: a snapshot from :meth:`serialize_fmu_state`'s bytes,
        possibly of another instance or process of the same FMU.

        Parameters
        ----------
        data : bytes
            From :meth:`serialize_fmu_state`.

        Returns
        -------
        object
            A snapshot for :meth:`set_fmu_state` (free it with :meth:`free_fmu_state`).
        """
        (saved_time,) = struct.unpack("<d", data[:8])
        return self._call("fmi2DeSerializeFMUstate", self._fmu.deSerializeFMUstate, data[8:]), saved_time

    # ---- Model Exchange --------------------------------------------------------------

    def continuous_states(self) -> np.ndarray:
        """The state vector (Model Exchange)."""
        return self._me_vector("reading states", self._fmu.getContinuousStates)

    def set_continuous_states(self, x: Sequence[float]) -> None:
        """Set the continuous states (Model Exchange).

        Parameters
        ----------
        x : sequence of float
            The states, in the order of :attr:`state_names`.
        """
        from ctypes import POINTER

        from fmpy.fmi2 import fmi2Real

        x = np.ascontiguousarray(x, dtype=float)
        if x.size:
            self._call("setting states", self._fmu.setContinuousStates,
                       x.ctypes.data_as(POINTER(fmi2Real)), x.size)

    def derivatives(self) -> np.ndarray:
        """The state derivatives at the current states, inputs and time (Model Exchange)."""
        return self._me_vector("evaluating derivatives", self._fmu.getDerivatives)

    def state_nominals(self) -> np.ndarray:
        """Nominal values of the states (Model Exchange)."""
        return self._me_vector("reading nominals", self._fmu.getNominalsOfContinuousStates)

    def set_time(self, t: float) -> None:
        """Set the time of a Model Exchange instance.

        Parameters
        ----------
        t : float
            Time [s].
        """
        self._call("setting time", self._fmu.setTime, float(t))
        self.time = float(t)

    def directional_derivative(self, unknowns: Sequence[str], knowns: Sequence[str],
                               seed: Sequence[float]) -> np.ndarray:
        """``fmi2GetDirectionalDerivative``: the derivative of `unknowns` along a seed.

        Parameters
        ----------
        unknowns : sequence of str
            Derivatives or outputs whose sensitivity is wanted.
        knowns : sequence of str
            States or inputs the seed is applied to.
        seed : sequence of float
            One value per known.

        Returns
        -------
        numpy.ndarray
            One value per unknown.
        """
        unknown_vr = [self.info(n).value_reference for n in unknowns]
        known_vr = [self.info(n).value_reference for n in knowns]
        return np.array(self._call("directional derivative", self._fmu.getDirectionalDerivative,
                                   unknown_vr, known_vr, list(seed)), dtype=float)

    # ---- internals ---------------------------------------------------------------------

    def error(self, exc: Exception, what: str) -> FMUError:
        """The :class:`FMUError` of a failed FMI call (time, function, log).

        Parameters
        ----------
        exc : Exception
            What fmpy raised.
        what : str
            Context appended to the message, e.g. ``" (setting inputs)"``.

        Returns
        -------
        FMUError
        """
        return _fmu_error(exc, self.time, self.log, what)

    def _fail_call(self, function, status, t=None):
        """:meth:`_fail` for the raw ``fmi2DoStep`` (to time `t`), ``fmi2GetReal`` and
        ``fmi2SetReal`` of the co-simulation loops (Python's and ``_loop.c``)."""
        self._fail(function, status, _CALL_CONTEXT[function].format(t=t))

    def _fail(self, function, status, what):
        """Raise the FMUError of an FMI call that returned a failing `status`: the one
        (chained to the same FMICallException) that fmpy's wrapper led to."""
        from fmpy.fmi1 import FMICallException

        exc = FMICallException(function=function, status=status)
        raise self.error(exc, what) from exc

    def _call(self, what, function, *args, **kwargs):
        try:
            return function(*args, **kwargs)
        except Exception as exc:
            raise self.error(exc, f" ({what})") from exc

    def _settable(self, name):
        info = self.info(name)
        if not info.settable_before_initialization:
            raise ConfigurationError(
                f"variable {name!r} ({info.causality}, {info.variability}"
                f"{', ' + info.initial if info.initial else ''}) has no settable start value",
                name=name)
        return info

    def _set_typed(self, info, value, what):
        setter = {"Real": self._fmu.setReal, "Integer": self._fmu.setInteger,
                  "Enumeration": self._fmu.setInteger, "Boolean": self._fmu.setBoolean,
                  "String": self._fmu.setString}[info.type]
        self._call(what, setter, [info.value_reference], [value])

    def _me_vector(self, what, function):
        from ctypes import POINTER

        from fmpy.fmi2 import fmi2Real

        n = len(self.model_description.derivatives)
        out = np.zeros(n)
        if n:
            self._call(what, function, out.ctypes.data_as(POINTER(fmi2Real)), n)
        return out

    def _event_iteration(self):
        for _ in range(_MAX_EVENT_ITERATIONS):
            if not self._call("event iteration", self._fmu.newDiscreteStates)[0]:
                return

    def __repr__(self):
        return f"<Plant {self.model_name} ({self.interface}) t={self.time:g} s>"


@functools.lru_cache(maxsize=64)
def _variables(md):
    """``{name: VariableInfo}`` of a model description (each is read once: Plants of the
    same extracted FMU share it)."""
    return {v.name: _variable_info(v) for v in md.modelVariables}


@functools.cache
def _fmpy_class(base):
    """fmpy's FMU class `base`, loading its FMI functions from a table made once.

    fmpy's ``_loadFunctions`` reads the signatures of its own methods with ``inspect`` for
    every instance (~8 ms, more than a 1 s run of a small plant in the C loop); the result
    is the same for every instance of the class, so the first instance records it (argument
    names, types and result type per function, as fmpy set them) and the others set the
    functions of their library from the record."""
    table = []

    def load_functions(fmu):
        if not table:
            base._loadFunctions(fmu)
            table.extend((name, f.argnames, f.argtypes, f.restype)
                         for name, f in fmu._functions.items())
            return
        for name, argnames, argtypes, restype in table:
            function = getattr(fmu.dll, name)
            function.argnames, function.argtypes, function.restype = argnames, argtypes, restype
            fmu._functions[name] = function

    return type(base.__name__, (base,), {"_loadFunctions": load_functions,
                                         "__doc__": base.__doc__})


def _variable_info(v):
    unit = getattr(v, "unit", None)
    if unit is None and getattr(v, "declaredType", None) is not None:
        unit = getattr(v.declaredType, "unit", None)
    return VariableInfo(name=v.name, type=v.type, causality=v.causality,
                        variability=v.variability, initial=v.initial, unit=unit,
                        description=v.description, start=v.start,
                        nominal=getattr(v, "nominal", None), value_reference=v.valueReference)

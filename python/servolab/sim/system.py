"""Systems of FMUs: named Co-Simulation instances, connections, and the coupling master.

A :class:`System` names its instances (``{"drive1": "fmus/CompliantVoltageDrive.fmu",
"arm": ...}``) and connects outputs to inputs (``"drive1.tau -> arm.tau1"``).
:func:`cosimulate_system` runs a sampled controller against it with the timing
semantics of :func:`~servolab.sim.cosim.cosimulate` — the same master loop runs both:
the system is presented to it as one plant whose variables are the instances'
variables, qualified ``instance.variable``.

What the controller sees and commands
-------------------------------------
``y`` holds every Real output of every instance (``"arm.q1"``); the controller
commands any *unconnected* input (``"drive1.u"``); connected inputs are the master's.
Sensors observe any Real variable (``"drive1.phi_m"``).  Sampling at t_k, commands at
t_k + d, zero-order hold: exactly as ``cosimulate``.

Macro steps and exchange
------------------------
The instances exchange values at every multiple of the macro step ``h`` (``0 < h <=
Ts``, computed as ``j * h``) and at every point of the master's grid (sampling, apply
and output instants; so the output interval of a system with connections is at least
h, by default ``max(Ts/10, h)``); points closer than ``1e-9·h`` are merged.  At every
communication point the exchange is *consistent*: connections are evaluated in stages
so that an output with direct feedthrough (``ModelStructure`` dependencies) is read
only after the inputs it depends on are set.  A cycle of feedthrough dependencies
across instances (an algebraic loop) is refused: no scheme here can order it.

Over a macro step ``[t0, t1]`` an FMU's connected inputs are constant (servolab's
FMUs do not interpolate inputs), at a value chosen by the scheme and the
extrapolation:

* ``"jacobi"``: all instances step in parallel from the values at t0;
  ``extrapolation="zoh"`` holds them, ``"linear"`` holds the value the line through
  the last two communication points has at the step's midpoint (the mean of the
  linear extrapolant over the step: second order).
* ``"gauss-seidel"``: the instances step one after another; an input whose source
  has already stepped gets its value at t1 (``"zoh"``) or the mean of its values at
  t0 and t1 (``"linear"``), the others as with Jacobi.  ``order`` gives the
  sequence; by default it is derived: an instance whose outputs to another have no
  direct feedthrough (functions of its states, as the arm's angles and speeds) steps
  before that one; instances the rule does not order keep their declaration order,
  and a cycle of such dependencies cannot be ordered (``ConfigurationError``).
* ``"iterative"``: every instance's state is saved at t0 (``fmi2GetFMUstate``), the
  step is taken with a guess of the exchanged values at t1 (extrapolated), the values
  at t1 are exchanged, and the step is rolled back (``fmi2SetFMUstate``) and redone
  until they change by less than ``iteration_tolerance`` (relative to the largest
  magnitude the connection has had, plus an absolute 1e-12); inputs held at the value
  at t1 (``"zoh"``: implicit, first order) or at the mean of t0 and t1 (``"linear"``,
  the default here: trapezoidal, second order).

Interface power
---------------
``power={"joint1": ("drive1.tau", "drive1.w_load", "arm.tau1", "arm.w1")}`` names a
power bond: effort and flow as side A sees them (its output, its input), then as side
B sees them (its input, its output).  At the start (inputs set) and the end (before
the exchange) of every macro step the master reads ``P_A = e_A·f_A`` and ``P_B =
e_B·f_B`` and integrates both by the trapezoidal rule; in a monolithic model they are
the same, so ``E_B - E_A`` is the energy the coupling creates.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigurationError, CosimulationError
from .cosim import CosimResult, _positive, _run, _Settings
from .plant import Plant

__all__ = ["System", "Connection", "SystemResult", "cosimulate_system", "SCHEMES",
           "EXTRAPOLATIONS"]

#: Coupling schemes of :func:`cosimulate_system`.
SCHEMES = ("jacobi", "gauss-seidel", "iterative")
#: Input extrapolations of :func:`cosimulate_system`.
EXTRAPOLATIONS = ("zoh", "linear")

_MERGE_REL = 1e-9


@dataclass(frozen=True)
class Connection:
    """One connection of a :class:`System`: an output feeding an input.

    Attributes
    ----------
    source, target : str
        Qualified names ``"instance.variable"`` (output, then input).
    """

    source: str
    target: str

    def __str__(self):
        return f"{self.source} -> {self.target}"


def _parse_connection(item):
    if isinstance(item, Connection):
        return item
    if isinstance(item, str):
        parts = item.split("->")
        if len(parts) != 2:
            raise ConfigurationError(f"connection {item!r} is not of the form "
                                     f"'instance.output -> instance.input'", name=item)
        return Connection(parts[0].strip(), parts[1].strip())
    try:
        source, target = item
    except (TypeError, ValueError):
        raise ConfigurationError(f"connection {item!r} is neither 'a.y -> b.u' nor a pair",
                                 name=str(item)) from None
    return Connection(str(source), str(target))


class System:
    """Named Co-Simulation FMU instances and the connections between them.

    Nothing is opened here; :func:`cosimulate_system` (or :meth:`check`) opens the
    instances and checks everything before any FMU is stepped.

    Parameters
    ----------
    instances : mapping of str to path
        Instance name (no dots) to its FMU file (or extracted directory).
    connections : iterable
        ``"a.y -> b.u"`` strings, ``(source, target)`` pairs or :class:`Connection`.
    start_values : mapping of str to mapping, optional
        Per instance, start values set before initialization (parameters of the system,
        written to and read from SSP).
    power : mapping of str to tuple of 4 str, optional
        Power bonds ``(A effort output, A flow input, B effort input, B flow output)``
        whose interface power and energy are recorded (see the module docstring).

    Attributes
    ----------
    instances : dict of str to pathlib.Path
    connections : tuple of Connection
    start_values : dict of str to dict
    power : dict of str to tuple of str

    Raises
    ------
    ConfigurationError
        A bad instance name, a start value for an unknown instance, a malformed
        connection or power bond.
    """

    def __init__(self, instances: Mapping[str, str | os.PathLike],
                 connections: Iterable[Any] = (),
                 start_values: Mapping[str, Mapping[str, Any]] | None = None,
                 power: Mapping[str, Sequence[str]] | None = None):
        self.instances = {}
        for name, fmu in dict(instances).items():
            if not isinstance(name, str) or not name or "." in name or "->" in name:
                raise ConfigurationError(f"instance name {name!r} must be a non-empty string "
                                         f"without '.'", name=str(name))
            self.instances[name] = Path(fmu)
        if not self.instances:
            raise ConfigurationError("a system needs at least one instance", name="instances")
        self.connections = tuple(_parse_connection(c) for c in connections)
        self.start_values = {k: dict(v) for k, v in (start_values or {}).items()}
        for name in self.start_values:
            if name not in self.instances:
                raise ConfigurationError(f"start values for unknown instance {name!r} "
                                         f"(instances: {', '.join(self.instances)})", name=name)
        self.power = {}
        for name, bond in (power or {}).items():
            bond = tuple(str(b) for b in bond)
            if len(bond) != 4:
                raise ConfigurationError(f"power bond {name!r} needs 4 names (A effort output, "
                                         f"A flow input, B effort input, B flow output), got "
                                         f"{len(bond)}", name=name)
            self.power[str(name)] = bond

    def check(self) -> None:
        """Open the instances, check the connections and power bonds, free them again.

        Raises
        ------
        ConfigurationError
            Naming the first bad item (see :func:`cosimulate_system`).
        """
        system = _SystemPlant(self, _Coupling.default())
        system.free()

    def __repr__(self):
        return (f"<System {', '.join(f'{n}={p.name}' for n, p in self.instances.items())}; "
                f"{len(self.connections)} connections>")


class SystemResult(CosimResult):
    """Result of :func:`cosimulate_system`: a :class:`CosimResult` with qualified names, and
    the coupling's record.

    Parameters
    ----------
    result : CosimResult
        What the master loop returned.
    coupling : dict
        ``scheme``, ``extrapolation``, ``macro_step``, ``order``, ``steps``,
        ``iterations``, ``unconverged``, ``interfaces`` (see Attributes).

    Attributes
    ----------
    scheme, extrapolation : str
    macro_step : float
        h [s].
    order : tuple of str
        The instances' stepping order (Gauss–Seidel), else their declaration order.
    steps : int
        Macro steps taken.
    iterations : numpy.ndarray
        Per macro step, how many times it was taken (1 unless iterative).
    unconverged : int
        Iterative macro steps that reached ``max_iterations`` without converging.
    interfaces : dict of str to numpy.ndarray
        Per power bond, a structured array with one row per macro step end:
        ``time``, ``P_a``, ``P_b`` (power at the end of the step, before the exchange,
        [W]), ``E_a``, ``E_b`` (energy since t = 0 [J]).
    energy_error : dict of str to float
        Per power bond, ``E_b - E_a`` at the end [J]: the energy the coupling created.
    """

    def __init__(self, result, coupling):
        super().__init__(result.samples, result.trace, result.sample_period, result.delay,
                         result.output_interval, result.stop_time, result.measured,
                         result.commands, result.log)
        self.scheme = coupling["scheme"]
        self.extrapolation = coupling["extrapolation"]
        self.macro_step = coupling["macro_step"]
        self.order = tuple(coupling["order"])
        self.steps = coupling["steps"]
        self.iterations = coupling["iterations"]
        self.unconverged = coupling["unconverged"]
        self.interfaces = coupling["interfaces"]
        self.energy_error = {name: float(arr["E_b"][-1] - arr["E_a"][-1]) if len(arr) else 0.0
                             for name, arr in self.interfaces.items()}

    def __repr__(self):
        return (f"<SystemResult {self.scheme}/{self.extrapolation} h={self.macro_step:g} s, "
                f"{self.steps} macro steps, {len(self.samples)} samples>")


@dataclass(frozen=True)
class _Coupling:
    """The checked coupling options."""

    scheme: str
    extrapolation: str
    macro_step: float | None
    order: tuple | None
    tolerance: float
    max_iterations: int

    @classmethod
    def default(cls):
        return cls("jacobi", "zoh", None, None, 1e-8, 20)

    @classmethod
    def checked(cls, scheme, extrapolation, macro_step, order, iteration_tolerance,
                max_iterations):
        if scheme not in SCHEMES:
            raise ConfigurationError(f"scheme {scheme!r} is not one of {', '.join(SCHEMES)}",
                                     name="scheme")
        if extrapolation is None:
            extrapolation = "linear" if scheme == "iterative" else "zoh"
        if extrapolation not in EXTRAPOLATIONS:
            raise ConfigurationError(f"extrapolation {extrapolation!r} is not one of "
                                     f"{', '.join(EXTRAPOLATIONS)}", name="extrapolation")
        if order is not None and scheme != "gauss-seidel":
            raise ConfigurationError(f"order is for the Gauss-Seidel scheme, not {scheme!r}",
                                     name="order")
        h = None if macro_step is None else _positive("macro_step", macro_step)
        tol = _positive("iteration_tolerance", iteration_tolerance)
        if not isinstance(max_iterations, int) or max_iterations < 1:
            raise ConfigurationError(f"max_iterations must be an integer >= 1, got "
                                     f"{max_iterations!r}", name="max_iterations")
        return cls(scheme, extrapolation, h,
                   None if order is None else tuple(str(o) for o in order), tol, max_iterations)


def _split(qualified, instances, what):
    """(instance, variable) of ``"instance.variable"``, or a ConfigurationError."""
    name, dot, var = str(qualified).partition(".")
    if not dot or not var:
        raise ConfigurationError(f"{what} {qualified!r} is not 'instance.variable'",
                                 name=str(qualified))
    if name not in instances:
        raise ConfigurationError(f"{what} {qualified!r} names unknown instance {name!r} "
                                 f"(instances: {', '.join(instances)})", name=str(qualified))
    return name, var


def _unit(info):
    return info.unit if info.unit not in (None, "", "1") else "1"


class _Topology:
    """The checked connections: who feeds what, the exchange stages, the stepping order."""

    def __init__(self, plants, connections):
        self.connections = list(connections)
        self.by_target = {}
        for c in self.connections:
            self._check(plants, c)
            if c.target in self.by_target:
                raise ConfigurationError(f"input {c.target!r} is fed twice: by "
                                         f"{self.by_target[c.target].source!r} and by "
                                         f"{c.source!r}", name=c.target)
            self.by_target[c.target] = c
        self.feedthrough = {c.source: self._input_dependencies(plants, c.source)
                            for c in self.connections}
        self.stages = self._stages()

    @staticmethod
    def _check(plants, c):
        infos = []
        for qualified, role in ((c.source, "output"), (c.target, "input")):
            inst, var = _split(qualified, plants, f"connection {c}:")
            info = plants[inst].variables.get(var)
            if info is None:
                raise ConfigurationError(f"connection {c}: {inst} ({plants[inst].model_name}) "
                                         f"has no variable {var!r}", name=qualified)
            if info.causality != role:
                raise ConfigurationError(f"connection {c}: {qualified!r} is {info.causality}, "
                                         f"not an {role} (a connection goes from an output to "
                                         f"an input)", name=qualified)
            if info.type != "Real":
                raise ConfigurationError(f"connection {c}: {qualified!r} is {info.type}; only "
                                         f"Real variables are connected", name=qualified)
            infos.append(info)
        if _unit(infos[0]) != _unit(infos[1]):
            raise ConfigurationError(f"connection {c}: units differ ({c.source} in "
                                     f"{_unit(infos[0])!r}, {c.target} in {_unit(infos[1])!r})",
                                     name=str(c))

    @staticmethod
    def _input_dependencies(plants, qualified):
        """The inputs (qualified) an output depends on directly (all, if undeclared)."""
        inst, var = qualified.split(".", 1)
        plant = plants[inst]
        inputs = set(plant.names("input"))
        for unknown in plant.model_description.outputs:
            if unknown.variable.name == var:
                deps = unknown.dependencies
                names = inputs if deps is None else {d.name for d in deps} & inputs
                return {f"{inst}.{n}" for n in sorted(names)}
        return {f"{inst}.{n}" for n in sorted(inputs)}   # pragma: no cover - outputs are listed

    def _stages(self):
        """Per connection its exchange stage; a feedthrough cycle is an algebraic loop."""
        stage, visiting = {}, []

        def visit(c):
            if c.source in stage:
                return stage[c.source]
            if c.source in visiting:
                loop = visiting[visiting.index(c.source):] + [c.source]
                raise ConfigurationError(
                    "the connections form an algebraic loop through direct feedthrough ("
                    + " -> ".join(loop) + "): no coupling scheme here can order it",
                    name=c.source)
            visiting.append(c.source)
            feeders = [self.by_target[u] for u in self.feedthrough[c.source] if u in self.by_target]
            stage[c.source] = 1 + max((visit(f) for f in feeders), default=-1)
            visiting.pop()
            return stage[c.source]

        return [visit(c) for c in self.connections]

    def derived_order(self, names):
        """Gauss–Seidel order: an instance whose state outputs feed another steps first."""
        after = {n: set() for n in names}           # instance -> instances that must precede
        why = {}
        for c in self.connections:
            a, b = c.source.split(".", 1)[0], c.target.split(".", 1)[0]
            if a != b and not self.feedthrough[c.source]:
                after[b].add(a)
                why.setdefault((a, b), str(c))
        order, placed = [], set()
        while len(order) < len(names):
            ready = [n for n in names if n not in placed and after[n] <= placed]
            if not ready:
                left = [n for n in names if n not in placed]
                pairs = [w for (a, b), w in why.items() if a in left and b in left]
                raise ConfigurationError(
                    f"Gauss-Seidel cannot order the instances {', '.join(left)}: each waits for "
                    f"another's state outputs ({'; '.join(pairs)}); give order=",
                    name=left[0])
            order.append(ready[0])
            placed.add(ready[0])
        return order


class _Vector:
    """A :class:`~servolab.sim.plant.RealVector` over qualified names of several instances."""

    def __init__(self, plants, names):
        self.names = tuple(names)
        self.values = np.zeros(len(self.names))
        groups = {}
        for i, q in enumerate(self.names):
            inst, var = q.split(".", 1)
            groups.setdefault(inst, ([], []))
            groups[inst][0].append(var)
            groups[inst][1].append(i)
        self._parts = [(plants[inst].real_vector(vars_), np.array(idx, dtype=int))
                       for inst, (vars_, idx) in groups.items()]
        self._single = len(self._parts) == 1 and np.array_equal(self._parts[0][1],
                                                                np.arange(len(self.names)))
        if self._single:
            self.values = self._parts[0][0].values

    def read(self):
        """Fill :attr:`values` from the instances and return it."""
        if self._single:
            return self._parts[0][0].read()
        for vector, idx in self._parts:
            self.values[idx] = vector.read()
        return self.values

    def write(self, values=None):
        """Send :attr:`values` (after copying `values` into it) to the instances."""
        if values is not None:
            self.values[:] = values
        if self._single:
            self._parts[0][0].write()
            return
        for vector, idx in self._parts:
            vector.write(self.values[idx])


class _Bonds:
    """The power bonds: their variables, and the energy each side exchanges."""

    def __init__(self, plants, power, topology):
        self.names = list(power)
        self.variables = []
        self._index = []
        roles = (("output", "A effort"), ("input", "A flow"), ("input", "B effort"),
                 ("output", "B flow"))
        for name, bond in power.items():
            for qualified, (causality, role) in zip(bond, roles):
                inst, var = _split(qualified, plants, f"power bond {name!r}:")
                info = plants[inst].variables.get(var)
                if info is None or info.type != "Real" or info.causality != causality:
                    raise ConfigurationError(f"power bond {name!r}: {qualified!r} ({role}) must "
                                             f"be a Real {causality} of {inst}", name=qualified)
                if causality == "input" and qualified not in topology.by_target:
                    raise ConfigurationError(f"power bond {name!r}: {qualified!r} ({role}) is "
                                             f"not a connected input", name=qualified)
            if bond[0].split(".")[0] != bond[1].split(".")[0] or \
                    bond[2].split(".")[0] != bond[3].split(".")[0]:
                raise ConfigurationError(f"power bond {name!r}: each side's two variables must "
                                         f"belong to one instance", name=name)
            self._index.append([self._position(q) for q in bond])
        self._index = np.array(self._index, dtype=int).reshape(-1, 4)
        self.vector = _Vector(plants, self.variables)
        self._own = {}
        for inst in plants:
            own = [k for k, q in enumerate(self.variables) if q.split(".", 1)[0] == inst]
            if own:
                self._own[inst] = (np.array(own, dtype=int),
                                   _Vector(plants, [self.variables[k] for k in own]))
        self.start = np.zeros(len(self.variables))
        self.energy = np.zeros((len(self.names), 2))
        self.rows = []

    def _position(self, qualified):
        if qualified not in self.variables:
            self.variables.append(qualified)
        return self.variables.index(qualified)

    def powers(self, values):
        """(P_A, P_B) per bond from the bond variables' values."""
        i = self._index
        return values[i[:, 0]] * values[i[:, 1]], values[i[:, 2]] * values[i[:, 3]]

    def read_start(self, instance=None):
        """Take the bond variables at the start of a step (of one instance's, or all)."""
        if not self.names:
            return
        if instance is None:
            self.start[:] = self.vector.read()
        elif instance in self._own:
            idx, vector = self._own[instance]
            self.start[idx] = vector.read()

    def end(self, t1, h, end=None):
        """The step's end (the bond variables now, or `end` read before): integrate both
        sides' power over the step and record the row."""
        if not self.names:
            return
        if end is None:
            end = self.vector.read()
        pa0, pb0 = self.powers(self.start)
        pa1, pb1 = self.powers(end)
        self.energy[:, 0] += 0.5 * h * (pa0 + pa1)
        self.energy[:, 1] += 0.5 * h * (pb0 + pb1)
        self.rows.append((t1, pa1, pb1, self.energy.copy()))

    def record(self):
        dtype = np.dtype([(n, np.float64) for n in ("time", "P_a", "P_b", "E_a", "E_b")])
        rows = np.zeros((len(self.rows), len(self.names), 5))
        for k, (t1, pa, pb, energy) in enumerate(self.rows):
            rows[k, :, 0], rows[k, :, 1], rows[k, :, 2] = t1, pa, pb
            rows[k, :, 3:] = energy
        return {name: np.ascontiguousarray(rows[:, j, :]).view(dtype).reshape(-1)
                for j, name in enumerate(self.names)}


class _SystemPlant:
    """The system as one plant for the master loop of ``cosimulate``: qualified variables,
    ``step_to`` by macro steps with the coupling scheme."""

    def __init__(self, system, coupling, macro_step=None):
        self.plants = {}
        try:
            for name, path in system.instances.items():
                self.plants[name] = Plant(path, instance_name=name)
            self._setup(system, coupling, macro_step)
        except BaseException:
            self.free()
            raise

    def _setup(self, system, coupling, macro_step):
        for name, values in system.start_values.items():
            for var in values:
                self.plants[name].info(var)
        self.system, self.coupling, self.h = system, coupling, macro_step
        self.topology = top = _Topology(self.plants, system.connections)
        self.model_name = f"system({', '.join(self.plants)})"
        self.variables = {}
        for inst, plant in self.plants.items():
            for var, info in plant.variables.items():
                q = f"{inst}.{var}"
                connected = q in top.by_target
                self.variables[q] = replace(info, name=q,
                                            causality="local" if connected else info.causality)
        self.order = self._order(coupling)
        self.bonds = _Bonds(self.plants, system.power, top)
        self._vectors()
        self.time = 0.0
        self._initialized = False

    def _order(self, coupling):
        names = list(self.plants)
        if coupling.scheme != "gauss-seidel":
            return names
        if coupling.order is None:
            return self.topology.derived_order(names)
        if sorted(coupling.order) != sorted(names):
            raise ConfigurationError(f"order {list(coupling.order)} must name every instance "
                                     f"once ({', '.join(names)})", name="order")
        return list(coupling.order)

    def _vectors(self):
        conns, stages = self.topology.connections, self.topology.stages
        self.n = len(conns)
        self._stages = []
        for s in sorted(set(stages)):
            idx = np.array([i for i, st in enumerate(stages) if st == s], dtype=int)
            self._stages.append((idx, _Vector(self.plants, [conns[i].source for i in idx]),
                                 _Vector(self.plants, [conns[i].target for i in idx])))
        self._inputs, self._outputs = {}, {}
        for inst in self.plants:
            into = np.array([i for i, c in enumerate(conns)
                             if c.target.split(".", 1)[0] == inst], dtype=int)
            out = np.array([i for i, c in enumerate(conns)
                            if c.source.split(".", 1)[0] == inst], dtype=int)
            self._inputs[inst] = (into, _Vector(self.plants, [conns[i].target for i in into]))
            self._outputs[inst] = (out, _Vector(self.plants, [conns[i].source for i in out]))
        self._from = {inst: np.array([c.source.split(".", 1)[0] for c in conns])
                      for inst in self.plants}

    # ---- the Plant interface the master loop uses -----------------------------------

    def names(self, causality, type=None):
        """Qualified names of a causality (and type), instance by instance."""
        return [q for q, v in self.variables.items()
                if v.causality == causality and (type is None or v.type == type)]

    def info(self, name):
        """The VariableInfo of a qualified name."""
        try:
            return self.variables[name]
        except KeyError:
            raise ConfigurationError(f"unknown variable {name!r} (not in {self.model_name})",
                                     name=name) from None

    def real_vector(self, names):
        """A vector over qualified Real variables."""
        for q in names:
            self.info(q)
        return _Vector(self.plants, names)

    def _target(self, name):
        self.info(name)
        inst, var = name.split(".", 1)
        return self.plants[inst], var

    def get_value(self, name):
        """Current value of a qualified variable."""
        plant, var = self._target(name)
        return plant.get_value(var)

    def typed(self, name, value):
        """`value` converted to the type of a qualified variable."""
        plant, var = self._target(name)
        return plant.typed(var, value)

    def set(self, name, value):
        """Set a qualified variable."""
        plant, var = self._target(name)
        plant.set(var, value)

    @property
    def log(self):
        """The instances' log messages, each prefixed with the instance name."""
        return [f"{inst}: {m}" for inst, p in self.plants.items() for m in p.log]

    def initialize(self, start_values=None, *, tolerance=None):
        """Initialize every instance (system and run start values), then exchange."""
        values = {inst: dict(v) for inst, v in self.system.start_values.items()}
        for q, value in (start_values or {}).items():
            inst, var = _split(q, self.plants, "start value")
            self.plants[inst].info(var)
            values.setdefault(inst, {})[var] = value
        for inst, plant in self.plants.items():
            plant.initialize(values.get(inst), tolerance=tolerance)
        self.time = self.t0 = 0.0
        self.t_prev = None
        self.v0 = self._exchange()
        self.v_prev = self.v0.copy()
        self.scale = np.abs(self.v0)
        self.steps = 0
        self.iterations = []
        self.unconverged = 0
        self._initialized = True

    def free(self):
        """Free every instance."""
        for plant in self.plants.values():
            plant.free()

    # ---- coupling ------------------------------------------------------------------

    def _exchange(self):
        """The consistent exchange at a communication point, stage by stage."""
        v = np.empty(self.n)
        for idx, sources, targets in self._stages:
            values = sources.read()
            targets.write(values)
            v[idx] = values
        return v

    def step_to(self, t):
        """Macro steps from :attr:`time` to `t`, exchanging at every multiple of h."""
        h = self.h
        while self.time < t:
            j = math.floor(self.time / h + _MERGE_REL) + 1
            t1 = j * h
            if t1 >= t - _MERGE_REL * h:
                t1 = t
            self._macro_step(t1)

    def _extrapolated(self, H, fraction):
        """The exchanged values extrapolated to t0 + fraction·H (linear), or held (zoh)."""
        if self.coupling.extrapolation == "zoh" or self.t_prev is None:
            return self.v0
        slope = (self.v0 - self.v_prev) / (self.t0 - self.t_prev)
        return self.v0 + slope * (fraction * H)

    def _set_inputs(self, inst, values):
        idx, vector = self._inputs[inst]
        if idx.size:
            vector.write(values[idx])
        self.bonds.read_start(inst)

    def _macro_step(self, t1):
        t0, H = self.t0, t1 - self.t0
        scheme = self.coupling.scheme
        if scheme == "gauss-seidel":
            self._gauss_seidel(t1, H)
            v1, taken = self._exchange(), 1
        elif scheme == "iterative" and self.n:
            v1, taken = self._iterate(t1, H)
        else:
            held = self._extrapolated(H, 0.5)
            for inst in self.plants:
                if held is self.v0:     # held at t0: the exchange has set them already
                    self.bonds.read_start(inst)
                else:
                    self._set_inputs(inst, held)
            for plant in self.plants.values():
                plant.step_to(t1)
            self.bonds.end(t1, H)
            v1, taken = self._exchange(), 1
        self.iterations.append(taken)
        self.t_prev, self.v_prev = t0, self.v0
        self.t0, self.v0, self.time = t1, v1, t1
        self.scale = np.maximum(self.scale, np.abs(v1))
        self.steps += 1

    def _gauss_seidel(self, t1, H):
        held = self._extrapolated(H, 0.5).copy()
        ahead = self.v0.copy()                  # values at t1 of the instances stepped
        done = np.zeros(self.n, dtype=bool)
        linear = self.coupling.extrapolation == "linear"
        for inst in self.order:
            values = held.copy()
            values[done] = 0.5 * (self.v0[done] + ahead[done]) if linear else ahead[done]
            self._set_inputs(inst, values)
            self.plants[inst].step_to(t1)
            idx, vector = self._outputs[inst]
            if idx.size:
                ahead[idx] = vector.read()
                done[idx] = True
        self.bonds.end(t1, H)

    def _iterate(self, t1, H):
        """Repeat the step with the values at t1 exchanged, until they converge."""
        states = [(p, p.get_fmu_state()) for p in self.plants.values()]
        try:
            guess = self._extrapolated(H, 1.0)
            linear = self.coupling.extrapolation == "linear"
            for taken in range(1, self.coupling.max_iterations + 1):
                held = 0.5 * (self.v0 + guess) if linear else guess
                for inst in self.plants:
                    self._set_inputs(inst, held)
                for plant in self.plants.values():
                    plant.step_to(t1)
                end = self.bonds.vector.read().copy() if self.bonds.names else None
                v1 = self._exchange()
                limit = self.coupling.tolerance * np.maximum(self.scale, np.abs(v1)) + 1e-12
                if np.all(np.abs(v1 - guess) <= limit):
                    break
                if taken == self.coupling.max_iterations:
                    self.unconverged += 1
                    break
                for plant, state in states:
                    plant.set_fmu_state(state)
                guess = v1
            self.bonds.end(t1, H, end)
            return v1, taken
        finally:
            for plant, state in states:
                plant.free_fmu_state(state)

    def record(self):
        """The coupling's record for :class:`SystemResult`."""
        return {"scheme": self.coupling.scheme, "extrapolation": self.coupling.extrapolation,
                "macro_step": self.h, "order": self.order, "steps": self.steps,
                "iterations": np.array(self.iterations, dtype=int),
                "unconverged": self.unconverged, "interfaces": self.bonds.record()}


def cosimulate_system(system: System, controller: Any, stop_time: float = 0.5,
                      start_values: Mapping[str, Any] | None = None, sensors: Sequence = (),
                      delay: float = 0.0, output_interval: float | None = None, *,
                      tolerance: float | None = None, macro_step: float | None = None,
                      scheme: str = "jacobi", extrapolation: str | None = None,
                      order: Sequence[str] | None = None, iteration_tolerance: float = 1e-8,
                      max_iterations: int = 20) -> SystemResult:
    """Run a sampled digital controller against a :class:`System` of Co-Simulation FMUs.

    The timing of sampling, commands and output points is that of
    :func:`~servolab.sim.cosim.cosimulate` (the same loop runs); the coupling is
    described in the module docstring.  A system of one instance gives results
    bit-identical to ``cosimulate`` on its FMU (the columns named ``instance.name``).

    Parameters
    ----------
    system : System
        The instances and connections.
    controller : object
        ``sample_period`` and ``controller(t, y) -> {input: value}``; ``y`` has every
        Real output of every instance, ``"instance.output"``; it commands unconnected
        inputs ``"instance.input"``.
    stop_time : float
        End of the run [s].
    start_values : dict, optional
        Qualified start values (``{"drive1.R": 1.2}``), on top of the system's own.
    sensors : sequence of Sensor
        Observing qualified Real variables.
    delay : float
        Computation delay [s], ``0 <= delay <= sample_period``.
    output_interval : float, optional
        Spacing of the trace, at least `macro_step` when the system has connections
        (output points are communication points); default ``max(sample_period / 10,
        macro_step)``, without connections ``sample_period / 10`` as ``cosimulate``.
    tolerance : float, optional
        Relative tolerance of every instance's integrator.
    macro_step : float, optional
        h, the exchange interval [s], ``0 < h <= sample_period``; default the sample
        period.
    scheme : {"jacobi", "gauss-seidel", "iterative"}
        The coupling scheme.
    extrapolation : {"zoh", "linear"}, optional
        Of the exchanged values over a macro step; default ``"zoh"``, ``"linear"`` for
        the iterative scheme.
    order : sequence of str, optional
        Gauss–Seidel stepping order (every instance once); default derived.
    iteration_tolerance : float
        Iterative scheme: relative change of the exchanged values that ends the
        iteration.
    max_iterations : int
        Iterative scheme: most repetitions of a macro step (then it is accepted and
        counted in ``unconverged``).

    Returns
    -------
    SystemResult

    Raises
    ------
    ConfigurationError
        Before any FMU is stepped: bad settings (as ``cosimulate``), a macro step
        longer than the sample period, an unknown scheme; a connection naming an
        unknown instance or variable, an output connected to an output (or an input
        to an input), an input fed twice, units that differ across a connection, an
        algebraic loop, an order Gauss–Seidel cannot derive; each naming the item.
    ControllerError, FMUError
        As ``cosimulate``.
    """
    settings = _Settings(controller, stop_time, delay, output_interval, tolerance)
    coupling = _Coupling.checked(scheme, extrapolation, macro_step, order, iteration_tolerance,
                                 max_iterations)
    h = settings.sample_period if coupling.macro_step is None else coupling.macro_step
    if h > settings.sample_period * (1 + 1e-12):
        raise ConfigurationError(f"macro_step {h:g} s is longer than the sample period "
                                 f"{settings.sample_period:g} s", name="macro_step")
    if settings.stop_time / h > 1e8:
        raise ConfigurationError(f"macro_step {h:g} s gives more than 1e8 macro steps up to "
                                 f"stop_time {settings.stop_time:g} s", name="macro_step")
    if not isinstance(system, System):
        raise ConfigurationError(f"system must be a System, got {type(system).__name__}",
                                 name="system")
    if system.connections:
        if output_interval is None:
            settings = _Settings(controller, stop_time, delay,
                                 max(settings.sample_period / 10, h), tolerance)
        elif settings.output_interval < h * (1 - 1e-9):
            raise ConfigurationError(
                f"output_interval {settings.output_interval:g} s is shorter than macro_step "
                f"{h:g} s: every output point is a communication point, so it would shorten "
                f"the macro step", name="output_interval")
    plant = _SystemPlant(system, coupling, h)
    try:
        result = _run(plant, controller, settings, list(sensors), start_values)
    finally:
        plant.free()
    if plant.steps == 0 and settings.stop_time > 0:  # pragma: no cover - the grid steps
        raise CosimulationError("internal error: no macro step taken", time=0.0)
    return SystemResult(result, plant.record())

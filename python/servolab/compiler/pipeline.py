"""The back-end pipeline: flat model -> causal model ready for C generation.

Stages (each in its own module): parameter ordering (here), alias
elimination (:mod:`.alias`), index reduction (:mod:`.index_reduction`),
matching, BLT and block solution (:mod:`.structure`, :mod:`.causalize`),
then the FMI view of the variables and their dependencies.
"""

from dataclasses import dataclass, field

import sympy

from ..errors import ModelError
from .alias import eliminate_aliases
from .causalize import Assignment, LinearSystem, NonlinearSystem, causalize
from .flatmodel import TIME, Assertion, Relation, SourceLocation, WhenAssignment
from .index_reduction import reduce_index
from .simplify import simplify_linear_systems

#: One evaluation step of a compiled model.
Step = Assignment | LinearSystem | NonlinearSystem

__all__ = ["ScalarVariable", "CompiledModel", "compile_flat_model"]


@dataclass
class ScalarVariable:
    """A variable as the FMU exposes it (value reference = position in ``r``).

    Attributes
    ----------
    vr : int
        Value reference.
    name : str
        Modelica name.
    symbol : sympy.Symbol
        The symbol of the flat model.
    type : str
        ``'Real'``, ``'Integer'`` or ``'Boolean'``.
    causality, variability : str
        As in modelDescription.xml.
    initial : str or None
        ``'exact'``, ``'calculated'`` or None (the attribute is not allowed).
    start : float or None
        Start value (also the internal initial guess of calculated ones).
    unit : str or None
        The unit.
    description : str
        Description string.
    derivative_of : int or None
        For a derivative, the value reference of its state.
    min, max : float or None
        Bounds (checked for parameters).
    location : SourceLocation or None
        The declaration.
    """

    vr: int
    name: str
    symbol: sympy.Symbol
    type: str
    causality: str          # parameter, calculatedParameter, input, output, local
    variability: str        # fixed, continuous, discrete
    initial: str | None     # exact, calculated or None (not allowed)
    start: float | None = None
    unit: str | None = None
    description: str = ""
    derivative_of: int | None = None  # vr of the state, for derivatives
    min: float | None = None
    max: float | None = None
    location: SourceLocation | None = None


@dataclass
class CompiledModel:
    """Everything the C generator and the modelDescription writer need.

    Attributes
    ----------
    name, identifier, description : str
        Qualified model name, FMI model identifier, description string.
    experiment : dict
        DefaultExperiment attributes and the solver choice.
    variables : list of ScalarVariable
        By value reference.
    parameter_steps : list of (sympy.Symbol, sympy.Expr)
        Calculated parameters and parameter-bound start values, in order.
    states, derivatives : list of ScalarVariable
        The states and their derivatives, in the same order.
    steps : list of Assignment, LinearSystem or NonlinearSystem
        The evaluation, in BLT order.
    alias_steps : list of Assignment
        Alias assignments run after the steps.
    relations : list of Relation
        The event-generating relations.
    when_assignments : list of WhenAssignment
        When-clause assignments.
    pre_of : dict
        pre(x) symbol -> x symbol.
    assertions : list of Assertion
        The assert() calls.
    fixed_checks : list of (sympy.Symbol, sympy.Expr)
        Fixed start values that are not states' (checked at initialization).
    dependencies : dict
        vr -> sorted vrs of the states and inputs an output or derivative depends on.
    initial_dependencies : dict
        vr -> sorted vrs an initial unknown depends on.
    source_files : list of str
        The files compiled, as the front-end read them (not written into the FMU).
    """

    name: str
    identifier: str
    description: str
    experiment: dict[str, float | str]
    variables: list[ScalarVariable]
    #: (symbol, expr) computed from parameters, in order
    parameter_steps: list[tuple[sympy.Symbol, sympy.Expr]]
    states: list[ScalarVariable]
    derivatives: list[ScalarVariable]
    #: evaluation steps: Assignment, LinearSystem, NonlinearSystem
    steps: list[Step]
    #: alias assignments run after the steps
    alias_steps: list[Assignment]
    relations: list[Relation]
    #: when-clause assignments (FlatModel.when_assignments) and pre(x) -> x
    when_assignments: list[WhenAssignment] = field(default_factory=list)
    pre_of: dict[sympy.Symbol, sympy.Symbol] = field(default_factory=dict)
    assertions: list[Assertion] = field(default_factory=list)
    #: (symbol, start expression) of fixed start values that are not states' (checked at init)
    fixed_checks: list[tuple[sympy.Symbol, sympy.Expr]] = field(default_factory=list)
    #: vr -> sorted vrs of states/inputs an output or derivative depends on
    dependencies: dict[int, list[int]] = field(default_factory=dict)
    #: vr -> sorted vrs of inputs and exact parameters/states an initial unknown depends on
    initial_dependencies: dict[int, list[int]] = field(default_factory=dict)
    #: the files the model was compiled from, as the front-end read them (not written into the FMU)
    source_files: list[str] = field(default_factory=list)


def _number(expr):
    try:
        if expr is sympy.true:
            return 1.0
        if expr is sympy.false:
            return 0.0
        if expr is not None and expr.is_number:
            return float(expr)
    except (TypeError, ValueError):
        pass
    return None


def _order_parameters(params, location_of):
    """Topologically order parameter expressions (symbol -> expr)."""
    ordered, done, visiting = [], set(), []

    def visit(sym):
        if sym in done:
            return
        if sym in visiting:
            cycle = visiting[visiting.index(sym):] + [sym]
            raise ModelError("parameters defined in a cycle: " + " -> ".join(s.name for s in cycle),
                             location_of.get(sym))
        visiting.append(sym)
        for dep in sorted(params[sym].free_symbols, key=lambda s: s.name):
            if dep in params:
                visit(dep)
        visiting.pop()
        done.add(sym)
        ordered.append((sym, params[sym]))

    for sym in params:
        visit(sym)
    return ordered


def compile_flat_model(flat, identifier):
    """Run the back-end on `flat`.

    Long because it is the one place that lays out the FMI variables (parameters,
    inputs, states, derivatives, discrete, pre and algebraic variables) in their
    value-reference order from the results of the passes.

    Parameters
    ----------
    flat : FlatModel
    identifier : str
        FMI model identifier (a C identifier).

    Returns
    -------
    CompiledModel
    """
    location_of = {v.symbol: v.location for v in flat.variables}
    variables = {v.symbol: v for v in flat.variables}

    # constants are substituted; parameters stay symbolic (settable at run time)
    constants = {v.symbol: v.binding if v.binding is not None else v.start
                 for v in flat.variables if v.kind == "constant"}
    for _ in range(len(constants)):
        constants = {s: e.xreplace(constants) for s, e in constants.items()}
    if constants:
        for eq in flat.equations:
            eq.residual = eq.residual.xreplace(constants)
        for v in flat.variables:
            for attr in ("binding", "start"):
                if getattr(v, attr) is not None:
                    setattr(v, attr, getattr(v, attr).xreplace(constants))
        for rel in flat.relations:
            rel.lhs, rel.rhs = rel.lhs.xreplace(constants), rel.rhs.xreplace(constants)
        for a in flat.assertions:
            a.condition = a.condition.xreplace(constants)

    params = [v for v in flat.variables if v.kind == "parameter"]
    param_syms = {v.symbol for v in params}
    for v in params:
        if v.binding is None and v.start is None:
            raise ModelError(f"parameter '{v.name}' has neither a value nor a start value", v.location)
    calculated = {v.symbol: v.binding for v in params
                  if v.binding is not None and _number(v.binding) is None}
    for s, e in calculated.items():
        bad = sorted((x for x in e.free_symbols if x not in param_syms), key=str)
        if bad:
            raise ModelError(f"binding of parameter '{s}' uses non-parameter '{bad[0]}'", location_of.get(s))
    known = set(param_syms) | {TIME}
    # discrete variables assigned in when-clauses, and pre() values, are
    # constant between events: known to the continuous equations
    when_targets = list(dict.fromkeys(w.target for w in flat.when_assignments))
    held = set(when_targets) | set(flat.pre_of)

    aliases = eliminate_aliases(flat, known | held)
    alias_syms = {v.symbol for v, _ in aliases}

    relation_syms = {r.symbol for r in flat.relations}
    discrete = {v.symbol for v in flat.variables if v.kind == "discrete"} | held
    unknowns = [v.symbol for v in flat.variables
                if v.kind in ("continuous", "discrete") and v.symbol not in alias_syms and v.symbol not in held]
    used = {s for e in flat.equations for s in e.residual.free_symbols}
    derivative_of = {d: x for d, x in flat.derivative_of.items() if d in used}

    def keep_score(sym):
        v = variables.get(sym)
        if v is None:
            return (0, 0, 0, 0)
        return ({"always": 3, "prefer": 2, "default": 1, "avoid": 0, "never": -1}.get(v.state_select, 1),
                1, v.top_level, -v.name.count("."))

    reduced = reduce_index(flat.equations, unknowns, derivative_of,
                           known | relation_syms | discrete, keep_score,
                           velocities=_velocities(flat.equations, variables, derivative_of))
    steps = simplify_linear_systems(causalize(reduced.equations, reduced.unknowns))

    # ---- FMI variables -------------------------------------------------
    fmi_vars = []
    by_symbol = {}

    def add(sym, name, vtype, causality, variability, initial, start, source=None, derivative_of=None):
        sv = ScalarVariable(len(fmi_vars), name, sym, vtype, causality, variability, initial, start,
                            derivative_of=derivative_of)
        if source is not None:
            sv.unit, sv.description, sv.location = source.unit, source.description, source.location
            sv.min, sv.max = source.min, source.max
        fmi_vars.append(sv)
        by_symbol[sym] = sv
        return sv

    parameter_steps = []
    state_set = set(reduced.states)
    for v in params:
        if v.symbol in calculated:
            add(v.symbol, v.name, v.type, "calculatedParameter", "fixed", "calculated", None, v)
        else:
            value = v.binding if v.binding is not None else v.start
            start = _number(value)
            if start is None:
                raise ModelError(f"start value of parameter '{v.name}' must be a number or use only parameters",
                                 v.location)
            add(v.symbol, v.name, v.type, "parameter", "fixed", "exact", start, v)
    for v in flat.variables:
        if v.kind == "input":
            add(v.symbol, v.name, v.type, "input", "continuous" if v.type == "Real" else "discrete", None,
                _number(v.start) if v.start is not None else 0.0, v)
    derivative_vrs = []
    start_exprs = {}
    for x in reduced.states:
        v = variables[x]
        start = _number(v.start) if v.start is not None else 0.0
        if start is None:
            if not v.start.free_symbols <= param_syms:
                raise ModelError(f"start value of '{v.name}' must use only parameters", v.location)
            start_exprs[x] = v.start
            sv = add(x, v.name, v.type, "output" if v.causality == "output" else "local", "continuous",
                     "calculated", None, v)
        else:
            sv = add(x, v.name, v.type, "output" if v.causality == "output" else "local", "continuous",
                     "exact", start, v)
    for x in reduced.states:
        d = reduced.derivative[x]
        dv = add(d, d.name, "Real", "local", "continuous", "calculated", None, derivative_of=by_symbol[x].vr)
        dv.description = f"time derivative of {x.name}"
        derivative_vrs.append(dv)
    for v in flat.variables:
        if v.symbol in held:
            start = _number(v.start) if v.start is not None else 0.0
            if start is None:
                raise ModelError(f"start value of discrete '{v.name}' must be a number", v.location)
            add(v.symbol, v.name, v.type, "output" if v.causality == "output" and v.top_level else "local",
                "discrete", "exact", start, v)
    for pre, x in flat.pre_of.items():
        if x not in held:
            raise ModelError(f"pre({x.name}) of a variable that no when-equation assigns is not supported",
                             location_of.get(x))
        sv = add(pre, pre.name, by_symbol[x].type, "local", "discrete", "exact", by_symbol[x].start)
        sv.description = f"value of {x.name} before the current event iteration step"
    for v in flat.variables:
        if v.kind in ("continuous", "discrete") and v.symbol not in state_set and v.symbol not in held:
            causality = "output" if v.causality == "output" and v.top_level else "local"
            add(v.symbol, v.name, v.type, causality, "continuous" if v.kind == "continuous" else "discrete",
                "calculated", _number(v.start) if v.start is not None else None, v)
    for s in reduced.unknowns:
        if s not in by_symbol:
            add(s, s.name, "Real", "local", "continuous", "calculated", 0.0)
    # outputs' initial guesses are internal only: FMI forbids start on calculated variables
    parameter_steps = _order_parameters({**calculated, **start_exprs}, location_of)

    alias_steps = [Assignment(v.symbol, e, v.location) for v, e in aliases]
    # aliases may refer to other aliases computed later: order them
    alias_steps = _order_aliases(alias_steps)

    fixed_checks = [(v.symbol, v.start) for v in flat.variables
                     if v.kind == "continuous" and v.fixed and v.start is not None and v.symbol not in state_set]

    model = CompiledModel(
        name=flat.name, identifier=identifier, description=flat.description,
        experiment=dict(flat.experiment), variables=fmi_vars, parameter_steps=parameter_steps,
        states=[by_symbol[x] for x in reduced.states], derivatives=derivative_vrs,
        steps=steps, alias_steps=alias_steps, relations=flat.relations, fixed_checks=fixed_checks,
        when_assignments=list(flat.when_assignments), pre_of=dict(flat.pre_of),
        # an assert the front-end evaluated to true at translation checks nothing
        assertions=[a for a in flat.assertions if a.condition is not sympy.true],
        source_files=list(flat.source_files))
    _dependencies(model)
    return model


def _order_aliases(steps):
    targets = {s.target: s for s in steps}
    ordered = _order_parameters({s.target: s.expr for s in steps}, {})
    return [targets[sym] for sym, _ in ordered]


def _step_targets(step):
    if isinstance(step, Assignment):
        return [step.target]
    return list(step.unknowns)


def _step_symbols(step):
    if isinstance(step, Assignment):
        exprs = [step.expr]
    elif isinstance(step, LinearSystem):
        exprs = [e for row in step.matrix for e in row] + list(step.rhs)
    else:
        exprs = list(step.residuals)
    out = set()
    for e in exprs:
        out |= e.free_symbols
    return out


def _dependencies(model):
    """Fill ModelStructure dependencies by propagating through the steps."""
    rel_inputs = {r.symbol: (r.lhs.free_symbols | r.rhs.free_symbols) for r in model.relations}

    def propagate(base):
        deps = dict(base)
        for step in list(model.steps) + list(model.alias_steps):
            acc = set()
            for s in _step_symbols(step):
                if s in rel_inputs:
                    # a relation's value changes only at events, but it is computed from these
                    for t in rel_inputs[s]:
                        acc |= deps.get(t, set())
                acc |= deps.get(s, set())
            for t in _step_targets(step):
                deps[t] = set(acc)
        return deps

    continuous_base = {v.symbol: {v.vr} for v in model.variables
                       if v.symbol in {s.symbol for s in model.states} or v.causality == "input"}
    deps = propagate(continuous_base)
    for v in model.variables:
        if v.causality == "output" or v.derivative_of is not None:
            if v.initial == "exact" and v.derivative_of is None:
                continue  # a state that is an output depends only on itself
            model.dependencies[v.vr] = sorted(deps.get(v.symbol, set()))

    initial_base = {v.symbol: {v.vr} for v in model.variables
                    if v.causality == "input" or v.initial == "exact"}
    param_deps = {}
    for sym, expr in model.parameter_steps:
        acc = set()
        for s in expr.free_symbols:
            acc |= initial_base.get(s, set()) | param_deps.get(s, set())
        param_deps[sym] = acc
    base = dict(initial_base)
    base.update(param_deps)
    ideps = propagate(base)
    state_symbols = {s.symbol for s in model.states}
    for v in model.variables:
        if v.causality == "calculatedParameter" or (v.initial == "calculated" and v.symbol in state_symbols):
            model.initial_dependencies[v.vr] = sorted(param_deps.get(v.symbol, set()))
        elif (v.causality == "output" and v.initial != "exact") or v.derivative_of is not None:
            model.initial_dependencies[v.vr] = sorted(ideps.get(v.symbol, set()))


def _velocities(equations, variables, derivative_of):
    """{der(x): v} for equations ``v = der(x)`` whose v has an explicit stateSelect.

    Index reduction then treats v as the derivative of x, so the states it keeps are
    the variables the model marked (a Revolute's phi and w), not x and der(x).
    """
    out = {}
    for eq in equations:
        syms = eq.residual.free_symbols
        d = next((s for s in syms if s in derivative_of), None)
        v = next((variables[s] for s in syms if s in variables and s is not d), None)
        if len(syms) != 2 or d is None or v is None or v.state_select == "default":
            continue
        if sympy.expand(eq.residual + sympy.diff(eq.residual, d) * (v.symbol - d)) == 0 and \
                sympy.diff(eq.residual, d) in (1, -1):
            out[d] = v.symbol
    return out

"""C code generation: a :class:`~servolab.compiler.pipeline.CompiledModel` -> ``config.h`` + ``model.c``.

The generated files implement ``runtime/model.h``; everything else in the
FMU is the fixed runtime.  Model names only ever reach the C code as escaped
string literals; symbols are printed as ``V(<value reference>)``.
"""

import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import sympy
from sympy.core.sorting import default_sort_key
from sympy.printing.c import C99CodePrinter
from sympy.printing.precedence import precedence

from ..errors import UnsupportedError
from .causalize import Assignment, LinearSystem, NonlinearSystem
from .flatmodel import TIME
from .model_description import log_categories_c
from .symbolic import diff

__all__ = ["generate_config_h", "generate_model_c", "evaluation_plan", "EvaluationPlan", "split_evaluation",
           "c_string", "c_comment", "when_triggers", "affine_between_events", "jacobian_rows",
           "time_relations", "TimeInstant", "mode_symbols", "time_invariant", "SOLVER_METHODS"]

#: The solvers of the runtime's co-simulation, defined here only: annotation
#: name (``__servolab(solver="rosenbrock")``) and the C macro of its id, which
#: is its position.  ``config.h`` gets the macros (runtime/solver.h, solver.c).
_SOLVER_TABLE = (
    ("dopri5", "SL_METHOD_DOPRI5"),
    ("rosenbrock", "SL_METHOD_RODAS4"),
    ("exponential", "SL_METHOD_EXPONENTIAL"),
)

#: Solver annotation name -> method id (SL_SOLVER_METHOD in config.h).
SOLVER_METHODS = {name: k for k, (name, _) in enumerate(_SOLVER_TABLE)}
_MAX_WHEN_ROUNDS = 50

_TYPE_CODE = {"Real": "SL_REAL", "Integer": "SL_INTEGER", "Boolean": "SL_BOOLEAN"}
_CAUSALITY_CODE = {"parameter": "SL_PARAMETER", "calculatedParameter": "SL_CALCULATED", "input": "SL_INPUT",
                   "output": "SL_OUTPUT", "local": "SL_LOCAL"}


def c_string(text):
    """`text` as a C string literal.

    Parameters
    ----------
    text : str
        Any text, e.g. a Modelica name or an assertion message.

    Returns
    -------
    str
        The literal with its quotes: printable ASCII is kept, ``"`` and ``\\``
        are escaped, everything else (and ``?``, against trigraphs) becomes
        octal escapes of its UTF-8 bytes.
    """
    out = []
    for ch in str(text):
        if ch in '"\\':
            out.append("\\" + ch)
        elif " " <= ch <= "~" and ch != "?":  # '?' would risk trigraphs
            out.append(ch)
        else:
            out.extend(f"\\{b:03o}" for b in ch.encode("utf-8"))
    return '"' + "".join(out) + '"'


def c_comment(text, limit=160):
    """`text` made safe as the inside of a C block comment.

    Printable ASCII is kept, except that ``*/`` and ``/*`` are broken up by a
    space and ``?`` and ``\\`` (trigraphs, line splices) are escaped like
    every other character, as ``\\xNN`` per UTF-8 byte.  Newlines are escaped
    too, so the comment stays on one line.

    Parameters
    ----------
    text : str
        Any text, e.g. a Modelica name.
    limit : int
        Longer texts are cut to this many characters, ending in ``...``.

    Returns
    -------
    str
        Text that cannot end or nest the comment it is placed in.
    """
    text = str(text)
    if len(text) > limit:
        text = text[:limit - 3] + "..."
    out = []
    for ch in text:
        if " " <= ch <= "~" and ch not in "?\\":
            out.append(ch)
        else:
            out.extend(f"\\x{b:02x}" for b in ch.encode("utf-8"))
    safe = "".join(out)
    while "*/" in safe or "/*" in safe:
        safe = safe.replace("*/", "* /").replace("/*", "/ *")
    return safe


def _c_double(x):
    """A double as a C constant expression (also usable in static initializers)."""
    x = float(x)
    if math.isnan(x):
        return "NAN"
    if math.isinf(x):
        return "HUGE_VAL" if x > 0 else "(-HUGE_VAL)"
    return repr(x)


class _Printer(C99CodePrinter):
    """Prints model symbols as accesses to the variable array."""

    def __init__(self, names):
        super().__init__({"strict": False})
        self._names = names

    def _print_Symbol(self, expr):
        try:
            return self._names[expr]
        except KeyError:
            raise KeyError(f"symbol '{expr}' has no storage") from None

    def _print_Or(self, expr):
        # sympy leaves `a && b || c` to C's precedence; spell it out (and keep -Wparentheses quiet)
        prec = precedence(expr)
        return " || ".join(f"({self._print(a)})" if isinstance(a, sympy.And) else self.parenthesize(a, prec)
                           for a in sorted(expr.args, key=default_sort_key))

    def _print_Heaviside(self, expr):
        return f"(({self._print(expr.args[0])}) > 0 ? 1.0 : 0.0)"

    def _print_BooleanTrue(self, expr):
        return "1"

    def _print_BooleanFalse(self, expr):
        return "0"

    def _print_Integer(self, expr):
        # doubles everywhere: keep integer division out of the C code
        return f"{int(expr)}.0" if abs(int(expr)) < 2**53 else repr(float(expr))

    def _print_Piecewise(self, expr):
        parts = []
        for value, cond in expr.args[:-1]:
            parts.append(f"({self._print(cond)}) ? ({self._print(value)}) : ")
        last_value, last_cond = expr.args[-1]
        if last_cond is not sympy.true:
            # sympy only drops the final True when a condition is exhaustive; keep C total
            parts.append(f"({self._print(last_cond)}) ? ({self._print(last_value)}) : (NAN)")
        else:
            parts.append(f"({self._print(last_value)})")
        return "(" + "".join(parts) + ")"


def generate_config_h(model, guid, plan=None):
    """The per-model ``config.h``.

    Parameters
    ----------
    model : CompiledModel
    guid : str
        The instantiation token (:func:`servolab.compiler.packaging.generate_sources`).
    plan : EvaluationPlan, optional
        :func:`evaluation_plan` of `model`, when the caller has it (computed here otherwise).

    Returns
    -------
    str
        Sizes, the solver chosen by the model's annotation, the solver ids
        and the log categories (the C side of :data:`SOLVER_METHODS` and
        :data:`~servolab.compiler.model_description.LOG_CATEGORIES`).

    Raises
    ------
    UnsupportedError
        For an unknown solver.
    """
    tol = model.experiment.get("Tolerance")
    plan = plan or evaluation_plan(model)
    lines = [
        "/* Generated by servolab; do not edit. */",
        "#ifndef SERVOLAB_CONFIG_H",
        "#define SERVOLAB_CONFIG_H",
        f"#define MODEL_IDENTIFIER {model.identifier}",
        f"#define MODEL_NAME {c_string(model.name)}",
        f"#define INSTANTIATION_TOKEN {c_string(guid)}",
        f"#define NR {len(model.variables)}",
        f"#define NX {len(model.states)}",
        f"#define NZ {len(model.relations)}",
        f"#define NZS {sum(instant is None for instant in plan.instants)}  /* state events */",
        f"#define NW {len(when_triggers(model))}",
        f"#define NA {len(model.assertions)}",
        f"#define NH {len(plan.held.values)}",
        *_cache_defines(model, plan.held.solved),
    ]
    if tol:
        lines.append(f"#define DEFAULT_TOLERANCE {float(tol)!r}")
    method = SOLVER_METHODS.get(model.experiment.get("solver", "dopri5"))
    if method is None:
        raise UnsupportedError(f"unknown solver '{model.experiment['solver']}' in the __servolab annotation; "
                               f"choose one of {', '.join(SOLVER_METHODS)}")
    affine = affine_between_events(model)
    lines.append("/* solver methods (servolab.compiler.codegen.SOLVER_METHODS) */")
    lines += [f"#define {macro} {k}" for k, (_, macro) in enumerate(_SOLVER_TABLE)]
    lines.append(f"#define SL_NUM_METHODS {len(_SOLVER_TABLE)}")
    lines.append(f"#define SL_SOLVER_METHOD {method}  /* {_SOLVER_TABLE[method][1]} */")
    lines.append(f"#define SL_JACOBIAN_CONSTANT {int(affine)}")
    exponential = method == SOLVER_METHODS["exponential"]
    lines.append(f"#define NKEY {len(mode_symbols(model)) if exponential else 0}  /* model_mode_key */")
    lines.append(f"#define SL_TIME_INVARIANT {int(time_invariant(model, plan))}")
    lines += log_categories_c()
    lines += ["#endif", ""]
    return "\n".join(lines)


def _array(ctype, name, values, per_line=8):
    values = list(values) or ["0"]
    rows = [", ".join(values[i:i + per_line]) for i in range(0, len(values), per_line)]
    return f"static const {ctype} {name}[SL_DIM({len(values) if values != ['0'] else 0})] = {{\n    " + \
        ",\n    ".join(rows) + "\n};\n"


def _indicator(relation, c):
    """The C expression of a relation's event indicator: positive exactly where it holds."""
    if relation.op in (">=", "<="):
        return f"sl_closed_indicator({c(relation.indicator)})"
    return c(relation.indicator)


def split_evaluation(model, instants=None):
    """Split the evaluation steps into those the solver needs and those only read at communication points.

    A step is *eager* if the derivatives, the event indicators, the
    relations, ``pre()`` and when-clauses of the event iteration or the
    assertions checked during integration depend on it (transitively), or if
    it is a nonlinear system (Newton starts from the previous solution, so it
    keeps running at every evaluation).  Every other step -- outputs and
    aliases that nothing in the integration reads -- is *deferred*: the
    runtime computes it only when the variables are read (getters,
    communication points, event iteration).

    Parameters
    ----------
    model : CompiledModel
    instants : list, optional
        :func:`time_relations` of `model`, when the caller has them.

    Returns
    -------
    eager, deferred : list
        The steps of ``model.steps + model.alias_steps`` in their original
        order, each step in exactly one of the two lists; a deferred step only
        reads eager steps or earlier deferred ones.
    """
    steps = list(model.steps) + list(model.alias_steps)
    needed = {d.symbol for d in model.derivatives} | set(model.pre_of.values())
    instants = instants if instants is not None else time_relations(model)
    for rel, instant in zip(model.relations, instants, strict=True):
        # a time event's relation is updated from its instant (parameters and discrete variables)
        needed |= sympy.sympify(instant.time if instant else rel.indicator).free_symbols
    for w in model.when_assignments:
        needed |= sympy.sympify(w.expr).free_symbols
        needed.update(*(sympy.sympify(t).free_symbols for t in w.triggers if t != "initial"))
    for k in _integration_assertions(model):
        needed |= model.assertions[k].condition.free_symbols
    eager = [isinstance(step, NonlinearSystem) for step in steps]
    changed = True
    while changed:   # fixed point: does not rely on the steps being in dependency order
        changed = False
        for k in range(len(steps) - 1, -1, -1):
            if not eager[k] and needed.intersection(_targets(steps[k])):
                eager[k] = True
            if eager[k]:
                symbols = _symbols(steps[k])
                if not symbols <= needed:
                    needed |= symbols
                    changed = True
    return ([st for st, e in zip(steps, eager, strict=True) if e],
            [st for st, e in zip(steps, eager, strict=True) if not e])


def _targets(step):
    return [step.target] if isinstance(step, Assignment) else list(step.unknowns)


def _relation_dependent(model):
    """The relations and every variable the steps compute from one (directly or through others)."""
    decided = {rel.symbol for rel in model.relations}
    steps = list(model.steps) + list(model.alias_steps)
    grown = True
    while grown:   # fixed point: does not rely on the steps being in dependency order
        grown = False
        for step in steps:
            targets = set(_targets(step))
            if not targets <= decided and _symbols(step) & decided:
                decided |= targets
                grown = True
    return decided


def _symbols(step):
    if isinstance(step, Assignment):
        exprs = [step.expr]
    elif isinstance(step, LinearSystem):
        exprs = [e for row in step.matrix for e in row] + list(step.rhs)
    else:
        exprs = list(step.residuals) + list(step.unknowns)
    out = set()
    for e in exprs:
        out |= sympy.sympify(e).free_symbols
    return out


def _parameter_assertions(model):
    fixed = {v.symbol for v in model.variables if v.causality in ("parameter", "calculatedParameter")}
    return [k for k, a in enumerate(model.assertions) if a.condition.free_symbols <= fixed]


def _integration_assertions(model):
    parameter = set(_parameter_assertions(model))
    return [k for k in range(len(model.assertions)) if k not in parameter]


def _start_table(model):
    """Start values of every variable (0 where there is none) as a static table, 4 per row."""
    rows = []
    variables = list(model.variables)
    for i in range(0, len(variables), 4):
        group = variables[i:i + 4]
        values = ", ".join(_c_double(v.start if v.start is not None else 0.0) for v in group)
        names = c_comment(", ".join(v.name for v in group), limit=100)
        rows.append(f"    {values},  /* {group[0].vr}: {names} */")
    if not rows:
        rows = ["    0.0"]
    return ("/* Start values, by value reference (0 where there is none). */\n"
            "static const double sl_start_value[SL_DIM(NR)] = {\n" + "\n".join(rows) + "\n};\n\n"
            "void model_set_start_values(SLModel *m)\n{\n"
            "    memcpy(m->r, sl_start_value, sizeof m->r);\n}\n")


def generate_model_c(model, plan=None):
    """The per-model ``model.c``.

    Parameters
    ----------
    model : CompiledModel
    plan : EvaluationPlan, optional
        :func:`evaluation_plan` of `model`, when the caller has it (computed here otherwise).

    Returns
    -------
    str
        C source implementing ``runtime/model.h`` (with ``SL_SOLVER_UNIT``
        defined, only the tables and functions the solver reads: see
        ``runtime/fmu.c``).  Model names appear only as escaped string
        literals (:func:`c_string`) and sanitized comments
        (:func:`c_comment`); variables as ``V(<value reference>)``.
    """
    names = {v.symbol: f"V({v.vr})" for v in model.variables}
    names[TIME] = "m->time"
    for k, rel in enumerate(model.relations):
        names[rel.symbol] = f"m->rel[{k}]"
    p = _Printer(names)

    def c(expr):
        return p.doprint(sympy.sympify(expr))

    vr = {v.symbol: v.vr for v in model.variables}
    label = {v.symbol: v.name for v in model.variables}

    def assign(target, value, indent="    "):
        return f"{indent}V({vr[target]}) = {value};  /* {c_comment(label.get(target, target.name))} */"

    out = ["/* Generated by servolab; do not edit. */",
           "#include <math.h>",
           "#include <string.h>",
           '#include "model.h"',
           "",
           "#define V(vr) (m->r[vr])",
           ""]
    out.append(_array("unsigned int", "sl_state_vr", [str(s.vr) for s in model.states]))
    out.append(_array("unsigned int", "sl_derivative_vr", [str(d.vr) for d in model.derivatives]))
    plan = plan or evaluation_plan(model)
    instants = plan.instants
    state_relations = [k for k, instant in enumerate(instants) if instant is None]
    derivative_rows, indicator_rows = jacobian_rows(model, instants)
    out.append(_array("unsigned char", "sl_jacobian_rows", derivative_rows, 4))
    out.append(_array("unsigned char", "sl_indicator_rows", indicator_rows, 4))
    out.append(_array("unsigned int", "sl_state_relation", [str(k) for k in state_relations]))
    out.append(_array("unsigned char", "sl_var_type", [_TYPE_CODE[v.type] for v in model.variables]))
    out.append(_array("unsigned char", "sl_var_causality",
                      [_CAUSALITY_CODE[v.causality] for v in model.variables], 4))
    out.append(_array("char *const", "sl_var_name", [c_string(v.name) for v in model.variables], 4))

    # events: a relation on time alone (a PWM edge) is a time event, stepped to; the others' indicators
    # a relation that holds at equality (>=, <=) has its indicator 0 there moved to the positive side
    body = [f"    z[{j}] = {_indicator(model.relations[k], c)};" for j, k in enumerate(state_relations)]
    body = body or ["    (void)m;", "    (void)z;"]
    out.append("void model_state_indicators(const SLModel *m, double *z)\n{\n" + "\n".join(body) + "\n}\n")

    body = ["    double next = 1e300, t;"]
    for instant in filter(None, instants):
        body.append(f"    t = {c(instant.time)};")
        body.append("    if (t > m->time && t < next) next = t;")
    body.append("    (void)t;")
    body.append("    (void)m;")
    body.append("    return next;")
    out.append("double model_next_time_event(const SLModel *m)\n{\n" + "\n".join(body) + "\n}\n")
    out.append(_update_time_relations(model, c, instants))
    exponential = model.experiment.get("solver") == "exponential"
    out.append(_mode_key(model, c, exponential))
    out.append("#ifndef SL_SOLVER_UNIT  /* fmu.c's solver unit reads only the above */\n")
    out.append(_start_table(model))

    evaluation, held_from_parameters = _evaluation(model, plan, c, names, assign)
    # parameters
    body = []
    for v in model.variables:
        if v.causality in ("parameter",) and (v.min is not None or v.max is not None):
            for bound, op, word in ((v.min, "<", "minimum"), (v.max, ">", "maximum")):
                if bound is not None:
                    body.append(f"    if (V({v.vr}) {op} {_c_double(bound)}) {{\n"
                                f"        sl_log_error(m, \"parameter %s = %g is out of range: "
                                f"its {word} is %g\", {c_string(v.name)}, V({v.vr}), {_c_double(bound)});\n"
                                f"        return 1;\n    }}")
    for sym, expr in model.parameter_steps:
        body.append(assign(sym, c(expr)))
    body += _assertions(model, _parameter_assertions(model), c, "1")
    body += held_from_parameters
    # the factors' cache keeps with them values from parameters (HeldValues.solved): emptied
    body.append("    memset(m->lu_stamp, 0, sizeof m->lu_stamp);")
    body.append("    (void)m;")
    body.append("    return 0;")
    out.append("int model_compute_parameters(SLModel *m)\n{\n" + "\n".join(body) + "\n}\n")
    out.extend(evaluation)

    body = ["    double expected;"]
    for sym, start in model.fixed_checks:
        name = c_string(sym.name)
        body.append(f"    expected = {c(start)};")
        body.append(f"    if (fabs(V({vr[sym]}) - expected) > 1e-9 * (1.0 + fabs(expected))) {{\n"
                    f"        sl_log_error(m, \"start value %s = %.17g (fixed = true) is not consistent "
                    f"with the states, which give %.17g; set the start values of the states %s instead\", "
                    f"{name}, expected, "
                    f"V({vr[sym]}), {c_string(', '.join(s.name for s in model.states))});\n"
                    f"        return 1;\n    }}")
    body.append("    (void)expected;")
    body.append("    (void)m;")
    body.append("    return 0;")
    out.append("int model_check_initial_values(SLModel *m)\n{\n" + "\n".join(body) + "\n}\n")

    out.append(_update_relations(model, c, vr, instants))
    out.append("#endif  /* SL_SOLVER_UNIT */\n")
    return "\n".join(out)


def _evaluation(model, plan, c, names, assign):
    """model_evaluate_derivatives, model_evaluate_outputs, model_evaluate and their helpers
    (`names`: the printer's storage of each symbol, extended by the held values), and the lines
    of model_compute_parameters that compute the held values of parameters alone."""
    vr = {v.symbol: v.vr for v in model.variables}
    out = []
    # the evaluation: the part the solver needs at every evaluation, and the rest
    held = _held_symbols(model)
    cache = _LUCache(model)
    helpers = []
    index = {id(step): k for k, step in enumerate(list(model.steps) + list(model.alias_steps))}

    def emit(step, factored=None, hot=c):
        """The C lines of a step; a cached linear system's factor block goes to `factored`
        where given (the steps run after events), else before its solve block.  `hot` prints
        the expressions of a step run at every evaluation (through the held values)."""
        k = index[id(step)]
        if isinstance(step, Assignment):
            return [assign(step.target, hot(step.expr))]
        if isinstance(step, LinearSystem):
            if all(e.free_symbols <= held for row in step.matrix for e in row):
                factor, solve = _cached_linear_system(step, c, assign, cache, hot,
                                                      held_subexpressions.solved.get(id(step)))
                if factored is None:
                    return factor + solve
                factored.extend(factor)
                return solve
            return _linear_system(step, hot, assign)
        n = len(step.unknowns)
        res = [f"static void residual_{k}(SLModel *m, double *f)\n{{"]
        res += [f"    f[{i}] = {c(e)};" for i, e in enumerate(step.residuals)]
        res.append("}\n")
        jac = [f"static void jacobian_{k}(SLModel *m, double *J)\n{{"]
        jac += [f"    J[{i * n + j}] = {c(e)};"
                for i, row in enumerate(step.jacobian) for j, e in enumerate(row)]
        jac.append("}\n")
        helpers.append("\n".join(res))
        helpers.append("\n".join(jac))
        vrs = ", ".join(str(vr[s]) for s in step.unknowns)
        what = c_string(", ".join(s.name for s in step.unknowns))
        return [f"    {{ /* nonlinear system for {_comment(step.unknowns)} */\n"
                f"        static const unsigned int vrs[{n}] = {{{vrs}}};\n"
                f"        if (sl_solve_nonlinear(m, {n}, vrs, residual_{k}, jacobian_{k}, {what})) "
                f"return 1;\n"
                f"    }}"]

    eager, deferred, constant, factored_systems = plan.eager, plan.deferred, plan.constant, plan.factored
    held_subexpressions = plan.held
    for k, sym in enumerate(held_subexpressions.values.values()):
        names[sym] = f"m->held[{k}]"

    def hot(step):
        angles = held_subexpressions.angles.get(id(step), {})
        return lambda expr: c(held_subexpressions.replace(sympy.sympify(expr).xreplace(angles)))

    factored = []
    held_lines = {True: [], False: []}
    for expr, sym in held_subexpressions.values.items():
        held_lines[expr.free_symbols <= held_subexpressions.parameters].append(f"    {c(sym)} = {c(expr)};")
    after_events = [line for step in eager if id(step) in constant for line in emit(step)] + held_lines[False]
    derivatives = [line for step in eager if id(step) not in constant
                   for line in emit(step, factored if id(step) in factored_systems else None, hot(step))]
    derivatives += _assertions(model, _integration_assertions(model), c, "1")
    outputs = [line for step in deferred for line in emit(step)]
    out.extend(helpers)
    out.append("/* What only changes at events (parameters, relations, discrete variables): after each\n"
               " * change (m->held_stale), before the rest of the evaluation. */\n"
               "static int evaluate_held(SLModel *m)\n{\n" + "\n".join(after_events + factored)
               + ("\n" if after_events or factored else "") + "    m->held_stale = 0;\n    return 0;\n}\n")
    out.append("/* Derivatives, event indicators and the assertions: at every evaluation of the solver. */\n"
               "int model_evaluate_derivatives(SLModel *m)\n{\n"
               "    if (m->held_stale && evaluate_held(m)) return 1;\n" + "\n".join(derivatives)
               + "\n    return m->failed;\n}\n")
    out.append("/* Outputs and aliases nothing reads during integration: computed when they are read. */\n"
               "int model_evaluate_outputs(SLModel *m)\n{\n" + "\n".join(outputs)
               + ("\n" if outputs else "") + "    return m->failed;\n}\n")
    out.append("int model_evaluate(SLModel *m)\n{\n"
               "    if (model_evaluate_derivatives(m)) return 1;\n"
               "    return model_evaluate_outputs(m);\n}\n")
    return out, held_lines[True]


class HeldValues:
    """The subexpressions of the per-evaluation code that only change at events, each computed
    once after an event into ``m->held[k]`` (by ``evaluate_held``).

    A mechanism's mass matrix and right-hand side are full of products of parameters (lengths,
    masses, gear ratios) around the few sines and cosines of the joint angles; a bridge's gate
    logic selects parameters.  Each maximal subexpression of parameters, relations and discrete
    variables that costs an operation (in sums and products: the group of such terms or factors)
    becomes one held value; equal ones share it.

    A linear system whose matrix is factored after events and whose right-hand side is
    ``b_0 + sum_j b_j v_j`` with parameters in ``b_0, b_j`` and fewer varying variables ``v_j``
    than unknowns (a bridge's: the armature current) keeps the parts of its solution,
    ``x = x_0 + sum_j x_j v_j``, with the factors of each matrix (:attr:`solved`): solved for
    when the matrix is factored, ``n`` products per ``v_j`` at every evaluation.

    Parameters
    ----------
    constant : set of sympy.Symbol
        The symbols constant between events.
    parameters : set of sympy.Symbol
        The parameters.

    Attributes
    ----------
    values : dict
        Each held expression -> its symbol ``held(k)``, ``k`` in order of first use (those of
        parameters alone are computed with the parameters).
    solved : dict
        ``id`` of a linear system -> its varying variables ``v_j`` and the right-hand sides
        of the parts, ``[b_0, b_1, ...]``.
    angles : dict
        ``id`` of a step -> the sines and cosines it computes from others (:func:`_angle_sums`).
    """

    def __init__(self, constant, parameters):
        self.constant = constant
        self.parameters = parameters
        self.values = {}
        self.solved = {}
        self.angles = {}
        self._replaced = {}

    def solve_parts(self, step):
        """Plan the parts of a factored linear system's solution (:attr:`solved`) where its
        right-hand side allows; True if planned.

        Parameters
        ----------
        step : LinearSystem

        Returns
        -------
        bool
        """
        rhs = [sympy.sympify(e) for e in step.rhs]
        varying = sorted(set().union(*(e.free_symbols for e in rhs)) - self.parameters, key=default_sort_key)
        if not varying or len(varying) >= len(rhs):
            return False
        try:    # a variable inside a branch or a function is not affine (a gate's Piecewise)
            polys = [sympy.Poly(e, *varying) for e in rhs]
        except sympy.PolynomialError:
            return False
        if any(p.total_degree() > 1 for p in polys):
            return False
        monomials = [tuple(int(j == k) for j in range(len(varying))) for k in range(-1, len(varying))]
        columns = [[p.coeff_monomial(mono) for p in polys] for mono in monomials]
        if not all(e.free_symbols <= self.parameters for column in columns for e in column):
            return False
        self.solved[id(step)] = (varying, columns)
        return True

    def _fixed(self, expr):
        return isinstance(expr, sympy.Expr) and expr.free_symbols <= self.constant

    def _slot(self, expr):
        if expr.is_Atom or (expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1 and expr.args[1].is_Atom):
            return expr   # no operation saved
        if expr not in self.values:
            self.values[expr] = sympy.Symbol(f"held({len(self.values)})", real=True)
        return self.values[expr]

    def _factors(self, product):
        """A product's held factors and the others, each as a product."""
        fixed = [a for a in product.args if self._fixed(a)]
        return sympy.Mul(*fixed), sympy.Mul(*(a for a in product.args if not self._fixed(a)))

    def _terms(self, total):
        """A sum's terms by their factors that are not held -> the held coefficients of each
        (terms alike but for their coefficients share one held sum)."""
        terms = {}
        for term in total.args:
            fixed, varying = self._factors(term) if term.is_Mul else (
                (term, sympy.S.One) if self._fixed(term) else (sympy.S.One, term))
            terms.setdefault(varying, []).append(fixed)
        return terms

    def replace(self, expr):
        """`expr` with its held subexpressions replaced by their symbols.

        Parameters
        ----------
        expr : sympy.Basic

        Returns
        -------
        sympy.Basic
        """
        expr = sympy.sympify(expr)
        if expr.is_Atom:
            return expr
        if expr not in self._replaced:
            if self._fixed(expr):
                out = self._slot(expr)
            elif isinstance(expr, sympy.Add):
                out = sympy.Add(*(self._slot(sympy.Add(*coefficients)) * self.replace(varying)
                                  for varying, coefficients in self._terms(expr).items()))
            elif isinstance(expr, sympy.Mul) and any(self._fixed(a) for a in expr.args):
                fixed, varying = self._factors(expr)
                out = self._slot(fixed) * self.replace(varying)
            else:
                out = expr.func(*(self.replace(a) for a in expr.args))
            self._replaced[expr] = out
        return self._replaced[expr]


class EvaluationPlan(NamedTuple):
    """How a model's evaluation is split up, for ``model.c`` and ``config.h`` alike.

    Attributes
    ----------
    eager, deferred : list of Step
        :func:`split_evaluation`.
    constant, factored : set of int
        Ids of the eager assignments and linear systems evaluated after events only.
    held : HeldValues
        The held subexpressions of the steps that run at every evaluation (``NH``).
    instants : list of TimeInstant or None
        :func:`time_relations`.
    """

    eager: list
    deferred: list
    constant: set
    factored: set
    held: HeldValues
    instants: list


def evaluation_plan(model):
    """The :class:`EvaluationPlan` of a model (its analyses run once per build).

    Parameters
    ----------
    model : CompiledModel

    Returns
    -------
    EvaluationPlan
    """
    instants = time_relations(model)
    eager, deferred = split_evaluation(model, instants)
    constant, factored, symbols = _event_constant(model, eager)
    return EvaluationPlan(eager, deferred, constant, factored,
                          _held_values(model, eager, constant, factored, symbols), instants)


def _held_values(model, eager, constant, factored, symbols):
    parameters = {v.symbol for v in model.variables if v.variability == "fixed"}
    held, cached = HeldValues(symbols, parameters), _held_symbols(model)
    for step in eager:
        if id(step) not in constant and not (id(step) in factored and held.solve_parts(step)):
            exprs = [sympy.sympify(e) for e in _hot_expressions(step, cached)]
            angles = held.angles[id(step)] = _angle_sums(exprs)
            for expr in exprs:
                held.replace(expr.xreplace(angles))
    return held


def _angle_sums(exprs):
    """The sines and cosines in `exprs` of an angle that is the sum or difference of two others
    there, by the addition formulas (a chain's absolute link angles: one sincos less per link).

    Returns the substitution: ``sin(b + s c) = sin b cos c + s cos b sin c``,
    ``cos(b + s c) = cos b cos c - s sin b sin c`` (``s = +-1``); ``b, c`` computed directly."""
    angles = {f.args[0] for e in exprs for f in e.atoms(sympy.sin, sympy.cos)}
    bases, out = [], {}
    for a in sorted(angles, key=lambda a: (sympy.count_ops(a), default_sort_key(a))):
        pair = next(((b, a - b, 1) for b in bases if a - b in bases), None) or next(
            ((b, b - a, -1) for b in bases if b - a in bases), None)
        if pair is None:
            bases.append(a)
            continue
        b, c, sign = pair
        out[sympy.sin(a)] = sympy.sin(b) * sympy.cos(c) + sign * sympy.cos(b) * sympy.sin(c)
        out[sympy.cos(a)] = sympy.cos(b) * sympy.cos(c) - sign * sympy.sin(b) * sympy.sin(c)
    return out


def _hot_expressions(step, held):
    """The expressions of a per-evaluation step printed through :class:`HeldValues`."""
    if isinstance(step, Assignment):
        return [step.expr]
    if isinstance(step, LinearSystem):
        cached = all(e.free_symbols <= held for row in step.matrix for e in row)
        return list(step.rhs) if cached else [e for row in step.matrix for e in row] + list(step.rhs)
    return []


def _event_constant(model, eager):
    """The eager steps to evaluate only after events: assignments whose values depend on
    parameters, relations and the discrete variables no step computes (a PWM's gate logic),
    and the matrices of linear systems that read nothing else (a bridge's switch modes).
    Computed before the other steps, so their order among them is kept.

    Returns the ids of those assignments and of those linear systems, and the symbols constant
    between events (with those assignments' targets)."""
    steps = list(model.steps) + list(model.alias_steps)
    computed = {t for step in steps for t in _targets(step)}
    constant_symbols = {v.symbol for v in model.variables if v.variability == "fixed"
                        or (v.variability == "discrete" and v.symbol not in computed)}
    constant_symbols |= {rel.symbol for rel in model.relations}
    held = _held_symbols(model)
    assignments, systems = set(), set()
    for step in eager:
        if isinstance(step, Assignment) and sympy.sympify(step.expr).free_symbols <= constant_symbols:
            assignments.add(id(step))
            constant_symbols.add(step.target)
        elif isinstance(step, LinearSystem) and all(
                e.free_symbols <= constant_symbols and e.free_symbols <= held for row in step.matrix for e in row):
            systems.add(id(step))
    return assignments, systems, constant_symbols


def _comment(symbols):
    """Symbol names (or a text) made safe for a C comment."""
    text = symbols if isinstance(symbols, str) else ", ".join(s.name for s in symbols)
    return c_comment(text, limit=200)


def _where(location):
    """A source location as written into the FMU: relative to its library root (no absolute paths)."""
    if location is None:
        return "unknown location"
    if hasattr(location, "relative"):
        return location.relative()
    return Path(str(location)).name


def _assertions(model, indices, c, fail_value):
    """Checks of assert(): errors return `fail_value`, warnings are logged when they start to fail."""
    lines = []
    for k in indices:
        a = model.assertions[k]
        text = c_string(f"{a.message} ({_where(a.location)}: {a.condition})")
        if a.level == "error":
            lines.append(f"    if (!({c(a.condition)})) {{\n"
                         f"        sl_log_error(m, \"assertion failed at t = %.17g: %s\", m->time, {text});\n"
                         f"        return {fail_value};\n    }}")
        else:
            lines.append(f"    if (!({c(a.condition)})) {{\n"
                         f"        if (!m->warned[{k}]) "
                         f"sl_log_warning(m, \"t = %.17g: %s\", m->time, {text});\n"
                         f"        m->warned[{k}] = 1;\n    }} else {{\n        m->warned[{k}] = 0;\n    }}")
    return lines


def affine_between_events(model):
    """Whether the model is affine in its states between events.

    Parameters
    ----------
    model : CompiledModel

    Returns
    -------
    bool
        True if every evaluation step is affine in the non-held symbols
        (states, time, inputs, algebraic variables) with coefficients constant
        between events: then the Jacobian df/dx and df/dt only change at
        events (``SL_JACOBIAN_CONSTANT``; required by the exponential solver).
    """
    held = _held_symbols(model)
    return all(_step_affine(step, held) for step in list(model.steps) + list(model.alias_steps))


def _affine(expr, held):
    """Whether `expr` is affine in its non-held symbols, with branches on held conditions only."""
    expr = sympy.sympify(expr)
    for pw in expr.atoms(sympy.Piecewise):
        if any(not (cond.free_symbols <= held) for _, cond in pw.args if cond is not sympy.true):
            return False
    return _affine_term(expr, expr.free_symbols - held, held)


def _step_affine(step, held):
    if isinstance(step, Assignment):
        return _affine(step.expr, held)
    if isinstance(step, LinearSystem):
        return (all(e.free_symbols <= held for row in step.matrix for e in row)
                and all(_affine(e, held) for e in step.rhs))
    return False


def jacobian_rows(model, instants=None):
    """How each row of the Jacobian depends on the mode between events.

    Parameters
    ----------
    model : CompiledModel
    instants : list, optional
        :func:`time_relations` of `model`, when the caller has them.

    Returns
    -------
    derivative_rows, indicator_rows : list of str
        Per state derivative and per state event indicator (the relations that are not time
        events, in order: ``model_state_indicators``), the C bits (model.h)
        ``SL_ROW_SHARED`` if the steps it reads (transitively) involve no
        discrete variable or relation, so its row of df/dx (dz/dx) is the same
        in every mode, and ``SL_ROW_AFFINE`` if they are all affine in the
        states and time, so the row is constant within a mode; ``0`` for
        neither.  The exponential solver keeps the shared rows once for all
        modes (the arm's mechanics under switched bridges).
    """
    held = _held_symbols(model)
    switched = held - {v.symbol for v in model.variables if v.variability == "fixed"}
    steps = list(model.steps) + list(model.alias_steps)
    kind = {t: (True, True) for step in steps for t in _targets(step)}

    def reads(symbols, affine):
        shared = not (symbols & switched)
        for sym in symbols & kind.keys():
            shared, affine = shared and kind[sym][0], affine and kind[sym][1]
        return shared, affine

    facts = [(_targets(step), _symbols(step), _step_affine(step, held)) for step in steps]
    changed = True
    while changed:   # fixed point, as split_evaluation: does not rely on the order of the steps
        changed = False
        for targets, symbols, affine in facts:
            new = reads(symbols, affine)
            for t in targets:
                if kind[t] != new:
                    kind[t], changed = new, True

    def bits(shared_affine):
        flags = [name for name, on in zip(("SL_ROW_SHARED", "SL_ROW_AFFINE"), shared_affine) if on]
        return " | ".join(flags) or "0"

    derivative_rows = [bits(reads({d.symbol}, True)) for d in model.derivatives]
    instants = instants if instants is not None else time_relations(model)
    indicator_rows = [bits(reads(sympy.sympify(rel.indicator).free_symbols, _affine(rel.indicator, held)))
                      for rel, instant in zip(model.relations, instants, strict=True) if instant is None]
    return derivative_rows, indicator_rows


def _affine_term(expr, varying, held):
    """Whether `expr` is affine in `varying` with `held` coefficients: by its structure (sums,
    products with one varying factor, branches), by differentiation where that does not decide."""
    inside = expr.free_symbols & varying
    if not inside or expr in varying:
        return True
    if isinstance(expr, sympy.Add):
        return all(_affine_term(term, varying, held) for term in expr.args)
    if isinstance(expr, sympy.Mul):
        factors = [f for f in expr.args if f.free_symbols & varying]
        if len(factors) == 1 and all(f.free_symbols <= held for f in expr.args if f is not factors[0]):
            return _affine_term(factors[0], varying, held)
    if isinstance(expr, sympy.Piecewise) and all(c.free_symbols <= held for _, c in expr.args):
        return all(_affine_term(e, varying, held) for e, _ in expr.args)
    return all(not (diff(expr, v).free_symbols - held) for v in inside)


def mode_symbols(model):
    """The symbols that select the mode of a model affine between events.

    Parameters
    ----------
    model : CompiledModel

    Returns
    -------
    list of sympy.Symbol
        The discrete variables and relations (not the parameters, fixed after
        initialization) in the coefficients of the states, time and inputs in
        every evaluation step and event indicator: the key of the runtime's
        cache of Jacobians per mode (``model_mode_key``).  Values that enter
        only the constant terms (a PWM period's edges) are not in it.  For a
        model that is not affine the coefficients also depend on the states;
        the key then selects the switched part of the Jacobian.
    """
    held = _held_symbols(model)
    candidates = held - {v.symbol for v in model.variables if v.variability == "fixed"}
    found = set()

    def coefficients(expr):
        expr = sympy.sympify(expr)
        if not expr.free_symbols & candidates - found:
            return  # a derivative has no symbols its expression lacks: nothing to find
        for v in expr.free_symbols - held:
            found.update(diff(expr, v).free_symbols & candidates)

    for step in list(model.steps) + list(model.alias_steps):
        if isinstance(step, Assignment):
            coefficients(step.expr)
        elif isinstance(step, LinearSystem):
            found.update(*(e.free_symbols & candidates for row in step.matrix for e in row))
            for e in step.rhs:
                coefficients(e)
    for rel in model.relations:
        coefficients(rel.indicator)
    return sorted(found, key=default_sort_key)


def time_invariant(model, plan=None):
    """Whether the derivatives and event indicators do not depend on time between events.

    Parameters
    ----------
    model : CompiledModel
    plan : EvaluationPlan, optional
        :func:`evaluation_plan` of `model`, when the caller has it.

    Returns
    -------
    bool
        True if no step the solver evaluates reads ``time`` (time events
        read it only through their instants): df/dt = 0 needs no evaluation
        (``SL_TIME_INVARIANT``).
    """
    instants = plan.instants if plan else time_relations(model)
    eager = plan.eager if plan else split_evaluation(model, instants)[0]
    if any(TIME in _symbols(step) for step in eager):
        return False
    return all(instant or TIME not in sympy.sympify(rel.indicator).free_symbols
               for rel, instant in zip(model.relations, instants, strict=True))


def _mode_key(model, c, exponential):
    """model_mode_key: the values of :func:`mode_symbols` (see model.h)."""
    label = {v.symbol: v.name for v in model.variables}
    for rel in model.relations:
        label[rel.symbol] = f"relation {rel}"
    body = [f"    key[{j}] = {c(sym)};  /* {c_comment(label[sym])} */"
            for j, sym in enumerate(mode_symbols(model) if exponential else [])]
    body += ["    (void)m;", "    (void)key;"]
    return "void model_mode_key(const SLModel *m, double *key)\n{\n" + "\n".join(body) + "\n}\n"


def _cache_defines(model, solved):
    held = _held_symbols(model)
    cache = _LUCache(model)
    for step in model.steps:
        if isinstance(step, LinearSystem) and all(e.free_symbols <= held for row in step.matrix for e in row):
            cache.allocate(step, _parts_size(step, solved.get(id(step))))
    return [f"#define NLC {cache.systems}", f"#define NLS {cache.slots}", f"#define NLU {cache.doubles}",
            f"#define NLP {cache.pivots}"]


def _held_symbols(model):
    """Symbols constant between events: parameters, discrete variables, relation values."""
    held = {v.symbol for v in model.variables if v.variability in ("fixed", "discrete")}
    return held | {rel.symbol for rel in model.relations}


def _varying_entries(step):
    """(index, expr) of the matrix entries that are not numbers."""
    return [(i * len(step.unknowns) + j, e) for i, row in enumerate(step.matrix) for j, e in enumerate(row)
            if not e.is_number]


class _CacheSlots(NamedTuple):
    """Where one linear system's cached factors live (:meth:`_LUCache.allocate`)."""

    system: int          # index into lu_last
    stamp: int           # first slot's index into lu_stamp
    slots: int
    offset: int          # first double in lu
    pivots: int          # first index in lu_piv
    nv: int              # varying entries stored per slot (0: slots by mode)
    stride: int          # doubles per slot
    mode: list | None    # the Boolean symbols whose values select the slot


class _LUCache:
    """Offsets of the cached factors in SLModel.lu / lu_piv / lu_stamp / lu_last.

    A system whose matrix changes only at events keeps the factors of the matrices it had (switch
    modes alternate), with the parts of its solution if kept, ``n`` pivots and a stamp per slot.
    A matrix that reads, besides parameters, at most :attr:`MODE_BITS` Booleans (a bridge's gates
    and diode states) has a slot for each mode of them, the Booleans' bits its index; any other
    keeps its last few matrices, with their varying entries to find them again (least recently
    used slot replaced).
    """

    #: slots per system, fewer for large ones (at most ~0.5 MB each)
    MAX_SLOTS = 8
    SLOT_BUDGET = 65536
    MODE_BITS = 5

    def __init__(self, model):
        self.parameters = {v.symbol for v in model.variables if v.variability == "fixed"}
        self.booleans = {v.symbol for v in model.variables if v.type == "Boolean"}
        self.booleans |= {rel.symbol for rel in model.relations}
        self.systems = 0
        self.slots = 0
        self.doubles = 0
        self.pivots = 0

    def mode(self, entries):
        """The Boolean symbols the varying `entries` read besides parameters, sorted by name, if
        they read nothing else and are few enough to index slots."""
        read = set().union(*(e.free_symbols for _, e in entries)) - self.parameters
        if read <= self.booleans and len(read) <= self.MODE_BITS:
            return sorted(read, key=default_sort_key)
        return None

    def allocate(self, step, parts=0):
        """The :class:`_CacheSlots` of a linear system whose matrix only changes at events
        (`parts`: doubles kept with its factors, :func:`_parts_size`)."""
        n = len(step.unknowns)
        entries = _varying_entries(step)
        mode = self.mode(entries) if entries else None
        if mode is not None and (n * n + parts) << len(mode) <= self.SLOT_BUDGET:
            nv, slots = 0, 1 << len(mode)
        else:
            mode, nv = None, len(entries)
        stride = nv + n * n + parts
        if mode is None:
            slots = 1 if nv == 0 else max(1, min(self.MAX_SLOTS, self.SLOT_BUDGET // stride))
        where = _CacheSlots(self.systems, self.slots, slots, self.doubles, self.pivots, nv, stride, mode)
        self.systems += 1
        self.slots += slots
        self.doubles += slots * stride
        self.pivots += slots * n
        return where


def _singular(step, indent):
    what = c_string(", ".join(s.name for s in step.unknowns))
    return [f"{indent}sl_log_error(m, \"singular linear system for %s at t = %.17g\", {what}, m->time);",
            f"{indent}return 1;"]


def _linear_system(step, c, assign):
    """A x = b built and factored at every evaluation (the matrix depends on continuous variables)."""
    n = len(step.unknowns)
    lines = [f"    {{ /* linear system for {_comment(step.unknowns)} */",
             f"        double A[{n * n}], b[{n}];"]
    for i, row in enumerate(step.matrix):
        for j, e in enumerate(row):
            lines.append(f"        A[{i * n + j}] = {c(e)};")
    lines += [f"        b[{i}] = {c(e)};" for i, e in enumerate(step.rhs)]
    lines.append(f"        if (sl_solve_linear({n}, A, b)) {{")
    lines += _singular(step, "            ") + ["        }"]
    lines += [assign(s, f"b[{i}]", "        ") for i, s in enumerate(step.unknowns)]
    lines.append("    }")
    return lines


def _cached_linear_system(step, c, assign, cache, c_rhs, parts=None):
    """A x = b whose matrix only changes at events: factors of its last matrices kept (sl_lu_cache).

    Returns the block that selects (and if new, factors) the matrix, which leaves its cache slot
    in ``m->lu_last``, and the block that solves with it (its right-hand side printed by `c_rhs`):
    the first runs after events only where the matrix reads nothing else
    (:func:`_event_constant`), before the second.  Given the `parts` of its solution
    (:attr:`HeldValues.solved`), the first also solves for them, kept with the factors, the
    second adds them up."""
    n = len(step.unknowns)
    entries = _varying_entries(step)
    where = cache.allocate(step, _parts_size(step, parts))
    system, stamp, off, piv_off, nv, stride = (where.system, where.stamp, where.offset, where.pivots,
                                               where.nv, where.stride)
    comment = f"    {{ /* factors of the linear system for {_comment(step.unknowns)}; matrix constant between events"
    if where.mode is not None:
        bits = " | ".join(f"(({c(b)} != 0) << {k})" for k, b in enumerate(where.mode)) or "0"
        modes = f"a slot for each mode of {_comment(where.mode)}" if where.mode else "of parameters only"
        factor = [comment + f", {modes} */",
                  "        double *LU;",
                  "        int *piv;",
                  f"        const int slot = {bits};",
                  f"        m->lu_last[{system}] = slot;",
                  f"        if (!m->lu_stamp[{stamp} + slot]) {{",
                  f"            m->lu_stamp[{stamp} + slot] = 1;"]
        stored = {}
    else:
        factor = [comment + " */",
                  f"        double v[{max(nv, 1)}], *LU;",
                  "        int *piv, fresh, slot;"]
        factor += [f"        v[{j}] = {c(e)};" for j, (_, e) in enumerate(entries)]
        factor.append(f"        slot = sl_lu_cache(m, {system}, {stamp}, {where.slots}, m->lu + {off}, {stride}, "
                      f"{nv}, v, &fresh);")
        factor.append("        if (fresh) {")
        stored = {idx: f"v[{j}]" for j, (idx, _) in enumerate(entries)}
    factor.append(f"            LU = m->lu + {off} + slot * {stride} + {nv};")
    factor.append(f"            piv = m->lu_piv + {piv_off} + slot * {n};")
    for i, row in enumerate(step.matrix):
        for j, e in enumerate(row):
            idx = i * n + j
            factor.append(f"            LU[{idx}] = {stored.get(idx) or c(e)};")
    factor.append(f"            if (sl_lu_factor({n}, LU, piv)) {{")
    factor.append(f"                m->lu_stamp[{stamp} + slot] = 0;")
    factor += _singular(step, "                ") + ["            }"]
    if parts:
        factor += _solved_parts(step, parts, c)
    factor += ["        }", "    }"]
    if parts:
        return factor, _from_parts(step, parts[0], c, assign,
                                   f"m->lu + {off} + m->lu_last[{system}] * {stride} + {nv + n * n}")
    solve = [f"    {{ /* linear system for {_comment(step.unknowns)}, with the factors of its matrix */",
             f"        const int slot = m->lu_last[{system}];",
             f"        double b[{n}];",
             f"        const double *LU = m->lu + {off} + slot * {stride} + {nv};",
             f"        const int *piv = m->lu_piv + {piv_off} + slot * {n};"]
    solve += [f"        b[{i}] = {c_rhs(e)};" for i, e in enumerate(step.rhs)]
    solve.append(f"        sl_lu_solve({n}, LU, piv, b);")
    solve += [assign(s, f"b[{i}]", "        ") for i, s in enumerate(step.unknowns)]
    solve.append("    }")
    return factor, solve


def _parts_size(step, parts):
    """Doubles kept with each of a linear system's factors: the `parts` of its solution, if any."""
    return (len(parts[0]) + 1) * len(step.unknowns) if parts else 0


def _solved_parts(step, parts, c):
    """In the block that factors a matrix: the parts of the solution after the factors, x_0 for
    b_0 and x_j for b_j (parameters only)."""
    n = len(step.unknowns)
    varying, columns = parts
    lines = [f"            {{   /* the parts of the solution: x_0 and the factors of {_comment(varying)} */",
             f"                double *x = LU + {n * n};"]
    for k, column in enumerate(columns):
        lines += [f"                x[{k * n + i}] = {c(e)};" for i, e in enumerate(column)]
        lines.append(f"                sl_lu_solve({n}, LU, piv, x + {k * n});")
    return lines + ["            }"]


def _from_parts(step, varying, c, assign, parts):
    """A linear system's unknowns from the parts of its solution at `parts`: x_0 + sum_j x_j v_j,
    zero where the sum cancels to rounding (sl_cancelled): a solve gives the exact zeros of a
    switch mode (no current through an open diode in series), which its relations test."""
    n = len(step.unknowns)
    lines = [f"    {{ /* linear system for {_comment(step.unknowns)}, from the parts of its solution */",
             f"        const double *x = {parts};"]
    for i, unknown in enumerate(step.unknowns):
        terms = [f"x[{(j + 1) * n + i}] * {c(v)}" for j, v in enumerate(varying)]
        size = " + ".join(f"fabs({t})" for t in [f"x[{i}]", *terms])
        lines.append(assign(unknown, f"sl_cancelled({' + '.join([f'x[{i}]', *terms])}, {size})", "        "))
    return lines + ["    }"]


def when_triggers(model):
    """The distinct trigger conditions of the model's when-clauses.

    Parameters
    ----------
    model : CompiledModel

    Returns
    -------
    list
        Each trigger (a sympy boolean or ``"initial"``) once, in the order of
        first use; the runtime keeps one ``cond_prev`` slot per trigger.
    """
    triggers = []
    for w in model.when_assignments:
        for trig in w.triggers:
            if trig not in triggers:
                triggers.append(trig)
    return triggers


def _relation_update(model, c, instants, k):
    """The lines that evaluate relation k into rel[k], counting a change."""
    if instants[k]:
        # the same instant expression as model_next_time_event: the relation switches exactly there
        op = ">=" if instants[k].rising else "<"
        value = f"(m->time) {op} ({c(instants[k].time)})"
    else:
        # from the indicator itself (model_state_indicators): lhs op rhs computed apart could
        # round to the other side of an indicator that is 0 or a rounding from it
        value = f"({_indicator(model.relations[k], c)}) > 0.0"
    return [f"    value = {value};", f"    if (value != m->rel[{k}]) {{ m->rel[{k}] = value; changed++; }}"]


def _update_time_relations(model, c, instants):
    """model_update_time_relations: the time-event relations alone (see model.h)."""
    body = ["    int changed = 0, value;"]
    for k, instant in enumerate(instants):
        if instant:
            body += _relation_update(model, c, instants, k)
    body += ["    if (changed) m->held_stale = 1;", "    (void)value;", "    (void)m;", "    return changed;"]
    return "int model_update_time_relations(SLModel *m)\n{\n" + "\n".join(body) + "\n}\n"


def _update_relations(model, c, vr, instants):
    """model_update_relations: one event iteration step (see model.h)."""
    body = ["    int changed = 0, value;"]
    # every change of a value constant between events marks what is computed from them stale
    # (and the time relations, which may read them)
    body += [f"    if (V({vr[pre]}) != V({vr[x]})) {{ V({vr[pre]}) = V({vr[x]}); m->held_stale = 1; "
             f"m->time_relations_fresh = 0; }}  /* pre({c_comment(x.name)}) */" for pre, x in model.pre_of.items()]
    # time relations whose instants read only values that change at a pre update or a
    # when-clause's assignment (or parameters): switched at this instant by the event iteration,
    # they stay as they are until one of those clears the flag; an instant reading a discrete
    # variable an equation computes (an Integer from a relation) is evaluated every round
    steady = ({v.symbol for v in model.variables if v.variability == "fixed"} | set(model.pre_of)
              | {w.target for w in model.when_assignments})
    fresh = [k for k, instant in enumerate(instants) if instant and instant.time.free_symbols <= steady]
    if fresh:
        body.append("    if (!m->time_relations_fresh) {")
        for k in fresh:
            body += ["    " + line for line in _relation_update(model, c, instants, k)]
        body.append("    }")
    skipped = set(fresh)
    for k in range(len(model.relations)):
        if k not in skipped:
            body += _relation_update(model, c, instants, k)
    body.append("    if (changed) m->held_stale = 1;")
    triggers = when_triggers(model)
    if triggers:
        body.append(f"    int fire[{len(triggers)}];")
    for j, trig in enumerate(triggers):
        if trig == "initial":
            body.append("    value = m->initial;")
        else:
            body.append(f"    value = ({c(trig)}) ? 1 : 0;")
            # at initialization only initial() fires: conditions start from their values
            body.append(f"    if (m->initial) m->cond_prev[{j}] = value;")
        body.append(f"    fire[{j}] = value && !m->cond_prev[{j}];")
        body.append(f"    m->cond_prev[{j}] = value;")
    apply = []
    targets = list(dict.fromkeys(w.target for w in model.when_assignments))
    for target in targets:
        clauses = [w for w in model.when_assignments if w.target == target]
        keyword = "if"
        for w in clauses:
            cond = " || ".join(f"fire[{triggers.index(t)}]" for t in w.triggers)
            apply.append(f"    {keyword} ({cond}) {{ /* {_comment([target])} = ... "
                         f"at {_comment(_where(w.location))} */")
            apply.append(f"        next_value = {c(w.expr)};")
            apply.append(f"        if (next_value != V({vr[target]})) "
                         f"{{ V({vr[target]}) = next_value; changed++; }}")
            apply.append("    }")
            keyword = "else if"
    if triggers:
        # The equations of a firing clause hold together with the continuous
        # ones at the event instant: iterate them with model_evaluate until
        # the assigned values are consistent (clause equations may use
        # variables computed from other assigned ones).  A clause that reads a
        # variable a relation decides sees it with the relations just updated.
        any_fire = " || ".join(f"fire[{j}]" for j in range(len(triggers)))
        body += [f"    if ({any_fire}) {{",
                 "        int round, assigned;"]
        decided = _relation_dependent(model)
        if any(sympy.sympify(w.expr).free_symbols & decided for w in model.when_assignments):
            body.append("        if (changed && model_evaluate_derivatives(m)) return changed;")
        body += [
                 f"        for (round = 0; round < {_MAX_WHEN_ROUNDS}; ++round) {{",
                 "            assigned = apply_when_clauses(m, fire);",
                 "            if (assigned == 0) break;",
                 "            changed += assigned;",
                 "            m->held_stale = 1;",
                 "            m->time_relations_fresh = 0;",
                 "            if (model_evaluate_derivatives(m)) return changed;",
                 "        }",
                 f"        if (round == {_MAX_WHEN_ROUNDS})",
                 "            sl_log_error(m, \"when-clauses at t = %.17g do not reach consistent values\", "
                 "m->time);",
                 "        m->evaluated = round > 0;   /* evaluated since the last assignment */",
                 "    }"]
    body += ["    (void)value;", "    (void)m;", "    return changed;"]
    helper = ""
    if triggers:
        helper = ("static int apply_when_clauses(SLModel *m, const int *fire)\n{\n"
                  "    int changed = 0;\n    double next_value;\n" + "\n".join(apply)
                  + "\n    return changed;\n}\n\n")
    return helper + "int model_update_relations(SLModel *m)\n{\n" + "\n".join(body) + "\n}\n"


@dataclass(frozen=True)
class TimeInstant:
    """The instant at which a relation on time alone switches.

    Attributes
    ----------
    time : sympy.Expr
        The instant, from parameters and discrete variables (constant between events).
    rising : bool
        True if the relation is true from that instant on (``time >= c``),
        False if it is true before it (``time < c``).
    """

    time: sympy.Expr
    rising: bool


def time_relations(model):
    """Which relations depend on time alone, and when they switch.

    A relation whose sides, after substituting the variables computed from
    time, parameters and discrete variables only (``tau = time - t0`` of a PWM
    period), is ``a*time + b op 0`` with a constant ``a`` switches at the
    instant ``-b/a``: a time event, stepped to exactly, not a state event.

    Parameters
    ----------
    model : CompiledModel

    Returns
    -------
    list of TimeInstant or None
        Per relation, in order.
    """
    held = {v.symbol for v in model.variables if v.variability in ("fixed", "discrete")}
    known = held | {TIME}
    of_time = {}
    for step in list(model.steps) + list(model.alias_steps):
        if isinstance(step, Assignment):
            expr = step.expr.xreplace(of_time)
            if expr.free_symbols <= known and not expr.atoms(sympy.Piecewise):
                of_time[step.target] = expr
    return [_time_instant(rel, of_time, held) for rel in model.relations]


def _time_instant(rel, of_time, held):
    z = sympy.expand((rel.lhs - rel.rhs).xreplace(of_time))
    if not z.has(TIME):
        return None
    a = sympy.diff(z, TIME)
    if a.free_symbols or a == 0:
        return None
    c = sympy.expand(-(z - a * TIME) / a)
    if c.has(TIME) or not c.free_symbols <= held:
        return None
    return TimeInstant(c, (a > 0) == (rel.op in (">", ">=")))

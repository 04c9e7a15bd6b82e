"""Index reduction: Pantelides' algorithm with dummy derivatives.

When states are rigidly coupled -- two inertias joined directly or through an
ideal gear -- the constraint between them must be differentiated
(Pantelides 1988), and for every differentiated constraint one derivative
becomes an algebraic "dummy derivative" (Mattsson & Söderlind 1993), so the
remaining states are independent.  Dummies are chosen so that the Jacobian
of each level of differentiated equations with respect to them is regular,
checked numerically at a random point; the user's ``stateSelect`` and the
variables' origin decide between equivalent choices.
"""

import random

import numpy as np
import sympy

from ..errors import StructureError, UnsupportedError
from .flatmodel import TIME, Equation
from .structure import augment, maximum_matching
from .symbolic import diff

__all__ = ["reduce_index", "IndexReduced"]

_MAX_DIFFERENTIATIONS = 10


class IndexReduced:
    """Result of :func:`reduce_index`.

    Parameters
    ----------
    equations : list of Equation
        Original and differentiated equations.
    states : list of sympy.Symbol
        Symbols integrated by the solver, in a deterministic order.
    derivative : dict
        State symbol -> symbol of its derivative.
    unknowns : list of sympy.Symbol
        Everything the equations determine: algebraic variables, dummy
        derivatives and the derivatives of the states.
    dummies : list of sympy.Symbol
        Derivatives demoted to algebraic variables.
    """

    def __init__(self, equations, states, derivative, unknowns, dummies):
        self.equations = equations
        self.states = states
        self.derivative = derivative
        self.unknowns = unknowns
        self.dummies = dummies


def _der_name(sym):
    return f"der({sym.name})"


def reduce_index(equations, unknowns, derivative_of, known_in_time, keep_score, velocities=None):
    """Run Pantelides' algorithm and select dummy derivatives.

    Parameters
    ----------
    equations : list of Equation
    unknowns : list of sympy.Symbol
        Continuous unknowns (no derivatives among them).
    derivative_of : dict
        der symbol -> symbol, for derivatives appearing in `equations`.
    known_in_time : set of sympy.Symbol
        Symbols whose time derivative is zero (parameters, relation values,
        discrete variables).
    keep_score : callable
        ``keep_score(symbol)``, higher for variables that should rather stay
        states; ties are broken by name.
    velocities : dict, optional
        ``der(x) -> v`` for equations ``v = der(x)`` of velocities the model
        wants as states (explicit ``stateSelect``): v is used as the derivative
        of x throughout (see :func:`_velocities_as_derivatives`).

    Returns
    -------
    IndexReduced
    """
    equations, unknowns, derivative_of, velocity_of = _velocities_as_derivatives(
        equations, unknowns, derivative_of, velocities or {})
    variables = list(unknowns)
    derivative = {}  # symbol -> its derivative symbol
    for d, x in derivative_of.items():
        derivative[x] = d
    for x in list(derivative):
        if x not in variables:
            variables.append(x)
    for d in derivative_of:
        if d not in variables:
            variables.append(d)
    integral = {d: x for x, d in derivative.items()}
    index_of = {s: i for i, s in enumerate(variables)}

    def incidence_of(expr):
        return sorted({index_of[s] for s in expr.free_symbols if s in index_of})

    _check_regular(equations, unknowns, derivative_of)
    incidence = [incidence_of(e.residual) for e in equations]
    differentiated = {}  # equation index -> index of its derivative
    var_to_eq = {}

    def highest(v):
        return variables[v] not in derivative

    def new_derivative(sym):
        d = sympy.Symbol(_der_name(sym), real=True)
        derivative[sym] = d
        integral[d] = sym
        index_of[d] = len(variables)
        variables.append(d)
        return d

    def differentiate(eq):
        expr = eq.residual
        out = diff(expr, TIME)
        for s in sorted(expr.free_symbols, key=lambda s: s.name):
            if s in known_in_time or s == TIME:
                continue
            if s not in index_of:
                raise UnsupportedError(
                    f"index reduction needs the derivative of input '{s}' (equation 0 = {expr})", eq.location)
            part = diff(expr, s)
            if part != 0:
                out += part * (derivative.get(s) or new_derivative(s))
        return Equation(out, eq.location, eq.order + 1)

    for k0 in range(len(equations)):
        k = k0
        for _ in range(_MAX_DIFFERENTIATIONS + 1):
            colored_eqs, colored_vars = set(), set()
            if augment(k, incidence, var_to_eq, highest, colored_eqs, colored_vars):
                break
            if not incidence[k]:
                raise StructureError(f"equation 0 = {equations[k].residual} has no unknowns left: "
                                     "it is redundant or over-determines the model", equations[k].location)
            if max(equations[e].order for e in colored_eqs) >= _MAX_DIFFERENTIATIONS:
                names = ", ".join(sorted(variables[v].name for v in colored_vars))
                raise StructureError(
                    f"structurally singular equations (0 = {equations[k].residual}); "
                    f"they cannot determine the unknowns {names}", equations[k].location)
            for v in sorted(colored_vars):
                if variables[v] not in derivative:
                    new_derivative(variables[v])
            for e in sorted(colored_eqs):
                new = differentiate(equations[e])
                differentiated[e] = len(equations)
                equations.append(new)
                incidence.append(incidence_of(new.residual))
            for v in sorted(colored_vars):
                var_to_eq[index_of[derivative[variables[v]]]] = differentiated[var_to_eq[v]]
            k = differentiated[k]
        else:
            raise StructureError("index reduction did not terminate", equations[k0].location)

    dummies = _select_dummies(equations, differentiated, variables, derivative, integral, index_of, keep_score)
    states = [x for x in variables if x in derivative and derivative[x] not in dummies]
    for x, (d, v, location) in velocity_of.items():    # der(x) is written back as v
        equations.append(Equation(d - v, location, 0))
        variables.append(d)
        derivative[x] = d
    states.sort(key=lambda s: s.name)
    state_set = set(states)
    solved = [s for s in variables if s not in state_set]
    used = {s for e in equations for s in e.residual.free_symbols}
    solved = [s for s in solved if s in used or s in set(derivative[x] for x in states)]
    return IndexReduced(equations, states, {x: derivative[x] for x in states}, solved,
                        [d for d in variables if d in dummies])


def _velocities_as_derivatives(equations, unknowns, derivative_of, velocities):
    """Write der(x) as v where an equation ``v = der(x)`` defines a velocity v.

    v then is the derivative of x for Pantelides and the dummy selection, so the
    states kept are x and v (a Revolute's phi and w) rather than x and der(x).
    Returns the equations without ``v = der(x)``, the unknowns, the derivative
    map, and ``{x: (der(x), v)}`` to write der(x) back once the states are chosen.
    """
    equations = [Equation(e.residual, e.location, e.order) for e in equations]
    velocity_of = {}
    for d, v in velocities.items():
        x = derivative_of.get(d)
        defining = [e for e in equations if e.residual.free_symbols == {d, v}]
        if x is None or v not in unknowns or len(defining) != 1:
            continue
        equations = [Equation(e.residual.xreplace({d: v}), e.location, e.order)
                     for e in equations if e is not defining[0]]
        derivative_of = {k: s for k, s in derivative_of.items() if k != d}
        derivative_of[v] = x
        velocity_of[x] = (d, v, defining[0].location)
    return equations, list(unknowns), derivative_of, velocity_of


def _check_regular(equations, unknowns, derivative_of):
    """Pantelides terminates iff equations and variables match when x and der(x) count as one."""
    def root(s):       # der(der(x)) and der(x) count as x
        while s in derivative_of:
            s = derivative_of[s]
        return s

    base = {s: root(s) for s in [*unknowns, *derivative_of]}
    names = sorted(set(base.values()), key=lambda s: s.name)
    index_of = {s: i for i, s in enumerate(names)}
    incidence = [sorted({index_of[base[s]] for s in e.residual.free_symbols if s in base}) for e in equations]
    var_to_eq, unmatched = maximum_matching(incidence)
    if unmatched or len(var_to_eq) < len(names):
        free = [names[v] for v in range(len(names)) if v not in var_to_eq]
        parts = []
        if free:
            parts.append("no equation determines " + ", ".join(s.name for s in free[:10]))
        if unmatched:
            parts.append("over-determined: " + "; ".join(
                f"0 = {equations[e].residual}" + (f" ({equations[e].location})" if equations[e].location else "")
                for e in unmatched[:5]))
        where = equations[unmatched[0]].location if unmatched else None
        raise StructureError("structurally singular model: " + "; ".join(parts), where)


def _select_dummies(equations, differentiated, variables, derivative, integral, index_of, keep_score):
    if not differentiated:
        return set()
    predecessor = {d: e for e, d in differentiated.items()}
    # H1: highest forms of the differentiated equations
    level = [e for e in range(len(equations)) if equations[e].order >= 1 and e not in differentiated]
    candidates = sorted({s for e in level for s in equations[e].residual.free_symbols
                         if s in index_of and s not in derivative and s in integral},
                        key=lambda s: s.name)
    rng = random.Random(0)
    point = {}
    dummies = set()
    while level:
        rows = [equations[e].residual for e in level]
        order = sorted(candidates, key=lambda s: (keep_score(integral[s]), s.name))
        chosen = _regular_columns(rows, order, point, rng)
        if chosen is None:
            raise StructureError(
                "singular system of differentiated constraints for "
                + ", ".join(s.name for s in candidates), equations[level[0]].location)
        dummies.update(chosen)
        level = [predecessor[e] for e in level if equations[predecessor[e]].order >= 1]
        candidates = sorted({integral[s] for s in chosen if integral[s] in integral}, key=lambda s: s.name)
    return dummies


def _regular_columns(rows, order, point, rng):
    """Greedily pick len(rows) columns from `order` whose Jacobian block is regular."""
    m = len(rows)
    if m == 0:
        return []
    jac = [[diff(r, s) for s in order] for r in rows]
    syms = sorted({s for row in jac for e in row for s in e.free_symbols}, key=lambda s: s.name)
    for s in syms:
        # relation values are booleans; everything else a generic real
        point.setdefault(s, sympy.true if s.name.startswith("__rel") else rng.uniform(0.5, 1.5))
    values = np.array([[float(e.xreplace({s: point[s] for s in e.free_symbols})) if e.free_symbols
                        else float(e) for e in row] for row in jac]) if order else np.zeros((m, 0))
    chosen = []
    for j in range(len(order)):
        trial = chosen + [j]
        if np.linalg.matrix_rank(values[:, trial]) == len(trial):
            chosen = trial
            if len(chosen) == m:
                return [order[i] for i in chosen]
    return None

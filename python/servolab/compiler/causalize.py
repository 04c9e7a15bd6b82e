"""Causalization: solve each BLT block for its unknowns.

A block of one equation linear in its unknown becomes an assignment.  A
block linear in all its unknowns (coefficients may depend on earlier
unknowns and on frozen relations) becomes a dense linear system solved at
run time by LU.  Anything else becomes a nonlinear system solved by Newton's
method with the analytic Jacobian.
"""

from dataclasses import dataclass, field

import sympy

from ..errors import StructureError
from .flatmodel import SourceLocation
from .structure import blt, maximum_matching
from .symbolic import diff

__all__ = ["Assignment", "LinearSystem", "NonlinearSystem", "causalize"]


@dataclass
class Assignment:
    """``target = expr``.

    Attributes
    ----------
    target : sympy.Symbol
        The variable computed.
    expr : sympy.Expr
        Its value from earlier steps, states, inputs, parameters and relations.
    location : SourceLocation or None
        The equation it was solved from.
    """

    target: sympy.Symbol
    expr: sympy.Expr
    location: SourceLocation | None = None

    def __post_init__(self):
        # a solved constant (der(x) = 0) may come back as a Python int
        self.expr = sympy.sympify(self.expr)


@dataclass
class LinearSystem:
    """``A x = b`` with ``A[i][j]``, ``b[i]`` expressions of known symbols.

    Attributes
    ----------
    unknowns : list of sympy.Symbol
        x, in the order of the columns.
    matrix : list of list of sympy.Expr
        A, row-major.
    rhs : list of sympy.Expr
        b.
    locations : list of SourceLocation or None
        The equations of the rows.
    """

    unknowns: list[sympy.Symbol]
    matrix: list[list[sympy.Expr]]
    rhs: list[sympy.Expr]
    locations: list[SourceLocation | None] = field(default_factory=list)


@dataclass
class NonlinearSystem:
    """``0 = residuals(unknowns)`` with ``jacobian[i][j] = d residual_i / d unknown_j``.

    Attributes
    ----------
    unknowns : list of sympy.Symbol
        The variables Newton's method solves for.
    residuals : list of sympy.Expr
        Zero at the solution.
    jacobian : list of list of sympy.Expr
        Analytic derivatives of the residuals, row-major.
    locations : list of SourceLocation or None
        The equations of the residuals.
    """

    unknowns: list[sympy.Symbol]
    residuals: list[sympy.Expr]
    jacobian: list[list[sympy.Expr]]
    locations: list[SourceLocation | None] = field(default_factory=list)


def _describe(equations, unknowns):
    eqs = "; ".join(f"0 = {e.residual}" + (f" ({e.location})" if e.location else "") for e in equations[:6])
    return f"unknowns {', '.join(s.name for s in unknowns)} in equations {eqs}"


def causalize(equations, unknowns):
    """Sort and solve the equations for the unknowns.

    Parameters
    ----------
    equations : list of Equation
    unknowns : list of sympy.Symbol

    Returns
    -------
    list of Assignment, LinearSystem or NonlinearSystem
        In evaluation order.

    Raises
    ------
    StructureError
        If the system is not balanced or structurally singular.
    """
    index_of = {s: i for i, s in enumerate(unknowns)}
    incidence = [sorted({index_of[s] for s in e.residual.free_symbols if s in index_of}) for e in equations]
    if len(equations) != len(unknowns):
        raise StructureError(
            f"{len(equations)} equations for {len(unknowns)} unknowns after index reduction")
    var_to_eq, unmatched = maximum_matching(incidence)
    if unmatched:
        free = [unknowns[v] for v in range(len(unknowns)) if v not in var_to_eq]
        bad = [equations[e] for e in unmatched]
        raise StructureError("structurally singular: no equation left for "
                             + _describe(bad, free), bad[0].location)
    eq_to_var = {e: v for v, e in var_to_eq.items()}
    steps = []
    for block in blt(incidence, var_to_eq):
        eqs = [equations[e] for e in block]
        syms = [unknowns[eq_to_var[e]] for e in block]
        steps.extend(_solve_block(eqs, syms))
    return steps


def _solve_block(eqs, syms):
    residuals = [e.residual for e in eqs]
    jac = [[diff(r, s) for s in syms] for r in residuals]
    symset = set(syms)
    linear = all(not (entry.free_symbols & symset) for row in jac for entry in row)
    if linear:
        zero = {s: 0 for s in syms}
        rhs = [-r.xreplace(zero) for r in residuals]
        if len(syms) == 1:
            coeff = jac[0][0]
            if coeff == 0:
                raise StructureError(f"equation 0 = {residuals[0]} does not determine {syms[0]}",
                                     eqs[0].location)
            return [Assignment(syms[0], rhs[0] / coeff if coeff != 1 else rhs[0], eqs[0].location)]
        if sympy.Matrix(jac).is_zero_matrix:
            raise StructureError("singular linear system: " + _describe(eqs, syms), eqs[0].location)
        return _tear(eqs, syms, jac)
    return [NonlinearSystem(syms, residuals, jac, [e.location for e in eqs])]


def _safe_pivot(coeff):
    """A coefficient an unknown may be solved with whatever the parameters and modes:
    a nonzero number, or an if-expression all of whose values are nonzero numbers."""
    if coeff.is_number:
        return coeff != 0
    if isinstance(coeff, sympy.Piecewise):
        return all(value.is_number and value != 0 for value, _ in coeff.args)
    return False


def _tear(eqs, syms, jac):
    """Tear a linear block: solve what can be solved one equation at a time with a safe
    pivot, leaving a smaller linear system in the tearing variables.

    Returns the steps: a LinearSystem for the tearing variables, then the
    assignments of the others (or the whole block as one LinearSystem when
    tearing gains nothing)."""
    n = len(syms)
    coeff = {(i, j): jac[i][j] for i in range(n) for j in range(n) if jac[i][j] != 0}
    def propagate(unsolved, remaining, solved):
        """Solve equations with one unsolved unknown and a safe pivot, as long as possible."""
        progress = True
        while progress:
            progress = False
            for i in remaining:
                free = [j for j in unsolved if (i, j) in coeff]
                if len(free) == 1 and _safe_pivot(coeff[(i, free[0])]):
                    solved.append((i, free[0]))
                    remaining.remove(i)
                    unsolved.remove(free[0])
                    progress = True
                    break

    unsolved, remaining, tearing, solved = list(range(n)), list(range(n)), [], []
    propagate(unsolved, remaining, solved)
    while unsolved:
        # tear the unknown that lets most of the others be solved (one step of look-ahead),
        # then the one occurring in most remaining equations, then the first
        def gain(j):
            u, r, sv = [k for k in unsolved if k != j], list(remaining), []
            propagate(u, r, sv)
            return (len(sv), sum((i, j) in coeff for i in remaining), -j)

        j = max(unsolved, key=gain)
        tearing.append(j)
        unsolved.remove(j)
        propagate(unsolved, remaining, solved)
    if len(tearing) >= n - 1 or len(remaining) != len(tearing):
        return [LinearSystem(syms, jac, [-e.residual.xreplace({s: 0 for s in syms}) for e in eqs],
                             [e.location for e in eqs])]
    assignments = []
    value_of = {}
    for i, j in solved:
        expr = sympy.expand(syms[j] - eqs[i].residual / coeff[(i, j)])
        assignments.append(Assignment(syms[j], expr, eqs[i].location))
        value_of[syms[j]] = expr.xreplace(value_of)
    torn = [syms[j] for j in tearing]
    residuals = [sympy.expand(eqs[i].residual.xreplace(value_of)) for i in remaining]
    matrix = [[diff(r, t) for t in torn] for r in residuals]
    rhs = [-r.xreplace({t: 0 for t in torn}) for r in residuals]
    if len(torn) == 1:
        system = Assignment(torn[0], rhs[0] / matrix[0][0], eqs[remaining[0]].location)
    else:
        system = LinearSystem(torn, matrix, rhs, [eqs[i].location for i in remaining])
    return [system] + assignments

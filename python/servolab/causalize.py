"""Causalization: solve each BLT block for its unknowns.

A block of one equation linear in its unknown becomes an assignment.  A
block linear in all its unknowns (coefficients may depend on earlier
unknowns and on frozen relations) becomes a dense linear system solved at
run time by LU.  Anything else becomes a nonlinear system solved by Newton's
method with the analytic Jacobian.
"""

from dataclasses import dataclass, field

import sympy

from .errors import StructureError
from .structure import blt, maximum_matching

__all__ = ["Assignment", "LinearSystem", "NonlinearSystem", "causalize"]


@dataclass
class Assignment:
    """``target = expr``."""

    target: sympy.Symbol
    expr: sympy.Expr
    location: object = None


@dataclass
class LinearSystem:
    """``A x = b`` with ``A[i][j]``, ``b[i]`` expressions of known symbols."""

    unknowns: list
    matrix: list
    rhs: list
    locations: list = field(default_factory=list)


@dataclass
class NonlinearSystem:
    """``0 = residuals(unknowns)`` with ``jacobian[i][j] = d residual_i / d unknown_j``."""

    unknowns: list
    residuals: list
    jacobian: list
    locations: list = field(default_factory=list)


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
        steps.append(_solve_block(eqs, syms))
    return steps


def _solve_block(eqs, syms):
    residuals = [e.residual for e in eqs]
    jac = [[sympy.diff(r, s) for s in syms] for r in residuals]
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
            return Assignment(syms[0], rhs[0] / coeff if coeff != 1 else rhs[0], eqs[0].location)
        if sympy.Matrix(jac).is_zero_matrix:
            raise StructureError("singular linear system: " + _describe(eqs, syms), eqs[0].location)
        return LinearSystem(syms, jac, rhs, [e.location for e in eqs])
    return NonlinearSystem(syms, residuals, jac, [e.location for e in eqs])

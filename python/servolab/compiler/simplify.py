"""Shorter linear systems for mechanisms.

A planar chain flattened from frames and bodies gives the linear system for
its accelerations in terms of the frames' absolute positions and angles:
the entries of the mass matrix are long sums whose terms cancel only once
those positions are written in the joint angles and the products of sines
and cosines are turned into sums (the angle-addition formulas).  This pass
does exactly that for each entry of a linear system, and keeps the result
where it is shorter: the two-link arm's mass matrix becomes the textbook
H(q), a function of the elbow angle only (lecture notes eq 7.1.12).
"""

import sympy
from sympy.simplify.fu import TR8

from .causalize import Assignment, LinearSystem

__all__ = ["simplify_linear_systems"]

#: Assignments substituted into the entries: at most this many operations, without branches,
#: nested up to _INLINE_DEPTH deep (frame positions and angles of a chain).
_INLINE_OPS = 40
_INLINE_DEPTH = 6


def simplify_linear_systems(steps):
    """The steps with the trigonometric entries of their linear systems simplified.

    Parameters
    ----------
    steps : list of Assignment, LinearSystem or NonlinearSystem
        In evaluation order (:func:`~servolab.compiler.causalize.causalize`).

    Returns
    -------
    list
        The same steps, each linear system with every entry that contains a
        sine or cosine replaced by an equal, shorter expression where one is
        found: the earlier small assignments substituted, products of sines
        and cosines turned into sums, the terms collected by sine and cosine
        with common factors taken out.  Exact algebra:
        the values change by rounding only.
    """
    definitions = {}
    out = []
    for step in steps:
        if isinstance(step, LinearSystem):
            step = LinearSystem(step.unknowns,
                                [[_shorter(e, definitions) for e in row] for row in step.matrix],
                                [_shorter(e, definitions) for e in step.rhs], step.locations)
        elif (isinstance(step, Assignment) and not step.expr.has(sympy.Piecewise)
              and sympy.count_ops(step.expr) <= _INLINE_OPS):
            definitions[step.target] = step.expr
        out.append(step)
    return out


def _shorter(expr, definitions):
    inlined = expr
    for _ in range(_INLINE_DEPTH):
        known = {s: definitions[s] for s in inlined.free_symbols if s in definitions}
        if not known:
            break
        inlined = inlined.xreplace(known)
    if not inlined.has(sympy.sin, sympy.cos):
        return expr
    candidate = _collected(sympy.expand(TR8(sympy.expand(inlined))))
    return candidate if sympy.count_ops(candidate) < sympy.count_ops(expr) else expr


def _collected(expr):
    """`expr` as a sum over its sines and cosines, their coefficients with common factors out."""
    trig = sorted(expr.atoms(sympy.sin, sympy.cos), key=sympy.default_sort_key)
    return sympy.collect(expr, trig, func=sympy.factor_terms)

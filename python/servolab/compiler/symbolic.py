"""Symbolic differentiation shared by the passes and the C generator.

The back-end differentiates the same expressions again and again (alias
detection and block solution; the mode analysis once for ``config.h`` and
once for ``model.c``), mostly sums of products linear in the symbol, and
most entries of a block's Jacobian are derivatives by a symbol the
expression does not contain.  sympy's general machinery takes about a
millisecond for each of those; :func:`diff` takes the sum and product rules
itself, as sympy applies them, and leaves the rest to sympy.
"""

import functools

import sympy

__all__ = ["diff"]


def diff(expr, sym):
    """``sympy.diff(expr, sym)``, the same expression, computed faster.

    Parameters
    ----------
    expr : sympy.Expr
        The expression.
    sym : sympy.Symbol
        The symbol to differentiate by.

    Returns
    -------
    sympy.Expr
        The derivative, as sympy builds it.
    """
    if sym not in expr.free_symbols:
        return sympy.S.Zero     # what sympy.diff returns then, after its own search
    return _nonzero_derivative(expr, sym)


# expressions are immutable and hash by structure: equal ones have the same derivative
@functools.lru_cache(maxsize=1 << 16)
def _nonzero_derivative(expr, sym):
    if expr == sym:
        return sympy.S.One
    if isinstance(expr, sympy.Add):
        # sympy's Add._eval_derivative
        return sympy.Add(*[diff(term, sym) for term in expr.args])
    if isinstance(expr, sympy.Mul):
        varying = [f for f in expr.args if sym in f.free_symbols]
        if len(varying) == 1:
            # sympy's Leibniz rule, whose other terms are zero with one factor depending on sym
            return sympy.Mul(*[diff(f, sym) if f is varying[0] else f for f in expr.args])
    return sympy.diff(expr, sym)

"""Alias elimination: remove equations ``a = b``, ``a = -b``, ``a = k*b`` and ``a = c``.

Connections produce many such equations; removing them before structural
analysis keeps the systems small.  An eliminated variable is computed after
the model evaluation from the variable it aliases.  ``k`` and ``c`` may be
parameter expressions (a gear ratio), never time-varying ones, so
``der(a) = k*der(b)`` holds too.
"""

from collections import defaultdict

import sympy

from .flatmodel import TIME
from .symbolic import diff

__all__ = ["eliminate_aliases"]


def _numeric_unit(c):
    """+1 or -1 if `c` is numerically plus or minus one, else None."""
    if c.is_number and abs(abs(float(c)) - 1.0) < 1e-15:
        return 1 if float(c) > 0 else -1
    return None


def _keep_score(var, differentiated):
    """Higher scores are kept as representatives."""
    return (
        var.kind == "input",
        var.symbol in differentiated,
        var.state_select in ("prefer", "always"),
        var.top_level,
        -var.name.count("."),
        -len(var.name),
    )


def eliminate_aliases(flat, known):
    """Remove alias equations from `flat` in place.

    Parameters
    ----------
    flat : FlatModel
        The model; its equations and relations are rewritten.
    known : set of sympy.Symbol
        Symbols constant in time (parameters and constants).

    Returns
    -------
    list of (Variable, sympy.Expr)
        Eliminated variables with the expression computing each of them, in
        an order where every expression only uses remaining variables.
    """
    variables = {v.symbol: v for v in flat.variables}
    der_of = {x: d for d, x in flat.derivative_of.items()}
    aliases = {}  # symbol -> _Alias, its expression in remaining symbols
    rewriter = _Rewriter()
    for eq in flat.equations:
        rewriter.track(eq, "residual")
    for rel in flat.relations:
        rewriter.track(rel, "lhs")
        rewriter.track(rel, "rhs")
    changed = True
    while changed:
        changed = False
        differentiated = {flat.derivative_of[s] for e in flat.equations for s in e.residual.free_symbols
                          if s in flat.derivative_of}
        removed = set()
        for eq in flat.equations:
            found = _alias_of(eq.residual, variables, known, der_of, differentiated)
            if found is None:
                continue
            target, expr = found
            removed.add(id(eq))
            rewriter.untrack(eq, "residual")
            _transfer_start(variables[target], expr, variables)
            mapping = {target: expr}
            if target in der_of:
                mapping[der_of[target]] = _time_derivative(expr, der_of)
            rewriter.substitute(mapping)
            aliases[target] = _Alias(expr)
            rewriter.track(aliases[target], "expr")
            if target in differentiated:    # der(target) now reads der() of its representatives
                differentiated |= {s for s in expr.free_symbols if s in der_of}
            changed = True
        flat.equations[:] = [eq for eq in flat.equations if id(eq) not in removed]
    return [(variables[s], a.expr) for s, a in aliases.items()]


class _Alias:
    """The expression of an eliminated variable, rewritten as later aliases are eliminated."""

    def __init__(self, expr):
        self.expr = expr


class _Rewriter:
    """The expressions alias elimination rewrites, by the symbols they contain.

    An alias is substituted only into the expressions that contain it (``xreplace``
    returns the others unchanged): rewriting every equation, relation and earlier
    alias for each alias found made the pass quadratic in the size of the model.
    """

    def __init__(self):
        self._symbols = {}                   # (id, attribute) -> free symbols of its expression
        self._objects = {}                   # (id, attribute) -> the object holding the expression
        self._containing = defaultdict(set)  # symbol -> (id, attribute) of the expressions with it

    def track(self, obj, attr):
        """Rewrite ``obj.<attr>`` from now on."""
        key = (id(obj), attr)
        self._objects[key] = obj
        self._index(key, getattr(obj, attr).free_symbols)

    def untrack(self, obj, attr):
        """Stop rewriting ``obj.<attr>``."""
        key = (id(obj), attr)
        for s in self._symbols.pop(key):
            self._containing[s].discard(key)
        del self._objects[key]

    def substitute(self, mapping):
        """``xreplace(mapping)`` in every tracked expression that contains one of its keys."""
        for key in set().union(*(self._containing.get(s, ()) for s in mapping)):
            obj, attr = self._objects[key], key[1]
            expr = getattr(obj, attr).xreplace(mapping)
            setattr(obj, attr, expr)
            for s in self._symbols.pop(key):
                self._containing[s].discard(key)
            self._index(key, expr.free_symbols)

    def _index(self, key, symbols):
        self._symbols[key] = symbols
        for s in symbols:
            self._containing[s].add(key)


def _time_derivative(expr, der_of):
    # expr is k*b + c with k, c constant in time
    return sympy.Add(*[diff(expr, s) * der_of[s]
                       for s in sorted(expr.free_symbols, key=str) if s in der_of])


def _alias_of(residual, variables, known, der_of, differentiated):
    unknowns = [s for s in residual.free_symbols
                if s in variables and s not in known
                and variables[s].kind in ("continuous", "input", "discrete")]
    if len(unknowns) not in (1, 2) or residual.free_symbols - set(unknowns) - known:
        return None
    if residual.has(TIME) or residual.has(sympy.Piecewise):
        return None
    # free_symbols is a set: break ties by name so the result does not depend on hashing
    unknowns.sort(key=lambda s: (_keep_score(variables[s], differentiated), s.name))
    coeffs = {}
    for s in unknowns:
        c = diff(residual, s)
        if not c.free_symbols <= known or c == 0:
            return None
        coeffs[s] = c
    rest = sympy.expand(residual - sum(coeffs[s] * s for s in unknowns))
    if not rest.free_symbols <= known:
        return None
    # candidates to eliminate, least wanted representative first
    for target in unknowns:
        var = variables[target]
        if var.kind == "input":
            continue
        others = [s for s in unknowns if s != target]
        if target in differentiated and (not others or any(s not in der_of for s in others)):
            continue  # a state is no constant, and der(target) must not need der(input)
        if any(variables[s].type != var.type for s in others):
            continue
        sign = _numeric_unit(coeffs[target])
        if sign is None:
            continue
        expr = -sign * (rest + sum(coeffs[s] * s for s in others))
        return target, sympy.expand(expr)
    return None


def _transfer_start(var, expr, variables):
    """A fixed start value of an eliminated variable becomes the representative's."""
    if not var.fixed or var.start is None:
        return
    syms = [s for s in expr.free_symbols if s in variables and variables[s].kind != "parameter"
            and variables[s].kind != "constant"]
    if len(syms) != 1:
        return
    rep = variables[syms[0]]
    if rep.fixed:
        return
    k = diff(expr, rep.symbol)
    c = expr.subs(rep.symbol, 0)
    rep.start = sympy.simplify((var.start - c) / k)
    rep.fixed = True

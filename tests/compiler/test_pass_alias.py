"""Unit tests of the alias-elimination pass (:func:`servolab.compiler.alias.eliminate_aliases`).

The flat models are built here directly as FlatModel / sympy objects, not through rumoca, so a
failure points at the pass.  Expected alias maps are worked out by hand in each test.
"""

import pytest
import sympy

from servolab.compiler.alias import eliminate_aliases
from servolab.compiler.flatmodel import TIME, Equation, FlatModel, Relation, Variable


def real(name):
    return sympy.Symbol(name, real=True)


def der(sym):
    return real(f"der({sym.name})")


def model(continuous, equations, parameters=(), inputs=(), states=(), **attrs):
    """A FlatModel of the given names; `states` get a der() symbol; `attrs[name]` sets Variable fields."""
    variables = []
    for kind, names in (("continuous", continuous), ("parameter", parameters), ("input", inputs)):
        for n in names:
            causality = {"parameter": "parameter", "input": "input"}.get(kind, "local")
            variables.append(Variable(n, kind, "Real", causality, real(n), **attrs.get(n, {})))
    flat = FlatModel("M", variables=variables, equations=[Equation(e) for e in equations])
    flat.derivative_of = {der(real(n)): real(n) for n in states}
    return flat, {real(n) for n in parameters} | {TIME}


def alias_map(result):
    return {v.name: sympy.expand(e) for v, e in result}


a, b, c, d, e, y, k, u = (real(n) for n in "a b c d e y k u".split())


def test_chain_sign_factor_and_constant_alias():
    # a = b, b = -c, c = 2*d, e = k (constant alias); d is a state, y = a*c and the ODE are no aliases
    flat, known = model("a b c d e y".split(), [a - b, b + c, c - 2 * d, e - k, y - a * c, der(d) + d - e],
                        parameters=["k"], states=["d"])
    flat.relations = [Relation(">", a, e, real("__rel0"))]
    result = eliminate_aliases(flat, known)
    # by hand: c = 2d, b = -c = -2d, a = b = -2d, e = k
    assert alias_map(result) == {"a": -2 * d, "b": -2 * d, "c": 2 * d, "e": k}
    remaining = {s for eq in flat.equations for s in eq.residual.free_symbols}
    assert {sympy.expand(eq.residual) for eq in flat.equations} == {y + 4 * d**2, der(d) + d - k}
    assert not remaining & {a, b, c, e}
    # every alias expression only uses variables that remain (and parameters)
    for _, expr in result:
        assert expr.free_symbols <= {d, k}
    # relations are rewritten too
    assert sympy.expand(flat.relations[0].lhs - flat.relations[0].rhs) == -2 * d - k


def test_parameter_factor_and_der_of_alias_when_both_sides_are_states():
    # a = k*b with both a and b states: a (coefficient 1) goes, der(a) becomes k*der(b)
    flat, known = model(["a", "b", "y"], [a - k * b, der(a) - y, der(b) + b - u],
                        parameters=["k"], inputs=["u"], states=["a", "b"])
    result = eliminate_aliases(flat, known)
    assert alias_map(result) == {"a": k * b}
    residuals = [sympy.expand(eq.residual) for eq in flat.equations]
    assert residuals == [sympy.expand(k * der(b) - y), der(b) + b - u]


@pytest.mark.parametrize("keep", ["a.phi", "b.phi"])
def test_which_state_is_kept_follows_state_select(keep):
    # a.phi = b.phi, both states: names alone would keep b.phi; stateSelect=prefer decides
    pa, pb, w = real("a.phi"), real("b.phi"), real("w")
    flat, known = model(["a.phi", "b.phi", "w"], [pa - pb, der(pa) - w, der(pb) + pb],
                        states=["a.phi", "b.phi"], **{keep: {"state_select": "prefer"}})
    result = eliminate_aliases(flat, known)
    kept, gone = (pa, pb) if keep == "a.phi" else (pb, pa)
    assert alias_map(result) == {gone.name: kept}
    used = {s for eq in flat.equations for s in eq.residual.free_symbols}
    assert kept in used and der(kept) in used
    assert gone not in used and der(gone) not in used


def test_top_level_variable_is_kept_over_component_variable():
    inner = real("inertia.w")
    flat, known = model(["inertia.w", "w"], [real("w") - inner, der(inner) + inner], states=["inertia.w"])
    # inertia.w is differentiated, so it is kept even though w is top-level
    assert alias_map(eliminate_aliases(flat, known)) == {"w": inner}
    flat, known = model(["inertia.w", "w"], [real("w") + inner, inner - sympy.sin(TIME)])
    assert alias_map(eliminate_aliases(flat, known)) == {"inertia.w": -real("w")}


def test_inputs_are_never_eliminated():
    flat, known = model(["a"], [u - a], inputs=["u"])
    assert alias_map(eliminate_aliases(flat, known)) == {"a": u}
    assert flat.equations == []


@pytest.mark.parametrize("residual", [
    y - sympy.sin(a),        # nonlinear
    y - a * b,               # product of unknowns
    y - 2 * a - TIME,        # time-varying offset
    y - sympy.Piecewise((a, a > 0), (b, True)),
    a - 3,                   # a is a state: not a constant
    2 * b - a,               # a = 2*b would need der(b), b has none; b has no unit coefficient
], ids=["sin", "product", "time", "piecewise", "state_constant", "state_nonunit"])
def test_non_alias_equations_are_left_intact(residual):
    flat, known = model(["a", "b", "y"], [residual, der(a) + a], states=["a"])
    assert eliminate_aliases(flat, known) == []
    assert [eq.residual for eq in flat.equations] == [residual, der(a) + a]


def test_fixed_start_moves_to_the_representative():
    # c = 2*d with c(start=4, fixed=true): the kept d must start at 2, fixed
    flat, known = model(["c", "d"], [c - 2 * d, der(d) + d], states=["d"],
                        c={"start": sympy.Integer(4), "fixed": True})
    eliminate_aliases(flat, known)
    rep = flat.variable("d")
    assert rep.fixed is True and rep.start == 2


def test_derivative_survives_when_an_alias_becomes_differentiated_during_a_sweep():
    # der(b) is declared but not used until a = 2*b turns der(a) into 2*der(b)
    flat, known = model(["a", "b", "c"], [a - 2 * b, b - c, der(a) + a], states=["a", "b"])
    result = eliminate_aliases(flat, known)
    assert alias_map(result) == {"a": 2 * b, "c": b}
    assert [sympy.expand(eq.residual) for eq in flat.equations] == [2 * der(b) + 2 * b]

"""Unit tests of index reduction (:func:`servolab.compiler.index_reduction.reduce_index`):
Pantelides' algorithm and the dummy-derivative state selection.

Systems: the Cartesian pendulum (index 3) and two inertias coupled by an ideal gear after alias
elimination (index 2), written here as sympy equations.  The expected differentiations and states
are the textbook results (Pantelides 1988, Mattsson & Söderlind 1993), derived by hand below.
"""

import pytest
import sympy

from servolab.compiler.flatmodel import Equation
from servolab.compiler.index_reduction import reduce_index
from servolab.compiler.structure import maximum_matching
from servolab.errors import StructureError


def real(name):
    return sympy.Symbol(name, real=True)


def der(sym):
    return real(f"der({sym.name})")


def scorer(preferred=()):
    """keep_score: 1 for the preferred states, 0 otherwise."""
    names = set(preferred)
    return lambda s: (1 if s.name in names else 0,)


x, y, vx, vy, lam = (real(n) for n in ("x", "y", "vx", "vy", "lambda"))
m, g, L = (real(n) for n in ("m", "g", "L"))
PENDULUM = [der(x) - vx, der(y) - vy, m * der(vx) + lam * x, m * der(vy) + lam * y + m * g,
            x**2 + y**2 - L**2]


def pendulum(keep_score):
    equations = [Equation(e) for e in PENDULUM]
    derivative_of = {der(s): s for s in (x, y, vx, vy)}
    return reduce_index(equations, [x, y, vx, vy, lam], derivative_of, {m, g, L}, keep_score)


def test_pendulum_differentiates_the_constraint_twice_and_the_velocity_equations_once():
    reduced = pendulum(scorer())
    by_order = {}
    for eq in reduced.equations:
        by_order.setdefault(eq.order, set()).add(sympy.expand(eq.residual))
    dx, dy = der(x), der(y)
    assert by_order[0] == {sympy.expand(e) for e in PENDULUM}
    # d/dt of the constraint, of der(x) = vx and of der(y) = vy
    assert by_order[1] == {2 * x * dx + 2 * y * dy, der(dx) - der(vx), der(dy) - der(vy)}
    assert by_order[2] == {sympy.expand(2 * dx**2 + 2 * x * der(dx) + 2 * dy**2 + 2 * y * der(dy))}
    assert set(by_order) == {0, 1, 2}


@pytest.mark.parametrize("preferred,states", [
    (("x", "vx"), ["vx", "x"]),
    (("y", "vy"), ["vy", "y"]),
    # also valid: der(x) from der(x) = vx, der(y) from the differentiated constraint (y != 0)
    (("vx", "y"), ["vx", "y"]),
])
def test_pendulum_keeps_one_position_and_one_velocity(preferred, states):
    reduced = pendulum(scorer(preferred))
    assert [s.name for s in reduced.states] == states
    assert reduced.derivative == {real(n): der(real(n)) for n in states}
    # the other position's and velocity's derivatives are dummies, and both second derivatives
    q = y if "x" in states else x
    vq = vy if "vx" in states else vx
    assert set(reduced.dummies) == {der(q), der(vq), der(der(x)), der(der(y))}


def test_pendulum_default_state_selection():
    reduced = pendulum(scorer())
    names = [s.name for s in reduced.states]
    assert len(names) == 2 and names[0] in ("vx", "vy") and names[1] in ("x", "y")
    assert len(reduced.dummies) == 4


def test_pendulum_after_reduction_is_square_and_structurally_nonsingular():
    reduced = pendulum(scorer(("y", "vy")))
    # 5 original + 4 differentiated equations; unknowns: x, vx, lambda, the 4 dummies, der(y), der(vy)
    assert len(reduced.equations) == 9
    assert set(reduced.unknowns) == {x, vx, lam, der(x), der(vx), der(der(x)), der(der(y)), der(y), der(vy)}
    index_of = {s: i for i, s in enumerate(reduced.unknowns)}
    incidence = [[index_of[s] for s in e.residual.free_symbols if s in index_of] for e in reduced.equations]
    var_to_eq, unmatched = maximum_matching(incidence)
    assert unmatched == [] and len(var_to_eq) == 9


# Two inertias through an ideal gear phi1 = r*phi2, after alias elimination removed phi1
# (der(phi1) = r*der(phi2)):  w1 = r*der(phi2), J1*der(w1) = T - ta, J2*der(w2) = r*ta - d*w2,
# w2 = der(phi2).  der(phi2) is determined twice: the two velocity equations are differentiated once.
phi2, w1, w2, ta = (real(n) for n in ("phi2", "w1", "w2", "ta"))
J1, J2, r, T, d = (real(n) for n in ("J1", "J2", "r", "T", "d"))
GEAR = [w1 - r * der(phi2), J1 * der(w1) - T + ta, J2 * der(w2) - r * ta + d * w2, w2 - der(phi2)]


@pytest.mark.parametrize("preferred,states", [((), ["phi2", "w2"]), (("w1",), ["phi2", "w1"]),
                                              (("w2",), ["phi2", "w2"])])
def test_geared_inertias_index_two(preferred, states):
    derivative_of = {der(s): s for s in (phi2, w1, w2)}
    reduced = reduce_index([Equation(e) for e in GEAR], [phi2, w1, w2, ta], derivative_of,
                           {J1, J2, r, T, d}, scorer(preferred))
    differentiated = {sympy.expand(e.residual) for e in reduced.equations if e.order == 1}
    assert differentiated == {der(w1) - r * der(der(phi2)), der(w2) - der(der(phi2))}
    assert max(e.order for e in reduced.equations) == 1
    assert [s.name for s in reduced.states] == states
    other = w2 if states[1] == "w1" else w1
    assert set(reduced.dummies) == {der(der(phi2)), der(other)}
    assert len(reduced.unknowns) == len(reduced.equations) == 6


def test_index_one_system_is_left_alone():
    # J*der(w) = T - d*w, der(phi) = w: nothing to differentiate, both are states
    phi, w = real("phi"), real("w")
    eqs = [Equation(J1 * der(w) - T + d * w), Equation(der(phi) - w)]
    reduced = reduce_index(eqs, [phi, w], {der(phi): phi, der(w): w}, {J1, T, d}, scorer())
    assert [e.residual for e in reduced.equations] == [e.residual for e in eqs]
    assert [s.name for s in reduced.states] == ["phi", "w"] and reduced.dummies == []
    assert set(reduced.unknowns) == {der(phi), der(w)}


def test_structurally_singular_model_names_the_undetermined_variable():
    a, b_free = real("a"), real("b_free")
    eqs = [Equation(der(a) + a), Equation(a - 1)]
    with pytest.raises(StructureError, match="no equation determines b_free"):
        reduce_index(eqs, [a, b_free], {der(a): a}, set(), scorer())

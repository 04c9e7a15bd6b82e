"""Unit tests of causalization (:func:`servolab.compiler.causalize.causalize`): assignments, the
tearing of linear blocks with safe pivots, and nonlinear blocks.

The steps are evaluated here at numeric parameter values and compared with numpy.linalg.solve
of the same equations (built independently with sympy.linear_eq_to_matrix) or a hand solution.
"""

import numpy as np
import pytest
import sympy

from servolab.compiler.causalize import Assignment, LinearSystem, NonlinearSystem, causalize
from servolab.compiler.flatmodel import Equation


def real(names):
    return sympy.symbols(names, real=True)


def evaluate(steps, values):
    """Run the steps in order; every step may only use values known before it."""
    values = dict(values)

    def num(expr):
        missing = expr.free_symbols - set(values)
        assert not missing, f"{expr} uses {missing} before they are computed"
        return float(expr.xreplace(values))

    for step in steps:
        if isinstance(step, Assignment):
            values[step.target] = num(step.expr)
        elif isinstance(step, LinearSystem):
            A = np.array([[num(e) for e in row] for row in step.matrix])
            sol = np.linalg.solve(A, np.array([num(e) for e in step.rhs]))
            values.update(zip(step.unknowns, sol, strict=True))
        else:  # Newton with the step's own Jacobian, from 1 for every unknown
            guess = {**values, **{s: 1.0 for s in step.unknowns}}
            for _ in range(50):
                F = np.array([float(e.xreplace(guess)) for e in step.residuals])
                J = np.array([[float(e.xreplace(guess)) for e in row] for row in step.jacobian])
                dx = np.linalg.solve(J, -F)
                guess.update({s: guess[s] + dxi for s, dxi in zip(step.unknowns, dx, strict=True)})
            values.update({s: guess[s] for s in step.unknowns})
    return values


U, R1, R2, R3, R4, R5 = real("U R1 R2 R3 R4 R5")
vb, vc, i1, i2, i3, i4, i5 = real("vb vc i1 i2 i3 i4 i5")
BRIDGE_UNKNOWNS = [vb, vc, i1, i2, i3, i4, i5]
# Wheatstone bridge: U feeds node a; R1 a-b, R2 b-0, R3 a-c, R4 c-0, R5 b-c; KCL at b and c
BRIDGE = [R1 * i1 - (U - vb), R2 * i2 - vb, R3 * i3 - (U - vc), R4 * i4 - vc, R5 * i5 - (vb - vc),
          i1 - i2 - i5, i3 - i4 + i5]
PARAMS = {U: 12.0, R1: 1.0, R2: 2.0, R3: 3.0, R4: 4.0, R5: 5.0}


def test_bridge_is_one_torn_linear_block_with_the_exact_solution():
    steps = causalize([Equation(e) for e in BRIDGE], BRIDGE_UNKNOWNS)
    assert not any(isinstance(s, NonlinearSystem) for s in steps)
    torn = [s for s in steps if isinstance(s, LinearSystem)]
    assert len(torn) == 1 and 1 < len(torn[0].unknowns) < 7, "the 7x7 loop is torn to a smaller system"
    A, b = sympy.linear_eq_to_matrix(BRIDGE, BRIDGE_UNKNOWNS)
    expected = np.linalg.solve(np.array(A.subs(PARAMS), dtype=float), np.array(b.subs(PARAMS), dtype=float))
    values = evaluate(steps, PARAMS)
    assert [values[s] for s in BRIDGE_UNKNOWNS] == pytest.approx(expected.ravel(), rel=1e-12)


def test_bridge_tearing_never_divides_by_a_parameter():
    # a resistor equation R*i = dv may give dv (coefficient 1), never i (division by R, zero for R = 0)
    steps = causalize([Equation(e) for e in BRIDGE], BRIDGE_UNKNOWNS)
    for step in steps:
        if isinstance(step, Assignment):
            assert sympy.denom(sympy.together(step.expr)).is_number, step
    # the result also holds for a short-circuited bridge branch (R5 = 0: vb = vc)
    shorted = {**PARAMS, R5: 0.0}
    values = evaluate(steps, shorted)
    assert values[vb] == pytest.approx(values[vc])
    # by hand: R1 || R3 in series with R2 || R4: vb = U * (R2||R4) / (R1||R3 + R2||R4)
    par = lambda p, q: p * q / (p + q)  # noqa: E731
    assert values[vb] == pytest.approx(12.0 * par(2.0, 4.0) / (par(1.0, 3.0) + par(2.0, 4.0)), rel=1e-12)


def test_three_by_three_numeric_loop():
    x1, x2, x3 = real("x1 x2 x3")
    # x = (1, 2, 3) by construction
    eqs = [2 * x1 + x2 - x3 - 1, x1 - 3 * x2 + 2 * x3 - 1, -x1 + x2 + 4 * x3 - 13]
    steps = causalize([Equation(e) for e in eqs], [x1, x2, x3])
    assert len(steps) >= 1 and not any(isinstance(s, NonlinearSystem) for s in steps)
    values = evaluate(steps, {})
    assert [values[x1], values[x2], values[x3]] == pytest.approx([1.0, 2.0, 3.0], rel=1e-12)


def test_loop_without_safe_pivot_stays_one_linear_system():
    # every coefficient is a parameter: nothing can be solved without dividing by p or q
    p, q = real("p q")
    x1, x2, x3 = real("x1 x2 x3")
    eqs = [p * x1 + q * x2 - 1, q * x2 + p * x3 - 2, p * x3 + q * x1 - 3]
    steps = causalize([Equation(e) for e in eqs], [x1, x2, x3])
    assert len(steps) == 1 and isinstance(steps[0], LinearSystem)
    assert set(steps[0].unknowns) == {x1, x2, x3}
    A, b = sympy.linear_eq_to_matrix(eqs, [x1, x2, x3])
    at = {p: 2.0, q: 0.5}
    expected = np.linalg.solve(np.array(A.subs(at), dtype=float), np.array(b.subs(at), dtype=float)).ravel()
    values = evaluate(steps, at)
    assert [values[x1], values[x2], values[x3]] == pytest.approx(expected, rel=1e-12)


def test_linear_singleton_with_coefficient_from_an_earlier_block():
    # y first (y = 2), then y*z = 3 is linear in z with coefficient y: z = 3/y
    y, z = real("y z")
    steps = causalize([Equation(y * z - 3), Equation(y - 2)], [z, y])
    assert [type(s) for s in steps] == [Assignment, Assignment]
    assert [s.target for s in steps] == [y, z]
    assert sympy.simplify(steps[1].expr - 3 / y) == 0


def test_nonlinear_block_is_recognised_and_solved():
    # x**2 + y = 3, x + y**2 = 5 has the root (1, 2) next to (1, 1)
    x, y = real("x y")
    steps = causalize([Equation(x**2 + y - 3), Equation(x + y**2 - 5)], [x, y])
    assert len(steps) == 1 and isinstance(steps[0], NonlinearSystem)
    block = steps[0]
    assert set(block.unknowns) == {x, y}
    f, h = x**2 + y - 3, x + y**2 - 5
    hand = {(f, x): 2 * x, (f, y): 1, (h, x): 1, (h, y): 2 * y}
    for residual, row in zip(block.residuals, block.jacobian, strict=True):
        assert [hand[(residual, s)] for s in block.unknowns] == row
    values = evaluate(steps, {})
    assert (values[x], values[y]) == pytest.approx((1.0, 2.0), rel=1e-10)


def test_nonlinear_scalar_equation_is_a_nonlinear_block():
    x, = real("x,")
    steps = causalize([Equation(sympy.sin(x) + x - 1)], [x])
    assert len(steps) == 1 and isinstance(steps[0], NonlinearSystem)
    root = float(sympy.nsolve(sympy.sin(x) + x - 1, x, 0.5))
    assert evaluate(steps, {})[x] == pytest.approx(root, rel=1e-12)

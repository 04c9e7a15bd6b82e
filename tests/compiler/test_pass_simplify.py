"""Unit tests of the linear systems' simplification (:mod:`servolab.compiler.simplify`) and of the
per-row mode analysis of the Jacobian (:func:`servolab.compiler.codegen.jacobian_rows`).

The mass matrix of a two-link chain written with absolute frame positions, as a flattened planar
multibody model gives it, must become the closed form of the lecture notes (eq 7.1.12, written
here by hand), equal to the original at random values and shorter than it.
"""

import random

import sympy

from servolab.compiler.causalize import Assignment, LinearSystem
from servolab.compiler.codegen import jacobian_rows
from servolab.compiler.frontend import load_flat_model
from servolab.compiler.pipeline import compile_flat_model
from servolab.compiler.simplify import simplify_linear_systems

q1, q2, l1, lc1, lc2, m1, m2, I1, I2 = sympy.symbols("q1 q2 l1 lc1 lc2 m1 m2 I1 I2", real=True)
x0, y0 = sympy.symbols("x0 y0", real=True)   # the base's position (parameters)
x1, y1, a2, xc2, yc2, xc1, yc1, s = sympy.symbols("x1 y1 a2 xc2 yc2 xc1 yc1 s", real=True)
acc1, acc2 = sympy.symbols("acc1 acc2", real=True)
cos, sin = sympy.cos, sympy.sin

# frame positions and angles as the flattened chain computes them, then H11 and H12 from them
CHAIN = [
    Assignment(x1, x0 + l1 * cos(q1)),
    Assignment(y1, y0 + l1 * sin(q1)),
    Assignment(xc1, x0 + lc1 * cos(q1)),
    Assignment(yc1, y0 + lc1 * sin(q1)),
    Assignment(a2, q1 + q2),
    Assignment(xc2, x1 + lc2 * cos(a2)),
    Assignment(yc2, y1 + lc2 * sin(a2)),
]
# moments about the base of the bodies' inertia forces, expanded, as tearing leaves them
H11 = sympy.expand(m1 * ((xc1 - x0)**2 + (yc1 - y0)**2) + I1 + m2 * ((xc2 - x0)**2 + (yc2 - y0)**2) + I2)
H12 = sympy.expand(m2 * ((xc2 - x1) * (xc2 - x0) + (yc2 - y1) * (yc2 - y0)) + I2)
H22 = m2 * lc2**2 + I2


def system(*entries):
    return LinearSystem([acc1, acc2], [[entries[0], entries[1]], [entries[1], entries[2]]], [s, s])


def test_mass_matrix_of_a_chain_becomes_the_closed_form_in_the_elbow_angle():
    *_, simplified = simplify_linear_systems(CHAIN + [system(H11, H12, H22)])
    closed_h11 = m1 * lc1**2 + I1 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * cos(q2)) + I2
    closed_h12 = m2 * (lc2**2 + l1 * lc2 * cos(q2)) + I2
    assert sympy.expand(simplified.matrix[0][0] - closed_h11) == 0
    assert sympy.expand(simplified.matrix[0][1] - closed_h12) == 0
    assert q1 not in simplified.matrix[0][0].free_symbols | simplified.matrix[0][1].free_symbols
    assert sympy.count_ops(simplified.matrix[0][0]) < sympy.count_ops(H11)


def test_entries_stay_equal_to_the_original_at_random_values():
    rhs = sympy.expand(m2 * l1 * lc2 * ((xc2 - x0) * sin(q1) - (yc2 - y0) * cos(q1)) * s**2 + m1 * yc1)
    steps = simplify_linear_systems(CHAIN + [LinearSystem([acc1, acc2], [[H11, H12], [H12, H22]], [rhs, s])])
    definitions = {st.target: st.expr for st in CHAIN}
    rng = random.Random(7)
    for _ in range(5):
        values = {v: rng.uniform(-2.0, 2.0) for v in (q1, q2, l1, lc1, lc2, m1, m2, I1, I2, s, x0, y0)}
        for original, simplified in [(H11, steps[-1].matrix[0][0]), (H12, steps[-1].matrix[0][1]),
                                     (rhs, steps[-1].rhs[0])]:
            for _ in range(3):
                original, simplified = original.xreplace(definitions), simplified.xreplace(definitions)
            assert abs(float(original.xreplace(values)) - float(simplified.xreplace(values))) < 1e-12


def test_entries_without_trigonometry_or_not_shorter_are_kept():
    plain = m1 * x1 + m2
    kept = sympy.cos(q1) + 1
    *_, simplified = simplify_linear_systems(CHAIN + [system(plain, kept, H22)])
    assert simplified.matrix[0][0] is plain and simplified.matrix[0][1] is kept
    # a branch is not substituted: its value depends on a relation
    branch = sympy.Piecewise((l1 * cos(q1), q1 > 0), (0, True))
    steps = [Assignment(x1, branch), system(m2 * x1**2, m2 * x1, H22)]
    assert simplify_linear_systems(steps)[-1].matrix[0][0] == m2 * x1**2


SWITCHED_PENDULUM = """
model SwitchedPendulum "a switched RL circuit driving a pendulum"
  parameter Real R = 1, L = 0.01, k = 0.1, J = 0.01, g = 9.81;
  input Real u(start = 1);
  Real i(start = 0, fixed = true);
  Real phi(start = 0.1, fixed = true);
  Real w(start = 0, fixed = true);
  Real v;
equation
  v = if i > 0 then u else 0.5 * u - 2 * i;
  L * der(i) = v - R * i - k * w;
  der(phi) = w;
  J * der(w) = k * i - g * sin(phi);
end SwitchedPendulum;
"""


def test_jacobian_rows_separate_the_switched_electrics_from_the_mechanics(tmp_path):
    path = tmp_path / "SwitchedPendulum.mo"
    path.write_text(SWITCHED_PENDULUM)
    model = compile_flat_model(load_flat_model(path, "SwitchedPendulum"), "SwitchedPendulum")
    derivative_rows, indicator_rows = jacobian_rows(model)
    rows = {d.name: r for d, r in zip(model.derivatives, derivative_rows, strict=True)}
    assert rows == {"der(i)": "SL_ROW_AFFINE",                  # selected by the relation, affine
                    "der(phi)": "SL_ROW_SHARED | SL_ROW_AFFINE",
                    "der(w)": "SL_ROW_SHARED"}                  # sin(phi): changes along the run
    assert indicator_rows == ["SL_ROW_SHARED | SL_ROW_AFFINE"]  # z = i


def test_a_state_with_a_constant_derivative_compiles(tmp_path):
    """der(x) = 0 is solved to the Python int 0, on which the simplification's sympy calls
    failed (AttributeError: 'int' object has no attribute 'has')."""
    path = tmp_path / "DerZero.mo"
    path.write_text('model DerZero "x constant"\n  Real x(start = 1, fixed = true) "held";\n'
                    '  Real y "twice x";\nequation\n  der(x) = 0;\n  y = 2*x;\nend DerZero;\n')
    model = compile_flat_model(load_flat_model(path, "DerZero"), "DerZero")
    assert [(str(s.target), s.expr) for s in model.steps if isinstance(s, Assignment)
            and str(s.target) == "der(x)"] == [("der(x)", 0)]

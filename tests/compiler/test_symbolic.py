"""servolab.compiler.symbolic.diff builds the very expression sympy.diff builds.

The generated C is printed from these derivatives, so "equal" is not enough: the trees
must be the same (``srepr``), or a faster build would write different sources.
"""

import pytest
import sympy

from servolab.compiler.symbolic import diff

x, y, z, k = (sympy.Symbol(n, real=True) for n in "x y z k".split())
r = sympy.Symbol("__rel0")

EXPRESSIONS = [
    x, y, sympy.Integer(3), sympy.Float("0.25"),
    x - y, 2 * x - 3 * y + k, k * x - y, -x, x * y * z,
    sympy.Rational(1, 2) * (x + y) * z,          # a number times a sum, distributed only in the result
    k * (x - y), (x + 1) * (y + 2), x / k - y / (k + 1),
    x ** 2 * y, sympy.sin(x) * y + sympy.cos(k * x),
    sympy.exp(-x / k) * (y - z), sympy.sqrt(x ** 2 + y ** 2), sympy.atan2(y, x) * k,
    sympy.Piecewise((x * k, r), (y - x, True)) + z,
    sympy.Piecewise((x, sympy.Gt(x, y)), (2 * y, True)) * k,
    sympy.Abs(x - y) * k, sympy.Max(x, y) + z,
]


@pytest.mark.parametrize("expr", EXPRESSIONS, ids=str)
@pytest.mark.parametrize("sym", [x, y, k])
def test_same_tree_as_sympy(expr, sym):
    assert sympy.srepr(diff(expr, sym)) == sympy.srepr(sympy.diff(expr, sym))


def test_absent_symbol_is_sympy_zero():
    assert diff(x * y + sympy.sin(y), z) is sympy.S.Zero

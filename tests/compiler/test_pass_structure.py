"""Unit tests of matching and BLT ordering (:mod:`servolab.compiler.structure`), and of the
structural-singularity error :func:`servolab.compiler.causalize.causalize` raises from them.

Incidence lists are written by hand; the expected matchings and blocks are worked out by hand.
"""

import pytest
import sympy

from servolab.compiler.causalize import causalize
from servolab.compiler.flatmodel import Equation
from servolab.compiler.structure import blt, maximum_matching
from servolab.errors import StructureError


def test_lower_triangular_chain_has_unique_matching_and_singleton_blocks():
    # equations listed out of order: x3 <- x1 <- x0 <- x2, i.e. e2 solves x2, then e0, e3, e1
    incidence = [[0, 2], [3, 1], [2], [1, 0]]
    var_to_eq, unmatched = maximum_matching(incidence)
    assert unmatched == []
    assert var_to_eq == {2: 2, 0: 0, 1: 3, 3: 1}
    assert blt(incidence, var_to_eq) == [[2], [0], [3], [1]]


# x0 first (e2), then a loop x1, x2, x3 (e1, e3, e4), then x4 (e0); unknowns numbered 0..4
LOOP = [[4, 3], [3, 1], [0], [2, 3], [0, 1, 2]]
LOOP_BLOCKS = [[2], [1, 3, 4], [0]]


def test_algebraic_loop_is_one_block_between_its_dependencies():
    var_to_eq, unmatched = maximum_matching(LOOP)
    assert unmatched == []
    assert sorted(var_to_eq) == [0, 1, 2, 3, 4]
    assert all(v in LOOP[e] for v, e in var_to_eq.items())
    assert blt(LOOP, var_to_eq) == LOOP_BLOCKS


@pytest.mark.parametrize("var_to_eq", [
    {0: 2, 1: 4, 2: 3, 3: 1, 4: 0},   # x1 from e4, x2 from e3, x3 from e1
    {0: 2, 1: 1, 2: 4, 3: 3, 4: 0},   # the other way round the loop
])
def test_blocks_do_not_depend_on_the_perfect_matching(var_to_eq):
    assert blt(LOOP, var_to_eq) == LOOP_BLOCKS


def test_two_independent_loops_and_a_coupling_equation():
    # loop A: e0, e1 on x0, x1; loop B: e2, e3 on x2, x3; e4 needs both loops for x4
    incidence = [[0, 1], [1, 0], [2, 3], [3, 2], [4, 0, 2]]
    var_to_eq, unmatched = maximum_matching(incidence)
    assert unmatched == []
    blocks = blt(incidence, var_to_eq)
    assert sorted(blocks) == [[0, 1], [2, 3], [4]]
    assert blocks[-1] == [4]


def test_structurally_singular_incidence_leaves_an_equation_unmatched():
    # e1 and e2 both contain only x0; x2 occurs in e0 alone
    incidence = [[0, 1, 2], [0], [0]]
    var_to_eq, unmatched = maximum_matching(incidence)
    assert len(unmatched) == 1 and unmatched[0] in (1, 2)
    assert len(var_to_eq) == 2 and 0 in var_to_eq


def test_causalize_names_the_undetermined_variable_and_the_equation():
    # x occurs alone in two equations, so one of y_free, z_free is left without an equation
    x, y, z = sympy.symbols("x y_free z_free", real=True)
    eqs = [Equation(x + y + z - 1), Equation(x - 1), Equation(2 * x - 3)]
    with pytest.raises(StructureError) as info:
        causalize(eqs, [x, y, z])
    message = str(info.value)
    assert message.startswith("structurally singular")
    assert ("y_free" in message) != ("z_free" in message)
    assert ("0 = 2*x - 3" in message) != ("0 = x - 1" in message)


def test_causalize_rejects_an_unbalanced_system():
    x, y = sympy.symbols("x y", real=True)
    with pytest.raises(StructureError, match="1 equations for 2 unknowns"):
        causalize([Equation(x + y)], [x, y])

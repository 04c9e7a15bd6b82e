"""Structural analysis: bipartite matching and block-lower-triangular ordering.

Equations and unknowns are numbered; ``incidence[e]`` lists the unknowns
equation ``e`` contains.  The BLT form is the strongly connected components
of the dependency graph of the matched system (Tarjan), dependencies first.
"""

import sys

__all__ = ["maximum_matching", "augment", "blt"]


def augment(eq, incidence, var_to_eq, allowed=None, colored_eqs=None, colored_vars=None):
    """Search an augmenting path from equation `eq` (Duff's depth-first search).

    Parameters
    ----------
    eq : int
        Equation to match.
    incidence : list of list of int
        Unknowns of each equation.
    var_to_eq : dict
        Current matching, updated in place when a path is found.
    allowed : callable, optional
        ``allowed(var)`` is False for unknowns that must not be matched.
    colored_eqs, colored_vars : set, optional
        Receive the equations and unknowns visited (Pantelides needs them).

    Returns
    -------
    bool
        True if `eq` could be matched.
    """
    colored_eqs = set() if colored_eqs is None else colored_eqs
    colored_vars = set() if colored_vars is None else colored_vars
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(incidence) + 1000))
    try:
        return _augment(eq, incidence, var_to_eq, allowed, colored_eqs, colored_vars)
    finally:
        sys.setrecursionlimit(limit)


def _augment(eq, incidence, var_to_eq, allowed, colored_eqs, colored_vars):
    colored_eqs.add(eq)
    candidates = [v for v in incidence[eq] if allowed is None or allowed(v)]
    for v in candidates:  # cheap assignment first
        if v not in var_to_eq:
            colored_vars.add(v)
            var_to_eq[v] = eq
            return True
    for v in candidates:
        if v in colored_vars:
            continue
        colored_vars.add(v)
        if _augment(var_to_eq[v], incidence, var_to_eq, allowed, colored_eqs, colored_vars):
            var_to_eq[v] = eq
            return True
    return False


def maximum_matching(incidence, allowed=None):
    """Match equations to unknowns.

    Parameters
    ----------
    incidence : list of list of int
        Unknowns of each equation.
    allowed : callable, optional
        ``allowed(var)`` is False for unknowns that must not be matched.

    Returns
    -------
    var_to_eq : dict
        Unknown -> equation for every matched unknown.
    unmatched : list of int
        Equations that could not be matched.
    """
    var_to_eq = {}
    unmatched = []
    for eq in range(len(incidence)):
        if not augment(eq, incidence, var_to_eq, allowed):
            unmatched.append(eq)
    return var_to_eq, unmatched


def blt(incidence, var_to_eq):
    """Order a perfectly matched system into blocks.

    Parameters
    ----------
    incidence : list of list of int
        Unknowns of each equation.
    var_to_eq : dict
        A perfect matching, unknown -> equation (:func:`maximum_matching`).

    Returns
    -------
    list of list of int
        Blocks of equation numbers; every block only needs unknowns solved
        by itself or by earlier blocks.
    """
    eq_to_var = {e: v for v, e in var_to_eq.items()}
    n = len(incidence)
    # equation e depends on the equation solving each other unknown it contains
    deps = [[var_to_eq[v] for v in incidence[e] if v != eq_to_var[e] and v in var_to_eq] for e in range(n)]
    index = {}
    low = {}
    stack = []
    on_stack = set()
    blocks = []
    counter = [0]

    def strongconnect(root):
        # iterative Tarjan
        work = [(root, 0)]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, i = work[-1]
            if i < len(deps[node]):
                work[-1] = (node, i + 1)
                child = deps[node][i]
                if child not in index:
                    index[child] = low[child] = counter[0]
                    counter[0] += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, 0))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[node])
                if low[node] == index[node]:
                    block = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        block.append(w)
                        if w == node:
                            break
                    blocks.append(sorted(block))

    for e in range(n):
        if e not in index:
            strongconnect(e)
    return blocks

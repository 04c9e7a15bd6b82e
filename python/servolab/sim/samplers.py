"""The points of a parameter sweep: full-factorial grids, explicit lists and samplers.

Every function here returns (or a sampler's :meth:`~Sampler.points` returns) a
list of dicts ``{axis: value}`` in a fixed order, the order of the sweep's
``index``:

* :func:`grid_points` -- full factorial, the *last* axis varying fastest
  (``itertools.product`` order of the dict's axes);
* :func:`log_axis`, :func:`lin_axis` -- the values of one grid axis;
* :class:`RandomSampler`, :class:`LatinHypercube`, :class:`Sobol` -- ``n``
  points over :class:`Range` s (``(low, high)`` tuples are linear ranges,
  ``Range(low, high, log=True)`` log-uniform), reproducible from a seed
  (the sweep's ``seed`` unless the sampler has its own).

:func:`point_seed` derives each point's own seed from the sweep seed and the
point's index (``numpy.random.SeedSequence([seed, index])``), so a point's
random numbers (sensor noise) do not depend on the executor or on which
other points ran before it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigurationError

__all__ = ["Range", "grid_points", "lin_axis", "log_axis", "point_seed", "scalar",
           "Sampler", "RandomSampler", "LatinHypercube", "Sobol"]


def scalar(name: str, value: Any) -> float | int | bool | str:
    """An axis value as a plain Python scalar (numpy scalars converted), or an error.

    Parameters
    ----------
    name : str
        The axis (for the message).
    value : object
        A number, bool or string.

    Returns
    -------
    float, int, bool or str

    Raises
    ------
    ConfigurationError
        `value` is not a scalar.
    """
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, (bool, int, float, str)):
        return value
    raise ConfigurationError(f"axis {name!r}: value {value!r} is not a number, bool or string",
                             name=name)


def grid_points(grid: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """Full-factorial points of a grid, the last axis varying fastest.

    Parameters
    ----------
    grid : dict of str to sequence
        Axis name -> its values (at least one each).

    Returns
    -------
    list of dict

    Raises
    ------
    ConfigurationError
        An axis with no values or a non-scalar value.
    """
    names = list(grid)
    values = []
    for name in names:
        vals = grid[name]
        if isinstance(vals, (str, bytes)) or not hasattr(vals, "__iter__"):
            vals = [vals]
        vals = [scalar(name, v) for v in vals]
        if not vals:
            raise ConfigurationError(f"axis {name!r} has no values", name=name)
        values.append(vals)
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


def lin_axis(low: float, high: float, n: int) -> list[float]:
    """`n` linearly spaced values from `low` to `high` (both included).

    Parameters
    ----------
    low, high : float
        The ends.
    n : int
        Number of values (>= 1; 1 gives `low`).

    Returns
    -------
    list of float
    """
    return [float(v) for v in np.linspace(low, high, _count(n))]


def log_axis(low: float, high: float, n: int) -> list[float]:
    """`n` logarithmically spaced values from `low` to `high` (both included, both > 0).

    Parameters
    ----------
    low, high : float
        The ends, > 0.
    n : int
        Number of values (>= 1).

    Returns
    -------
    list of float
    """
    if not (low > 0 and high > 0):
        raise ConfigurationError(f"a log-spaced axis needs ends > 0, got {low!r}, {high!r}",
                                 name="log")
    return [float(v) for v in np.geomspace(low, high, _count(n))]


def _count(n):
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ConfigurationError(f"the number of axis values must be a whole number >= 1, "
                                 f"got {n!r}", name="n")
    return int(n)


def point_seed(seed: int, index: int) -> int:
    """The reproducible seed of point `index` of a sweep with seed `seed`.

    Parameters
    ----------
    seed : int
        The sweep's seed.
    index : int
        The point's index.

    Returns
    -------
    int
        In ``[0, 2**32)``.
    """
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1, np.uint32)[0])


@dataclass(frozen=True)
class Range:
    """A sampled axis: values in ``[low, high]``, uniform or log-uniform.

    Attributes
    ----------
    low, high : float
        The ends (``low < high``; both > 0 with `log`).
    log : bool
        Log-uniform instead of uniform.
    """

    low: float
    high: float
    log: bool = False

    def __post_init__(self):
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ConfigurationError(f"a range needs finite low < high, got ({self.low!r}, "
                                     f"{self.high!r})", name="range")
        if self.log and self.low <= 0:
            raise ConfigurationError(f"a log range needs low > 0, got {self.low!r}", name="range")

    def scale(self, u: np.ndarray) -> np.ndarray:
        """Map unit-interval values `u` onto the range.

        Parameters
        ----------
        u : numpy.ndarray
            Values in [0, 1).

        Returns
        -------
        numpy.ndarray
        """
        if self.log:
            lo, hi = math.log(self.low), math.log(self.high)
            return np.exp(lo + u * (hi - lo))
        return self.low + u * (self.high - self.low)


def _ranges(ranges):
    out = {}
    for name, r in ranges.items():
        if isinstance(r, Range):
            out[name] = r
        else:
            try:
                low, high = r
            except (TypeError, ValueError):
                raise ConfigurationError(f"axis {name!r}: a range is (low, high) or Range(...), "
                                         f"got {r!r}", name=name) from None
            out[name] = Range(float(low), float(high))
    if not out:
        raise ConfigurationError("a sampler needs at least one range", name="ranges")
    return out


class Sampler:
    """Base of the samplers: `n` points over named ranges.

    Parameters
    ----------
    ranges : dict of str to Range or (low, high)
        The sampled axes.
    n : int
        Number of points.
    seed : int, optional
        Own seed; default: the sweep's.
    """

    kind = "sampler"

    def __init__(self, ranges: Mapping[str, Range | tuple[float, float]], n: int,
                 seed: int | None = None):
        self.ranges = _ranges(ranges)
        self.n = _count(n)
        self.seed = seed

    def unit(self, n: int, d: int, seed: int) -> np.ndarray:
        """Points in the unit cube, shape ``(n, d)`` (defined by each sampler).

        Parameters
        ----------
        n, d : int
            Number of points and dimensions.
        seed : int
            The seed.

        Returns
        -------
        numpy.ndarray
        """
        raise NotImplementedError

    def points(self, seed: int = 0) -> list[dict[str, float]]:
        """The points, reproducible from the sampler's seed (or `seed`).

        Parameters
        ----------
        seed : int
            Used when the sampler has no seed of its own (the sweep's seed).

        Returns
        -------
        list of dict
        """
        s = self.seed if self.seed is not None else seed
        u = self.unit(self.n, len(self.ranges), int(s))
        cols = [r.scale(u[:, j]) for j, r in enumerate(self.ranges.values())]
        return [{name: float(c[k]) for name, c in zip(self.ranges, cols)} for k in range(self.n)]

    def describe(self) -> dict[str, Any]:
        """A JSON-able description (for the sweep's record).

        Returns
        -------
        dict
        """
        return {"kind": self.kind, "n": self.n, "seed": self.seed,
                "ranges": {k: [r.low, r.high, r.log] for k, r in self.ranges.items()}}


class RandomSampler(Sampler):
    """Independent uniform (or log-uniform) random points (``numpy.random.default_rng``).

    Parameters
    ----------
    ranges : dict of str to Range or (low, high)
        The sampled axes.
    n : int
        Number of points.
    seed : int, optional
        Own seed; default: the sweep's.
    """

    kind = "random"

    def unit(self, n, d, seed):
        return np.random.default_rng(seed).random((n, d))


class LatinHypercube(Sampler):
    """Latin hypercube points (``scipy.stats.qmc.LatinHypercube``).

    Parameters
    ----------
    ranges : dict of str to Range or (low, high)
        The sampled axes.
    n : int
        Number of points.
    seed : int, optional
        Own seed; default: the sweep's.
    """

    kind = "lhs"

    def unit(self, n, d, seed):
        from scipy.stats import qmc

        return qmc.LatinHypercube(d=d, seed=np.random.default_rng(seed)).random(n)


class Sobol(Sampler):
    """Scrambled Sobol points (``scipy.stats.qmc.Sobol``); `n` a power of 2 keeps the balance.

    Parameters
    ----------
    ranges : dict of str to Range or (low, high)
        The sampled axes.
    n : int
        Number of points.
    seed : int, optional
        Own seed; default: the sweep's.
    """

    kind = "sobol"

    def unit(self, n, d, seed):
        import warnings

        from scipy.stats import qmc

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")         # "balance properties" for n != 2**m
            return qmc.Sobol(d=d, scramble=True, seed=np.random.default_rng(seed)).random(n)

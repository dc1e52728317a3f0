"""The values a study's factors take, and the designs that combine them.

A factor is given as a list of levels, a range (`{start, stop, step}` or `{start, stop, num}`,
both ends included) or a distribution (`{distribution = "uniform", low, high}` or
`{distribution = "normal", mean, sd, low, high}`, the normal truncated to its bounds).  A design
turns the factors into points, each a {factor: value}: the full grid of the levels, a Latin
hypercube of n samples drawn with a seed, or an explicit table of points.  A grid and a Latin
hypercube are sequences (Grid, LatinHypercube) that make a point when it is asked for, from
the levels (a grid's point k is k in mixed radix over the numbers of levels) or from one array
of n numbers per factor (a Latin hypercube's): a million points take some tens of MB, not
the GB of a million dicts.

Plain data in, plain data out; a specification that cannot be used raises SpecificationError
with the reason (the caller adds the file and the key).
"""
from __future__ import annotations

import functools
import itertools
import json
import math
import operator
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

DESIGNS = ("grid", "latin-hypercube", "table")
MAX_LEVELS = 100_000      # a range longer than this is a typo (a step too small), not a study
MAX_POINTS = 1_000_000


class SpecificationError(ValueError):
    """A factor or design specification that cannot be used; the message says why."""


@dataclass(frozen=True)
class Levels:
    """A factor with discrete values (a list or a range), in the order given."""
    values: tuple

    def at(self, u: float):
        """The level of the stratum u in [0, 1) falls in (each level an equal share)."""
        return self.values[min(int(u * len(self.values)), len(self.values) - 1)]


@dataclass(frozen=True)
class Distribution:
    """A continuous factor: uniform on [low, high], or normal(mean, sd) truncated to it."""
    kind: str
    low: float
    high: float
    mean: float = None
    sd: float = None

    @functools.cached_property
    def _normal(self) -> tuple:
        """(NormalDist, cdf at low, cdf at high) of a normal, made once (not per value)."""
        normal = NormalDist(self.mean, self.sd)
        return normal, normal.cdf(self.low), normal.cdf(self.high)

    def at(self, u: float) -> float:
        """The value at cumulative probability u in [0, 1] (the inverse distribution)."""
        if self.kind == "uniform":
            return self.low + u * (self.high - self.low)
        normal, a, b = self._normal
        p = min(max(a + u * (b - a), 1e-300), 1.0 - 1e-16)   # inv_cdf is undefined at 0 and 1
        return min(max(normal.inv_cdf(p), self.low), self.high)

    def at_array(self, u: np.ndarray) -> np.ndarray:
        """at() of each u, as float64: the same values to the bit (the uniform's arithmetic
        is the same IEEE operations in the same order; the normal's at() itself, per value)."""
        if self.kind == "uniform":
            return self.low + u * (self.high - self.low)
        return np.fromiter((self.at(float(x)) for x in u), dtype=np.float64, count=len(u))


def kind_of(value) -> str:
    """The kind of a TOML value: number, boolean, string, table or array."""
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (int, float)):
        return "number"
    if isinstance(value, str):
        return "string"
    if isinstance(value, dict):
        return "table"
    if isinstance(value, list):
        return "array"
    return type(value).__name__


def canonical(value) -> str:
    """A text that is equal for equal values (tables and arrays included), for comparisons."""
    return json.dumps(value, sort_keys=True)


def _number(spec, key, integer=False):
    if key not in spec:
        raise SpecificationError(f"'{key}' missing")
    value = spec[key]
    if kind_of(value) != "number" or (integer and not isinstance(value, int)):
        raise SpecificationError(f"'{key}' must be {'an integer' if integer else 'a number'}, "
                                 f"not {value!r}")
    if not math.isfinite(value):
        raise SpecificationError(f"'{key}' must be finite, not {value}")
    return value


def _tidy(x: float) -> float:
    """A range value rounded to 12 significant digits: 0.1 steps give 0.3, not 0.30000000000000004."""
    return float(f"{x:.12g}")


def _range(spec: dict) -> tuple:
    allowed = {"start", "stop", "step", "num"}
    extra = sorted(set(spec) - allowed)
    if extra:
        raise SpecificationError(f"a range has no key '{extra[0]}' (it takes start, stop and step or num)")
    start, stop = _number(spec, "start"), _number(spec, "stop")
    if ("step" in spec) == ("num" in spec):
        raise SpecificationError("a range takes exactly one of 'step' and 'num'")
    integers = isinstance(start, int) and isinstance(stop, int)
    if "num" in spec:
        num = _number(spec, "num", integer=True)
        if num < 1:
            raise SpecificationError(f"'num' must be at least 1, not {num}")
        if num == 1:
            if start != stop:
                raise SpecificationError(f"a range of num = 1 from {start} to {stop} is ambiguous")
            return (start,)
        if num > MAX_LEVELS:
            raise SpecificationError(f"'num' = {num} is more than {MAX_LEVELS} levels")
        values = [_tidy(start + k * (stop - start) / (num - 1)) for k in range(num)]
    else:
        step = _number(spec, "step")
        if step == 0:
            raise SpecificationError("'step' must not be 0")
        span = (stop - start) / step
        if span < 0:
            raise SpecificationError(f"the range from {start} to {stop} with step {step} is empty "
                                     f"(the step goes the other way)")
        if span + 1 > MAX_LEVELS:
            raise SpecificationError(f"the range has {int(span) + 1} levels (more than {MAX_LEVELS}): "
                                     f"is the step {step} meant?")
        integers = integers and isinstance(step, int)
        values = [_tidy(start + k * step) for k in range(int(math.floor(span + 1e-9)) + 1)]
    if integers and all(v == int(v) for v in values):
        values = [int(v) for v in values]
    return tuple(values)


def _distribution(spec: dict) -> Distribution:
    kind = spec["distribution"]
    keys = {"uniform": ("low", "high"), "normal": ("mean", "sd", "low", "high")}
    if kind not in keys:
        raise SpecificationError(f"distribution '{kind}' is not one of {', '.join(keys)}")
    extra = sorted(set(spec) - set(keys[kind]) - {"distribution"})
    if extra:
        raise SpecificationError(f"a {kind} distribution has no key '{extra[0]}' "
                                 f"(it takes {', '.join(keys[kind])})")
    values = {key: float(_number(spec, key)) for key in keys[kind]}
    if not values["low"] < values["high"]:
        raise SpecificationError(f"'low' ({values['low']}) must be below 'high' ({values['high']})")
    if kind == "normal" and not values["sd"] > 0:
        raise SpecificationError(f"'sd' must be positive, not {values['sd']}")
    return Distribution(kind, **values)


def parse(spec):
    """Levels or Distribution of a factor's specification (a list, a range table or a
    distribution table).  Raises SpecificationError: an empty list, mixed kinds, a repeated
    value, a range with step 0 or going nowhere, a malformed distribution, a bare value."""
    if isinstance(spec, list):
        if not spec:
            raise SpecificationError("the list of levels is empty")
        kinds = sorted({kind_of(v) for v in spec})
        if len(kinds) > 1:
            raise SpecificationError(f"the levels mix {' and '.join(kinds)}: {spec!r}")
        seen = {}
        for k, value in enumerate(spec):
            if isinstance(value, float) and not math.isfinite(value):
                raise SpecificationError(f"level {value} is not finite")
            text = canonical(value)
            if text in seen:
                raise SpecificationError(f"the level {value!r} is given twice")
            seen[text] = k
        return Levels(tuple(spec))
    if isinstance(spec, dict):
        if "distribution" in spec:
            return _distribution(spec)
        if "start" in spec or "stop" in spec:
            return Levels(_range(spec))
        raise SpecificationError("a table here is a range {start, stop, step | num} or a distribution "
                                 "{distribution = 'uniform' | 'normal', ...}")
    raise SpecificationError(f"{spec!r} is a single value: give the levels as a list ([{spec!r}]), "
                             "a range or a distribution")


class Design(Sequence):
    """The points of a design, each a new {factor: value} made when asked for (point k by
    design[k], a slice as a list): len() is known without making any.  Equal to any sequence
    of the same points (a list of dicts included)."""
    names: list

    def __len__(self) -> int:
        return self._length

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self._point(i) for i in range(*k.indices(self._length))]
        k = operator.index(k)
        if k < 0:
            k += self._length
        if not 0 <= k < self._length:
            raise IndexError(f"design point {k} of {self._length}")
        return self._point(k)

    def __eq__(self, other):
        if not isinstance(other, Sequence) or isinstance(other, (str, bytes)):
            return NotImplemented
        return len(self) == len(other) and all(a == b for a, b in zip(self, other))

    __hash__ = None

    def __repr__(self) -> str:
        return f"<{type(self).__name__} of {self._length} points over {', '.join(self.names)}>"

    def _point(self, k: int) -> dict:
        raise NotImplementedError


class Grid(Design):
    """Every combination of the factors' levels, the last factor varying fastest (the order
    of itertools.product): point k is k in mixed radix over the numbers of levels."""

    def __init__(self, factors: dict):
        self.names = list(factors)
        self.levels = [factors[n].values for n in self.names]
        self._length = math.prod(len(v) for v in self.levels)
        # point k has level (k // strides[j]) % len(levels[j]) of factor j
        self.strides = [math.prod(len(v) for v in self.levels[j + 1:]) for j in range(len(self.levels))]

    def _point(self, k: int) -> dict:
        values = [None] * len(self.levels)
        for j in range(len(self.levels) - 1, -1, -1):
            k, r = divmod(k, len(self.levels[j]))
            values[j] = self.levels[j][r]
        return dict(zip(self.names, values))

    def first_points(self, names, limit: int):
        """The indices, ascending, of the points where each combination of the levels of the
        factors `names` first occurs (those of the others at their first level); None when
        there are more than `limit` combinations."""
        chosen = [j for j, n in enumerate(self.names) if n in names]
        if math.prod(len(self.levels[j]) for j in chosen) > limit:
            return None
        return sorted(sum(i * self.strides[j] for i, j in zip(combination, chosen))
                      for combination in itertools.product(*(range(len(self.levels[j])) for j in chosen)))

    def probe_points(self, names, limit: int) -> list:
        """Indices, ascending, of points that hold each level of each factor of `names` (the
        others at their first level; only the first and last level of each when that makes
        more than `limit`): the point 0 among them."""
        chosen = [j for j, n in enumerate(self.names) if n in names]
        every = sum(len(self.levels[j]) for j in chosen) <= limit
        found = {0}
        for j in chosen:
            count = len(self.levels[j])
            found.update(i * self.strides[j] for i in (range(count) if every else {0, count - 1}))
        return sorted(found)

    def first_duplicate(self):
        """None: the levels of a factor are distinct (parse), so are the grid's points."""
        return None


class LatinHypercube(Design):
    """`samples` points such that each factor's range (its probability, for a distribution;
    its levels, in equal shares, for a list or a range) is cut into `samples` strata and each
    stratum is sampled exactly once; the strata are paired at random.  The same seed gives the
    same points.  Held as one array of `samples` values u in [0, 1) per factor (a random
    permutation of the strata plus a uniform draw within each, drawn in the factors' order
    from numpy's default_rng(seed)); point k is each factor's value at its u[k]."""

    def __init__(self, factors: dict, samples: int, seed: int):
        self.names = list(factors)
        self.specs = dict(factors)
        self._length = samples
        rng = np.random.default_rng(seed)
        self.u = {}
        for name in self.names:
            # (permutation + random) / samples, computed in place: the same values bit for bit
            strata = rng.permutation(samples)
            u = rng.random(samples)
            np.add(strata, u, out=u)
            del strata
            u /= samples
            self.u[name] = u

    def _point(self, k: int) -> dict:
        return {name: self.specs[name].at(float(self.u[name][k])) for name in self.names}

    def codes(self, name: str) -> np.ndarray:
        """An int64 per point, equal where the factor's values are equal: the index of the
        level for levels, the bits of the value for a distribution (so -0.0 is not 0.0, as
        their texts differ)."""
        spec, u = self.specs[name], self.u[name]
        if isinstance(spec, Levels):
            count = len(spec.values)
            index = (u * count).astype(np.int64)     # Levels.at's index: int() of u * count, ...
            return np.minimum(index, count - 1, out=index)     # ... at most the last
        return spec.at_array(u).view(np.int64)

    def first_points(self, names, limit: int):
        """The indices, ascending, of the points where each combination of the values of the
        factors `names` first occurs; None when there are more than `limit`."""
        chosen = [n for n in self.names if n in names]
        if not chosen:
            return [0] if self._length else []
        bound = math.prod(len(self.specs[n].values) if isinstance(self.specs[n], Levels)
                          else self._length for n in chosen)
        if min(bound, self._length) > limit:
            return None
        order, new = _groups([self.codes(n) for n in chosen])
        first = order[new]          # the first point of each combination
        return None if len(first) > limit else sorted(first.tolist())

    def probe_points(self, names, limit: int) -> list:
        """Indices, ascending, of points that hold the extremes of each factor of `names`: the
        first point of each level of a factor of levels (its first and last level only when
        the levels are more than `limit`), the points of the least and the greatest u of a
        distribution; the point 0 among them."""
        found = {0} if self._length else set()
        for name in self.names:
            if name not in names:
                continue
            spec, u = self.specs[name], self.u[name]
            if isinstance(spec, Levels) and len(spec.values) <= limit:
                _, first = np.unique(self.codes(name), return_index=True)
                found.update(first.tolist())
            else:
                found.update((int(np.argmin(u)), int(np.argmax(u))))
        return sorted(found)

    def first_duplicate(self):
        """(i, j), i < j, of the first point j (in order) equal to an earlier point i; None when
        the points are distinct."""
        order, new = _groups([self.codes(n) for n in self.names])
        repeats = np.flatnonzero(~new)        # places (in `order`) of points equal to an earlier one
        if not len(repeats):
            return None
        place = int(repeats[np.argmin(order[repeats])])      # of the first such point
        starts = np.flatnonzero(new[:place + 1])
        return int(order[starts[-1]]), int(order[place])


def _groups(columns: list) -> tuple:
    """(order, new) of the rows of equal-length int64 columns (consumed): `order` the row
    indices sorted by row, equal rows in their order; new[p] True where order[p] is the first
    row of its values (a row unlike the one before it in that order)."""
    n = len(columns[0])
    order = np.lexsort(columns[::-1])          # stable: equal rows in their order
    new = np.zeros(n, dtype=bool)
    new[:1] = True
    while columns:
        ordered = columns.pop()[order]
        new[1:] |= ordered[1:] != ordered[:-1]
        del ordered
    return order, new


def grid(factors: dict) -> Grid:
    """Every combination of the factors' levels, the last factor varying fastest (a Grid: the
    points are made when asked for).  Raises SpecificationError: a distribution, more than
    MAX_POINTS points."""
    for name, spec in factors.items():
        if isinstance(spec, Distribution):
            raise SpecificationError(f"factor '{name}' is a distribution: a grid needs levels "
                                     "(a list or a range); a distribution needs design 'latin-hypercube'")
    count = math.prod(len(spec.values) for spec in factors.values())
    if count > MAX_POINTS:
        raise SpecificationError(f"the grid has {count} points (more than {MAX_POINTS})")
    return Grid(factors)


def latin_hypercube(factors: dict, samples: int, seed: int) -> LatinHypercube:
    """A LatinHypercube of `samples` points of the factors drawn with `seed` (its points made
    when asked for).  Raises SpecificationError: more than MAX_POINTS samples."""
    if samples > MAX_POINTS:
        raise SpecificationError(f"{samples} samples is more than {MAX_POINTS}")
    return LatinHypercube(factors, samples, seed)

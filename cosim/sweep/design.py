"""The values a study's factors take, and the designs that combine them.

A factor is given as a list of levels, a range (`{start, stop, step}` or `{start, stop, num}`,
both ends included) or a distribution (`{distribution = "uniform", low, high}` or
`{distribution = "normal", mean, sd, low, high}`, the normal truncated to its bounds).  A design
turns the factors into points, each a {factor: value}: the full grid of the levels, a Latin
hypercube of n samples drawn with a seed, or an explicit table of points.

Plain data in, plain data out; a specification that cannot be used raises SpecificationError
with the reason (the caller adds the file and the key).
"""
from __future__ import annotations

import itertools
import json
import math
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

    def at(self, u: float) -> float:
        """The value at cumulative probability u in [0, 1] (the inverse distribution)."""
        if self.kind == "uniform":
            return self.low + u * (self.high - self.low)
        normal = NormalDist(self.mean, self.sd)
        a, b = normal.cdf(self.low), normal.cdf(self.high)
        p = min(max(a + u * (b - a), 1e-300), 1.0 - 1e-16)   # inv_cdf is undefined at 0 and 1
        return min(max(normal.inv_cdf(p), self.low), self.high)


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


def grid(factors: dict) -> list:
    """Every combination of the factors' levels, the last factor varying fastest."""
    names = list(factors)
    for name, spec in factors.items():
        if isinstance(spec, Distribution):
            raise SpecificationError(f"factor '{name}' is a distribution: a grid needs levels "
                                     "(a list or a range); a distribution needs design 'latin-hypercube'")
    count = math.prod(len(spec.values) for spec in factors.values())
    if count > MAX_POINTS:
        raise SpecificationError(f"the grid has {count} points (more than {MAX_POINTS})")
    return [dict(zip(names, values))
            for values in itertools.product(*(factors[n].values for n in names))]


def latin_hypercube(factors: dict, samples: int, seed: int) -> list:
    """`samples` points such that each factor's range (its probability, for a distribution;
    its levels, in equal shares, for a list or a range) is cut into `samples` strata and each
    stratum is sampled exactly once; the strata are paired at random.  The same seed gives the
    same points."""
    if samples > MAX_POINTS:
        raise SpecificationError(f"{samples} samples is more than {MAX_POINTS}")
    rng = np.random.default_rng(seed)
    columns = {}
    for name, spec in factors.items():
        u = (rng.permutation(samples) + rng.random(samples)) / samples
        columns[name] = [spec.at(float(x)) for x in u]
    return [{name: columns[name][k] for name in factors} for k in range(samples)]

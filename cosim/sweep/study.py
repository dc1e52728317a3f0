"""Study files: what a sweep runs, read from TOML and checked before anything runs.

    description = "..."
    scenario = "speed-control"          # the base scenario: a shipped name or a file (relative
                                        # to the study file); or a factor of its own (below)
    systems = ["at", "cvt"]             # systems of cosim/data/systems.toml; each point runs on each
    step = 0.01                         # macro step [s] (default 0.01)
    order = "gauss-seidel"              # or "jacobi"
    batch = "auto"                      # cases per Dask task, or "auto" (cosim.sweep.runner.batch_size)
    timeout = 600                       # s of wall-clock time a case may take (default 600)

    [design]
    type = "grid"                       # grid | latin-hypercube (samples, seed) | table (cases)

    [factors]
    surface = ["dry", "wet", "snow", "ice"]                 # a scenario field
    grade_percent = { start = 0, stop = 6, step = 3 }       # grade in %, sets the field grade
    "controller.kp" = { distribution = "uniform", low = 15, high = 35 }
    "vehicle.chassis.m" = [2400.0, 2900.0, 3400.0]          # an FMU parameter: instance.variable

    [plots]
    heatmap = ["surface", "grade_percent"]   # the two factors of the heat map (default: the first two)
    difference = ["at", "cvt"]               # 100 (cvt - at) / at of the metric (default: the first two systems)
    metric = "fuel_kg"                       # a figure of cosim.summary.summarize
    pareto = ["time_to_60_kmh_s", "fuel_kg"] # x and y of the scatter; both minimised

A factor is
- a scenario field: any key a scenario file takes, a table's keys dotted (`surface`, `grade`,
  `payload`, `vehicle`, `controller.kp`, `driver.ki`, ...); the value replaces the base
  scenario's and the scenario is checked as a file would be.  `vehicle` is a vehicle set
  (paper, hmmwv, or a set file, relative to the study file), `payload` its payload [kg];
- `grade_percent` (sets grade = atan(p/100)), `cycle` (the drive cycle of a [cycle] base
  scenario: a shipped name, udds, hwfet, wltc, nedc, or a CSV file relative to the study file),
  `lockup` (true or false: both transmissions' lock-up clutch, the vehicle set's [at] and [cvt]
  lockUpControl.lockUp, as cosim.cycle_table switches it), or `scenario` (the base scenario
  itself: several of them, e.g. ["speed-control", "udds"]);
- an FMU parameter by instance and Modelica name (`vehicle.chassis.m`: instance `vehicle`,
  variable `chassis.m`), which every system of the study must have.
A table design gives its points as `[[design.cases]]` tables of {factor: value} instead of
[factors].

Each case's FMU start values are resolved here, on the client, as cosim/run.py resolves a
run's: the scenario's vehicle set with the lock-up changes and its payload
(cosim.vehicles.scenario_parameters), then the FMU parameter factors over them.  The case's
hash covers those values, so a changed vehicle set is a different case.

`load(path)` returns a Study with its cases; every problem raises StudyError naming the file
and the key (an unknown factor with the closest names).  The points and the cases are
sequences made when asked for (design.Grid, design.LatinHypercube, Cases), so that a study of
a million points loads in seconds: the checks are made once per combination of the values of
the factors that make a scenario and a vehicle set, at load up to EAGER_SCENARIOS of them
(every point checked before a case runs), beyond that partly as the cases are made.
"""
from __future__ import annotations

import collections
import copy
import dataclasses
import difflib
import hashlib
import json
import math
import operator
import os
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .. import cycles, fmi3, tomlfiles, vehicles
from .. import scenario as scenarios
from ..algorithm import MAX_MACRO_STEPS, ORDERS
from ..cycle_table import lockup_changes
from ..system import FMU_DIR, ROOT, MasterError, load_systems
from . import design
from .design import Distribution, Levels, SpecificationError
from .worker import Task, code_digest

TOP_KEYS = ("description", "scenario", "systems", "step", "order", "batch", "timeout", "design", "factors",
            "plots")
DESIGN_KEYS = {"grid": {"type"}, "latin-hypercube": {"type", "samples", "seed"},
               "table": {"type", "cases"}}
DEFAULT_TIMEOUT = 600.0     # s per case: a whole WLTC takes a few seconds
PLOT_KEYS = ("heatmap", "difference", "metric", "pareto")
DEFAULT_PLOTS = {"metric": "fuel_kg", "pareto": ["time_to_60_kmh_s", "fuel_kg"]}
STUDY_DIR = os.path.join(ROOT, "studies")
BASE = "scenario"            # the factor that chooses the base scenario
# Factors the sweep converts (_converted; lockup by lockup_changes): name -> (kind, what they set)
DERIVED = {"grade_percent": ("field", "grade"), "cycle": ("field", "cycle"),
           "lockup": ("set", "lockUpControl.lockUp")}
# The factors that decide a case's vehicle set (named when it cannot be applied)
SET_FACTORS = ("vehicle", "payload", "lockup")
SETTABLE_TYPES = ("Real", "Integer", "Boolean")
# A grid or Latin hypercube with at most this many combinations of the values of the factors
# that make a case's scenario and vehicle set (the base scenario, the scenario fields, lock-up)
# has each of them built and checked at load (at the point where it first occurs), and so
# every point checked before a case runs; one with more (a distribution over a scenario
# field, a huge grid of scenario fields) has the points of each factor's extremes checked at
# load and the others as their cases are made (StudyError then, from the cases).
EAGER_SCENARIOS = 10_000
CACHED = 1024           # scenarios and vehicle sets' start values kept once built (the last used)


class StudyError(Exception):
    """A study file that cannot be run; the message names the file and the key."""


@dataclass
class Factor:
    name: str          # as written in the study file
    kind: str          # 'base' (the base scenario), 'field' (a scenario key), 'set' (changes to
    #                    the vehicle set), 'parameter' (an FMU parameter)
    target: str        # the scenario key, the set's key or 'instance.variable'
    spec: object = None     # Levels or Distribution (None in a table design)
    variables: list = field(default_factory=list)   # a parameter's fmpy ScalarVariable per system


@dataclass
class Case:
    """One point of the design on one system: one co-simulation, one row of the table."""
    key: str           # hash of what determines the result (case_key)
    point: int         # index of the design point (its systems share it)
    system: str
    factors: dict      # factor name -> value
    task: Task


class _Cache:
    """At most `size` values by key, the least recently used dropped first."""

    def __init__(self, size: int):
        self.size, self.values = size, collections.OrderedDict()

    def get(self, key):
        """The value of key (now the most recently used), or None."""
        value = self.values.get(key)
        if value is not None:
            self.values.move_to_end(key)
        return value

    def put(self, key, value):
        """Keeps value under key; returns it."""
        self.values[key] = value
        if len(self.values) > self.size:
            self.values.popitem(last=False)
        return value


@dataclass
class Study:
    name: str
    path: str
    description: str
    systems: list
    step: float
    order: str
    design: str
    factors: list
    points: Sequence             # {factor: value} per design point (design.Grid,
    #                              design.LatinHypercube or, a table's, a list)
    cases: Sequence              # Case per point and system (Cases: made when asked for)
    fmus: dict                   # FMU stem -> path of the file the workers get
    fmu_hashes: dict             # FMU stem -> sha256 of the file
    plots: dict = field(default_factory=dict)
    batch: int = None            # cases per Dask task (None: chosen as the cases run)

    def factor_names(self) -> list:
        return [f.name for f in self.factors]


def sha256_file(path: str) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot hash a {type(value).__name__}")


def scenario_content(scenario) -> dict:
    """What of a Scenario determines a run: its fields but the files' paths (of the scenario
    and its cycle) and the vehicle set (which the FMU start values stand for)."""
    content = dataclasses.asdict(scenario)
    for key in ("path", "vehicle", "payload"):
        content.pop(key, None)
    if content.get("cycle"):
        content["cycle"].pop("path", None)
    return content


def scenario_digest(scenario) -> str:
    """The SHA-256 of a scenario's content (scenario_content), for case_key."""
    text = json.dumps(scenario_content(scenario), sort_keys=True, default=_jsonable)
    return hashlib.sha256(text.encode()).hexdigest()


def case_key(system: str, factors: dict, scenario, parameters: dict, step: float, order: str,
             fmu_hashes: dict, code: str) -> str:
    """A hash of everything that determines a case's result: the system, the factor values,
    the scenario's content, the FMU start values, the macro step and order, the FMU files'
    hashes and the code's (`code`: worker.code_digest(), which covers systems.toml too), so
    that a table of another version is never continued.  `scenario`: a Scenario, or its
    scenario_digest() where many cases share one (the content's conversion was most of the
    time a study took to load)."""
    digest = scenario if isinstance(scenario, str) else scenario_digest(scenario)
    payload = {"system": system, "factors": factors, "scenario": digest,
               "parameters": parameters, "step": step, "order": order, "fmus": fmu_hashes,
               "code": code}
    text = json.dumps(payload, sort_keys=True, default=_jsonable)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


class _Reader:
    """Reads one study file; `fail` raises StudyError with the file and key named."""

    def __init__(self, path: str, fmu_dir: str):
        self.path, self.fmu_dir = path, fmu_dir
        self.directory = os.path.dirname(os.path.abspath(path))
        self._descriptions = {}
        self._bases = {}
        self._start_values = _Cache(CACHED)
        self._set_values = _Cache(CACHED)      # the same without the payload

    def fail(self, key, why):
        raise StudyError(f"{self.path}: '{key}': {why}")

    def beside(self, name: str) -> str:
        """A file the study names: relative to the study file (a shipped name as it is)."""
        if (os.sep in name or "." in os.path.basename(name)) and not os.path.isabs(name):
            return os.path.join(self.directory, name)
        return name

    # ---- the base scenario(s) ----
    def base(self, key, name):
        """(raw TOML data, Scenario) of a base scenario name or file."""
        if not isinstance(name, str) or not name:
            self.fail(key, f"a scenario is a shipped name ({', '.join(scenarios.available())}) "
                           f"or a file, not {name!r}")
        if name not in self._bases:
            try:
                path, raw = tomlfiles.read(self.beside(name), scenarios.SCENARIO_DIR, "scenario",
                                           scenarios.ScenarioError)
                parsed = scenarios.parse(raw, path, os.path.splitext(os.path.basename(path))[0])
            except scenarios.ScenarioError as exc:
                self.fail(key, f"the scenario '{name}' cannot be used: {exc}")
            self._bases[name] = (raw, parsed)
        return self._bases[name]

    # ---- the FMU start values of a case ----
    def start_values(self, key, system, scenario, set_changes, what) -> dict:
        """({'instance.variable': value}, its SHA-256) of the scenario's vehicle set (with
        set_changes) and payload on `system` (cosim.vehicles.scenario_parameters), computed
        once per set, payload and changes while it is among the CACHED last used, and shared
        by the cases (not to be changed); `what` names the factors that chose them for an
        error.  The set's values (which read the FMUs' model descriptions: 0.1-0.2 s) are
        resolved once per set and changes, and the payload put over them, as
        scenario_parameters does: a payload of a million levels reads the FMUs once."""
        signature = (system.name, scenario.vehicle, scenario.payload,
                     design.canonical(set_changes))
        found = self._start_values.get(signature)
        if found is None:
            set_signature = signature[:2] + signature[3:]
            try:
                values = self._set_values.get(set_signature)
                if values is None:
                    values = self._set_values.put(set_signature, vehicles.scenario_parameters(
                        dataclasses.replace(scenario, payload=None), system, self.fmu_dir, set_changes))
                if scenario.payload is not None:    # as vehicles.scenario_parameters puts it
                    if "chassis" not in system.sets:
                        raise vehicles.VehicleSetError(
                            f"{scenario.path}: 'payload': the system {system.name} says of no "
                            "chassis where it goes (its 'sets')")
                    values = {**values, f"{system.sets['chassis']}.payload": scenario.payload}
            except (vehicles.VehicleSetError, MasterError) as exc:
                self.fail(key, f"with {what} the vehicle set cannot be applied to the system "
                               f"'{system.name}': {exc}")
            text = json.dumps(values, sort_keys=True, default=_jsonable)
            found = self._start_values.put(signature, (values, hashlib.sha256(text.encode()).hexdigest()))
        return found

    # ---- FMUs ----
    def variables(self, stem: str) -> dict:
        if stem not in self._descriptions:
            path = os.path.join(self.fmu_dir, stem + ".fmu")
            if not os.path.exists(path):
                raise StudyError(f"{path} is missing: run `make fmus` first")
            description = fmi3.read_description(path)   # FMI 3.0 types as FMI 2.0's
            self._descriptions[stem] = {v.name: v for v in description.modelVariables}
        return self._descriptions[stem]

    @staticmethod
    def settable(variables: dict) -> list:
        return [n for n, v in variables.items()
                if v.causality == "parameter" and v.type in SETTABLE_TYPES]

    def parameters(self, instances) -> dict:
        """{'instance.variable': description} of the settable parameters of (instance, stem)s."""
        return {f"{instance}.{name}": description for instance, stem in instances
                for name, description in self.described(stem).items()}

    def described(self, stem) -> dict:
        """{variable: description} of an FMU's settable parameters."""
        variables = self.variables(stem)
        return {name: variables[name].description or "" for name in self.settable(variables)}


def closest(name: str, candidates: dict, n: int = 5) -> list:
    """The names of candidates {name: description} most like `name`: those with the same last
    component ('body.m' -> 'chassis.m'), those whose description has the word ('mass' ->
    'chassis.m', "Vehicle mass"), then the most similar spellings."""
    leaf = name.rsplit(".", 1)[-1].lower()
    same_leaf = [c for c in candidates if c.rsplit(".", 1)[-1].lower() == leaf]
    described = [c for c, text in candidates.items()
                 if len(leaf) >= 3 and leaf in text.lower().replace(",", " ").split()]
    similar = difflib.get_close_matches(name, list(candidates), n=n, cutoff=0.5)
    return list(dict.fromkeys(same_leaf + described + similar))[:n]


def load(path: str, fmu_dir: str = FMU_DIR) -> Study:
    """The study of a TOML file (or of a name shipped in studies/), with every case it runs
    (study.cases, a Cases sequence: each made when asked for).  Raises StudyError: a file
    that is missing or not TOML, an unknown key or factor (with the closest names), a bad
    value, a scenario a factor makes invalid, a vehicle set that cannot be applied, a
    duplicate point, a missing FMU (for a study of more than EAGER_SCENARIOS scenarios, the
    points not checked at load raise it from study.cases)."""
    path, data = tomlfiles.read(path, STUDY_DIR, "study", StudyError)
    reader = _Reader(path, fmu_dir)
    fail = reader.fail
    for key in data:
        if key not in TOP_KEYS:
            close = difflib.get_close_matches(key, TOP_KEYS, n=3)
            fail(key, "unknown key" + (f" (did you mean {', '.join(close)}?)" if close else "")
                 + f"; a study has {', '.join(TOP_KEYS)}")

    systems_available = load_systems()
    systems = data.get("systems")
    if not isinstance(systems, list) or not systems or not all(isinstance(s, str) for s in systems):
        fail("systems", f"must be a non-empty list of system names ({', '.join(systems_available)})")
    for name in systems:
        if name not in systems_available:
            fail("systems", f"unknown system '{name}' (cosim/data/systems.toml has "
                            f"{', '.join(systems_available)})")
    if len(set(systems)) != len(systems):
        fail("systems", "a system is listed twice")
    step = data.get("step", 0.01)
    if isinstance(step, bool) or not isinstance(step, (int, float)) or not (step > 0 and math.isfinite(step)):
        fail("step", f"must be a positive number of seconds, not {step!r}")
    order = data.get("order", "gauss-seidel")
    if order not in ORDERS:
        fail("order", f"must be one of {', '.join(ORDERS)}, not {order!r}")
    batch = data.get("batch", "auto")
    if batch == "auto":
        batch = None
    elif isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        fail("batch", f"must be a positive number of cases per task or \"auto\", not {batch!r}")
    timeout = data.get("timeout", DEFAULT_TIMEOUT)
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not 0 < timeout < math.inf:
        fail("timeout", f"must be a positive number of seconds a case may take, not {timeout!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        fail("description", "must be a string")

    for name in systems:
        for instance, source in systems_available[name].instances:
            if os.sep in source or source.endswith(".fmu") or systems_available[name].archive:
                fail("systems", f"system '{name}': the FMU of '{instance}' is the file {source}; a "
                                "sweep runs systems whose FMUs are in the FMU directory (by stem)")
    stems = sorted({stem for s in systems for _, stem in systems_available[s].instances})
    fmus = {stem: os.path.join(fmu_dir, stem + ".fmu") for stem in stems}
    for stem in stems:
        reader.variables(stem)
    fmu_hashes = {stem: sha256_file(p) for stem, p in fmus.items()}

    design_table = data.get("design", {"type": "grid"})
    if not isinstance(design_table, dict):
        fail("design", "must be a table [design] with a 'type'")
    kind = design_table.get("type", "grid")
    if kind not in DESIGN_KEYS:
        fail("design.type", f"'{kind}' is not one of {', '.join(design.DESIGNS)}")
    for key in design_table:
        if key not in DESIGN_KEYS[kind]:
            fail(f"design.{key}", f"a {kind} design has no '{key}' "
                                  f"(it takes {', '.join(sorted(DESIGN_KEYS[kind]))})")

    factor_data = data.get("factors", {})
    if not isinstance(factor_data, dict):
        fail("factors", "must be a table [factors] of name = levels")
    if kind == "table":
        if "factors" in data:
            fail("factors", "a table design takes its factors from its [[design.cases]]")
        rows = design_table.get("cases")
        if not isinstance(rows, list) or not rows or not all(isinstance(r, dict) for r in rows):
            fail("design.cases", "must be a non-empty array of tables [[design.cases]]")
        names = list(rows[0])
        for k, row in enumerate(rows):
            if set(row) != set(names):
                fail(f"design.cases[{k}]", f"has the factors {sorted(row)}, the first case {sorted(names)}")
        factors = [_factor(reader, name, None, systems, systems_available) for name in names]
        points = [dict(row) for row in rows]
    else:
        if not factor_data:
            fail("factors", "a study needs at least one factor")
        factors = []
        for name, spec in factor_data.items():
            try:
                parsed = design.parse(spec)
            except SpecificationError as exc:
                fail(f"factors.{name}", str(exc))
            factors.append(_factor(reader, name, parsed, systems, systems_available))
        specs = {f.name: f.spec for f in factors}
        try:
            if kind == "grid":
                points = design.grid(specs)
            else:
                samples, seed = design_table.get("samples"), design_table.get("seed")
                for key, value, least in (("samples", samples, 1), ("seed", seed, 0)):
                    if isinstance(value, bool) or not isinstance(value, int) or value < least:
                        fail(f"design.{key}", f"a latin-hypercube design needs an integer '{key}' "
                                              f"of at least {least}, not {value!r}")
                points = design.latin_hypercube(specs, samples, seed)
        except SpecificationError as exc:
            fail("design", str(exc))
    targets = {}
    for f in factors:
        for (kind_of_other, target), other in targets.items():   # one key, or a key of its table
            if kind_of_other == f.kind and (target == f.target or f.target.startswith(target + ".")
                                            or target.startswith(f.target + ".")):
                fail(f"factors.{f.name}", f"sets '{f.target}', which '{other}' sets")
        targets[(f.kind, f.target)] = f.name
    # the payload field sets each system's chassis payload: a factor of that parameter too
    # would label rows with one value computed with the other
    payload = next((f.name for f in factors if f.kind == "field" and f.target == "payload"), None)
    for f in factors:
        chassis = {f"{systems_available[s].sets['chassis']}.payload" for s in systems
                   if "chassis" in systems_available[s].sets}
        if payload and f.kind == "parameter" and f.target in chassis:
            fail(f"factors.{f.name}", f"sets '{f.target}', which '{payload}' sets")
    if any(f.kind == "base" for f in factors) and "scenario" in data:
        fail("scenario", "is also a factor: give the base scenario in one place")

    maker = _Maker(reader, data, factors, systems, systems_available, step, order, fmu_hashes,
                   kind, float(timeout))
    _check_points(maker, points, factors, kind)
    cases = Cases(maker, points)
    plots = _plots(reader, data.get("plots", {}), factors, systems)
    name = os.path.splitext(os.path.basename(path))[0]
    return Study(name=name, path=path, description=description, systems=list(systems), step=step,
                 order=order, design=kind, factors=factors, points=points, cases=cases,
                 fmus=fmus, fmu_hashes=fmu_hashes, plots=plots, batch=batch)


def _factor(reader, name, spec, systems, systems_available) -> Factor:
    """The Factor of a name in [factors] (or a table design's column), its levels checked
    against the FMU variable's type."""
    key = f"factors.{name}"
    fail = reader.fail
    if name == BASE:
        if isinstance(spec, Distribution):
            fail(key, "the base scenario is a list of scenarios, not a distribution")
        for level in (spec.values if spec else ()):
            reader.base(key, level)
        return Factor(name, "base", BASE, spec)
    if name in DERIVED:
        if isinstance(spec, Distribution) and name != "grade_percent":
            fail(key, f"'{name}' takes a list of levels, not a distribution")
        return Factor(name, DERIVED[name][0], DERIVED[name][1], spec)
    if name in scenarios.keys():
        return Factor(name, "field", name, spec)
    instance, _, variable = name.partition(".")
    having = [s for s in systems if instance in dict(systems_available[s].instances)]
    if not having or not variable:
        instances = sorted({pair for s in systems for pair in systems_available[s].instances})
        candidates = dict.fromkeys(scenarios.keys() + list(DERIVED) + [BASE], "")
        candidates.update(reader.parameters(instances))
        close = closest(name, candidates)
        instances = sorted({i for i, _ in instances})
        fail(key, "unknown factor: not a scenario field, nor " + ", ".join(f"'{d}'" for d in DERIVED)
                  + f" or '{BASE}', nor an FMU parameter 'instance.variable' of the instances {', '.join(instances)}"
                  + (f"; closest: {', '.join(close)}" if close else ""))
    found = []
    for system_name in systems:
        system = systems_available[system_name]
        stems = dict(system.instances)
        if instance not in stems:
            fail(key, f"system '{system_name}' has no instance '{instance}' (its instances: "
                      f"{', '.join(stems)}); a parameter factor applies to every system of the "
                      "study: study the others separately")
        variables = reader.variables(stems[instance])
        if name == system.surface:
            fail(key, "is set from the scenario: use the factor 'surface'")
        variable = system.map.get(name, name.partition(".")[2])     # the FMU's own name
        if variable not in variables:
            close = [f"{instance}.{c}" for c in closest(variable, reader.described(stems[instance]))]
            fail(key, f"{stems[instance]}.fmu (instance '{instance}' of system '{system_name}') has "
                      f"no variable '{variable}'" + (f"; closest: {', '.join(close)}" if close else ""))
        v = variables[variable]
        if v.causality != "parameter" or v.type not in SETTABLE_TYPES:
            fail(key, f"'{variable}' of {stems[instance]}.fmu is a {v.type} of causality "
                      f"'{v.causality}': only Real, Integer and Boolean parameters can be factors")
        for level in spec.values if isinstance(spec, Levels) else ():
            _check_parameter(reader, key, level, v)
        if isinstance(spec, Distribution) and v.type != "Real":
            fail(key, f"'{variable}' is {v.type}: give it as a list or a range, not a distribution")
        found.append(v)
    return Factor(name, "parameter", name, spec, found)


def _check_parameter(reader, key, value, variable):
    """Raises StudyError unless value suits the FMU variable's type."""
    kind = design.kind_of(value)
    ok = {"Real": kind == "number" and math.isfinite(value),
          "Integer": kind == "number" and isinstance(value, int),
          "Boolean": kind == "boolean"}[variable.type]
    if not ok:
        reader.fail(key, f"{value!r} is not a value of the {variable.type} parameter "
                         f"'{variable.name}'" + (f" [{variable.unit}]" if getattr(variable, "unit", None) else ""))


class _Setup(collections.namedtuple("_Setup", "scenario digest set_changes parameters what culprit")):
    """What the cases of a design point share: its Scenario and scenario_digest, the changes
    to its vehicle set, its FMU parameter factors, and for an error of the vehicle set the
    factors that chose it (`what`) and their key (`culprit`)."""


class _Maker:
    """Makes the cases of a study's design points, and checks a point as it does (every
    check is per point: its values, its scenario, its vehicle set)."""

    def __init__(self, reader, data, factors, systems, systems_available, step, order, fmu_hashes,
                 kind, timeout):
        self.reader, self.factors, self.systems, self.step, self.order = reader, factors, systems, step, order
        self.systems_available, self.kind, self.timeout = systems_available, kind, timeout
        self.fixed_base = data.get("scenario", "speed-control")
        self.base_given = "scenario" in data
        self.scenarios = _Cache(CACHED)
        self.code = code_digest()
        self.set_names = [f.name for f in factors if f.name in SET_FACTORS or f.kind == "base"]
        self.hashes = {system: {stem: fmu_hashes[stem] for _, stem in systems_available[system].instances}
                       for system in systems}

    def setup(self, index, point) -> _Setup:
        """The _Setup of design point `index` ({factor: value}), its values checked and its
        scenario built and checked (once while among the CACHED last used).  Raises
        StudyError naming the key."""
        reader, step = self.reader, self.step
        where = f"design.cases[{index}]" if self.kind == "table" else "factors"
        base_name, changes, set_changes, parameters = self.fixed_base, {}, {}, {}
        for f in self.factors:
            value = point[f.name]
            if self.kind == "table":
                for variable in f.variables:
                    _check_parameter(reader, f"{where}.{f.name}", value, variable)
            if f.kind == "base":
                base_name = value
            elif f.kind == "field":
                changes[f.target] = _converted(reader, f"{where}.{f.name}", f.name, value)
            elif f.kind == "set":
                if not isinstance(value, bool):
                    reader.fail(f"{where}.{f.name}", "must be true (lock-up clutches engaged by "
                                                     f"their control) or false (open), not {value!r}")
                set_changes = lockup_changes(value)
            else:
                parameters[f.target] = value
        base_key = "scenario" if self.base_given else f"{where}.{BASE}"
        raw, base = reader.base(base_key, base_name)
        if "cycle" in changes and "cycle" not in raw:
            reader.fail(f"{where}.cycle", f"the base scenario '{base.name}' drives no cycle: the "
                                          "factor 'cycle' changes the [cycle] of a scenario such "
                                          f"as {', '.join(cycles.available())}")
        signature = json.dumps([base_name, changes], sort_keys=True, default=str)
        built = self.scenarios.get(signature)
        if built is None:
            written = {f.target: (f.name, point[f.name]) for f in self.factors if f.kind == "field"}
            scenario = _changed_scenario(reader, where, raw, base, changes, written, step)
            if scenario.duration / step > MAX_MACRO_STEPS:
                reader.fail(base_key if "duration" not in changes else f"{where}.duration",
                            f"{scenario.duration:g} s of {scenario.name} at the step {step:g} s are "
                            f"{scenario.duration / step:.3g} macro steps; a case takes at most "
                            f"{MAX_MACRO_STEPS} (every step is kept in memory)")
            built = self.scenarios.put(signature, (scenario, scenario_digest(scenario)))
        scenario, digest = built
        names = self.set_names
        what = ", ".join(f"{n} = {point[n]!r}" for n in names) or f"the scenario '{base.name}'"
        culprit = f"{where}.{names[0]}" if len(names) == 1 else (where if names else base_key)
        return _Setup(scenario, digest, set_changes, parameters, what, culprit)

    def start_values(self, setup: _Setup, system: str) -> tuple:
        """(start values, their digest) of a point's vehicle set on `system` (Reader.start_values).
        Raises StudyError: a set that cannot be applied."""
        return self.reader.start_values(setup.culprit, self.systems_available[system], setup.scenario,
                                        setup.set_changes, setup.what)

    def case(self, index, point, setup: _Setup, system: str) -> Case:
        """The Case of design point `index` on `system`."""
        base, base_digest = self.start_values(setup, system)
        # the factors over the vehicle set: their values are in `point`, so the set's digest
        # and the point determine every value the case sets
        key = case_key(system, point, setup.digest, {"set": base_digest, **setup.parameters}, self.step,
                       self.order, self.hashes[system], self.code)
        task = Task(system=system, scenario=setup.scenario, parameters=setup.parameters, step=self.step,
                    order=self.order, timeout=self.timeout, base_parameters=base)
        return Case(key=key, point=index, system=system, factors=dict(point), task=task)


class Cases(Sequence):
    """The cases of a study, made when asked for: case i is design point i // len(systems) on
    the system systems[i % len(systems)] (each point on each system, in the design's order).
    A slice gives a list.  Raises StudyError for a point whose check was left to its cases
    (EAGER_SCENARIOS)."""

    def __init__(self, maker: _Maker, points: Sequence):
        self.maker, self.points, self.systems = maker, points, list(maker.systems)
        self._last = None          # (index, point, _Setup) of the last point asked for

    def __len__(self) -> int:
        return len(self.points) * len(self.systems)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        i = operator.index(i)
        if i < 0:
            i += len(self)
        if not 0 <= i < len(self):
            raise IndexError(f"case {i} of {len(self)}")
        index, system = divmod(i, len(self.systems))
        return self.at(index, self.systems[system])

    def at(self, index: int, system: str) -> Case:
        """The case of design point `index` on `system` (a system of the study)."""
        if self._last is None or self._last[0] != index:
            point = self.points[index]
            self._last = index, point, self.maker.setup(index, point)
        _, point, setup = self._last
        return self.maker.case(index, point, setup, system)

    def position(self, point: int, system: str) -> int:
        """The position in the sequence of the case of design point `point` on `system`."""
        return point * len(self.systems) + self.systems.index(system)


def _check_points(maker, points, factors, kind):
    """Checks the design's points before any case is made, as each case would be: every point
    of a table, in order, with its duplicate; a grid's or a Latin hypercube's at the first
    point of each combination of the values of the factors that make a scenario and a vehicle
    set (no others differ in what is checked; their parameter factors' levels are checked
    against the FMUs by _factor), or, when those are more than EAGER_SCENARIOS, at the points
    of each factor's extremes (the others as their cases are made), and for duplicates (none
    in a grid: its levels are distinct).  Raises StudyError at the first point that fails."""
    if kind == "table":
        seen = {}
        for index, point in enumerate(points):
            setup = maker.setup(index, point)
            _check_duplicate(maker, points, kind, seen.get(design.canonical(point)), index)
            seen[design.canonical(point)] = index
            for system in maker.systems:
                maker.start_values(setup, system)
        return
    making = [f.name for f in factors if f.kind in ("base", "field", "set")]
    indices = points.first_points(making, EAGER_SCENARIOS)
    if indices is None:
        indices = points.probe_points(making, EAGER_SCENARIOS)
    duplicate = points.first_duplicate()
    for index in indices:
        if duplicate and duplicate[1] < index:
            break
        setup = maker.setup(index, points[index])
        for system in maker.systems:
            maker.start_values(setup, system)
    if duplicate:
        _check_duplicate(maker, points, kind, *duplicate)


def _check_duplicate(maker, points, kind, first, index):
    """Raises StudyError when design point `index` repeats the point `first` (None: it does
    not)."""
    if first is None:
        return
    where = f"design.cases[{index}]" if kind == "table" else "factors"
    maker.reader.fail(where, f"design points {first} and {index} are the same case {points[index]}"
                      + (" (a latin hypercube over few levels repeats them: use fewer samples "
                         "or a grid)" if kind == "latin-hypercube" else ""))


def _converted(reader, key, name, value):
    """The scenario value of a field factor's level: grade_percent's angle, cycle's [cycle]
    table, a vehicle set file relative to the study file; other levels as they are."""
    if name == "grade_percent":
        if design.kind_of(value) != "number":
            reader.fail(key, f"must be a number, not {value!r}")
        return math.atan(value / 100.0)
    if name == "cycle":
        if not isinstance(value, str) or not value:
            reader.fail(key, f"must be a shipped cycle ({', '.join(cycles.available())}) or a CSV "
                             f"file, not {value!r}")
        return {"name": value} if value in cycles.SHIPPED else {"file": reader.beside(value)}
    if name == "vehicle" and isinstance(value, str):
        return reader.beside(value)
    return value


def _with_changes(raw: dict, changes: dict) -> dict:
    """A copy of a scenario's TOML data with {key or 'table.key': value} put in."""
    data = copy.deepcopy(raw)
    for target, value in changes.items():
        table, _, key = target.partition(".")
        if key:
            if not isinstance(data.get(table, {}), dict):
                raise scenarios.ScenarioError(f"'{table}' is not a table, '{target}' cannot be set")
            data.setdefault(table, {})[key] = value
        else:
            data[table] = value
    return data


def _changed_scenario(reader, where, raw, base, changes, written, step):
    """The base scenario with the factor values (changes: {target: value}; written: {target:
    (factor name, level as the study gives it)}) put into its TOML data and parsed as a file is."""
    try:
        scenario = scenarios.parse(_with_changes(raw, changes), base.path, base.name)
    except scenarios.ScenarioError as exc:
        culprits = [t for t in changes if not _parses(raw, {t: changes[t]}, base)] or list(changes)
        shown = ", ".join(f"{written[t][0]} = {written[t][1]!r}" for t in culprits)
        reader.fail(f"{where}.{written[culprits[0]][0]}" if len(culprits) == 1 else where,
                    f"with {shown} the scenario '{base.name}' cannot be used: {exc}")
    n = round(scenario.duration / step)
    if n < 1 or abs(n * step - scenario.duration) > 1e-9 * scenario.duration:
        reader.fail("step", f"{step} s does not divide the duration {scenario.duration} s of the "
                            f"scenario '{scenario.name}'")
    return scenario


def _parses(raw, changes, base) -> bool:
    try:
        scenarios.parse(_with_changes(raw, changes), base.path, base.name)
    except scenarios.ScenarioError:
        return False
    return True


def _plots(reader, table, factors, systems) -> dict:
    if not isinstance(table, dict):
        reader.fail("plots", "must be a table [plots]")
    for key in table:
        if key not in PLOT_KEYS:
            reader.fail(f"plots.{key}", f"unknown key (a [plots] table has {', '.join(PLOT_KEYS)})")
    names = [f.name for f in factors]
    plots = dict(DEFAULT_PLOTS, heatmap=names[:2], difference=systems[:2])
    plots.update(table)

    def pair(key, allowed, what, length=(1, 2)):
        value = plots[key]
        if not isinstance(value, list) or len(value) not in length or not all(v in allowed for v in value):
            reader.fail(f"plots.{key}", f"must be a list of {' or '.join(map(str, length))} {what} "
                                        f"of the study ({', '.join(allowed)}), not {value!r}")
    if "heatmap" in table:
        pair("heatmap", names, "factors")
    if "difference" in table:
        pair("difference", systems, "systems", length=(2,))
    for key in ("metric",):
        if not isinstance(plots[key], str):
            reader.fail(f"plots.{key}", "must be the name of a figure, e.g. 'fuel_kg'")
    if not (isinstance(plots["pareto"], list) and len(plots["pareto"]) == 2
            and all(isinstance(v, str) for v in plots["pareto"])):
        reader.fail("plots.pareto", "must be two figure names [x, y], e.g. ['time_to_60_kmh_s', 'fuel_kg']")
    return plots

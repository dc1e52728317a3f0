"""rumoca's flat model (its JSON) into ours (`ir.FlatModel`): `Translator(flat, sources,
model_name).model()`.  The translator's methods are grouped by what they translate, one class a
module: declarations, equations, algorithms and functions, expressions, built-in operators."""
from __future__ import annotations

import collections
import json
import re

from .. import ir
from ..errors import ModelError
from . import modifiers
from .algorithms import Algorithms
from .builtin_calls import BuiltinCalls
from .declarations import Declarations
from .equations import Equations
from .evaluated import EvaluatedParameters
from .expressions import Expressions
from .external import ExternalFunctions
from .nodes import (
    Context,
    Sources,
    first_span,
)


class Translator(Declarations, Equations, Algorithms, ExternalFunctions, Expressions,
                 BuiltinCalls, EvaluatedParameters):
    def __init__(self, flat: dict, sources: Sources, model_name: str, source_index=None):
        self.flat = flat
        self.sources = sources
        self.model_name = model_name
        self.source_index = source_index
        self.variables: dict[str, ir.Variable] = {}
        self.arrays: dict[str, tuple] = {}
        self.functions: dict[str, ir.Function] = {}
        self.n_relations = 0
        self.n_time_events = 0
        self.n_samples = 0
        self.n_delays = 0
        self.n_algorithm_conditions = 0
        self.initial_algorithm_conditions: set = set()   # of them, those that read initial()
        self.terminate_messages: list = []
        # the assert()s of when-clauses on initial(): checked at the initialization
        self.initial_when_assertions: list = []
        self.structural: set = set()   # parameters whose values the translation used
        self._local_sources: dict = {}  # inputs of algorithm functions -> what they read
        self.strings: dict = {}         # String parameters and constants: name -> declaration
        self._translating: set = set()  # functions being translated
        self._known: dict = {}         # their values (None while being evaluated)
        self.enum_literals = {name: ordinal for name, ordinal in
                              flat.get("enum_literal_ordinals", {}).items()}
        self.enum_types = self.enumeration_types()
        self.enumerations: dict = {}   # the types the model's variables use
        types = flat["predefined_types"]
        self._type_names = {types["real"]: ir.REAL, types["integer"]: ir.INTEGER,
                            types["boolean"]: ir.BOOLEAN}

    def fail(self, message: str, ctx: Context, node=None, error=ModelError):
        """Raises ModelError (or `error`) with the place of node (or of the context)."""
        where = ctx.where
        if node is not None:
            where = self.sources.location(first_span(node)) or where
        raise error(f"{where or self.model_name}: {message}")

    def absent_bus_signals(self) -> list:
        """The variables declared in an expandable connector that no connect() puts on it
        and that nothing refers to: only potentially present, so not present (MLS 9.1.3),
        yet kept by rumoca as unknowns no equation determines (the MSL's BusUsage: its bus
        declares realSignal2, which no component puts on it).  rumoca's flags say which they
        are (it marks one that something refers to as connected: the model is then not
        balanced, as MLS 9.1.3 makes referring to it an error); the source text must confirm
        that each is an element of an instance of an expandable connector
        (modifiers.in_expandable_connectors)."""
        variables = self.flat["variables"]
        candidates = [name for name, var in variables.items()
                      if var.get("from_expandable_connector") and not var.get("connected")
                      and var.get("binding") is None]
        if not candidates:
            return []
        referenced = collections.Counter(_references(
            {k: v for k, v in self.flat.items() if k != "variables"}))
        own = dict.fromkeys(candidates)   # what each one's own entry refers to (its reference)
        for name, var in variables.items():
            names = set(_references(var))
            referenced.update(names)
            if name in own:
                own[name] = names
        unreferenced = [name for name in candidates
                        if referenced[name] == (1 if name in own[name] else 0)]
        return modifiers.in_expandable_connectors(unreferenced, self.model_name, self.source_index)

    def unsupported(self, what: str, ctx: Context, node=None):
        self.fail(f"unsupported construct: {what}", ctx, node)

    def model(self) -> ir.FlatModel:
        flat = self.flat
        for name, fn in flat.get("functions", {}).items():
            # assertion functions are inlined where they are called; one that takes a String
            # is translated where it is called (the String function of a branch never taken,
            # `if tableOnFile then isEmpty(fileName) ...`, is not refused)
            if not self.asserts_only(name) and not any(
                    a["type_name"] == ir.STRING for a in fn["inputs"] + fn["outputs"]):
                self.translated_function(name, Context())
        if self.source_index is not None:
            for name in self.absent_bus_signals():
                del flat["variables"][name]
            # rumoca 0.10.2 loses or overrides bindings and attributes of nested
            # modifications (modifiers.py); the ones that apply by the source are restored
            for name, restored in modifiers.check(flat["variables"], self.model_name,
                                                  self.source_index, self.sources.file_of).items():
                flat["variables"][name].update(restored)
        string_type = flat["predefined_types"].get("string")
        declared = []
        for name, var in flat["variables"].items():
            if flat["effective_types"][str(var["type_id"])]["canonical_type"] == string_type:
                self.strings[name] = var   # evaluated where used, not an FMU variable
            else:
                declared.append((name, var))
        # Register every variable first: a start value or binding may refer to a variable
        # declared further down.
        for name, var in declared:
            self.register(name, var)
        for name, var in declared:
            self.declare(name, var)
        equations = []
        for name, var in declared:
            equations += self.binding_equations(name, var)
        equations += self.equations(flat["equations"], flat.get("structured_equations") or [])
        initial = self.equations(flat.get("initial_equations") or [],
                                 flat.get("initial_structured_equations") or [])
        checks = []   # sections that assign nothing: the assertions of their calls
        for k, section in enumerate(flat.get("algorithms") or []):
            if section["outputs"]:
                equations += self.algorithm(section, f"algorithm{k + 1}")
            else:
                checks += self.checks(section, False)
        for k, section in enumerate(flat.get("initial_algorithms") or []):
            if section["outputs"]:
                initial += self.algorithm(section, f"initial_algorithm{k + 1}")
            else:
                checks += self.checks(section, True)
        conditions: list = []
        whens = [self.when_clause(chain, conditions) for chain in flat.get("when_chains", [])]
        targets, initialized = self.active_at_initialization(whens, conditions)
        initial += [eq for _, eq in targets]
        assertions = [self.assertion(a, False) for a in flat.get("assert_equations") or []]
        assertions += [self.assertion(a, True)
                       for a in flat.get("initial_assert_equations") or []]
        assertions += checks + self.initial_when_assertions
        for var in self.variables.values():
            if var.variability == "parameter" and var.binding is not None \
                    and var.fixed is not False:   # with fixed = false, an initial equation
                self.check_parameter_binding(var)
        evaluated = self.evaluated_parameters()
        equations, initial = self.with_evaluated(equations, initial, evaluated)
        destructors = {}
        for var in self.variables.values():
            if var.type == ir.OBJECT:
                constructor = var.binding.name
                destructors[constructor] = self.destructor(constructor, Context(where=var.location))
        for name in self.structural:
            var = self.variables[name]
            var.variability, var.binding = "constant", None
            var.start = ir.Const(self._known[name], var.type)
        return ir.FlatModel(
            name=self.model_name, description=flat.get("model_description") or "",
            variables=self.variables, arrays=self.arrays, equations=equations,
            initial_equations=initial, when_clauses=whens, when_conditions=conditions,
            functions=self.functions, n_relations=self.n_relations,
            source_files=self.sources.paths(), enumerations=self.enumerations,
            experiment=self.source_index.experiment(self.model_name) if self.source_index else {},
            n_time_events=self.n_time_events, n_samples=self.n_samples, n_delays=self.n_delays,
            terminate_messages=self.terminate_messages,
            n_algorithm_conditions=self.n_algorithm_conditions,
            initial_algorithm_conditions=frozenset(self.initial_algorithm_conditions),
            initial_when_targets=tuple(t for t, _ in targets), initialized_conditions=initialized,
            assertions=assertions,
            destructors=destructors)


def _references(node) -> list:
    """The names of the variables a part of rumoca's flat model refers to (VarRef), with
    repeats."""
    return _VAR_REF.findall(json.dumps(node))


_VAR_REF = re.compile(r'"VarRef": \{"name": \{"name": "([^"]+)"')

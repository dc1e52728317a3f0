"""modelDescription.xml: variables with causality, variability and initial, units, and the
ModelStructure (outputs, derivatives, initial unknowns and their dependencies)."""
from __future__ import annotations

from xml.sax.saxutils import quoteattr

from .. import ir, settings
from ..analysis import structure
from ..analysis.structure import Role
from ..errors import ModelError
from .package import source_files
from .units import base_unit, derivative_unit, display_conversion, offset

GENERATOR = "fmus (Modelica -> FMI 2.0 via rumoca)"


def _number(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def _attributes(**attrs) -> str:
    return "".join(f" {k}={quoteattr(str(v))}" for k, v in attrs.items() if v is not None)


def _solver_parameter(name: str) -> tuple:
    """(start, type attributes) of a solver parameter: the ranges the runtime refuses values
    outside of (settings.h has the same)."""
    if name == settings.SOLVER_METHOD:
        return settings.DEFAULT_SOLVER_METHOD.number, {
            "min": str(settings.SOLVER_METHODS[0].number),
            "max": str(settings.SOLVER_METHODS[-1].number)}
    if name == settings.SOLVER_STEP:
        return settings.SOLVER_STEP_DEFAULT, {"unit": Role.STATE, "min": _number(0.0)}
    return settings.SOLVER_MAX_STEPS_DEFAULT, {"min": str(settings.SOLVER_MAX_STEPS_MIN)}


def _entries(model: ir.FlatModel, roles: structure.Roles, slots: dict) -> tuple:
    """(entries, index_of, units, display_units) shared by both standards: entries are
    (name, slot, attributes, type attributes) in the order of the variable list (Reals,
    Integers, Booleans, each by value reference), index_of their 1-based FMI 2.0 index."""
    entries = []   # (name, slot, attributes, type element text), in the order of the list
    index_of = {}
    ordered = sorted(slots.values(), key=lambda s: ({ir.REAL: 0, ir.INTEGER: 1, ir.BOOLEAN: 2}[s.type], s.vr))
    units = set()
    display_units: dict = {}   # unit -> {display unit: (factor, offset)}
    for slot in ordered:
        name = slot.name
        var = model.variables.get(name)
        kind = roles.kind.get(name)
        start = None
        type_attrs = {}
        description = var.description if var is not None else None
        # the runtime refuses values of the solver parameters outside these ranges
        if name in settings.SOLVER_PARAMETERS:
            causality, variability, initial = "parameter", "tunable", "exact"
            start, type_attrs = _solver_parameter(name)
            description = settings.SOLVER_DESCRIPTIONS[name]
        elif kind == Role.DERIVATIVE:
            state = roles.derivative_of[name]
            causality, variability, initial = "local", "continuous", "calculated"
            svar = model.variables[state]
            if svar.unit:
                type_attrs["unit"] = derivative_unit(svar.unit)
            description = f"der({state})"
        else:
            causality, variability, initial, start = _classify(var, kind, model, roles)
        if var is not None:
            if var.type == ir.REAL:
                if var.unit:
                    type_attrs["unit"] = var.unit
                if var.display_unit and var.unit and var.display_unit != var.unit:
                    try:
                        conversion = display_conversion(var.unit, var.display_unit)
                    except ValueError as exc:
                        raise ModelError(f"{var.location}: {name}: displayUnit {exc}") from None
                    if conversion is not None:   # one we cannot convert is left out
                        type_attrs["displayUnit"] = var.display_unit
                        display_units.setdefault(var.unit, {})[var.display_unit] = conversion
                if var.nominal is not None:
                    type_attrs["nominal"] = _number(var.nominal)
            if var.type != ir.BOOLEAN:
                if var.min is not None:
                    type_attrs["min"] = _number(var.min if var.type == ir.REAL else int(var.min))
                if var.max is not None:
                    type_attrs["max"] = _number(var.max if var.type == ir.REAL else int(var.max))
        if "unit" in type_attrs:
            units.add(type_attrs["unit"])
        if var is not None and var.enumeration is not None:
            type_attrs = {"declaredType": var.enumeration, **type_attrs}
        if start is not None:
            type_attrs["start"] = _number(bool(start) if slot.type == ir.BOOLEAN else
                                          int(start) if slot.type == ir.INTEGER else float(start))
        if kind == Role.DERIVATIVE:
            type_attrs["derivative"] = str(index_of[roles.derivative_of[name]])
        entries.append((name, slot, dict(causality=causality, variability=variability,
                                         initial=initial, description=description), type_attrs))
        index_of[name] = len(entries)
    return entries, index_of, units, display_units


def render(model: ir.FlatModel, roles: structure.Roles, slots: dict, identifier: str,
           guid: str, dependencies: dict, initial_dependencies: dict,
           directional: bool = False, output_order: int = 0, c_sources=()) -> str:
    """The FMI 2.0 XML text (c_sources: the C files of the external functions, listed with the
    sources).  slots: name -> codegen.VariableSlot (value references);
    dependencies: name -> the states and inputs it depends on in continuous time;
    initial_dependencies: name -> the Knowns of initialization (inputs, initial="exact") it
    depends on; directional: model.c has directional derivatives; output_order: the
    maxOutputDerivativeOrder (1 where they have the time's derivative too, else 0)."""
    entries, index_of, units, display_units = _entries(model, roles, slots)
    lines = (_root_and_interfaces(model, identifier, guid, directional, output_order, c_sources)
             + _unit_definitions(units, display_units) + _type_definitions(model, slots)
             + _categories_and_experiment(model) + _model_variables(entries)
             + _model_structure(entries, index_of, roles, dependencies, initial_dependencies))
    return "\n".join(lines + ["</fmiModelDescription>"]) + "\n"


def _root_and_interfaces(model: ir.FlatModel, identifier: str, guid: str,
                         directional: bool, output_order: int, c_sources=()) -> list:
    """The XML declaration, the fmiModelDescription element's opening tag, and the
    ModelExchange and CoSimulation elements with their capabilities and source files."""
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             "<fmiModelDescription" + _attributes(
                 fmiVersion="2.0", modelName=model.name, guid=guid,
                 description=model.description or None, generationTool=GENERATOR,
                 variableNamingConvention="structured",
                 numberOfEventIndicators=model.n_relations) + ">"]
    # an external object's own state is not in an FMU state (fmi2_api.c)
    states = "false" if model.destructors else "true"
    interface = _attributes(modelIdentifier=identifier, canGetAndSetFMUstate=states,
                            canSerializeFMUstate=states,
                            providesDirectionalDerivative="true" if directional else "false")
    sources = "".join(f'\n      <File name="{f}"/>' for f in source_files(2, c_sources))
    # the histories of delay() record the accepted points of the importer's integrator
    lines.append(f"  <ModelExchange{interface}" + _attributes(
        completedIntegratorStepNotNeeded="false" if model.n_delays else "true")
        + f">\n    <SourceFiles>{sources}\n    </SourceFiles>\n  </ModelExchange>")
    lines.append(f"  <CoSimulation{interface}" + _attributes(
        canHandleVariableCommunicationStepSize="true", canInterpolateInputs="true",
        # first-order output derivatives come from the directional ones (fmi2_api.c)
        maxOutputDerivativeOrder=str(output_order))
        + f">\n    <SourceFiles>{sources}\n    </SourceFiles>\n  </CoSimulation>")
    return lines


def _type_definitions(model: ir.FlatModel, slots: dict) -> list:
    """TypeDefinitions: a SimpleType per enumeration type an FMU variable has (none without)."""
    if not model.enumerations:
        return []
    used = sorted({v.enumeration for v in model.variables.values()
                   if v.enumeration is not None and v.name in slots})
    lines = ["  <TypeDefinitions>"]
    for name in used:
        description, literals = model.enumerations[name]
        lines.append(f"    <SimpleType{_attributes(name=name, description=description or None)}>")
        lines.append("      <Enumeration>")
        lines += [f"        <Item{_attributes(name=lit, value=k, description=text or None)}/>"
                  for k, (lit, text) in enumerate(literals, start=1)]
        lines.append("      </Enumeration>")
        lines.append("    </SimpleType>")
    return lines + ["  </TypeDefinitions>"]


def _model_variables(entries: list) -> list:
    """ModelVariables: a ScalarVariable per entry, with its index as a comment."""
    lines = ["  <ModelVariables>"]
    for k, (name, slot, attrs, type_attrs) in enumerate(entries, start=1):
        lines.append(f"    <!-- {k} -->")
        lines.append(f"    <ScalarVariable{_attributes(name=name, valueReference=slot.vr, **attrs)}>")
        element = "Enumeration" if "declaredType" in type_attrs else slot.type
        lines.append(f"      <{element}{_attributes(**type_attrs)}/>")
        lines.append("    </ScalarVariable>")
    return lines + ["  </ModelVariables>"]


def _model_structure(entries: list, index_of: dict, roles: structure.Roles,
                     dependencies: dict, initial_dependencies: dict) -> list:
    """ModelStructure: the outputs, derivatives and initial unknowns, each with the indices of
    what it depends on (omitted for a discrete variable: it depends on everything)."""
    def unknown(k, name, slot, table):
        if slot.type != ir.REAL or roles.kind.get(name) == Role.DISCRETE:
            return f'      <Unknown index="{k}"/>'
        found = table.get(name, set())
        return (f'      <Unknown index="{k}" dependencies="'
                f'{" ".join(str(index_of[d]) for d in sorted(found, key=index_of.get))}"/>')

    outputs = [(k, e) for k, e in enumerate(entries, start=1) if e[2]["causality"] == "output"]
    derivatives = [(k, e) for k, e in enumerate(entries, start=1)
                   if roles.kind.get(e[0]) == Role.DERIVATIVE]
    initial_unknowns = [(k, e) for k, e in enumerate(entries, start=1)
                        if (e[2]["causality"] == "output" and e[2]["initial"] in ("approx", "calculated"))
                        or e[2]["causality"] == "calculatedParameter"
                        or (roles.kind.get(e[0]) in (Role.STATE, Role.DERIVATIVE)
                            and e[2]["initial"] in ("approx", "calculated"))]
    lines = ["  <ModelStructure>"]
    for element, unknowns, table in (("Outputs", outputs, dependencies),
                                     ("Derivatives", derivatives, dependencies),
                                     ("InitialUnknowns", initial_unknowns, initial_dependencies)):
        if unknowns:
            lines.append(f"    <{element}>")
            lines += [unknown(k, e[0], e[1], table) for k, e in unknowns]
            lines.append(f"    </{element}>")
    return lines + ["  </ModelStructure>"]


def _unit_definitions(units: set, display_units: dict) -> list:
    """The UnitDefinitions element's lines (the same in FMI 2.0 and 3.0)."""
    lines = []
    if units:
        lines.append("  <UnitDefinitions>")
        for u in sorted(units):
            base = base_unit(u)
            displays = "".join(
                f"<DisplayUnit{_attributes(name=d, factor=_factor(f), offset=_factor(o, 0.0))}/>"
                for d, (f, o) in sorted(display_units.get(u, {}).items()))
            if base is None:
                lines.append(f"    <Unit{_attributes(name=u)}{'/' if not displays else ''}>"
                             + (f"{displays}</Unit>" if displays else ""))
            else:
                exponents, factor = base
                attrs = {k: str(v) for k, v in exponents.items() if v}
                if factor != 1.0:
                    attrs["factor"] = repr(factor)
                if offset(u):
                    attrs["offset"] = repr(offset(u))
                lines.append(f"    <Unit{_attributes(name=u)}><BaseUnit{_attributes(**attrs)}/>"
                             f"{displays}</Unit>")
        lines.append("  </UnitDefinitions>")
    return lines


def _categories_and_experiment(model: ir.FlatModel) -> list:
    """The LogCategories and DefaultExperiment elements' lines (the same in FMI 2.0 and 3.0)."""
    lines = []
    lines.append("  <LogCategories>")
    for category in settings.LOG_CATEGORIES:
        lines.append(f"    <Category{_attributes(name=category.name, description=category.description)}/>")
    lines.append("  </LogCategories>")
    experiment = model.experiment
    lines.append("  <DefaultExperiment" + _attributes(
        startTime=_number(float(experiment.get("StartTime", 0.0))),
        stopTime=_number(float(experiment.get("StopTime", 1.0))),
        tolerance=_number(float(experiment.get("Tolerance", settings.DEFAULT_TOLERANCE))),
        stepSize=_number(float(experiment["Interval"])) if "Interval" in experiment else None) + "/>")
    return lines


def _factor(value: float, default: float = 1.0):
    """A factor or offset attribute, left out when it is the default."""
    return None if value == default else repr(float(value))


def initial_of(var: ir.Variable, kind: str, model: ir.FlatModel, roles: structure.Roles) -> str:
    """The FMI 'initial' attribute of a model variable ('exact', 'approx', 'calculated'; None
    for inputs).  A state is 'exact' when its constant start value is its initial value; with
    initial equations, a state without fixed=true is solved for them ('approx': the start value
    is the guess); a start value computed from parameters is 'calculated' (also for a discrete
    variable, and for one an initial equation determines)."""
    constant_start = isinstance(var.start, ir.Const)
    if kind == Role.INPUT:
        return None
    if kind in (Role.CONSTANT, Role.PARAMETER):
        return "exact"
    if kind == Role.DISCRETE:   # discrete: its start value, unless that is computed
        if var.name in roles.initial_discretes:
            return "calculated"
        return "exact" if var.start is None or constant_start else "calculated"
    if kind == Role.STATE:
        free = (var.name in roles.free_states if roles.free_states is not None
                else bool(model.initial_equations) and var.fixed is not True)
        if free:
            return "approx" if constant_start else "calculated"
        return "exact" if constant_start else "calculated"
    return "calculated"


def _classify(var: ir.Variable, kind: str, model: ir.FlatModel, roles: structure.Roles):
    """(causality, variability, initial, start) for a model variable."""
    const_start = var.start.value if isinstance(var.start, ir.Const) else None
    initial = initial_of(var, kind, model, roles)
    continuous = "continuous" if var.type == ir.REAL else "discrete"
    if kind == Role.CONSTANT:
        return "local", "constant", "exact", const_start
    if kind == Role.PARAMETER:
        return "parameter", "tunable", "exact", const_start
    if kind == Role.CALCULATED_PARAMETER:
        return "calculatedParameter", "tunable", "calculated", None
    if kind == Role.INITIAL_PARAMETER:   # computed by the initialization, constant afterwards
        return "calculatedParameter", "fixed", "calculated", None
    if kind == Role.INPUT:
        return "input", continuous, None, const_start if const_start is not None else 0
    causality = "output" if var.causality == "output" else "local"
    if kind == Role.STATE:
        return causality, "continuous", initial, const_start if initial != "calculated" else None
    if kind == Role.DISCRETE:
        if initial == "calculated":
            return causality, "discrete", initial, None
        return causality, "discrete", initial, const_start if const_start is not None else 0
    return causality, continuous, "calculated", None



# ---- FMI 3.0 -------------------------------------------------------------------------------

GENERATOR_3 = "fmus (Modelica -> FMI 3.0 via rumoca)"
TIME_VR = 0
EVENT_INDICATOR = settings.RESERVED_PREFIX + ".eventIndicator[{}]"
_TYPE_ORDER = (ir.REAL, ir.INTEGER, ir.BOOLEAN)


def value_references_3(slots: dict, n_event_indicators: int) -> dict:
    """FMI 3.0 value references: one namespace for every variable (FMI 2.0 numbers each base
    type from 0).  time is 0; then the Reals, Integers and Booleans in the order of the runtime's
    arrays (an FMI 2.0 value reference plus the count before its type), then the event
    indicators, which FMI 3.0 declares as variables.  fmi3_api.c maps them back the same way.
    Returns name -> value reference (time and the event indicators included)."""
    counts = {t: sum(1 for s in slots.values() if s.type == t) for t in _TYPE_ORDER}
    base, offsets = 1, {}
    for t in _TYPE_ORDER:
        offsets[t] = base
        base += counts[t]
    vrs = {"time": TIME_VR}
    vrs.update({name: offsets[s.type] + s.vr for name, s in slots.items()})
    vrs.update({EVENT_INDICATOR.format(k + 1): base + k for k in range(n_event_indicators)})
    return vrs


def _type_attributes_3(slot, type_attrs: dict, vr_of_state) -> dict:
    """An FMI 2.0 type element's attributes as FMI 3.0 variable attributes (the derivative
    attribute names the state's value reference instead of its index)."""
    attrs = dict(type_attrs)
    if "derivative" in attrs:
        attrs["derivative"] = str(vr_of_state)
    return attrs


def structure_3(model, roles, slots: dict, dependencies: dict, initial_dependencies: dict) -> dict:
    """What ModelStructure says in FMI 3.0 value references, for the XML and for the tables of
    model_fmi3.c: {"outputs", "derivatives", "initial", "event_indicators"}: lists of
    (value reference, dependencies or None for "depends on every known"), and
    "continuous_knowns", "initial_knowns": the knowns of each."""
    entries, _, _, _ = _entries(model, roles, slots)
    vrs = value_references_3(slots, model.n_relations)

    def deps(name, slot, table):
        if slot.type != ir.REAL or roles.kind.get(name) == Role.DISCRETE:
            return None   # discrete: depends on everything (attribute omitted)
        return sorted(vrs[d] for d in table.get(name, set()))

    outputs = [(vrs[e[0]], deps(e[0], e[1], dependencies)) for e in entries
               if e[2]["causality"] == "output"]
    derivatives = [(vrs[e[0]], deps(e[0], e[1], dependencies)) for e in entries
                   if roles.kind.get(e[0]) == Role.DERIVATIVE]
    initial = [(vrs[e[0]], deps(e[0], e[1], initial_dependencies)) for e in entries
               if (e[2]["causality"] == "output" and e[2]["initial"] in ("approx", "calculated"))
               or e[2]["causality"] == "calculatedParameter"
               or (roles.kind.get(e[0]) in (Role.STATE, Role.DERIVATIVE)
                            and e[2]["initial"] in ("approx", "calculated"))]
    indicators = [(vrs[EVENT_INDICATOR.format(k + 1)], None) for k in range(model.n_relations)]
    continuous_knowns = sorted(vrs[n] for n, k in roles.kind.items() if k in (Role.STATE, Role.INPUT))
    initial_knowns = sorted(
        vrs[n] for n, var in model.variables.items()
        if n in slots and roles.kind[n] != Role.CONSTANT and
        (roles.kind[n] == Role.INPUT or initial_of(var, roles.kind[n], model, roles) == "exact"))
    initial_knowns = sorted(set(initial_knowns) | {vrs[n] for n in settings.SOLVER_PARAMETERS})
    return dict(outputs=outputs, derivatives=derivatives, initial=initial,
                event_indicators=indicators, continuous_knowns=continuous_knowns,
                initial_knowns=initial_knowns)


def render_3(model: ir.FlatModel, roles: structure.Roles, slots: dict, identifier: str,
             token: str, dependencies: dict, initial_dependencies: dict,
             directional: bool = False, output_order: int = 0) -> str:
    """The FMI 3.0 XML text of the same FMU as render() (the same variables, units, types,
    categories, experiment and dependencies); token: the instantiationToken, the FMI 2.0
    guid, which model.c holds and both APIs check."""
    entries, _, units, display_units = _entries(model, roles, slots)
    vrs = value_references_3(slots, model.n_relations)
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             "<fmiModelDescription" + _attributes(
                 fmiVersion="3.0", modelName=model.name, instantiationToken=token,
                 description=model.description or None, generationTool=GENERATOR_3,
                 variableNamingConvention="structured") + ">"]
    states = "false" if model.destructors else "true"   # as in FMI 2.0
    common = dict(modelIdentifier=identifier, canGetAndSetFMUState=states,
                  canSerializeFMUState=states,
                  providesDirectionalDerivatives="true" if directional else "false")
    # the histories of delay() record the accepted points of the importer's integrator
    lines.append("  <ModelExchange" + _attributes(
        **common, needsCompletedIntegratorStep="true" if model.n_delays else "false",
        providesEvaluateDiscreteStates="false") + "/>")
    lines.append("  <CoSimulation" + _attributes(
        **common, canHandleVariableCommunicationStepSize="true", hasEventMode="true",
        canReturnEarlyAfterIntermediateUpdate="false", providesIntermediateUpdate="false",
        maxOutputDerivativeOrder=str(output_order)) + "/>")
    lines += _unit_definitions(units, display_units)
    if model.enumerations:
        used = sorted({v.enumeration for v in model.variables.values()
                       if v.enumeration is not None and v.name in slots})
        if used:
            lines.append("  <TypeDefinitions>")
            for name in used:
                description, literals = model.enumerations[name]
                lines.append(f"    <EnumerationType{_attributes(name=name, description=description or None)}>")
                lines += [f"      <Item{_attributes(name=lit, value=k, description=text or None)}/>"
                          for k, (lit, text) in enumerate(literals, start=1)]
                lines.append("    </EnumerationType>")
            lines.append("  </TypeDefinitions>")
    lines += _categories_and_experiment(model)
    lines.append("  <ModelVariables>")
    lines.append("    <Float64" + _attributes(
        name="time", valueReference=TIME_VR, causality="independent", variability="continuous",
        description="the independent variable") + "/>")
    element = {ir.REAL: "Float64", ir.INTEGER: "Int32", ir.BOOLEAN: "Boolean"}
    for name, slot, attrs, type_attrs in entries:
        state = roles.derivative_of.get(name)
        attributes = _type_attributes_3(slot, type_attrs, vrs.get(state))
        tag = "Enumeration" if "declaredType" in attributes else element[slot.type]
        start = attributes.pop("start", None)
        lines.append(f"    <{tag}" + _attributes(name=name, valueReference=vrs[name], **attrs)
                     + _attributes(**attributes) + _attributes(start=start) + "/>")
    for k in range(model.n_relations):
        name = EVENT_INDICATOR.format(k + 1)
        lines.append("    <Float64" + _attributes(
            name=name, valueReference=vrs[name], causality="local", variability="continuous",
            initial="calculated",
            description=f"the zero crossing of the model's relation {k + 1} (outside noEvent)")
            + "/>")
    lines.append("  </ModelVariables>")
    lines.append("  <ModelStructure>")
    s = structure_3(model, roles, slots, dependencies, initial_dependencies)

    def unknown(tag, vr, deps):
        text = "" if deps is None else f' dependencies="{" ".join(map(str, deps))}"'
        return f'    <{tag} valueReference="{vr}"{text}/>'
    for tag, key in (("Output", "outputs"), ("ContinuousStateDerivative", "derivatives"),
                     ("InitialUnknown", "initial"), ("EventIndicator", "event_indicators")):
        lines += [unknown(tag, vr, deps) for vr, deps in s[key]]
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"


def model_fmi3_c(model, roles, slots: dict, dependencies: dict, initial_dependencies: dict) -> str:
    """model_fmi3.c: the tables the FMI 3.0 API needs beyond model.c (which is the same for
    both standards): ModelStructure's unknowns with their dependencies, for
    fmi3GetVariableDependencies, and which Integers are enumerations (fmi3GetInt64)."""
    s = structure_3(model, roles, slots, dependencies, initial_dependencies)
    unknowns = {}   # vr -> [continuous deps or None, initial deps or None, in ct, in init]
    for key in ("outputs", "derivatives", "event_indicators"):
        for vr, deps in s[key]:
            entry = unknowns.setdefault(vr, [None, None, False, False])
            entry[0], entry[2] = deps, True
    for vr, deps in s["initial"]:
        entry = unknowns.setdefault(vr, [None, None, False, False])
        entry[1], entry[3] = deps, True
    lines = ["/* model_fmi3.c - generated by fmus: ModelStructure and the enumerations for the",
             " * FMI 3.0 API (fmi3_api.c); model.c is the same in the FMI 2.0 and 3.0 FMUs. */",
             '#include "fmi3_model.h"', ""]

    def array(name, ctype, values):
        if not values:
            return "NULL"
        lines.append(f"static const {ctype} {name}[] = {{{', '.join(map(str, values))}}};")
        return name
    rows = []
    for k, (vr, (ct, init, in_ct, in_init)) in enumerate(sorted(unknowns.items())):
        ct_name = array(f"continuous_{k}", "fmi3ValueReference", ct or [])
        init_name = array(f"initial_{k}", "fmi3ValueReference", init or [])
        n_ct = -2 if not in_ct else -1 if ct is None else len(ct)
        n_init = -2 if not in_init else -1 if init is None else len(init)
        rows.append(f"    {{{vr}, {n_ct}, {n_init}, {ct_name}, {init_name}}}")
    if rows:
        lines.append("static const Fmi3Unknown unknowns[] = {\n" + ",\n".join(rows) + "\n};")
    continuous = array("continuous_knowns", "fmi3ValueReference", s["continuous_knowns"])
    initial = array("initial_knowns", "fmi3ValueReference", s["initial_knowns"])
    integers = sorted((sl for sl in slots.values() if sl.type == ir.INTEGER), key=lambda sl: sl.vr)
    flags = [1 if model.variables.get(sl.name) is not None and
             model.variables[sl.name].enumeration is not None else 0 for sl in integers]
    enumeration = array("enumeration", "unsigned char", flags if any(flags) else [])
    lines += ["", "const Fmi3Model FMI3_MODEL = {",
              f"    {len(rows)}, {'unknowns' if rows else 'NULL'},",
              f"    {len(s['continuous_knowns'])}, {continuous},",
              f"    {len(s['initial_knowns'])}, {initial},",
              f"    {enumeration}", "};", ""]
    return "\n".join(lines)

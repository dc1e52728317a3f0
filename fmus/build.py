"""The exporter's pipeline: Modelica source -> flat model -> sorted, solved equations -> C ->
FMU.  `translate()` stops at the C source and modelDescription.xml; `build_fmu()` also
compiles and packages.
"""
from __future__ import annotations

import dataclasses
import hashlib
import os
import uuid
import warnings
from dataclasses import dataclass

from . import filesystem, ir, settings
from .analysis import differentiate, index_reduction, initialisation, solve, structure
from .analysis.linear_blocks import mark_linear
from .analysis.loop_relations import number_loop_relations
from .analysis.structure import PARAMETERS, Role
from .backend import codegen, model_description, package
from .errors import ModelError, ModelWarning
from .frontend import classes, flatten
from .frontend import libraries as libraries_module


@dataclass
class Translation:
    """Everything the packager needs: the C source, the XML, and what they were made from."""
    model: ir.FlatModel
    identifier: str
    model_c: str
    model_description: str
    slots: dict
    reduction: index_reduction.Reduction | None = None   # of a model of index > 1
    # FMI 3.0: modelDescription.xml, and model_fmi3.c (its ModelStructure for the FMI 3.0 API);
    # model.c is the same, its guid the instantiationToken
    model_description_3: str = None
    model_fmi3_c: str = None
    c_sources: list = ()   # the C files of its external functions, compiled into the FMU


def model_identifier(model_name: str) -> str:
    """FMI modelIdentifier: the last part of the class name, as a C identifier."""
    return codegen.c_identifier(model_name.split(".")[-1])


def translate(path: str, model_name: str, libraries=()) -> Translation:
    """Translates a Modelica model into model.c and modelDescription.xml, with the library
    folders `libraries` beside those of MODELICAPATH; a model of index > 1 is index-reduced
    first.  Raises ModelError for a model it cannot take; warns (ModelWarning)
    of a static state selection that depends on the solution and of stateSelect attributes not
    honoured."""
    model = flatten.load(path, model_name, libraries)
    if settings.RESERVED_PREFIX in {n.split(".")[0] for n in model.variables}:
        raise ModelError(f"{model_name}: the name {settings.RESERVED_PREFIX} is reserved for the "
                         "FMU's solver parameters; rename the model's component")
    roles = structure.classify(model)
    reduction = None
    try:
        eval_blocks = _sorted_equations(model, roles, model_name)
    except structure.StructurallySingular:
        reduction = index_reduction.reduce(model, roles, model_name)
        model = reduction.model
        roles = structure.classify(model)
        eval_blocks = _sorted_equations(model, roles, model_name)
    types = {name: var.type for name, var in model.variables.items()}
    for d in roles.derivative_of:
        types[d] = ir.REAL
    fixed = _fixed_values(model, roles)
    eval_steps = solve.solve_blocks(eval_blocks, types, model.arrays, fixed)
    model = initialisation.pre_values_as_starts(model, roles)
    init = initialisation.plan(model, roles, model_name, _pre_as_value,
                               reduction.states if reduction is not None else None)
    roles.free_states = init.free_states
    init_steps = None
    if init.equations is not None:
        init_blocks = structure.sort_equations(
            init.equations, init.unknowns, model.arrays,
            [s for s in roles.states if s not in init.free_states], init.what)
        init_steps = solve.solve_blocks(init_blocks, types, model.arrays, fixed)
    _check_parameters(model, roles)
    mark_linear(eval_steps + (init_steps or []), model.arrays)
    model, n_loop_indicators = number_loop_relations(model, eval_steps, init_steps)

    slots = _value_references(model, roles)
    c = codegen.CModel(model, slots, model.arrays)
    c.state_names = roles.states
    c.initial_discretes = roles.initial_discretes
    c.initialisation = init
    leaves = list(solve.leaves(eval_steps + (init_steps or [])))
    for k, step in enumerate(s for s in leaves if isinstance(s, solve.NonlinearBlock)):
        step.index = k + 1
    for k, step in enumerate(s for s in leaves if isinstance(s, solve.NonlinearBlock)
                             and s.linear is not None):
        step.slot = k
    for k, step in enumerate(_mixed_blocks(eval_steps + (init_steps or []))):
        step.index = k + 1
    guesses = [(n, v.start) for n, v in model.variables.items()
               if roles.kind[n] not in PARAMETERS and v.start is not None
               and not isinstance(v.start, ir.Const)
               and not (roles.kind[n] == Role.INITIAL_PARAMETER and _reads_unknowns(v.start, roles))]
    for name, expr in guesses:
        _require_parameters(model, roles, expr, f"start value of {name}", model.variables[name])
    initialisation.check_accounts(model, roles, init, init_steps, guesses)
    try:   # before the XML, which says whether there are directional derivatives
        directional = (c.directional_function(eval_steps), None)
    except differentiate.NotDifferentiable as exc:
        directional = (None, f"the exporter cannot differentiate the model: {exc}")
    initial_directional = (None, None)   # where the initialisation solves a problem of its own
    if directional[0] is not None and init_steps is not None:
        try:   # else refused in Initialization Mode with this message (runtime: fmi2_api.c)
            initial_directional = (c.initial_directional_function(init_steps), None)
        except differentiate.NotDifferentiable as exc:
            initial_directional = (None, f"the exporter cannot differentiate the initialisation: "
                                         f"{exc}")
    parameter_order = _parameter_order(model, roles)
    dependencies = _dependencies(eval_steps, roles, model)
    initial_dependencies = _initial_dependencies(eval_steps, init_steps, parameter_order, roles,
                                                 model)
    identifier = model_identifier(model_name)
    provides = directional[0] is not None
    # output derivatives: the directional ones with the time's (codegen.directional_function)
    output_order = 1 if provides and c.no_time_derivative is None else 0
    # model.c first: the C sources of the external functions it calls are listed in the XML
    model_c = codegen.print_model_c(c, "{GUID}", codegen.ModelCode(
        eval_steps, init_steps, parameter_order, guesses,
        solver_vrs=tuple(slots[name].vr for name in settings.SOLVER_PARAMETERS),
        zero_columns=set(roles.states) - set().union(*[dependencies[structure.derivative_name(s)]
                                                       for s in roles.states]),
        reduction=reduction,
        autonomous=not any(_propagate(eval_steps, model, {"time"}, {}).get(
            structure.derivative_name(s)) for s in roles.states),
        directional=directional,
        overwritten_starts=_overwritten_starts(model, roles, eval_steps + (init_steps or [])),
        initial_directional=initial_directional, n_loop_indicators=n_loop_indicators))
    # external objects are no FMU variables
    exported = {name: slot for name, slot in slots.items() if slot.type != ir.OBJECT}
    xml_without_guid = model_description.render(model, roles, exported, identifier, "{GUID}",
                                                dependencies, initial_dependencies, provides,
                                                output_order, c.c_sources)
    guid = "{" + str(uuid.UUID(hashlib.md5(xml_without_guid.encode()).hexdigest())) + "}"
    xml = xml_without_guid.replace("{GUID}", guid)
    model_c = model_c.replace('.guid = "{GUID}"', f'.guid = "{guid}"')
    for message in (reduction.warnings if reduction is not None
                    else index_reduction.state_select_warnings(model, roles.states)) + init.warnings:
        warnings.warn(ModelWarning(message), stacklevel=2)
    xml_3 = model_description.render_3(model, roles, exported, identifier, guid, dependencies,
                                       initial_dependencies, provides, output_order)
    model_fmi3_c = model_description.model_fmi3_c(model, roles, exported, dependencies,
                                                  initial_dependencies)
    return Translation(model, identifier, model_c, xml, slots, reduction, xml_3, model_fmi3_c,
                       c.c_sources)


def _overwritten_starts(model: ir.FlatModel, roles: structure.Roles, steps: list) -> set:
    """The variables a value set before the end of the initialisation cannot change, since the
    initialisation overwrites it (the runtime refuses to set them): the states and discrete
    variables whose start is computed from parameters (initial = "calculated"), and the locals
    the evaluation computes that are no iteration variable of a Newton block (whose start value
    is the guess Newton starts from)."""
    guesses = {v for b in solve.leaves(steps) if isinstance(b, solve.NonlinearBlock) and b.linear is None
               for v in b.tearing}
    return {n for n, v in model.variables.items()
            if roles.kind[n] in (Role.STATE, Role.DISCRETE)
            and model_description.initial_of(v, roles.kind[n], model, roles) == "calculated"
            or roles.kind[n] == Role.UNKNOWN and n not in guesses}


FMI_VERSIONS = (2, 3)


def build_fmu(path: str, model_name: str, output: str, *, compile_binary: bool = True,
              depfile: str = None, emit_c: str = None, libraries=(),
              fmi_version: int = 2) -> Translation:
    """Builds the FMU file `output` (Co-Simulation and Model Exchange, with sources/ and, unless
    compile_binary is False, a binary for this platform) of model_name from path, with the
    library folders `libraries` (--library) beside those of MODELICAPATH, in FMI 2.0 or, with
    fmi_version 3, in FMI 3.0 (the same model.c and runtime); with depfile, also a make rule
    listing
    the Modelica files it was built from; with emit_c, also a copy of model.c.  Every file is
    written or none.  Returns the Translation.  Raises ModelError for a model the exporter
    cannot take, package.BuildError if the C compiler fails, package.OutputError for an output
    path that is an input, a directory, not a regular file, in a missing or read-only
    directory, or cannot be written."""
    if fmi_version not in FMI_VERSIONS:
        raise ValueError(f"fmi_version {fmi_version}: the exporter writes FMI 2.0 or 3.0")
    outputs = [p for p in (output, depfile, emit_c) if p]
    package.check_outputs(outputs, input_files(path, libraries))
    translation = translate(path, model_name, libraries)
    texts = {}
    if depfile:
        sources = " ".join(p.replace(" ", "\\ ") for p in translation.model.source_files)
        texts[depfile] = f"{output}: {sources}\n"
    if emit_c:
        texts[emit_c] = translation.model_c
    package.write_fmu(translation.identifier, translation.model_c,
                      translation.model_description if fmi_version == 2
                      else translation.model_description_3,
                      output, compile_binary=compile_binary, texts=texts,
                      fmi_version=fmi_version, model_fmi3_c=translation.model_fmi3_c,
                      c_sources=translation.c_sources)
    return translation


def input_files(path: str, libraries=()) -> list:
    """The files a build reads and must never overwrite: every file of a package directory, or
    a .mo file and the .mo files beside it, and the .mo files of the library folders."""
    found = [f for root in libraries_module.roots(libraries) for f in libraries_module.modelica_files(root)]
    if os.path.isdir(path):
        return filesystem.files_under(path) + found
    return (classes.source_files(path) if os.path.exists(path) else []) + found


# ---- helpers ---------------------------------------------------------------------------

def _unknowns(roles: structure.Roles) -> list:
    return [n for n, k in roles.kind.items() if k in (Role.UNKNOWN, Role.DERIVATIVE)]


def _sorted_equations(model: ir.FlatModel, roles: structure.Roles, model_name: str) -> list:
    """The blocks of the evaluation system.  Raises structure.StructurallySingular for a
    model of index > 1 (or a singular one), ModelError for an unbalanced one."""
    return structure.sort_equations(model.equations, _unknowns(roles), model.arrays,
                                    roles.states, model_name)


def _fixed_values(model: ir.FlatModel, roles: structure.Roles) -> dict:
    """The parameters and constants with their default values (calculated ones evaluated
    where they can be), for the solver's checks of divisors."""
    values = {n: v.start.value for n, v in model.variables.items()
              if roles.kind[n] in (Role.CONSTANT, Role.PARAMETER) and isinstance(v.start, ir.Const)}
    for n in _parameter_order(model, roles):
        try:
            values[n] = ir.evaluate(model.variables[n].binding, values)
        except (KeyError, TypeError, ValueError, ZeroDivisionError, OverflowError):
            continue
    return values


def _pre_as_value(eq: ir.Equation, discretes: list) -> ir.Equation:
    """eq for the initialization problem: pre(v) of a discrete variable that an initial
    equation determines is v there (its when-clause does not fire: v = pre(v))."""
    if not discretes:
        return eq
    names = set(discretes)

    def rewrite(e):
        if isinstance(e, ir.Pre) and e.name in names:
            return ir.Ref(e.name)
        fields = {}
        for f in dataclasses.fields(e) if dataclasses.is_dataclass(e) else ():
            value = getattr(e, f.name)
            if dataclasses.is_dataclass(value):
                fields[f.name] = rewrite(value)
            elif isinstance(value, tuple):
                fields[f.name] = tuple(
                    rewrite(v) if dataclasses.is_dataclass(v) else
                    tuple(rewrite(w) for w in v) if isinstance(v, tuple) else v for v in value)
        return dataclasses.replace(e, **fields) if fields else e
    residual = rewrite(eq.residual)
    return eq if residual == eq.residual else ir.Equation(residual, eq.location, eq.text)


# a parameter computed in initialization is, to the runtime, a calculated parameter
_KIND_OF_ROLE = {**{role: role for role in (Role.CONSTANT, Role.PARAMETER, Role.CALCULATED_PARAMETER,
                                            Role.INPUT, Role.STATE, Role.DERIVATIVE, Role.DISCRETE)},
                 Role.INITIAL_PARAMETER: Role.CALCULATED_PARAMETER}


def _value_references(model: ir.FlatModel, roles: structure.Roles) -> dict:
    """Slots in declaration order per base type; derivatives follow their states' type block;
    the solver parameters come last."""
    counters = {ir.REAL: 0, ir.INTEGER: 0, ir.BOOLEAN: 0, ir.OBJECT: 0}
    slots, macros = {}, codegen.CNames()

    def add(name, vtype, kind):
        macro = macros(name, "v_" + codegen.c_identifier(name))
        slots[name] = codegen.VariableSlot(name, vtype, counters[vtype], kind, macro)
        counters[vtype] += 1

    for name, var in model.variables.items():
        role = roles.kind[name]
        kind = _KIND_OF_ROLE.get(role) or (Role.OUTPUT if var.causality == "output" else Role.LOCAL)
        add(name, var.type, kind)
    for state in roles.states:
        add(structure.derivative_name(state), ir.REAL, Role.DERIVATIVE)
    add(settings.SOLVER_METHOD, ir.INTEGER, Role.PARAMETER)
    add(settings.SOLVER_STEP, ir.REAL, Role.PARAMETER)
    add(settings.SOLVER_MAX_STEPS, ir.INTEGER, Role.PARAMETER)
    return slots


def _reads_unknowns(expr, roles) -> bool:
    """Whether expr reads anything but parameters and constants (rumoca gives a parameter
    with fixed = false its binding as start value: not a guess computed before the
    initialization, whose unknown it reads)."""
    return any(isinstance(n, (ir.Ref, ir.Pre, ir.Der)) and roles.kind.get(n.name) not in
               PARAMETERS for n in ir.walk(expr))


def _require_parameters(model, roles, expr, what, var):
    for node in ir.walk(expr):
        if isinstance(node, ir.Ref) and (node.name == "time" or roles.kind[node.name] not in PARAMETERS):
            raise ModelError(f"{var.location}: the {what} depends on {node.name}, which is not a "
                             "parameter")


def _check_parameters(model, roles):
    for name, var in model.variables.items():
        if roles.kind[name] == Role.CALCULATED_PARAMETER:
            _require_parameters(model, roles, var.binding, f"binding of parameter {name}", var)


def _parameter_order(model: ir.FlatModel, roles: structure.Roles) -> list:
    """Calculated parameters in dependency order; raises ModelError on a cycle."""
    calculated = [n for n, k in roles.kind.items() if k == Role.CALCULATED_PARAMETER]
    depends = {}
    for n in calculated:
        refs = set()
        for node in ir.walk(model.variables[n].binding):
            if isinstance(node, ir.Ref) and roles.kind.get(node.name) == Role.CALCULATED_PARAMETER:
                refs.add(node.name)
            elif isinstance(node, (ir.ArrayArg, ir.Element)) and node.base in model.arrays:
                refs.update(e for e in model.arrays[node.base][1] if roles.kind.get(e) == Role.CALCULATED_PARAMETER)
        depends[n] = refs
    order, done, visiting = [], set(), set()

    def visit(n):
        if n in done:
            return
        if n in visiting:
            raise ModelError(f"{model.variables[n].location}: parameter {n} depends on itself")
        visiting.add(n)
        for d in sorted(depends[n]):
            visit(d)
        visiting.discard(n)
        done.add(n)
        order.append(n)

    for n in calculated:
        visit(n)
    return order


def _references(e, model: ir.FlatModel) -> set:
    """Names of the variables expression e reads (der(x) as 'der(x)', pre(x) as x, whole arrays
    passed to functions as their elements, time for a delay)."""
    names = set()
    for node in ir.walk(e):
        if isinstance(node, (ir.Ref, ir.Pre)):
            names.add(node.name)
        elif isinstance(node, ir.Der):
            names.add(structure.derivative_name(node.name))
        elif isinstance(node, (ir.ArrayArg, ir.Element)) and node.base in model.arrays:
            names.update(model.arrays[node.base][1])
        elif isinstance(node, ir.Delay):   # its value comes from the history at time - delay
            names.add("time")
    return names


def _knowns_of(e, model: ir.FlatModel, knowns: set, deps: dict) -> set:
    """The knowns expression e depends on, directly or through the variables in deps."""
    found = set()
    for n in _references(e, model):
        if n in knowns:
            found.add(n)
        elif n in deps:
            found |= deps[n]
    return found


def _mixed_blocks(steps: list):
    """The MixedBlocks of steps, nested ones after the block they are in."""
    for step in steps:
        if isinstance(step, solve.MixedBlock):
            yield step
            yield from _mixed_blocks(step.steps)


def _propagate(steps: list, model: ir.FlatModel, knowns: set, deps: dict) -> dict:
    """deps extended, in evaluation order, to every unknown the steps solve: the knowns it
    depends on, directly or through other unknowns (one set for all unknowns of a block)."""
    def direct(e):
        return _knowns_of(e, model, knowns, deps)

    for step in solve.leaves(steps):
        if isinstance(step, solve.Assignment):
            deps[step.target] = direct(step.value)
        else:
            found = set()
            for eq in step.residuals + [a.equation for a in step.inner]:
                found |= direct(eq.residual)
            for n in step.tearing + [a.target for a in step.inner]:
                deps[n] = found
    return deps


def _dependencies(steps: list, roles: structure.Roles, model: ir.FlatModel) -> dict:
    """For every unknown: the states and inputs it depends on in continuous time (the Knowns of
    ModelStructure/Outputs and Derivatives)."""
    knowns = {n for n, k in roles.kind.items() if k in (Role.STATE, Role.INPUT)}
    deps = _propagate(steps, model, knowns, {})
    for s in roles.states:
        deps[s] = {s}
    return deps


def _initial_dependencies(eval_steps: list, init_steps, parameter_order: list,
                          roles: structure.Roles, model: ir.FlatModel) -> dict:
    """For every initial unknown: the Knowns of initialization it depends on (inputs and the
    variables with initial="exact": parameters, states with a fixed start value, discrete
    variables, whose start values a user can set; model_description.initial_of says which)."""
    knowns = {n for n, var in model.variables.items()
              if model_description.initial_of(var, roles.kind[n], model, roles) == "exact"
              and roles.kind[n] != Role.CONSTANT} | {n for n, k in roles.kind.items() if k == Role.INPUT}
    deps = {}
    for n in parameter_order:   # calculated parameters, in dependency order
        deps[n] = _knowns_of(model.variables[n].binding, model, knowns, deps)
    for n, kind in roles.kind.items():   # start values computed from parameters
        if kind in (Role.STATE, Role.DISCRETE) and n not in knowns and model.variables[n].start is not None:
            deps[n] = _knowns_of(model.variables[n].start, model, knowns, deps)
    return _propagate(init_steps if init_steps is not None else eval_steps, model, knowns, deps)

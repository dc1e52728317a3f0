"""Co-simulated systems as SSP 1.0 archives (System Structure and Parameterization, the
Modelica Association's format for systems of FMUs): other tools run ours, the master runs theirs.

    python -m cosim.ssp export at -o build/ssp/HMMWV-at.ssp [--scenario NAME|FILE] [--step H]
    python -m cosim.ssp export --all -o build/ssp          # every system of systems.toml
    python -m cosim.ssp validate build/ssp/HMMWV-at.ssp    # against the SSP 1.0 schemas

An exported archive holds SystemStructure.ssd (the components, their connectors with causality,
type and unit, the connections, the unit definitions, the default experiment with the macro step
in the annotation libcosim reads), the FMUs under resources/ and one parameter set (.ssv) per
component: the scenario's road surface and grade, the system's parameters, and the profile and
gains of the `driver`, the speed controller as an FMU (modelica/SpeedControl, built into
build/fmus/SpeedController.fmu), which closes the loop in any tool.  An annotation of this
project's (type org.hmmwv-powertrain.master) names the driver, the ports the master's own
controller reads and writes in its place, and the signals a run records.

`load(path)` reads an archive, ours or another tool's, into a System whose FMUs stay in the
archive; with driver="master" (the default) the master's controller stands in for the driver,
so that the run gives the TOML system's numbers; driver="fmu" keeps the driver FMU.

Exit status of the command: 0 done, 1 an FMU or port is missing or the archive is not valid,
2 bad arguments.
"""
from __future__ import annotations

import argparse
import datetime
import io
import math
import os
import sys
import tempfile
import zipfile
from dataclasses import dataclass

import fmpy.ssp
from lxml import etree

from . import fmi3, vehicles, wiring
from . import scenario as scenarios
from .archives import (
    MAX_FMU_BYTES,
    MAX_XML_BYTES,
    ArchiveError,
    check_member_path,
    check_name,
    check_zip,
    read_member,
)
from .results import atomic_write
from .system import FMU_DIR, ROOT, SYSTEMS_FILE, MasterError, System, fmu_file, load_systems

SSD = "SystemStructure.ssd"
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "hm": "urn:hmmwv-powertrain:master",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
OSP_ANNOTATION = "com.opensimulationplatform"      # libcosim's: the fixed-step algorithm
# OMSimulator's: its fixed-step master and the step.  OMSimulator makes a system only of one
# whose first annotation is this one (Model::getSystemType; without it the import fails,
# "Unable to add System"), and takes the step from it, not from its command line.
OMS_ANNOTATION = "org.openmodelica"
MASTER_ANNOTATION = "org.hmmwv-powertrain.master"  # this project's: the master's roles
# The schemas of each SSP version the master reads (one namespace for both): fmpy ships 1.0's;
# 2.0's (what OMSimulator writes) are the Modelica Association's, tag v2.0 of ssp-standard.
SCHEMAS = {"1": os.path.join(os.path.dirname(fmpy.ssp.__file__), "schema"),
           "2": os.path.join(os.path.dirname(os.path.abspath(__file__)), "ssp_schema", "2.0")}
MAX_SSP_BYTES = 4 * MAX_FMU_BYTES  # what a whole archive may unpack to
DRIVER, DRIVER_FMU = "driver", "SpeedController"
PROFILE_POINTS = 16   # the driver FMU's profile table (modelica/SpeedControl)
FMU_TYPE = "application/x-fmu-sharedlibrary"


def _q(name: str) -> str:
    """'ssd:System' -> '{namespace}System'."""
    prefix, _, local = name.partition(":")
    return f"{{{NS[prefix]}}}{local}"


def _element(parent, tag, **attributes):
    """A child element 'prefix:Name' with the attributes that are not None."""
    return etree.SubElement(parent, _q(tag), {k: v for k, v in attributes.items() if v is not None})


def _number(value) -> str:
    return repr(float(value)) if isinstance(value, float) else str(value)


# ---- export ----

def _driver_parameters(scenario: scenarios.Scenario, step: float) -> dict:
    """The driver FMU's parameters for a scenario: its profile, interpolation and gains."""
    closed = scenario.closed_loop
    times, values = scenario.speed_points if closed else scenario.throttle_points
    if len(times) > PROFILE_POINTS:
        raise MasterError(f"{scenario.path}: the profile has {len(times)} points; the driver "
                          f"FMU takes at most {PROFILE_POINTS}")
    pad = [0.0] * (PROFILE_POINTS - len(times))
    parameters = {"mode": 1 if closed else 2, "samplePeriod": float(step),
                  "points": len(times), "interpolation": 2 if closed and
                  scenario.interpolation == "linear" else 1}
    for k, (t, v) in enumerate(zip(list(times) + pad, list(values) + pad), start=1):
        parameters[f"profileTimes[{k}]"] = float(t)
        parameters[f"profileValues[{k}]"] = float(v)
    if closed:
        parameters.update(kp=float(scenario.kp), ki=float(scenario.ki), kd=float(scenario.kd))
    return parameters


class _Component:
    """An instance of the exported system with its FMU and modelDescription."""

    def __init__(self, name, path, resource):
        self.name, self.path, self.resource = name, path, resource
        self.description = fmi3.read_description(path)
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.parameters = {}
        self.fmu = self.description.coSimulation.modelIdentifier if \
            self.description.coSimulation else os.path.basename(path)


def export(system: System, scenario: scenarios.Scenario, path: str, *, step: float = 0.01,
           fmu_dir: str = FMU_DIR, parameters: dict = None) -> str:
    """Writes `system` running `scenario` at the macro step `step` [s] as the SSP archive
    `path` (with the driver FMU where the system has a controller); `parameters` ('inst.var':
    value) are bound too.  Returns the path.  Raises MasterError for a missing FMU, a port its
    FMU does not have, or a profile the driver FMU cannot take."""
    if not 0 < step < math.inf:
        raise MasterError(f"macro step must be a positive number of seconds (got {step})")
    if scenario.driven:
        raise MasterError(f"{scenario.path}: the cycle driver runs in the master only; the "
                          "driver FMU is the speed controller of Table 7 (export a [speed] or "
                          "[throttle] scenario)")
    with tempfile.TemporaryDirectory(prefix="ssp-") as work:
        components, resources = {}, {}     # resources: real path of an FMU -> its member
        sources = list(system.instances)
        controlled = bool(system.speed or system.throttle)
        if controlled:
            if DRIVER in dict(sources):
                raise MasterError(f"{system.name}: an instance is called '{DRIVER}', the name "
                                  "of the driver the export adds")
            # first: a master stepping the elements in order (Gauss-Seidel) gives the engine
            # the throttle computed from the speed at the start of the step, as ours does
            driver = os.path.join(os.path.abspath(fmu_dir), DRIVER_FMU + ".fmu")
            if not os.path.exists(driver):
                raise MasterError(f"{driver} is missing: run `make fmus` first")
            sources.insert(0, (DRIVER, driver))
        for instance, source in sources:
            file = fmu_file(system, instance, source, fmu_dir, work)
            key = os.path.realpath(file) if not system.archive else (system.archive, source)
            if key not in resources:     # one member per FMU file, however many instances
                name = os.path.basename(source)
                resource = f"resources/{name if name.endswith('.fmu') else name + '.fmu'}"
                if resource in resources.values():   # two different FMU files of one name
                    resource = f"resources/{instance}/{os.path.basename(resource)}"
                resources[key] = resource
            components[instance] = _Component(instance, file, resources[key])

        def variable(port, mapped=True):
            """(component, the FMU's variable name) of a port, through the map if `mapped`."""
            instance, name = port.split(".", 1)
            if instance not in components:
                raise MasterError(f"{system.name}: no instance '{instance}' in '{port}'")
            c = components[instance]
            name = system.map.get(port, name) if mapped else name
            if name not in c.variables:
                raise MasterError(f"{system.name}: {c.fmu} (instance '{instance}') has no "
                                  f"variable '{name}' ('{port}')")
            return c, name

        def ported(port):
            c, name = variable(port)
            return f"{c.name}.{name}"

        # (from, to) in the FMUs' names, with the system's own (from, to) where there is one
        connections = [(ported(a), ported(b), (a, b)) for a, b in system.connections]
        roles = {"signals": {name: ported(port) for name, port in system.signals.items()},
                 "grade": [ported(p) for p in system.grade],
                 "surface": ported(system.surface) if system.surface else None}
        if controlled:
            if system.speed:
                roles["speed"] = ported(system.speed)
                connections.append((roles["speed"], f"{DRIVER}.v", None))
            roles["throttle"] = [ported(p) for p in system.throttle]
            roles["brake"] = [ported(p) for p in system.brake]   # the master's, not the driver's
            connections += [(f"{DRIVER}.throttle", p, None) for p in roles["throttle"]]
            components[DRIVER].parameters.update(_driver_parameters(scenario, step))
        values = dict(system.parameters)
        if system.surface:
            values[system.surface] = scenarios.SURFACES[scenario.surface]
        for port in system.grade:
            c, name = variable(port)
            gain, offset = wiring.conversion(wiring.GRADE_UNIT, wiring.unit_of(c.description, c.variables[name]))
            values[port] = gain * scenario.grade + offset
        values.update(parameters or {})
        for port, value in values.items():
            c, name = variable(port)
            declared = c.variables[name]
            # FMPy's simulate_ssp reads every ssv:Boolean as true (it compares the text with
            # 0.0): a Boolean that restates the FMU's start is left out, so FMPy runs it right
            if declared.type == "Boolean" and bool(value) == (declared.start in ("true", "1")):
                continue
            c.parameters[name] = value
        # Units are converted as the master converts them, and written as the connection's
        # LinearTransformation with unit conversion suppressed: tools that do not convert
        # units (libcosim) then exchange the same numbers as those that do.
        transforms = {}
        for a, b, own in connections:
            (ca, na), (cb, nb) = variable(a, mapped=False), variable(b, mapped=False)
            factor, offset, suppress = system.transforms.get(own, (1.0, 0.0, False))
            try:
                conversion = wiring.IDENTITY if suppress else wiring.conversion(
                    wiring.unit_of(ca.description, ca.variables[na]),
                    wiring.unit_of(cb.description, cb.variables[nb]))
            except wiring.UnitError as exc:
                raise MasterError(f"{system.name}: connection {a} -> {b}: {exc}") from None
            transform = wiring.compose((factor, offset), conversion)
            if transform != wiring.IDENTITY:
                transforms[(a, b)] = transform
        ssd = _ssd(system, scenario, step, components, [(a, b) for a, b, _ in connections],
                   transforms, roles)
        with atomic_write(path, "wb") as f, zipfile.ZipFile(f, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(SSD, ssd)
            for c in components.values():
                if c.resource not in z.namelist():
                    z.write(c.path, c.resource)
                if c.parameters:
                    z.writestr(_ssv_name(c), _ssv(c, scenario.name))
    return path


def _unit_list(parent, used_units):
    """An ssc:Unit with its BaseUnit under `parent` for each wiring.Unit of {name: Unit}."""
    for name, unit in sorted(used_units.items()):
        attrs = {b: str(e) for b, e in zip(wiring.BASE, unit.exponents) if e}
        if unit.factor != 1.0:
            attrs["factor"] = repr(unit.factor)
        if unit.offset != 0.0:
            attrs["offset"] = repr(unit.offset)
        _element(_element(parent, "ssc:Unit", name=name), "ssc:BaseUnit", **attrs)


def _ssv_name(component) -> str:
    return f"resources/{component.name}.ssv"


def _type(parent, variable, description):
    """The ssc:Real/Integer/Boolean/String element of a connector (an Enumeration as Integer,
    the type FMI exchanges it as), with the unit where the FMU defines it."""
    kind = "Integer" if variable.type == "Enumeration" else variable.type
    unit = wiring.unit_of(description, variable) if kind == "Real" else None
    return _element(parent, "ssc:" + kind,
                    unit=unit.name if unit and unit.exponents is not None else None)


def _ssd(system, scenario, step, components, connections, transforms, roles):
    """SystemStructure.ssd (bytes) of the exported system; `roles` names the master's ports
    in the FMUs' names (signals, grade, surface; speed and throttle where there is a driver)."""
    # every namespace declared at the top: libcosim reads the SSD without namespaces, and an
    # xmlns attribute on an annotation's element would read as one more child to it
    root = etree.Element(_q("ssd:SystemStructureDescription"), nsmap=NS,
        version="1.0", name=f"HMMWV-{system.name}",
        generationTool="hmmwv-powertrain cosim.ssp",
        generationDateAndTime=datetime.datetime.now(datetime.UTC).strftime(
            "%Y-%m-%dT%H:%M:%SZ"))
    top = _element(root, "ssd:System", name=system.name,
                   description=system.description or None)
    elements = _element(top, "ssd:Elements")
    used_units = {}
    connected = {b for _, b in connections}
    for c in components.values():
        component = _element(elements, "ssd:Component", name=c.name, source=c.resource,
                             type=FMU_TYPE, implementation="CoSimulation")
        connectors = _element(component, "ssd:Connectors")
        for v in c.description.modelVariables:
            # Outputs, the inputs a connection feeds, the parameters the parameter set binds.
            # An input left open (the road grade) is not a connector: the parameter set gives
            # its start value (SSP binds parameters to such inputs); as a connector fmpy.ssp
            # would feed it from the connection of the input before it.
            kind = {"output": "output", "parameter": "parameter"}.get(v.causality)
            if v.causality == "input" and f"{c.name}.{v.name}" in connected:
                kind = "input"
            if kind is None or (kind == "parameter" and v.name not in c.parameters):
                continue
            connector = _element(connectors, "ssd:Connector", name=v.name, kind=kind,
                                 description=v.description or None)
            unit = _type(connector, v, c.description).get("unit")
            if unit:
                used_units.setdefault(unit, wiring.unit_of(c.description, v))
        if c.parameters:
            bindings = _element(component, "ssd:ParameterBindings")
            _element(bindings, "ssd:ParameterBinding", source=_ssv_name(c))
    wired = _element(top, "ssd:Connections")
    for a, b in connections:
        (ea, ca), (eb, cb) = a.split(".", 1), b.split(".", 1)
        connection = _element(wired, "ssd:Connection", startElement=ea, startConnector=ca,
                              endElement=eb, endConnector=cb,
                              suppressUnitConversion="true" if (a, b) in transforms else None)
        if (a, b) in transforms:
            factor, offset = transforms[(a, b)]
            _element(connection, "ssc:LinearTransformation", factor=_number(factor),
                     offset=_number(offset))
    annotations = _element(top, "ssd:Annotations")
    oms = _element(_element(_element(annotations, "ssc:Annotation", type=OMS_ANNOTATION),
                            "oms:Annotations"), "oms:SimulationInformation")
    # the tolerance OMSimulator hands every FMU (fmi2SetupExperiment): the tightest the FMUs
    # declare as their default, what each would integrate at in our master
    declared = [c.description.defaultExperiment.tolerance for c in components.values()
                if c.description.defaultExperiment and c.description.defaultExperiment.tolerance]
    _element(oms, "oms:FixedStepMaster", description="oms-ma", stepSize=_number(float(step)),
             relativeTolerance=_number(float(min(declared))) if declared else None)
    annotation = _element(annotations, "ssc:Annotation", type=MASTER_ANNOTATION)
    master = _element(annotation, "hm:Master", scenario=scenario.name)
    if DRIVER in components:
        _element(master, "hm:Controller", component=DRIVER, speed=roles.get("speed"),
                 throttle=" ".join(roles["throttle"]), brake=" ".join(roles["brake"]) or None)
    if roles["grade"] or roles["surface"]:
        _element(master, "hm:Road", grade=" ".join(roles["grade"]) or None,
                 surface=roles["surface"])
    for name, port in roles["signals"].items():
        _element(master, "hm:Signal", name=name, port=port)
    if used_units:
        _unit_list(_element(root, "ssd:Units"), used_units)
    experiment = _element(root, "ssd:DefaultExperiment", startTime="0.0",
                          stopTime=_number(float(scenario.duration)))
    osp = _element(_element(experiment, "ssd:Annotations"), "ssc:Annotation", type=OSP_ANNOTATION)
    _element(_element(osp, "osp:Algorithm"), "osp:FixedStepAlgorithm",
             baseStepSize=_number(float(step)))
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _ssv(component, name) -> bytes:
    """The parameter set (bytes) of a component: its parameters' values and, in its own Units,
    the definition of every unit a value names (SSP 1.0, 5.2: a unit is defined where it is
    used)."""
    root = etree.Element(_q("ssv:ParameterSet"), nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]},
                         version="1.0", name=name)
    values = _element(root, "ssv:Parameters")
    used_units = {}
    for variable_name, value in component.parameters.items():
        v = component.variables[variable_name]
        parameter = _element(values, "ssv:Parameter", name=variable_name)
        if v.type == "Real":
            unit = wiring.unit_of(component.description, v)
            defined = unit is not None and unit.exponents is not None
            if defined:
                used_units[unit.name] = unit
            _element(parameter, "ssv:Real", value=_number(float(value)),
                     unit=unit.name if defined else None)
        elif v.type == "Boolean":
            _element(parameter, "ssv:Boolean", value="true" if value else "false")
        elif v.type in ("Integer", "Enumeration"):
            _element(parameter, "ssv:Integer", value=str(int(value)))
        else:
            _element(parameter, "ssv:String", value=str(value))
    if used_units:
        _unit_list(_element(root, "ssv:Units"), used_units)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


# ---- validation ----

def _schema(version, name):
    return etree.XMLSchema(file=os.path.join(SCHEMAS[version], name))


def _major(root):
    """'1' or '2', the SSP version a document declares, or None for one the master cannot read."""
    major = (root.get("version") or "").split(".", 1)[0]
    return major if major in SCHEMAS else None


def validate(path: str) -> list:
    """Problems of an SSP archive against the SSP 1.0 or 2.0 schemas (the version the .ssd
    declares; the .ssd and every .ssv it binds), in what it references (FMUs and parameter files
    that are not in the archive, sources that point outside it) and in its structure (component
    names that are not instance names or appear twice, an input fed by two connections), and
    sizes beyond the master's bounds (archives.py); [] for a valid one."""
    try:
        archive = check_zip(path, MAX_SSP_BYTES, path)
    except ArchiveError as exc:
        return [str(exc)]
    with archive:
        try:
            root = etree.fromstring(read_member(archive, SSD, MAX_XML_BYTES, path))
        except ArchiveError as exc:
            return [str(exc)]
        except etree.XMLSyntaxError as exc:
            return [f"{path}/{SSD}: not well-formed XML: {exc}"]
        if _major(root) is None:
            return [f"{path}/{SSD}: SSP version {root.get('version')!r}; the master reads SSP 1.0 and 2.0"]
        names = set(archive.namelist())
        problems = _structure_problems(path, root, names)
        documents = [(SSD, "SystemStructureDescription.xsd")]
        for binding in root.iter(_q("ssd:ParameterBinding")):
            if binding.get("source") is None:
                continue
            try:
                source = check_member_path(binding.get("source"), f"{path}: parameter binding")
            except ArchiveError as exc:
                problems.append(str(exc))
                continue
            if source in names:
                documents.append((source, "SystemStructureParameterValues.xsd"))
            else:
                problems.append(f"{path}: parameter binding source '{source}' is not in the archive")
        for member, schema_file in documents:
            try:
                tree = root if member == SSD else etree.fromstring(
                    read_member(archive, member, MAX_XML_BYTES, path))
            except ArchiveError as exc:
                problems.append(str(exc))
                continue
            except etree.XMLSyntaxError as exc:
                problems.append(f"{path}/{member}: not well-formed XML: {exc}")
                continue
            version = _major(tree)
            if version is None:
                problems.append(f"{path}/{member}: SSP version {tree.get('version')!r}; the master "
                                "reads SSP 1.0 and 2.0")
                continue
            schema = _schema(version, schema_file)
            if not schema.validate(tree):
                problems += [f"{path}/{member}:{e.line}: {e.message}" for e in schema.error_log]
    return problems


def _structure_problems(path, root, names) -> list:
    """What the SSP standard or the master's rules forbid beyond the schema: components named
    other than NAME_RULE or twice, sources outside or missing from the archive, an input that
    two connections feed (SSP 1.0, 5.3.5: each input at most one)."""
    problems, seen, fed = [], set(), {}
    for c in root.iter(_q("ssd:Component")):
        try:
            name = check_name(c.get("name"), f"{path}: component")
        except ArchiveError as exc:
            problems.append(str(exc))
            continue
        if name in seen:
            problems.append(f"{path}: two components are named '{name}'")
        seen.add(name)
        try:
            source = check_member_path(c.get("source"), f"{path}: component '{name}'")
        except ArchiveError as exc:
            problems.append(str(exc))
            continue
        if source not in names:
            problems.append(f"{path}: component '{name}': its source '{c.get('source')}' is not "
                            "in the archive")
    for c in root.iter(_q("ssd:Connection")):
        end = f"{c.get('endElement')}.{c.get('endConnector')}"
        start = f"{c.get('startElement')}.{c.get('startConnector')}"
        if end in fed:
            problems.append(f"{path}: the input '{end}' is fed by two connections (from "
                            f"'{fed[end]}' and '{start}'); an input takes one")
        fed.setdefault(end, start)
    return problems


# ---- import ----

def _unit_definitions(element) -> dict:
    """{name: wiring.Unit} of the ssc:Unit definitions under an element (an SSD's or a parameter
    set's Units)."""
    definitions = {}
    for unit in element.iterfind(".//ssc:Unit", NS):
        base = unit.find("ssc:BaseUnit", NS)
        if base is not None:
            definitions[unit.get("name")] = wiring.Unit(
                unit.get("name"), tuple(int(base.get(b, 0)) for b in wiring.BASE),
                float(base.get("factor", 1.0)), float(base.get("offset", 0.0)))
    return definitions


@dataclass
class _Value:
    """One parameter value as a parameter set gives it, before it is checked against the FMU."""
    kind: str          # Real, Integer, Boolean or String: the ssv element
    text: str
    unit: wiring.Unit | None
    where: str         # the file and parameter, for messages


def _parameter_set(element, prefix, where, definitions) -> dict:
    """{name: _Value} of an ssv:ParameterSet element, with `prefix` stripped (names without it
    are not for this element); `definitions` are the SSD's units, which the set's own extend."""
    definitions = {**definitions, **_unit_definitions(element)}
    values = {}
    for p in element.iterfind("ssv:Parameters/ssv:Parameter", NS):
        name = p.get("name")
        if not name.startswith(prefix):
            continue
        for kind in ("Real", "Integer", "Boolean", "String"):
            typed = p.find(f"ssv:{kind}", NS)
            if typed is not None:
                unit = typed.get("unit") if kind == "Real" else None
                values[name[len(prefix):]] = _Value(
                    kind, typed.get("value"), None if unit is None else definitions.get(unit, wiring.Unit(unit)),
                    f"{where}: parameter '{name}'")
                break
        else:
            raise MasterError(f"{where}: parameter '{name}': only Real, Integer, Boolean and "
                              "String values are supported")
    return values


def _bindings(archive, path, element, where, definitions):
    """{name: _Value} of the parameter bindings of an SSD element."""
    values = {}
    for binding in element.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        prefix = binding.get("prefix", "")
        if binding.get("sourceBase", "SSD") != "SSD" or binding.find("ssd:ParameterMapping", NS) is not None:
            raise MasterError(f"{path}: {where}: parameter bindings relative to the component "
                              "or with a ParameterMapping are not supported")
        source = binding.get("source")
        if source is not None:
            member = check_member_path(source, f"{path}: {where}")
            tree = etree.fromstring(read_member(archive, member, MAX_XML_BYTES, f"{path}: {where}"))
            values.update(_parameter_set(tree, prefix, f"{path}/{member}", definitions))
        for inline in binding.iterfind("ssd:ParameterValues/ssv:ParameterSet", NS):
            values.update(_parameter_set(inline, prefix, f"{path}/{SSD}: {where}", definitions))
    return values


_KINDS = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean",
          "String": "String"}


def _description(archive, member, where):
    """The fmpy ModelDescription of the FMU `member` of the archive, read in memory."""
    data = read_member(archive, member, MAX_FMU_BYTES, where)
    try:
        return fmi3.read_description(io.BytesIO(data))
    except Exception as exc:    # fmpy raises plain Exceptions for a bad FMU
        raise MasterError(f"{where}: '{member}' is not a valid FMU: {exc}") from None


def _typed(value: _Value, description, variable):
    """The Python value of a parameter for the FMU variable `variable` (fmpy; None where the FMU
    has no such variable: the value as its element says), in the variable's unit.  Raises
    MasterError for a value of another type, text that is not one, or a unit that does not
    convert."""
    expected = _KINDS.get(variable.type) if variable else value.kind
    if value.kind != expected:
        raise MasterError(f"{value.where} is an ssv:{value.kind}; the FMU's '{variable.name}' is "
                          f"{variable.type} (give an ssv:{expected})")
    try:
        if value.kind == "Real":
            number = float(value.text)
        elif value.kind == "Integer":
            return int(value.text)
        elif value.kind == "Boolean":
            if value.text not in ("true", "false", "1", "0"):
                raise ValueError
            return value.text in ("true", "1")
        else:
            return value.text
    except (TypeError, ValueError):
        raise MasterError(f"{value.where}: {value.text!r} is not an {value.kind} value") from None
    if value.unit is None or variable is None:
        return number
    target = wiring.unit_of(description, variable)
    if value.unit.exponents is None:    # a name without a definition: only the FMU's own is clear
        if target is not None and target.name == value.unit.name:
            return number
        raise MasterError(f"{value.where}: the unit '{value.unit.name}' is not defined (ssc:Unit "
                          "in the parameter set or the SSD) and is not the FMU's "
                          f"('{target.name if target else 'none'}')")
    if target is not None and target.name == value.unit.name and target.exponents is not None \
            and target != value.unit:
        raise MasterError(f"{value.where}: the unit '{value.unit.name}' is defined otherwise than "
                          f"in the FMU ({value.unit} against {target})")
    if target is None:     # nothing to convert into: only a coherent SI value is unambiguous
        if value.unit.factor == 1.0 and value.unit.offset == 0.0:
            return number
        raise MasterError(f"{value.where}: the FMU's '{variable.name}' declares no unit to "
                          f"convert '{value.unit.name}' into")
    try:
        gain, offset = wiring.conversion(value.unit, target)
    except wiring.UnitError as exc:
        raise MasterError(f"{value.where}: {exc}") from None
    return gain * number + offset


def load(path: str, *, driver: str = "master") -> System:
    """The System of an SSP archive, its FMUs read from the archive.  driver="master": the
    component this project's annotation names as the driver is left out and the master's
    controller reads and writes its ports; driver="fmu": it is run as an FMU like the others.
    Raises MasterError for an archive that is not valid SSP 1.0 or uses what the master does
    not support (sub-systems, connections to the system's own connectors, parameter mappings,
    a start time other than 0), naming the file and the element."""
    if driver not in ("master", "fmu"):
        raise MasterError(f"driver must be 'master' or 'fmu' (got {driver!r})")
    problems = validate(path)
    if problems:
        raise MasterError(f"{path} is not a valid SSP archive:\n  " + "\n  ".join(problems))
    try:
        with zipfile.ZipFile(path) as archive:
            root = etree.fromstring(archive.read(SSD))
            top = root.find("ssd:System", NS)
            name = top.get("name")
            if top.find("ssd:Elements/ssd:System", NS) is not None or \
                    top.find("ssd:Elements/ssd:SignalDictionaryReference", NS) is not None:
                raise MasterError(f"{path}: system '{name}': sub-systems and signal dictionaries "
                                  "are not supported (flatten the system)")
            definitions = _unit_definitions(root.find("ssd:Units", NS) if root.find("ssd:Units", NS)
                                            is not None else etree.Element("none"))
            instances, values, descriptions = [], {}, {}
            for c in top.iterfind("ssd:Elements/ssd:Component", NS):
                instance, where = c.get("name"), f"component '{c.get('name')}'"
                if c.get("type", FMU_TYPE) != FMU_TYPE:
                    raise MasterError(f"{path}: {where} is a '{c.get('type')}', not an FMU")
                source = check_member_path(c.get("source"), f"{path}: {where}")
                instances.append((instance, source))
                descriptions[instance] = _description(archive, source, f"{path}: {where}")
                for key, value in _bindings(archive, path, c, where, definitions).items():
                    values[f"{instance}.{key}"] = value
            values.update(_bindings(archive, path, top, f"system '{name}'", definitions))
            parameters = {}
            for port, value in values.items():
                instance, _, variable_name = port.partition(".")
                description = descriptions.get(instance)
                variable = next((v for v in description.modelVariables if v.name == variable_name),
                                None) if description else None
                # a port the FMU does not have: the master names it with what the FMU has
                parameters[port] = _typed(value, description, variable)
                problem = variable and vehicles.range_problem(variable, parameters[port])
                if problem:
                    raise MasterError(f"{value.where}: {problem} (its bounds in the FMU)")
        connections, transforms = [], {}
        for c in top.iterfind("ssd:Connections/ssd:Connection", NS):
            if c.get("startElement") is None or c.get("endElement") is None:
                raise MasterError(f"{path}: connection {c.get('startConnector')} -> "
                                  f"{c.get('endConnector')}: connections to the system's own "
                                  "connectors are not supported")
            pair = (f"{c.get('startElement')}.{c.get('startConnector')}",
                    f"{c.get('endElement')}.{c.get('endConnector')}")
            connections.append(pair)
            linear = c.find("ssc:LinearTransformation", NS)
            suppress = c.get("suppressUnitConversion", "false") in ("true", "1")
            if linear is not None or suppress:
                transforms[pair] = (float(linear.get("factor", 1.0)) if linear is not None else 1.0,
                                    float(linear.get("offset", 0.0)) if linear is not None else 0.0,
                                    suppress)
        experiment = root.find("ssd:DefaultExperiment", NS)
        stop_time, step = None, None
        if experiment is not None:
            if float(experiment.get("startTime", 0.0)) != 0.0:
                raise MasterError(f"{path}: the default experiment starts at "
                                  f"{experiment.get('startTime')} s; the master starts at 0")
            stop_time = float(experiment.get("stopTime")) if experiment.get("stopTime") else None
            fixed = experiment.find(f"ssd:Annotations/ssc:Annotation[@type='{OSP_ANNOTATION}']"
                                    "/osp:Algorithm/osp:FixedStepAlgorithm", NS)
            if fixed is not None:
                step = float(fixed.get("baseStepSize"))
    except ArchiveError as exc:
        raise MasterError(str(exc)) from None
    master = top.find(f"ssd:Annotations/ssc:Annotation[@type='{MASTER_ANNOTATION}']/hm:Master", NS)
    system = System(name=name, description=top.get("description", ""), instances=instances,
                    connections=connections, signals={}, parameters=parameters,
                    transforms=transforms, archive=os.path.abspath(path), step=step,
                    stop_time=stop_time)
    if master is None:    # another tool's: record every Real output
        system.signals = {f"{c.get('name')}.{k.get('name')}": f"{c.get('name')}.{k.get('name')}"
                          for c in top.iterfind("ssd:Elements/ssd:Component", NS)
                          for k in c.iterfind("ssd:Connectors/ssd:Connector", NS)
                          if k.get("kind") == "output" and k.find("ssc:Real", NS) is not None}
        return system
    system.signals = {s.get("name"): s.get("port") for s in master.iterfind("hm:Signal", NS)}
    road = master.find("hm:Road", NS)
    controller = master.find("hm:Controller", NS)
    if controller is None or driver == "fmu":
        if controller is not None:
            own = controller.get("component")
            system.signals.update({f"{own}.{v}": f"{own}.{v}" for v in ("throttle", "v_ref")})
        return system
    if road is not None:
        system.grade = (road.get("grade") or "").split()
        system.surface = road.get("surface")
    own = controller.get("component")
    system.instances = [(n, s) for n, s in instances if n != own]
    system.connections = [(a, b) for a, b in connections
                          if own not in (a.split(".", 1)[0], b.split(".", 1)[0])]
    system.parameters = {p: v for p, v in parameters.items() if p.split(".", 1)[0] != own}
    system.speed = controller.get("speed")
    system.throttle = controller.get("throttle", "").split()
    system.brake = controller.get("brake", "").split()
    return system


# ---- command line ----

def main(argv=None, prog="python -m cosim.ssp") -> int:
    parser = argparse.ArgumentParser(prog=prog,
                                     description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    out = commands.add_parser("export", help="write a system as an SSP archive")
    systems = load_systems(SYSTEMS_FILE)
    out.add_argument("system", nargs="?", choices=sorted(systems),
                     help="a system of cosim/data/systems.toml")
    out.add_argument("--all", action="store_true",
                     help="every system, as OUT/HMMWV-<system>.ssp (-o names the directory)")
    out.add_argument("-o", "--output", required=True, help="the .ssp file (a directory with --all)")
    out.add_argument("--scenario", default="speed-control",
                     help="a shipped scenario name or a TOML file (default: speed-control)")
    out.add_argument("--step", type=float, default=0.01, help="macro step in s (default 0.01)")
    out.add_argument("--surface", choices=list(scenarios.SURFACES),
                     help="road surface of Table 1 (default: the scenario's)")
    out.add_argument("--vehicle", help="vehicle parameter set bound to the components: "
                     + ", ".join(vehicles.available()) + " or a TOML file (default: the "
                     "scenario's, else paper)")
    out.add_argument("--fmu-dir", default=FMU_DIR, help="where the FMUs are (default build/fmus)")
    check = commands.add_parser("validate", help="check an SSP archive against the SSP 1.0 schemas")
    check.add_argument("files", nargs="+", help=".ssp files")
    args = parser.parse_args(argv)

    if args.command == "validate":
        problems = [p for f in args.files for p in validate(f)]
        for p in problems:
            print(f"error: {p}", file=sys.stderr)
        if not problems:
            print(f"{len(args.files)} archive(s) valid SSP 1.0")
        return 1 if problems else 0
    if (args.system is None) == (not args.all):
        parser.error("give a system or --all")
    if not 0 < args.step < math.inf:
        parser.error(f"--step must be a positive number of seconds (got {args.step})")
    try:
        scenario = scenarios.load(args.scenario)
    except scenarios.ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.surface:
        scenario = scenario.with_changes(surface=args.surface)
    if args.vehicle:
        scenario = scenario.with_changes(vehicle=args.vehicle)
    targets = ({name: os.path.join(args.output, f"HMMWV-{name}.ssp") for name in systems}
               if args.all else {args.system: args.output})
    try:
        vehicle = vehicles.load(scenario.vehicle)
        for name, target in targets.items():
            os.makedirs(os.path.dirname(os.path.abspath(target)), exist_ok=True)
            export(systems[name], scenario, target, step=args.step, fmu_dir=args.fmu_dir,
                   parameters=vehicle.parameters(systems[name], args.fmu_dir))
            print(f"{os.path.relpath(target, ROOT) if target.startswith(ROOT) else target}: "
                  f"{name}, {scenario.name}, vehicle set {vehicle.name}, {args.step} s macro step")
    except vehicles.VehicleSetError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except MasterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

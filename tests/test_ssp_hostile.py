"""SSP archives and system files as a hostile user writes them: a name from a file never becomes
a path outside the run, an archive's FMU always comes from the archive, duplicates and fan-in
are refused, parameter values keep their units and types, and an archive cannot make the master
spend memory it did not mean to. Each case is refused with one line naming the file and field,
or answered right."""
import os
import zipfile

import pytest
from conftest import project_fmu

from cosim import archives, ssp
from cosim import scenario as scenarios
from cosim.algorithm import CoSimulation
from cosim.simulation import load_system
from cosim.system import MasterError, load_systems

SHORT = scenarios.parse({"duration": 2.0, "speed": {"time": [0.0], "kmh": [30.0]}}, "<test>", "short")


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    """The AT system exported with the SHORT scenario and the vehicle's mass bound (2400 kg)."""
    for stem in ("EngineTC", "ATGearbox", "Vehicle", ssp.DRIVER_FMU):
        project_fmu(stem)
    path = tmp_path_factory.mktemp("ssp") / "at.ssp"
    return ssp.export(load_systems()["at"], SHORT, str(path), parameters={"vehicle.chassis.m": 2400.0})


def rewrite(source, target, edits=None, extra=None):
    """A copy of the archive `source` at `target` with each member's text edited by
    edits[member] (a function of the text), and the members of `extra` ({name: bytes}) added."""
    edits, extra = edits or {}, extra or {}
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as new:
        for member in old.namelist():
            data = old.read(member)
            if member in edits:
                data = edits[member](data.decode()).encode()
            new.writestr(member, data)
        for name, data in extra.items():
            new.writestr(name, data)
    return str(target)


def refused(path, message):
    """Both validate() and load() name the problem."""
    assert any(message in p for p in ssp.validate(path)), ssp.validate(path)
    with pytest.raises(MasterError, match=message):
        ssp.load(path)


# ---- names never become paths ----

@pytest.mark.parametrize("name", ["/tmp/elsewhere/EngineTC", "../.ssh/authorized_keys", "a b", "", "x" * 65])
def test_a_component_name_that_is_not_an_instance_name_is_refused(archive, tmp_path, name):
    path = rewrite(archive, tmp_path / "named.ssp",
                   {"SystemStructure.ssd": lambda t: t.replace('name="engine"', f'name="{name}"')
                    .replace('startElement="engine"', f'startElement="{name}"')
                    .replace('endElement="engine"', f'endElement="{name}"')})
    refused(path, "is not a letter or '_'")
    assert not os.path.exists("/tmp/elsewhere")


@pytest.mark.parametrize("name", ["/tmp/elsewhere/EngineTC", "../evil", "engine.x"])
def test_a_system_file_instance_name_that_is_not_an_instance_name_is_refused(tmp_path, name):
    text = (f'[s]\ninstances = [["{name}", "EngineTC"]]\nconnections = []\nsignals = {{}}\n')
    (tmp_path / "s.toml").write_text(text)
    with pytest.raises(MasterError, match=r"s\.toml: 's\.instances': the instance name"):
        load_system(str(tmp_path / "s.toml"))


def test_two_instances_of_one_name_in_a_system_file_are_refused(tmp_path):
    (tmp_path / "s.toml").write_text('[s]\ninstances = [["a", "EngineTC"], ["a", "CVT"]]\n'
                                     'connections = []\nsignals = {}\n')
    with pytest.raises(MasterError, match="two instances are named 'a'"):
        load_system(str(tmp_path / "s.toml"))


@pytest.mark.parametrize("source", ["/tmp/EngineTC.fmu", "../EngineTC.fmu", "resources/../../x.fmu",
                                    "file:resources/EngineTC.fmu", "C:\\EngineTC.fmu"])
def test_a_component_source_outside_the_archive_is_refused(archive, tmp_path, source):
    """Even where the archive holds a member of that very name (a decoy): the FMU run is
    always one inside the archive, named relative to it."""
    path = rewrite(archive, tmp_path / "source.ssp",
                   {"SystemStructure.ssd": lambda t: t.replace('source="resources/EngineTC.fmu"',
                                                               f'source="{source}"')},
                   extra={source: b"decoy"})
    refused(path, "is not a relative path inside the archive")


def test_two_components_of_one_name_are_refused(archive, tmp_path):
    path = rewrite(archive, tmp_path / "twice.ssp",
                   {"SystemStructure.ssd": lambda t: t.replace('name="gearbox"', 'name="engine"', 1)})
    refused(path, "two components are named 'engine'")


def test_an_input_fed_by_two_connections_is_refused(archive, tmp_path):
    """The last connection used to win: 4.97 s / 0.271 kg became 9.29 s / 0.228 kg."""
    def fan_in(text):
        head, sep, tail = text.partition("<ssd:Connection ")
        first = sep + tail[:tail.index("/>") + 2]
        end = first[first.index('endElement='):first.index('/>')]
        other = '<ssd:Connection startElement="vehicle" startConnector="v" ' + end + "/>"
        return head + other + "\n" + first + tail[tail.index("/>") + 2:]
    path = rewrite(archive, tmp_path / "fan.ssp", {"SystemStructure.ssd": fan_in})
    refused(path, "is fed by two connections")


# ---- parameter values keep their units and types ----

def vehicle_mass(archive, tmp_path, element):
    """The vehicle's mass as the master reads it from an archive whose parameter set gives it
    as `element` (an ssv:Real/... element's text)."""
    path = rewrite(archive, tmp_path / "mass.ssp", {"resources/vehicle.ssv": lambda t: t.replace(
        '<ssv:Real value="2400.0" unit="kg"/>', element)})
    return ssp.load(path).parameters["vehicle.chassis.m"]


def test_a_value_in_another_unit_is_converted(archive, tmp_path):
    """2 400 000 g is 2400 kg, not 2.4e6 kg: the parameter set defines g, the FMU kg."""
    def grams(text):
        text = text.replace('<ssv:Real value="2400.0" unit="kg"/>', '<ssv:Real value="2400000.0" unit="g"/>')
        return text.replace("</ssv:Units>", '<ssc:Unit name="g"><ssc:BaseUnit kg="1" factor="0.001"/>'
                            "</ssc:Unit></ssv:Units>")
    path = rewrite(archive, tmp_path / "grams.ssp", {"resources/vehicle.ssv": grams})
    assert ssp.load(path).parameters["vehicle.chassis.m"] == pytest.approx(2400.0, rel=1e-15)


@pytest.mark.parametrize("element,message", [
    ('<ssv:Boolean value="true"/>', "is an ssv:Boolean; the FMU's 'chassis.m' is Real"),
    ('<ssv:String value="heavy"/>', "is an ssv:String; the FMU's 'chassis.m' is Real"),
    ('<ssv:Integer value="2400"/>', "is an ssv:Integer; the FMU's 'chassis.m' is Real"),
    ('<ssv:Real value="2400" unit="lb"/>', "the unit 'lb' is not defined"),
    ('<ssv:Real value="-2400.0" unit="kg"/>', "'chassis.m' = -2400.0 is below its minimum 0"),
])
def test_a_value_of_another_type_or_an_undefined_unit_is_refused(archive, tmp_path, element, message):
    with pytest.raises(MasterError, match=message) as info:
        vehicle_mass(archive, tmp_path, element)
    assert "vehicle.ssv: parameter 'chassis.m'" in str(info.value)


def test_a_real_for_an_integer_is_refused(archive, tmp_path):
    path = rewrite(archive, tmp_path / "int.ssp", {"resources/vehicle.ssv": lambda t: t.replace(
        '<ssv:Integer value="1"/>', '<ssv:Real value="1.5"/>')})
    with pytest.raises(MasterError, match="parameter 'surface' is an ssv:Real; the FMU's 'surface' is Integer"):
        ssp.load(path)


def test_a_unit_of_the_fmus_name_with_another_definition_is_refused(archive, tmp_path):
    path = rewrite(archive, tmp_path / "kg.ssp", {"resources/vehicle.ssv": lambda t: t.replace(
        "</ssv:Units>", '<ssc:Unit name="kg"><ssc:BaseUnit kg="1" factor="0.001"/></ssc:Unit></ssv:Units>')})
    with pytest.raises(MasterError, match="the unit 'kg' is defined otherwise than in the FMU"):
        ssp.load(path)


def test_booleans_that_restate_the_fmus_start_are_not_written(archive):
    """FMPy's simulate_ssp reads every ssv:Boolean as true; each one written is one that must be
    true where the FMU starts false (or the other way round), never a restated default."""
    with zipfile.ZipFile(archive) as z:
        sets = {m: z.read(m).decode() for m in z.namelist() if m.endswith(".ssv")}
    assert all('ssv:Boolean value="false"' not in text for text in sets.values())


# ---- SSP 2.0 beside 1.0 ----

@pytest.mark.slow
def test_an_ssp_2_archive_runs_as_its_1_0_twin(archive, tmp_path):
    """What OMSimulator writes: the same namespaces with version="2.0", validated against SSP
    2.0's own schemas; the run is the 1.0 archive's to the bit."""
    def two(text):
        return text.replace('version="1.0"', 'version="2.0"', 1)
    edits = {"SystemStructure.ssd": two, "resources/vehicle.ssv": two, "resources/driver.ssv": two}
    path = rewrite(archive, tmp_path / "two.ssp", edits)
    assert ssp.validate(path) == []
    ours, theirs = (CoSimulation(ssp.load(p), step=0.01).run(SHORT) for p in (archive, path))
    assert all((ours[s] == theirs[s]).all() for s in ours)


def test_an_unknown_ssp_version_is_refused(archive, tmp_path):
    path = rewrite(archive, tmp_path / "three.ssp",
                   {"SystemStructure.ssd": lambda t: t.replace('version="1.0"', 'version="3.0"', 1)})
    refused(path, "SSP version '3.0'; the master reads SSP 1.0 and 2.0")


# ---- sizes bounded before memory is spent ----

def test_a_member_that_unpacks_beyond_its_bound_is_refused_before_it_is_read(archive, tmp_path):
    """A 16 MiB SSD of blanks packs into a few kB; it is refused from its header and, should the
    header lie, reading stops at the bound."""
    path = rewrite(archive, tmp_path / "bomb.ssp",
                   {"SystemStructure.ssd": lambda t: t.replace("<ssd:System ", " " * archives.MAX_XML_BYTES
                                                               + "<ssd:System ", 1)})
    with zipfile.ZipFile(path) as z:
        assert z.getinfo("SystemStructure.ssd").compress_size < 100_000
    refused(path, "'SystemStructure.ssd' unpacks to")


def test_an_fmu_that_unpacks_beyond_its_bound_is_refused(tmp_path):
    bomb = tmp_path / "bomb.fmu"
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("binaries/linux64/big.so", b"\0" * 3_000_000)
    with pytest.raises(archives.ArchiveError, match=r"unpacks to 1 members and 3000000 bytes; the master takes"):
        archives.check_zip(str(bomb), 2_000_000, "instance 'engine'")
    assert archives.check_zip(str(bomb), 3_000_000, "instance 'engine'").namelist()


@pytest.mark.slow
def test_export_makes_the_folder_it_writes_into_and_refuses_an_infinite_step(archive, tmp_path):
    """`make ssp` on a fresh clone: build/ssp does not exist yet."""
    target = tmp_path / "new" / "folder"
    assert ssp.main(["export", "--all", "-o", str(target)]) == 0
    assert sorted(os.listdir(target)) == sorted(f"HMMWV-{n}.ssp" for n in load_systems())
    with pytest.raises(SystemExit) as info:
        ssp.main(["export", "at", "-o", str(tmp_path / "x.ssp"), "--step", "inf"])
    assert info.value.code == 2

"""Library folders for a build (python -m fmus build --library DIR, MODELICAPATH): rumoca is
given only the library files a model can reach (fmus.frontend.libraries.Universe.closure), its flat
model is kept for the next build of the same files (fmus.frontend.libraries.ParseCache), and neither
ever serves a stale or a different answer: a changed file, or a new class that Modelica's
lookup (MLS 5.3) now finds first, is seen by the next build."""
import os
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from fmus import settings
from fmus.__main__ import main
from fmus.frontend import flatten, libraries


def _write(root, files: dict):
    for name, text in files.items():
        path = os.path.join(root, name)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            f.write(text)


LIBRARY = {
    "Lib/package.mo": "package Lib\nend Lib;\n",
    "Lib/package.order": "Parts\nExamples\nOther\n",
    "Lib/Parts/package.mo": "within Lib;\npackage Parts\nend Parts;\n",
    "Lib/Parts/Decay.mo": "within Lib.Parts;\nmodel Decay \"dx/dt = -k x\"\n  parameter Real k = 2;\n"
                          "  Real x(start = 1, fixed = true);\nequation\n  der(x) = -k*x;\nend Decay;\n",
    "Lib/Examples/package.mo": "within Lib;\npackage Examples\nend Examples;\n",
    "Lib/Examples/Demo.mo": "within Lib.Examples;\nmodel Demo\n  Parts.Decay decay;\nend Demo;\n",
    # Never used by Demo: a library is more than what one model needs.
    "Lib/Other/package.mo": "within Lib;\npackage Other\n  model Unused\n    Lib.Parts.Decay d(k = 7);\n"
                            "  end Unused;\nend Other;\n",
}


@pytest.fixture
def library(tmp_path, monkeypatch):
    """A library folder (tmp/lib holding package Lib), a cache of its own (sharing only the
    compiled runtime, keyed by its sources), and no MODELICAPATH from the environment."""
    shared = settings.cache_root()
    monkeypatch.delenv("MODELICAPATH", raising=False)
    monkeypatch.setenv("FMUS_CACHE", str(tmp_path / "cache"))
    os.makedirs(tmp_path / "cache")
    if shared:
        os.makedirs(os.path.join(shared, "runtime"), exist_ok=True)
        os.symlink(os.path.join(shared, "runtime"), tmp_path / "cache" / "runtime")
    _write(str(tmp_path / "lib"), LIBRARY)
    return tmp_path


def _start_of(fmu: str, name: str) -> str:
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    variable = next(v for v in root.iter("ScalarVariable") if v.get("name") == name)
    return float(next(iter(variable)).get("start"))


@pytest.mark.slow
def test_a_model_of_the_users_builds_with_a_library_given_by_option(library):
    _write(str(library / "user"), {"Use.mo": "model Use\n  Lib.Parts.Decay decay(k = 3);\nend Use;\n"})
    fmu = str(library / "Use.fmu")
    assert main(["build", str(library / "user" / "Use.mo"), "Use", "-o", fmu,
                 "--library", str(library / "lib")]) == 0
    assert _start_of(fmu, "decay.k") == 3
    assert _start_of(fmu, "decay.x") == 1
    # Without the library the class is not found: the option is what supplied it.
    assert main(["build", str(library / "user" / "Use.mo"), "Use", "-o", fmu]) == 1


@pytest.mark.slow
def test_the_form_of_today_still_builds_the_librarys_own_example(library, monkeypatch):
    """The library's package directory as the source, MODELICAPATH beside it."""
    monkeypatch.setenv("MODELICAPATH", str(library / "lib"))
    fmu = str(library / "Demo.fmu")
    assert main(["build", str(library / "lib" / "Lib"), "Lib.Examples.Demo", "-o", fmu]) == 0
    assert _start_of(fmu, "decay.k") == 2
    # Also with the library given by option, and the package directory standing for its folder.
    monkeypatch.delenv("MODELICAPATH")
    assert main(["build", str(library / "lib" / "Lib"), "Lib.Examples.Demo", "-o", fmu,
                 "--library", str(library / "lib" / "Lib")]) == 0
    assert _start_of(fmu, "decay.k") == 2


def _build_demo(library, fmu_name="Demo.fmu"):
    fmu = str(library / fmu_name)
    assert main(["build", str(library / "lib" / "Lib"), "Lib.Examples.Demo", "-o", fmu,
                 "--library", str(library / "lib")]) == 0
    return fmu


@pytest.mark.slow
def test_a_changed_library_file_is_seen_by_the_next_build(library, monkeypatch):
    assert _start_of(_build_demo(library), "decay.k") == 2
    kept = os.listdir(library / "cache" / "libraries" / "flat")
    assert len(kept) == 1
    # The same files again: rumoca is not asked (the kept flat model is served).
    with monkeypatch.context() as m:
        m.setattr(flatten.rumoca, "Session", _no_rumoca)
        assert _start_of(_build_demo(library), "decay.k") == 2
    decay = library / "lib" / "Lib" / "Parts" / "Decay.mo"
    decay.write_text(decay.read_text().replace("k = 2", "k = 3"))
    assert _start_of(_build_demo(library), "decay.k") == 3
    assert len(os.listdir(library / "cache" / "libraries" / "flat")) == 2


def _no_rumoca(*args, **kwargs):
    raise AssertionError("rumoca was asked although the flat model was kept")


@pytest.mark.slow
def test_a_new_class_that_the_lookup_finds_first_is_seen(library, monkeypatch):
    """MLS 5.3: Parts.Decay in Lib.Examples.Demo is looked up in Lib.Examples first, so a new
    package Lib.Examples.Parts hides Lib.Parts; the build must see the file it was not given."""
    assert _start_of(_build_demo(library), "decay.k") == 2
    _write(str(library / "lib"), {
        "Lib/Examples/Parts/package.mo": "within Lib.Examples;\npackage Parts\nend Parts;\n",
        "Lib/Examples/Parts/Decay.mo": "within Lib.Examples.Parts;\nmodel Decay\n  parameter Real k = 5;\n"
                                       "  Real x(start = 1, fixed = true);\nequation\n  der(x) = -k*x;\n"
                                       "end Decay;\n"})
    assert _start_of(_build_demo(library), "decay.k") == 5
    # rumoca given the whole library agrees: that is the lookup's answer, not the closure's.
    with monkeypatch.context() as m:
        m.setattr(libraries.Universe, "closure", lambda self, start: set(self.files))
        assert _start_of(_build_demo(library, "Whole.fmu"), "decay.k") == 5


def test_the_closure_leaves_out_what_the_model_cannot_reach(library):
    root = str(library / "lib")
    universe = libraries.Universe(libraries.read_files(libraries.modelica_files(root), None))
    needed = {os.path.relpath(p, root) for p in universe.closure(["Lib.Examples.Demo"])}
    assert needed == {"Lib/package.mo", "Lib/Parts/package.mo", "Lib/Parts/Decay.mo",
                      "Lib/Examples/package.mo", "Lib/Examples/Demo.mo"}
    assert "Lib/Other/package.mo" in {os.path.relpath(p, root)
                                      for p in universe.closure(["Lib.Other.Unused"])}


def test_a_closure_that_misses_a_file_makes_the_build_take_the_whole_library(library, monkeypatch):
    """Should rumoca fail on the copy, the build runs again on the library folders themselves."""
    closure = libraries.Universe.closure
    monkeypatch.setattr(libraries.Universe, "closure",
                        lambda self, start: {p for p in closure(self, start) if not p.endswith("Decay.mo")})
    assert _start_of(_build_demo(library), "decay.k") == 2


def test_an_import_alias_is_followed(library):
    _write(str(library / "lib"), {
        "Lib/Deep/package.mo": "within Lib;\npackage Deep\nend Deep;\n",
        "Lib/Deep/Inner/package.mo": "within Lib.Deep;\npackage Inner\nend Inner;\n",
        "Lib/Deep/Inner/Decay.mo": LIBRARY["Lib/Parts/Decay.mo"].replace("Lib.Parts", "Lib.Deep.Inner")
                                                                .replace("k = 2", "k = 4"),
        "Lib/Examples/Aliased.mo": "within Lib.Examples;\nmodel Aliased\n  import P = Lib.Deep.Inner;\n"
                                   "  P.Decay decay;\nend Aliased;\n"})
    root = str(library / "lib")
    universe = libraries.Universe(libraries.read_files(libraries.modelica_files(root), None))
    assert os.path.join(root, "Lib/Deep/Inner/Decay.mo") in universe.closure(["Lib.Examples.Aliased"])


def test_a_global_name_after_a_keyword_is_followed(library):
    """`inner .Lib.Parts.Decay d` (MLS 5.3.3: a name with a leading dot is looked up at the top
    level), as the MSL's noise examples write it."""
    _write(str(library / "lib"), {
        "Lib/Examples/Global.mo": "within Lib.Examples;\nmodel Global\n  inner .Lib.Parts.Decay decay;\n"
                                  "end Global;\n"})
    root = str(library / "lib")
    universe = libraries.Universe(libraries.read_files(libraries.modelica_files(root), None))
    assert os.path.join(root, "Lib/Parts/Decay.mo") in universe.closure(["Lib.Examples.Global"])


# ---- parameters bound to an external object, rewritten for rumoca ---------------------------

OBJECT_CLASS = '''within Lib;
model Friction "a table object and parameters of it"
  parameter Real table[:, 2] = [0, 0.5];
protected
  final parameter Table tableID = Table(table) "the object";
  final parameter Real mu0 =
    value(tableID, 0)
    "at rest";
  parameter Real scaled(unit = "1") = 2*value(tableID, 1) annotation(Evaluate = true);
  parameter Real given(fixed = true) = value(tableID, 2);
  parameter Real a = value(tableID, 3), b = 1;
  parameter Real plain = 2*table[1, 2];
  Real y = value(tableID, time);
public
  Real z;
equation
  z = mu0;
end Friction;
'''


def test_a_parameter_bound_to_an_external_object_is_computed_by_the_initialisation():
    """object_parameters.rewrite gives rumoca `p(fixed = false)` and `initial equation p =
    binding` for a parameter whose binding names an external object of its class (MLS 8.6:
    the same value), keeps every line where it was, reopens the section it was in, and leaves
    the rest alone: a parameter that says `fixed`, a list of components, a parameter of no
    object, a variable."""
    from fmus.frontend import object_parameters
    text, names = object_parameters.rewrite("Friction.mo", OBJECT_CLASS, {"Table"})
    assert names == ["Lib.Friction.mu0", "Lib.Friction.scaled"]
    assert text.count("\n") == OBJECT_CLASS.count("\n")
    lines, before = text.splitlines(), OBJECT_CLASS.splitlines()
    assert lines[5] == ('  final parameter Real mu0(fixed = false) "at rest"; initial equation '
                        'mu0 = value(tableID, 0); protected')
    assert lines[8] == ('  parameter Real scaled(fixed = false, unit = "1") annotation(Evaluate = '
                        'true); initial equation scaled = 2*value(tableID, 1); protected')
    assert lines[6:8] == ["", ""]
    assert lines[9:] == before[9:]   # given, a and b, plain, y and what follows
    assert lines[:5] == before[:5]


def test_a_file_without_external_objects_is_given_as_it_is():
    from fmus.frontend import object_parameters
    assert object_parameters.rewrite("Friction.mo", OBJECT_CLASS, {"Other"}) == (OBJECT_CLASS, [])


FIRST_TRUE = '''  function firstTrue "Modelica.Math.BooleanVectors.firstTrueIndex's body"
    input Boolean b[:];
    output Integer index;
  algorithm
    index := 0;
    for i in 1:size(b, 1) loop
      if b[i] then
        index := i;
        return;
      end if;
    end for;
  end firstTrue;
'''
# the same with a statement after the loop: left as it is
THEN_MORE = FIRST_TRUE.replace("firstTrue", "returnsThenMore").replace(
    "    end for;\n", "    end for;\n    index := index + 1;\n")
RETURNING = "within Lib;\npackage Vectors\n" + FIRST_TRUE + THEN_MORE + "end Vectors;\n"


def test_a_return_that_leaves_a_loop_is_given_to_rumoca_as_a_flag():
    """nested_returns.rewrite: firstTrueIndex's shape (the loop last, its body ending with an
    if whose branch ends with the return) has the return written as a flag that the loop's
    later iterations test, every line where it was; another shape is left alone."""
    from fmus.frontend import nested_returns
    text, names = nested_returns.rewrite("Vectors.mo", RETURNING)
    assert names == ["Lib.Vectors.firstTrue"]
    assert text.count("\n") == RETURNING.count("\n")
    lines, before = text.splitlines(), RETURNING.splitlines()
    assert lines[5] == "  protected Boolean fmus_returned = false; algorithm"
    assert lines[7] == "    for i in 1:size(b, 1) loop if not fmus_returned then"
    assert lines[10] == "        fmus_returned := true;"
    assert lines[12] == "    end if; end for;"
    assert [k for k, (a, b) in enumerate(zip(lines, before)) if a != b] == [5, 7, 10, 12]


@pytest.mark.slow
def test_a_librarys_function_that_returns_from_a_loop_builds(library):
    """rumoca 0.10.2 refuses the return inside the loop (the MSL's firstTrueIndex, which
    Blocks.Examples.RealNetwork1 calls); the build gives it the library's copy with the return
    as a flag, and the function's values are the first true element's index."""
    _write(str(library / "lib"), {"Lib/Vectors.mo": "within Lib;\npackage Vectors\n" + FIRST_TRUE
                                  + "end Vectors;\n"})
    _write(str(library / "user"), {"First.mo": (
        "model First\n  Integer k = Lib.Vectors.firstTrue({time > 0.5, time > 0.2, false});\n"
        "end First;\n")})
    fmu = str(library / "First.fmu")
    assert main(["build", str(library / "user" / "First.mo"), "First", "-o", fmu,
                 "--library", str(library / "lib")]) == 0
    from fmpy import simulate_fmu
    r = simulate_fmu(fmu, stop_time=1.0, output_interval=0.1, output=["k"])
    expected = {0.0: 0, 0.1: 0, 0.3: 2, 0.4: 2, 0.6: 1, 0.9: 1}
    for t, k in expected.items():
        assert r["k"][int(round(t / 0.1))] == k, (t, r)


SLIDER = '''within Lib.Parts;
model Slider "MassWithStopAndFriction's shape: its base nested in it, encapsulated"
  extends Base;
  parameter Real m = 2 "mass";
  encapsulated partial model Base "the position s by extends, and a stop"
    import Lib.Parts.Rigid;
    extends Rigid(s(start = 1, fixed = true));
    parameter Real smax = 10 "stop";
    Boolean atStop "s at its stop";
  protected
    constant Real unit = 1;
  equation
    atStop = s >= smax*unit;
    annotation (Documentation(info = "<html>base</html>"));
  end Base;
  Real v(start = 0, fixed = true) "velocity";
equation
  der(s) = v;
  m*der(v) = 4;
end Slider;
'''
RIGID = '''within Lib.Parts;
partial model Rigid "a position"
  Real s "position";
end Rigid;
'''


def test_an_encapsulated_class_its_enclosing_class_extends_is_given_to_rumoca_inlined():
    """nested_classes.rewrite: the `extends Base;`, Base's header and its annotation blanked,
    its `end Base;` written as `public`, every other line as it was; a nested class that is
    not encapsulated, or that the enclosing class also names elsewhere, is left alone."""
    from fmus.frontend import nested_classes
    text, names = nested_classes.rewrite("Slider.mo", SLIDER)
    assert names == ["Lib.Parts.Slider.Base"]
    assert text.count("\n") == SLIDER.count("\n")
    lines, before = text.splitlines(), SLIDER.splitlines()
    assert [k for k, (a, b) in enumerate(zip(lines, before)) if a != b] == [2, 4, 13, 14]
    assert lines[2].strip() == lines[4].strip() == lines[13].strip() == ""
    assert lines[14].strip() == "public"
    plain = SLIDER.replace("  encapsulated partial model", "  partial model")
    assert nested_classes.rewrite("Slider.mo", plain) == (plain, [])
    named = SLIDER.replace("  parameter Real m = 2", "  Base.unit m = 2")
    assert nested_classes.rewrite("Slider.mo", named) == (named, [])


@pytest.mark.slow
def test_a_librarys_class_that_extends_the_encapsulated_class_it_nests_builds(library):
    """rumoca 0.10.2 refuses Base's reference to s, which Base has by its own extends, once
    Slider extends Base (the MSL's MassWithStopAndFriction, in Translational.Examples.Friction);
    the build gives it the copy with Base inlined: s = 1 + t^2 from m a = 4 with m = 2, and the
    stop reached where s = 10, t = 3."""
    _write(str(library / "lib"), {"Lib/Parts/Slider.mo": SLIDER, "Lib/Parts/Rigid.mo": RIGID})
    _write(str(library / "user"), {"Use.mo": "model Use\n  Lib.Parts.Slider slider;\nend Use;\n"})
    fmu = str(library / "Use.fmu")
    assert main(["build", str(library / "user" / "Use.mo"), "Use", "-o", fmu,
                 "--library", str(library / "lib")]) == 0
    from fmpy import simulate_fmu
    r = simulate_fmu(fmu, stop_time=4.0, output_interval=0.25, output=["slider.s", "slider.atStop"])
    np.testing.assert_allclose(r["slider.s"], 1 + r["time"] ** 2, rtol=1e-6)
    away = np.abs(r["time"] - 3.0) > 1e-6   # (the rows at the event: fmpy records both sides)
    np.testing.assert_array_equal(r["slider.atStop"][away], r["time"][away] > 3.0)

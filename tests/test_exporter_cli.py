"""Hostile input to the exporter (`python -m fmus build`): an output path naming a source, a
directory or a pipe; Modelica names whose C names collided; a class that is missing or is not
a model; a source file that is not UTF-8; outputs that cannot be written; file modes."""
import errno
import os
import stat
import subprocess
import sys
import zipfile

import pytest
from conftest import ROOT, TEST_MODELS, run_with_read_only
from fmpy import simulate_fmu

from fmus import __main__ as cli
from fmus.build import translate
from fmus.errors import ModelError, ModelWarning

DECAY = "model Decay\n  Real x(start = 1, fixed = true);\nequation\n  der(x) = -x;\nend Decay;\n"
# Pairs whose C names were the same: functions A.B_C and A_B.C (fn_Names_A_B_C), the size of
# array input k and a scalar input k_n1 (L_k_n1), model variables k[1] and k_1 (v_k_1).
NAMES = """package Names
  package A
    function B_C
      input Real x;
      output Real y;
    algorithm
      y := 2 * x;
    end B_C;
  end A;
  package A_B
    function C
      input Real x;
      output Real y;
    algorithm
      y := 3 * x;
    end C;
  end A_B;
  function last
    input Real k[:];
    input Real k_n1;
    output Real y;
  algorithm
    y := k[size(k, 1)] + k_n1;
  end last;
  model M
    output Real a;
    output Real b;
    output Real c;
    output Real k[2];
    output Real k_1;
  equation
    a = A.B_C(time);
    b = A_B.C(time);
    c = last({1.0, 2.0}, time);
    k = {time, 2 * time};
    k_1 = 5 * time;
  end M;
end Names;
"""


def build(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "fmus", "build", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, **kwargs)


def assert_error_line(result, code, text):
    """Exit status `code` and one line on stderr, 'error: ...' containing text."""
    assert result.returncode == code, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and text in lines[0], result.stderr


@pytest.fixture
def decay(tmp_path):
    source = tmp_path / "Decay.mo"
    source.write_text(DECAY)
    return source


def listing(directory):
    return sorted(os.listdir(directory))


# ---- item 9: outputs that must not be replaced ----

@pytest.mark.slow
@pytest.mark.parametrize("option", ["-o", "--depfile", "--emit-c"])
def test_an_output_naming_the_source_is_refused_and_the_source_kept(decay, tmp_path, option):
    other = [] if option == "-o" else ["-o", tmp_path / "Decay.fmu"]
    result = build(decay, "Decay", *other, option, decay)
    assert_error_line(result, 2, "is an input of the build")
    assert decay.read_text() == DECAY and listing(tmp_path) == ["Decay.mo"]


@pytest.mark.slow
def test_an_output_naming_any_file_of_the_source_package_is_refused(tmp_path):
    package = tmp_path / "P"
    package.mkdir()
    (package / "package.mo").write_text("package P\nend P;\n")
    (package / "package.order").write_text("M\n")
    (package / "M.mo").write_text("within P;\n" + DECAY.replace("Decay", "M"))
    for target in ("package.order", "M.mo"):
        before = (package / target).read_bytes()
        assert_error_line(build(package, "P.M", "-o", package / target), 2, "is an input of the build")
        assert (package / target).read_bytes() == before


@pytest.mark.slow
def test_an_output_that_is_a_directory_or_a_pipe_is_refused(decay, tmp_path):
    """A pipe stands for /dev/null and other devices: not a regular file, so never replaced."""
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    assert_error_line(build(decay, "Decay", "-o", tmp_path), 2, "is a directory")
    assert_error_line(build(decay, "Decay", "-o", pipe), 2, "not a regular file")
    assert stat.S_ISFIFO(os.stat(pipe).st_mode) and listing(tmp_path) == ["Decay.mo", "pipe"]


@pytest.mark.slow
def test_depfile_and_c_file_are_renamed_into_place(decay, tmp_path):
    """Written to a temporary file and renamed: a hard link elsewhere to the old file keeps
    the old text (writing in place would change it too)."""
    for name in ("Decay.d", "model.c"):
        (tmp_path / f"old-{name}").write_text("old\n")
        os.link(tmp_path / f"old-{name}", tmp_path / name)
    result = build(decay, "Decay", "-o", tmp_path / "Decay.fmu", "--depfile", tmp_path / "Decay.d",
                   "--emit-c", tmp_path / "model.c")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "old-Decay.d").read_text() == "old\n" == (tmp_path / "old-model.c").read_text()
    assert (tmp_path / "Decay.d").read_text() == f"{tmp_path / 'Decay.fmu'}: {decay}\n"
    assert "der(x) = -x" in (tmp_path / "model.c").read_text()


# ---- item 10: C names, and sources compiled with --no-binary ----

@pytest.mark.slow
def test_modelica_names_whose_c_names_collided_build_and_compute_right(tmp_path):
    source = tmp_path / "Names.mo"
    source.write_text(NAMES)
    fmu = tmp_path / "M.fmu"
    result = build(source, "Names.M", "-o", fmu)
    assert result.returncode == 0, result.stderr
    r = simulate_fmu(str(fmu), stop_time=1.0, output_interval=0.5,
                     output=["a", "b", "c", "k[1]", "k[2]", "k_1"])
    assert [r[n][-1] for n in ("a", "b", "c", "k[1]", "k[2]", "k_1")] == pytest.approx(
        [2.0, 3.0, 3.0, 1.0, 2.0, 5.0])


@pytest.mark.slow
def test_no_binary_still_compiles_the_sources(decay, tmp_path):
    fmu = tmp_path / "Decay.fmu"
    result = build(decay, "Decay", "-o", fmu, "--no-binary", env=dict(os.environ, CC="false"))
    assert result.returncode == 1 and "the C compiler failed" in result.stderr
    assert listing(tmp_path) == ["Decay.mo"]
    assert build(decay, "Decay", "-o", fmu, "--no-binary").returncode == 0
    names = zipfile.ZipFile(fmu).namelist()
    assert "sources/model.c" in names and not any(n.startswith("binaries/") for n in names)


# ---- item 11: what the model given is, source files that are not UTF-8, outputs that fail ----

def line_of(text):
    with open(TEST_MODELS) as f:
        return next(k for k, line in enumerate(f, 1) if text in line)


@pytest.mark.slow
@pytest.mark.parametrize("name,said", [
    ("ExporterTests.Quadratur",
     "there is no class ExporterTests.Quadratur; did you mean ExporterTests.Quadrature"),
    ("Quadrature", "there is no class Quadrature; did you mean ExporterTests.Quadrature"),
    ("ExporterTests.interpolate",
     f"ExporterTests.mo:{line_of('function interpolate')}) is a function, not a model"),
    ("ExporterTests.VelocityFlange",
     f"ExporterTests.mo:{line_of('connector VelocityFlange')}) is a connector, not a model"),
    ("ExporterTests", "is a package, not a model; the models in it: ExporterTests."),
])
def test_a_class_that_is_missing_or_not_a_model_is_said_to_be_so(name, said):
    with pytest.raises(ModelError) as info:
        translate(TEST_MODELS, name)
    assert said in str(info.value)
    assert "resolve/parse failed" not in str(info.value)


LATIN1 = 'within P;\nmodel Bad "caf\xe9"\n  Real x;\nequation\n  x = 1;\nend Bad;\n'.encode("latin-1")


@pytest.mark.slow
def test_a_source_that_is_not_utf8_beside_the_model_is_left_out_with_a_warning(tmp_path):
    package = tmp_path / "P"
    package.mkdir()
    (package / "package.mo").write_text("package P\nend P;\n")
    (package / "M.mo").write_text("within P;\n" + DECAY.replace("Decay", "M"))
    (package / "Bad.mo").write_bytes(LATIN1)
    (package / "Ext.mo").write_text("within P;\nmodel Ext\n  function f\n    input Real u;\n"
                                    "    output Real y;\n  external \"C\" y = sin(u);\n  end f;\n"
                                    "  Real y;\nequation\n  y = f(time);\nend Ext;\n")
    fmu = tmp_path / "M.fmu"
    result = build(package, "P.M", "-o", fmu)
    assert result.returncode == 0 and fmu.exists(), result.stderr
    assert f"warning: {package / 'Bad.mo'}: not UTF-8 text" in result.stderr
    # Messages name the user's files, not the copy the exporter loaded.
    with pytest.warns(ModelWarning, match="Bad.mo"), pytest.raises(ModelError) as info:
        translate(str(package), "P.Ext")
    assert f"{package / 'Ext.mo'}:3: unsupported construct: external function" in str(info.value)
    with pytest.warns(ModelWarning), pytest.raises(ModelError) as info:
        translate(str(package), "P.Bad")
    assert f"{package / 'Bad.mo'}:2: P.Bad is defined in a file that is not UTF-8" in str(info.value)
    # a single .mo file: rumoca reads the files beside it too
    (tmp_path / "Bad.mo").write_bytes(LATIN1)
    with pytest.warns(ModelWarning, match="Bad.mo"):
        translate(str(tmp_path / "P" / "M.mo"), "P.M")
        (tmp_path / "Decay.mo").write_text(DECAY)
        translate(str(tmp_path / "Decay.mo"), "Decay")


@pytest.mark.slow
@pytest.mark.parametrize("option", ["-o", "--depfile", "--emit-c"])
def test_an_output_in_a_missing_directory_is_an_error_and_nothing_is_written(decay, tmp_path, option):
    outputs = {"-o": tmp_path / "Decay.fmu", option: tmp_path / "no" / "such" / "file"}
    result = build(decay, "Decay", *[x for pair in outputs.items() for x in pair])
    assert_error_line(result, 2, f"the directory {tmp_path / 'no' / 'such'} does not exist")
    assert listing(tmp_path) == ["Decay.mo"]


@pytest.mark.slow
def test_an_output_in_a_read_only_directory_is_an_error(decay, tmp_path):
    read_only = tmp_path / "read-only"
    read_only.mkdir()
    result = run_with_read_only(read_only, [sys.executable, "-m", "fmus", "build", decay, "Decay",
                                            "-o", read_only / "Decay.fmu"], cwd=ROOT)
    assert_error_line(result, 2, f"the directory {read_only} is not writable")
    assert listing(read_only) == []


def test_a_full_disk_is_an_error_and_leaves_the_old_files(decay, tmp_path, monkeypatch, capsys):
    fmu, depfile = tmp_path / "Decay.fmu", tmp_path / "Decay.d"
    fmu.write_bytes(b"the FMU of an earlier build")

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(zipfile.ZipFile, "write", full)
    status = cli.main(["build", str(decay), "Decay", "-o", str(fmu), "--depfile", str(depfile)])
    error = capsys.readouterr().err
    assert status == 2 and error == f"error: {fmu}: cannot write: No space left on device\n"
    assert fmu.read_bytes() == b"the FMU of an earlier build"
    assert listing(tmp_path) == ["Decay.fmu", "Decay.mo"]


# ---- item 17: file modes ----

@pytest.mark.slow
@pytest.mark.parametrize("umask,mode", [(0o022, 0o644), (0o027, 0o640)])
def test_outputs_have_the_usual_mode(decay, tmp_path, umask, mode):
    files = [tmp_path / "Decay.fmu", tmp_path / "Decay.d", tmp_path / "model.c"]
    result = build(decay, "Decay", "-o", files[0], "--depfile", files[1], "--emit-c", files[2],
                   umask=umask)
    assert result.returncode == 0, result.stderr
    assert [oct(stat.S_IMODE(os.stat(f).st_mode)) for f in files] == [oct(mode)] * 3

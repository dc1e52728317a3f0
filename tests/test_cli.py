"""The `hmmwv` front door (cosim/cli.py, the console script of pyproject.toml): it lists its
subcommands, runs each under its own name, refuses a bad subcommand or argument with one error
line naming what is wrong, and runs what the older commands run."""
import os
import re
import subprocess
import sys
import sysconfig

import pytest
from conftest import ROOT
from test_cosim import needs_fmus

from cosim import cli
from cosim import run as run_script
from cosim import scenario as scenarios

SCRIPT = os.path.join(sysconfig.get_path("scripts"), "hmmwv")


def hmmwv(*args):
    """The installed console script, run as a user runs it (from the repository)."""
    assert os.path.exists(SCRIPT), f"{SCRIPT} missing: `make venv` installs the hmmwv command"
    return subprocess.run([SCRIPT, *args], capture_output=True, text=True, cwd=ROOT)


def test_hmmwv_help_lists_every_subcommand_and_exits_0():
    done = hmmwv("--help")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: hmmwv ")
    listed = re.findall(r"^  (\w+) +\S", done.stdout.split("commands:\n", 1)[1], re.M)
    assert listed == list(cli.COMMANDS) == ["run", "compare", "cycles", "sweep", "ssp", "verify",
                                            "bench", "build"]


@pytest.mark.parametrize("args, said", [
    (("bogus",), "argument COMMAND: invalid choice: 'bogus' (choose from 'run', 'compare'"),
    ((), "the following arguments are required: COMMAND"),
    (("-x", "run"), "unknown option -x: the COMMAND comes first"),
    (("run", "--transmission", "xyz"),
     "hmmwv run: error: argument --transmission: invalid choice: 'xyz' (choose from 'at', 'at4', 'cvt')"),
    (("compare", "--monolithic"), "hmmwv compare: error: argument --monolithic: not allowed with "
                                  "argument --compare"),
])
def test_a_bad_subcommand_or_argument_is_one_error_line_and_exit_2(args, said):
    done = hmmwv(*args)
    assert done.returncode == 2, done.stderr
    assert done.stdout == ""
    assert "Traceback" not in done.stderr
    errors = [line for line in done.stderr.splitlines() if ": error: " in line]
    assert len(errors) == 1 and said in errors[0], done.stderr


@pytest.mark.parametrize("name", sorted(cli.COMMANDS))
def test_every_subcommand_gives_its_help_under_its_hmmwv_name(name, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main([name, "--help"])
    assert exit_.value.code == 0
    usage = capsys.readouterr().out
    assert usage.startswith(f"usage: hmmwv {name} "), usage[:200]


def test_the_cli_page_lists_every_subcommand():
    with open(os.path.join(ROOT, "docs", "cli.md"), encoding="utf-8") as f:
        rows = re.findall(r"^\| `hmmwv (\w+)` \|", f.read(), re.M)
    assert rows == list(cli.COMMANDS)


def test_run_py_keeps_its_name_as_a_script():
    done = subprocess.run([sys.executable, os.path.join(ROOT, "cosim", "run.py"), "--help"],
                          capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: python cosim/run.py ")


def result_files(out):
    """{name: bytes} of the time series and summary tables of the result sets under out (the
    .json has the wall time, the .png a renderer's bytes)."""
    found = {}
    for directory, _, files in os.walk(out):
        for f in files:
            if f.endswith((".csv", ".md")):
                with open(os.path.join(directory, f), "rb") as data:
                    found[os.path.relpath(os.path.join(directory, f), out)] = data.read()
    return found


@pytest.mark.slow     # an end-to-end run (a whole run or a CLI process)
@needs_fmus
def test_hmmwv_run_writes_what_run_py_writes(tmp_path, capsys):
    scenario = tmp_path / "short.toml"
    scenario.write_text("description = 'short'\nduration = 4.0\n[speed]\ntime = [0.0]\nkmh = [40.0]\n")
    args = ["--transmission", "cvt", "--scenario", str(scenario)]
    assert cli.main(["run", *args, "--out", str(tmp_path / "hmmwv")]) == 0
    assert run_script.main([*args, "--out", str(tmp_path / "script")]) == 0
    ours, theirs = result_files(tmp_path / "hmmwv"), result_files(tmp_path / "script")
    assert sorted(ours) == ["short-cvt/short-cvt.csv", "short-cvt/short-cvt.md"]
    assert ours == theirs


def test_the_step_study_with_linear_extrapolation_is_a_result_set_of_its_own():
    """make study runs the study held and linear: the two must not overwrite each other."""
    scenario = scenarios.load("speed-control")
    held = run_script.parse_arguments(["--study", "steps"])
    linear = run_script.parse_arguments(["--study", "steps", "--extrapolation", "linear"])
    assert run_script.set_name(held, scenario, None) == "speed-control-step-study"
    assert run_script.set_name(linear, scenario, None) == "speed-control-step-study-linear"

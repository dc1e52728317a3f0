"""A run's time series as Parquet (--format parquet) holds the arrays of the run to the bit, with
their names and units, read back by pyarrow and by pandas; the CSV is what it was, byte for byte;
and a command imports only what it uses: no matplotlib without a plot, no pyarrow without
Parquet, no dask outside a sweep (nor for the sweep's help)."""
import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from conftest import ROOT, project_fmu
from test_results_csv import cell_by_cell

from cosim import run
from cosim import scenario as scenarios
from cosim.results import write_columns, write_parquet
from cosim.simulation import simulate

SHORT = "description = \"5 s speed control\"\nduration = 5.0\n[speed]\ntime = [0.0]\nkmh = [40.0]\n"


def same_bits(a, b) -> bool:
    """a and b are the same float64 values to the bit (NaN payloads and -0.0 included)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype == np.float64 and a.shape == b.shape and \
        np.array_equal(a.view(np.uint64), b.view(np.uint64))


def test_parquet_holds_the_arrays_to_the_bit_with_their_units(tmp_path):
    rng = np.random.default_rng(5)
    n = 1000
    x = rng.standard_normal(n) * 10.0 ** rng.integers(-300, 300, n)
    x[:8] = [np.nan, np.inf, -np.inf, -0.0, 0.0, 5e-324, -1.7976931348623157e308, 0.1]
    columns = {"time": (np.arange(n) * 0.01, "s"), "v": (x, "m/s"),
               "gear": (rng.integers(-6, 7, n), "1"), "tau_engine": (-x[::-1].copy(), "N.m")}
    path = write_columns(str(tmp_path / "run"), columns, "parquet")
    assert path == str(tmp_path / "run.parquet")
    table = pq.read_table(path)
    assert table.column_names == list(columns)
    assert {f.name: f.metadata for f in table.schema} == \
        {name: {b"unit": unit.encode()} for name, (_, unit) in columns.items()}
    frame = pd.read_parquet(path)
    assert list(frame.columns) == list(columns)
    for name, (values, _) in columns.items():
        if values.dtype == np.float64:
            assert same_bits(table.column(name).to_numpy(), values), name
            assert same_bits(frame[name].to_numpy(), values), name
        else:
            assert np.array_equal(table.column(name).to_numpy(), values)
            assert frame[name].dtype == values.dtype and np.array_equal(frame[name], values)


def test_a_parquet_of_columns_of_different_lengths_is_refused(tmp_path):
    with pytest.raises(ValueError, match="columns of different lengths"):
        write_parquet(str(tmp_path / "x.parquet"), {"a": ([1.0], "1"), "b": ([1.0, 2.0], "1")})
    assert not os.listdir(tmp_path)
    with pytest.raises(ValueError, match="no output format 'xlsx'"):
        write_columns(str(tmp_path / "x"), {"a": ([1.0], "1")}, "xlsx")


@pytest.mark.slow
def test_a_run_writes_its_arrays_as_parquet_and_the_same_csv_as_before(tmp_path):
    for stem in ("EngineTC", "ATGearbox", "Vehicle"):
        project_fmu(stem)
    scenario_file = tmp_path / "short.toml"
    scenario_file.write_text(SHORT)
    written = {}
    for format in ("csv", "parquet"):
        out = tmp_path / format
        assert run.main(["--transmission", "at", "--scenario", str(scenario_file), "--no-plot",
                         "--format", format, "--out", str(out)]) == 0
        written[format] = {name: (out / "short-at" / name).read_bytes()
                           for name in os.listdir(out / "short-at")}
    assert set(written["csv"]) == {"short-at.csv", "short-at.json", "short-at.md", ".result-set"}
    assert set(written["parquet"]) == {"short-at.parquet", "short-at.json", "short-at.md",
                                       ".result-set"}
    # the same run again in the library: runs are deterministic, so these are the arrays written
    result = simulate("at", scenarios.load(str(scenario_file)))
    columns = run.csv_columns(result.signals, result.units)
    cell_by_cell(str(tmp_path / "reference.csv"),
                 {name: (values.tolist(), unit) for name, (values, unit) in columns.items()})
    assert written["csv"]["short-at.csv"] == (tmp_path / "reference.csv").read_bytes()
    assert result.write(str(tmp_path / "library")) == str(tmp_path / "library.csv")
    assert (tmp_path / "library.csv").read_bytes() == written["csv"]["short-at.csv"]
    library = pq.read_table(result.write(str(tmp_path / "library"), "parquet"))
    assert library.equals(pq.read_table(tmp_path / "parquet" / "short-at" / "short-at.parquet"),
                          check_metadata=True)
    for name in ("short-at.json", "short-at.md"):
        if name.endswith(".json"):   # the same summary but for its wall time
            a, b = (json.loads(written[f][name]) for f in ("csv", "parquet"))
            a.pop("wall_time_s")
            b.pop("wall_time_s")
            assert a == b
        else:
            assert written["csv"][name] == written["parquet"][name]
    path = str(tmp_path / "parquet" / "short-at" / "short-at.parquet")
    table, frame = pq.read_table(path), pd.read_parquet(path)
    assert table.column_names == list(columns) == list(frame.columns)
    assert "gear" in columns and "v" in columns and len(columns["v"][0]) == 501
    for name, (values, unit) in columns.items():
        assert table.schema.field(name).metadata == {b"unit": unit.encode()}, name
        assert same_bits(table.column(name).to_numpy(), values), name
        assert same_bits(frame[name].to_numpy(), values), name


# What each command may not have imported when it ends, and what it must have: a module asked
# for (matplotlib for the plot, pyarrow for Parquet) shows the check sees an import.
IMPORT_CHECK = """
import json, sys
sys.argv = ["hmmwv"]
import cosim.cli
from cosim import run
seen = {}
run.parse_arguments(["--transmission", "at"], prog="hmmwv run")
seen["parser"] = sorted(m for m in ("matplotlib", "pyarrow", "pandas", "dask", "distributed")
                        if m in sys.modules)
status = cosim.cli.main(["run", *sys.argv_run])
seen["run"] = sorted(m for m in ("matplotlib", "pyarrow", "pandas", "dask", "distributed")
                     if m in sys.modules)
print(json.dumps([status, seen]))
"""


@pytest.mark.parametrize("flags, imported", [
    (["--no-plot"], []),
    (["--no-plot", "--format", "parquet"], ["pyarrow"]),
    pytest.param([], ["matplotlib"], marks=pytest.mark.slow),
])
def test_a_run_imports_only_what_it_uses(tmp_path, flags, imported):
    for stem in ("EngineTC", "ATGearbox", "Vehicle"):
        project_fmu(stem)
    scenario_file = tmp_path / "short.toml"
    scenario_file.write_text(SHORT)
    argv = ["--transmission", "at", "--scenario", str(scenario_file), "--out", str(tmp_path / "out"),
            *flags]
    done = subprocess.run([sys.executable, "-c", f"import sys; sys.argv_run = {argv!r}\n"
                           + IMPORT_CHECK], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    status, seen = json.loads(done.stdout.strip().splitlines()[-1])
    assert status == 0, done.stderr
    assert seen == {"parser": [], "run": imported}


def test_parquet_keeps_booleans_and_text_as_they_are(tmp_path):
    columns = {"on": (np.array([True, False, True]), "1"), "name": (np.array(["a", "bé", ""]), ""),
               "big": (np.array([2**62, -1, 0], dtype=np.int64), "1"),
               "f32": (np.array([0.1, -0.0, np.inf], dtype=np.float32), "m")}
    write_parquet(str(tmp_path / "x.parquet"), columns)
    frame = pd.read_parquet(tmp_path / "x.parquet")
    assert frame["on"].tolist() == [True, False, True]
    assert frame["name"].tolist() == ["a", "bé", ""]
    assert frame["big"].tolist() == [2**62, -1, 0]
    assert frame["f32"].dtype == np.float32
    assert np.array_equal(frame["f32"].to_numpy().view(np.uint32), columns["f32"][0].view(np.uint32))


@pytest.mark.slow     # imports dask.dataframe
def test_dask_reads_the_parquet_as_written(tmp_path):
    import dask.dataframe as dd
    rng = np.random.default_rng(9)
    columns = {"time": (np.arange(2000) * 0.01, "s"), "v": (rng.standard_normal(2000), "m/s")}
    path = write_columns(str(tmp_path / "run"), columns, "parquet")
    frame = dd.read_parquet(path).compute()
    assert list(frame.columns) == ["time", "v"]
    for name, (values, _) in columns.items():
        assert same_bits(frame[name].to_numpy(), values), name


def test_the_sweep_help_imports_no_cluster_and_no_plotting():
    check = ("import contextlib, io, json, sys\n"
             "import cosim.cli\n"
             "try:\n"
             "    with contextlib.redirect_stdout(io.StringIO()):\n"
             "        cosim.cli.main(['sweep', '--help'])\n"
             "except SystemExit as exc:\n"
             "    status = exc.code\n"
             "print(json.dumps([status, sorted(m for m in ('matplotlib', 'pyarrow', 'pandas', "
             "'dask', 'distributed') if m in sys.modules)]))\n")
    done = subprocess.run([sys.executable, "-c", check], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1]) == [0, []]

"""The physical checks that hold whatever FMU is swapped in: no number that is not finite, fuel
that never runs backwards, an engine that never turns backwards. A swapped-in FMU whose fuel
was NaN gave "fuel kg nan, checks passed", fuel running backwards -0.27 kg, and a vehicle
rolling back down a grade at -131 km/h with its engine at -8 970 rpm passed every check."""
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, project_fmu

from cosim.plausibility import signal_failures

T = np.linspace(0.0, 1.0, 11)


def run(**signals):
    base = {"time": T, "v_ref": np.full(T.size, np.nan), "throttle": np.full(T.size, np.nan),
            "fuel_mass": np.linspace(0.0, 1e-3, T.size), "fuel_rate": np.full(T.size, 1e-3),
            "w_engine": np.full(T.size, 80.0)}
    base.update(signals)
    return base


def test_a_plausible_run_has_no_failure_and_the_masters_own_nan_columns_are_allowed():
    assert signal_failures(run()) == []


def test_a_value_that_is_not_finite_is_named_with_its_first_time():
    fuel = np.linspace(0.0, 1e-3, T.size)
    fuel[4:] = np.nan
    assert signal_failures(run(fuel_mass=fuel)) == ["'fuel_mass' is nan at t = 0.4 s"]
    speed = np.full(T.size, 80.0)
    speed[7] = np.inf
    assert signal_failures(run(w_engine=speed)) == ["'w_engine' is inf at t = 0.7 s"]


def test_fuel_that_runs_backwards_fails():
    failures = signal_failures(run(fuel_mass=np.linspace(0.0, -0.27, T.size),
                                   fuel_rate=np.full(T.size, -0.27)))
    assert failures == ["the fuel used falls (from 0 kg) at t = 0.1 s",
                        "the fuel rate is negative at t = 0 s"]


def test_fuel_that_falls_by_rounding_only_passes():
    fuel = np.linspace(0.0, 1e-3, T.size)
    fuel[5] = fuel[4] - 1e-12
    assert signal_failures(run(fuel_mass=fuel)) == []


def test_an_engine_turning_backwards_fails():
    speed = np.linspace(80.0, -901.3, T.size)
    assert signal_failures(run(w_engine=speed)) == [
        "the engine turns backwards (-901.3 rad/s) from t = 0.1 s"]


@pytest.mark.slow
@pytest.mark.parametrize("transmission", ["at", "cvt"])
def test_a_vehicle_rolling_back_down_a_grade_with_its_engine_reversed_is_not_plausible(tmp_path, transmission):
    """Standing on a 0.49 rad grade with the throttle closed: the vehicle rolls back and drives
    its engine backwards, which no combustion engine does (it stalls); the run says so (exit 3)
    and writes nothing."""
    for stem in ("EngineTC", "ATGearbox", "CVT", "Vehicle"):
        project_fmu(stem)
    scenario = tmp_path / "rollback.toml"
    scenario.write_text('duration = 5.0\ngrade = 0.49\n[throttle]\ntime = [0.0]\npercent = [0.0]\n')
    done = subprocess.run([sys.executable, os.path.join(ROOT, "cosim", "run.py"), "--transmission",
                           transmission, "--scenario", str(scenario), "--out", str(tmp_path / "out")],
                          capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 3, done.stderr
    assert "the engine turns backwards" in done.stderr
    assert not (tmp_path / "out").exists() or not os.listdir(tmp_path / "out")

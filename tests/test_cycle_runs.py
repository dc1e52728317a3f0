"""The drive cycles run on the co-simulated vehicles: the cycle driver keeps the EPA speed
tolerance on every cycle with both transmissions and both vehicle sets (every excursion one
where the throttle is full: the vehicle's power, not the driver, falls short), never presses
both pedals; fuel grows with payload and grade; scenarios with cycles, grade profiles and
payloads are read and refused as documented."""
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import FMU_DIR, ROOT, cycle_run_params, project_fmu

from cosim import cycles
from cosim import scenario as scenarios
from cosim.simulation import simulate

OPTIONS = {"fmu_dir": FMU_DIR, "step": 0.01, "order": "gauss-seidel"}


def needs_fmus():
    for stem in ("EngineTC", "ATGearbox", "CVT", "Vehicle"):
        project_fmu(stem)


def cycle_scenario(tmp_path, text, name="run"):
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return scenarios.load(str(path))


@pytest.mark.slow
@pytest.mark.parametrize("cycle,transmission,vehicle,lockup", cycle_run_params(
    (cycle, transmission, vehicle, None) for cycle in cycles.available()
    for transmission in ("at", "cvt") for vehicle in ("paper", "hmmwv")))
def test_the_driver_keeps_the_epa_tolerance(cycle_run, cycle, transmission, vehicle, lockup):
    """Each cycle run of make cycles with the vehicle set's own lock-up setting."""
    run = cycle_run(cycle, transmission, vehicle, lockup)
    assert run.checks["passed"], run.checks["failures"]
    result, figures = run.signals, run.cycle_figures
    # an excursion is only allowed below the trace at full throttle (40 CFR 86.115(c)): the
    # vehicle's power, not the driver, falls short there (the README lists where)
    assert figures["epa_violations"] == figures["epa_violations_power_limited"], \
        figures["epa_excursions"]
    assert not np.any((result["throttle"] > 0) & (result["brake"] > 0))
    schedule = cycles.load(cycle)
    assert result["x"][-1] == pytest.approx(schedule.distance, rel=0.01)
    # the fuel only grows, but while it is cut off the integrator may move its total by an
    # ulp or two (2e-16 kg seen on 1.8 kg): 1 ng bounds that round-off, not a real decrease
    assert np.all(np.diff(result["fuel_mass"]) >= -1e-12)


def short_udds(tmp_path, **extra):
    lines = "".join(f"{k} = {v}\n" for k, v in extra.items())
    return cycle_scenario(tmp_path, f"duration = 300.0\n{lines}[cycle]\nname = 'udds'\n",
                          name="short-" + "-".join(f"{k}{v}" for k, v in extra.items()))


@pytest.mark.slow
@pytest.mark.parametrize("transmission", ["at", "cvt"])
def test_fuel_grows_with_the_payload_and_the_grade(tmp_path, transmission):
    """The first 300 s of UDDS: heavier, or uphill, the same trace takes more work, so more
    fuel (an invariant of the physics, whatever the figures)."""
    needs_fmus()

    def fuel(sc):
        result = simulate(transmission, sc, **OPTIONS).signals
        return result["fuel_mass"][-1]
    by_payload = [fuel(short_udds(tmp_path, payload=p)) for p in (0.0, 600.0, 1200.0)]
    by_grade = [fuel(short_udds(tmp_path, grade=math.atan(g))) for g in (0.0, 0.02, 0.04)]
    assert by_payload[0] < by_payload[1] < by_payload[2]
    assert by_grade[0] < by_grade[1] < by_grade[2]


@pytest.mark.slow
def test_a_flat_grade_profile_is_the_constant_grade(tmp_path):
    """A grade profile read against the distance every step, where it is 3 % everywhere,
    gives the run of the constant 3 % grade to the last bit."""
    needs_fmus()
    constant = short_udds(tmp_path, grade=math.atan(0.03)).with_changes(duration=120.0)
    profile = cycle_scenario(tmp_path, "duration = 120.0\n[grade]\ndistance = [0.0, 10000.0]\n"
                             "percent = [3.0, 3.0]\n[cycle]\nname = 'udds'\n")
    a = simulate("at", constant, **OPTIONS).signals
    b = simulate("at", profile, **OPTIONS).signals
    for name in ("v", "fuel_mass", "throttle", "brake"):
        assert np.array_equal(a[name], b[name]), name


@pytest.mark.slow
def test_a_hill_on_the_way_costs_fuel_and_the_grade_follows_the_distance(tmp_path):
    needs_fmus()
    (tmp_path / "hill.csv").write_text("distance [m],grade [%]\n0,0\n300,0\n400,6\n700,6\n"
                                       "800,0\n5000,0\n")
    hill = cycle_scenario(tmp_path, "duration = 250.0\n[grade]\nfile = 'hill.csv'\n"
                          "[cycle]\nname = 'udds'\n")
    assert hill.grade_at(np.array([0.0, 350.0, 500.0, 900.0])) == pytest.approx(
        [0.0, math.atan(0.03), math.atan(0.06), 0.0])
    flat = hill.with_changes(grade_profile=None, grade=0.0)
    up = simulate("cvt", hill, **OPTIONS).signals
    level = simulate("cvt", flat, **OPTIONS).signals
    assert up["x"][-1] > 800.0                      # the run crossed the hill
    assert up["fuel_mass"][-1] > level["fuel_mass"][-1]


@pytest.mark.slow
def test_braking_energy_of_the_co_simulation_is_the_whole_vehicles(tmp_path):
    """The integral of the Vehicle FMU's P_brake against the whole-vehicle FMU's own E_brake
    on the same 200 s of UDDS: they differ by the coupling error only."""
    needs_fmus()
    project_fmu("VehicleAT")
    sc = short_udds(tmp_path).with_changes(duration=200.0)
    co = simulate("at", sc, **OPTIONS).cycle_figures
    mono = simulate("at-monolithic", sc, **OPTIONS).cycle_figures
    assert co["braking_energy_kJ"] > 100.0
    assert co["braking_energy_kJ"] == pytest.approx(mono["braking_energy_kJ"], rel=0.02)


@pytest.mark.parametrize("text,key,message", [
    ("[cycle]\nname = 'ftp75'\n", "'cycle.name'", "not a shipped cycle"),
    ("[cycle]\nname = 'udds'\nfile = 'x.csv'\n", "'cycle'", "exactly one"),
    ("[cycle]\nfile = 'missing.csv'\n", "'cycle'", "no such cycle file"),
    ("duration = 2000.0\n[cycle]\nname = 'udds'\n", "'duration'", "longer than the cycle udds"),
    ("payload = -5.0\n[cycle]\nname = 'udds'\n", "'payload'", "must not be negative"),
    ("payload = nan\n[cycle]\nname = 'udds'\n", "'payload'", "finite"),
    ("[cycle]\nname = 'udds'\n[controller]\nkp = 1.0\n", "'controller'", "only a [speed]"),
    ("duration = 5.0\n[speed]\ntime = [0.0]\nkmh = [10.0]\n[driver]\npreview = 1.0\n", "'driver'",
     "only a [cycle]"),
    ("[cycle]\nname = 'udds'\n[driver]\npreview = 0.0\n", "'driver.preview'", "positive"),
    ("[cycle]\nname = 'udds'\n[driver]\nhold_brake = 2.0\n", "'driver.hold_brake'", "outside"),
    ("[grade]\ndistance = [0.0, 10.0]\npercent = [1.0]\n[cycle]\nname = 'udds'\n",
     "'grade.percent'", "at least two"),
    ("[grade]\ndistance = [0.0, 10.0]\npercent = [1.0, 60.0]\n[cycle]\nname = 'udds'\n",
     "'grade'", "50 %"),
    ("[grade]\ndistance = [5.0, 10.0]\npercent = [1.0, 2.0]\n[cycle]\nname = 'udds'\n",
     "'grade.distance'", "must start at 0"),
    ("[grade]\nfile = 'missing.csv'\n[cycle]\nname = 'udds'\n", "'grade.file'", "no such grade"),
    ("[grade]\nslope = 3\n[cycle]\nname = 'udds'\n", "'grade.slope'", "unknown key"),
    ("duration = 5.0\n[speed]\ntime = [0.0]\nkmh = [10.0]\n[cycle]\nname = 'udds'\n",
     "'throttle/speed/cycle'", "exactly one"),
])
def test_a_bad_cycle_scenario_is_refused_naming_the_key(tmp_path, text, key, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(scenarios.ScenarioError) as info:
        scenarios.load(str(path))
    assert str(info.value).startswith(f"{path}: {key}: ")
    assert message in str(info.value)


def test_a_users_cycle_file_and_a_bad_line_in_it(tmp_path):
    (tmp_path / "mine.csv").write_text("time [s],speed [km/h]\n0,0\n10,36\n20,0\n")
    sc = cycle_scenario(tmp_path, "[cycle]\nfile = 'mine.csv'\n")
    assert sc.driven and sc.duration == 20.0 and sc.target_kmh(5.0) == pytest.approx(18.0)
    (tmp_path / "broken.csv").write_text("time [s],speed [km/h]\n0,0\n10,36\n5,0\n")
    with pytest.raises(scenarios.ScenarioError, match=r"broken\.csv:4: time 5 s does not increase"):
        cycle_scenario(tmp_path, "[cycle]\nfile = 'broken.csv'\n")


@pytest.mark.slow
def test_compare_on_a_users_cycle_writes_the_cycle_table_and_plot(tmp_path):
    needs_fmus()
    (tmp_path / "mine.csv").write_text("# a short trip\ntime [s],speed [km/h]\n0,0\n5,0\n20,45\n"
                                       "40,45\n55,0\n60,0\n")
    scenario = tmp_path / "trip.toml"
    scenario.write_text("description = 'a short trip'\n[cycle]\nfile = 'mine.csv'\n")
    run = subprocess.run([sys.executable, os.path.join(ROOT, "cosim", "run.py"), "--compare",
                          "--scenario", str(scenario), "--vehicle", "hmmwv", "--out",
                          str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    folder = tmp_path / "out" / "trip-hmmwv-comparison"
    table = (folder / "trip-hmmwv-comparison.md").read_text()
    for row in ("fuel per distance", "US mpg", "CO2", "braking energy", "EPA tolerance",
                "J2951 inertial work rating IWR", "time in lock-up"):
        assert row in table
    assert (folder / "trip-hmmwv-comparison.png").stat().st_size > 20000
    assert {"trip-hmmwv-at.csv", "trip-hmmwv-cvt.csv"} <= set(os.listdir(folder))

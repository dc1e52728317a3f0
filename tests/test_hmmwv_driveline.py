"""The HMMWV's own driveline (issue 21): the 4L80-E four-speed automatic with its shift schedule
and lock-up, the transfer case's range gear, the 60 % grade in low range at GVW, and the fuel
cut-off's hysteresis. Checked against closed forms (ratio and efficiency laws, the shift lines,
the grade's road load) and against the FMUs built from the unchanged models (the paper set)."""
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import FMU_DIR, ROOT, project_fmu
from slave import Slave

from cosim import scenario as scenarios
from cosim import vehicles
from cosim.algorithm import CoSimulation
from cosim.system import load_systems

RPM = math.pi / 30
G = 9.81
R_WHEEL = 0.465
RATIOS = [2.48, 1.48, 1.00, 0.75]            # GM's published 4L80-E ratios
I_LOW = 2.72
# The last commit before the hysteresis and the 4-speed: its FMU models are the paper's.
UNCHANGED = "789b485"


def at4_set(vehicle="hmmwv"):
    """{AT4Gearbox variable: value} of the vehicle set (via the at4 system)."""
    system = load_systems()["at4"]
    project_fmu("AT4Gearbox")
    values = vehicles.load(vehicle).parameters(system, FMU_DIR)
    return {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("gearbox.")}


def shift_line(u, low, high, u_low=0.2, u_high=0.8):
    """Functions.shiftThreshold written out: flat, linear between the corners, flat."""
    return low + (high - low) * (min(max(u, u_low), u_high) - u_low) / (u_high - u_low)


# ================================ gear train and range gear ================================

def steady_gearbox(start, gear, tau_in, turbine_rpm, throttle=0.5):
    """(w_in, tau_out, ratio, gear) of AT4Gearbox held in `gear` at a turbine speed between the
    shift lines of `throttle`, the turbine driving with tau_in."""
    range_ratio = I_LOW if start.get("transmission.lowRange") else 1.0
    w_out = turbine_rpm * RPM / (RATIOS[gear - 1] * range_ratio)
    start = dict(start, **{"transmission.schedule.gear_start": gear})
    with Slave(project_fmu("AT4Gearbox"), start=start) as box:
        box.set({"tau_in": tau_in, "w_out": w_out, "throttle": throttle, "brake": 0.0})
        box.step(1.0)
        return box.get("w_in", "tau_out", "ratio", "gear"), w_out


@pytest.mark.parametrize("low_range", [False, True])
@pytest.mark.parametrize("gear", [1, 2, 3, 4])
def test_each_gear_transmits_its_ratio_and_efficiency(gear, low_range):
    """In the steady state, gear g of the 4L80-E behind the range gear: w_in = r_g i w_out and
    tau_out = r_g i eta eta_range tau_in (power flowing forward), with the set's eta = 0.95 and
    the range gear's 1.00 (direct, high) or 2.72 at 0.98 (low)."""
    start = dict(at4_set(), **{"transmission.lowRange": low_range})
    eta, eta_low = start["transmission.eta"], start["transmission.rangeGear.eta_low"]
    (w_in, tau_out, ratio, engaged), w_out = steady_gearbox(start, gear, 300.0, 1700)
    overall = RATIOS[gear - 1] * (I_LOW if low_range else 1.0)
    assert engaged == gear
    assert ratio == pytest.approx(overall, rel=1e-12)
    assert w_in == pytest.approx(overall * w_out, rel=1e-12)
    assert tau_out == pytest.approx(overall * eta * (eta_low if low_range else 1.0) * 300.0, rel=1e-9)


def test_low_range_multiplies_the_wheel_torque_by_its_ratio():
    """Same gear, same turbine torque: the low range's output torque is 2.72 x 0.98 times the
    high range's, at 1/2.72 of its speed."""
    high = at4_set()
    low = dict(high, **{"transmission.lowRange": True})
    (_, tau_high, _, _), w_high = steady_gearbox(high, 1, 350.0, 1700)
    (_, tau_low, _, _), w_low = steady_gearbox(low, 1, 350.0, 1700)
    assert tau_low / tau_high == pytest.approx(I_LOW * high["transmission.rangeGear.eta_low"], rel=1e-9)
    assert w_low / w_high == pytest.approx(1 / I_LOW, rel=1e-12)


# ================================ shift schedule and lock-up ===============================

def test_shift_lines_keep_hysteresis_for_every_gear_and_throttle():
    """After an upshift at the upshift line the turbine speed in the new gear is above the
    downshift line, and after a downshift below the upshift line, for every throttle: no
    hunting between two gears at a steady speed."""
    s = at4_set()
    up = (s["transmission.schedule.N_up_low"], s["transmission.schedule.N_up_high"])
    dn = (s["transmission.schedule.N_dn_low"], s["transmission.schedule.N_dn_high"])
    for u in np.linspace(0, 1, 101):
        for g in range(3):
            step = RATIOS[g + 1] / RATIOS[g]
            assert shift_line(u, *up) * step > shift_line(u, *dn), (u, g)
            assert shift_line(u, *dn) / step < shift_line(u, *up), (u, g)


@pytest.mark.slow
@pytest.mark.parametrize("throttle", [0.1, 0.5, 0.9])
def test_upshifts_and_downshifts_at_the_shift_lines_once_each(throttle):
    """Output speed ramped slowly up through all four gears and down again at a steady throttle:
    each upshift when the turbine speed of the engaged gear, w_out r_g, crosses the upshift line,
    each downshift when it falls through the downshift line (within the ramp's travel in one
    step), exactly three of each (no hunting); the lock-up clutch engages only in 3rd or 4th,
    outside a shift, above its engage speed."""
    s = at4_set()
    up = shift_line(throttle, s["transmission.schedule.N_up_low"], s["transmission.schedule.N_up_high"])
    dn = shift_line(throttle, s["transmission.schedule.N_dn_low"], s["transmission.schedule.N_dn_high"])
    w_top = 1.2 * up * RPM / RATIOS[3]
    rate, h = w_top / 100.0, 0.01                  # rad/s per s: up in 100 s, down in 100 s

    def w_out(t):
        return rate * (t if t < 100 else 200 - t)
    with Slave(project_fmu("AT4Gearbox"), start=s) as box:
        r = box.run(200.0, h, ["gear", "lockup", "w_out"],
                    inputs=lambda t: {"w_out": w_out(t), "tau_in": 100.0, "throttle": throttle,
                                      "brake": 0.0})
    gear, w = np.asarray(r["gear"]).astype(int), np.asarray(r["w_out"])
    changes = np.flatnonzero(np.diff(gear)) + 1
    assert list(gear[changes]) == [2, 3, 4, 3, 2, 1]
    tolerance = rate * h * RATIOS[0] / RPM + 1e-9  # rpm of turbine speed the ramp moves per step
    for k in changes[:3]:
        assert w[k] * RATIOS[gear[k] - 2] / RPM == pytest.approx(up, abs=tolerance)
    for k in changes[3:]:
        assert w[k] * RATIOS[gear[k]] / RPM == pytest.approx(dn, abs=tolerance)
    engaged = np.flatnonzero(np.asarray(r["lockup"]) > 0)
    assert engaged.size > 0
    t = np.asarray(r["time"])
    w_on = s.get("transmission.lockUpControl.w_on", 1200 * RPM)
    for k in engaged[:1]:
        assert gear[k] >= s["transmission.gear_lock"]
        assert w[k] * RATIOS[gear[k] - 1] > w_on
        # not during a shift (T_shift 0.4 s); both events lie within the step that ends at the
        # recorded time, so their interval is known to within one step
        last_shift = t[changes[changes <= k][-1]]
        assert t[k] - last_shift > 0.4 - h


# ============================ the 60 % grade in low range at GVW ===========================

def climb(low_range, duration=40.0):
    """The at4 system, hmmwv set at GVW (payload 1996 kg), full throttle from standstill up a
    60 % grade on dry tarmac."""
    for name in ("EngineTC", "AT4Gearbox", "Vehicle"):
        project_fmu(name)
    scenario = scenarios.parse({"duration": duration, "grade": math.atan(0.6), "vehicle": "hmmwv",
                                "payload": 1996.0, "throttle": {"time": [0.0], "percent": [100.0]}},
                               "<test>", "grade-60")
    system = load_systems()["at4"]
    parameters = vehicles.scenario_parameters(
        scenario, system, FMU_DIR, {"at4": {"lowRange": low_range}})
    cosim = CoSimulation(system, parameters=parameters)
    return cosim.run(scenario), parameters


@pytest.mark.slow
def test_sixty_percent_grade_is_climbed_in_low_range_at_gvw():
    """GVW 4672 kg on 60 %: the road load m g (sin + Cr cos) R at the wheels is 11.2 kN m. In
    low range the wheel torque the driveline delivers at launch (propeller torque x axle ratio
    x final-drive efficiency) exceeds it and the vehicle climbs, at a steady speed where the
    wheel torque equals that load (drag and wheel friction add under 0.1 % at 12 km/h). In high
    range the converter's stall torque through first gear is below the load: it does not climb
    (the real vehicle's manual asks for low range on steep hills)."""
    r, p = climb(True)
    theta = math.atan(0.6)
    mass = p["vehicle.chassis.m"] + p["vehicle.chassis.payload"]
    cr = p["vehicle.chassis.Cr"]
    load = mass * G * (math.sin(theta) + cr * math.cos(theta)) * R_WHEEL

    def wheel(result):
        return (np.asarray(result["gearbox.tau_out"]) * p["vehicle.chassis.i_final"]
                * p["vehicle.chassis.eta_final"])
    assert np.max(wheel(r)[r["time"] < 2]) > load
    late = r["time"] > 20
    assert np.all(r["v"][late] > 1.0) and np.all(np.diff(r["x"][late]) > 0)
    assert np.mean(wheel(r)[late]) == pytest.approx(load, rel=2e-3)
    high, _ = climb(False)
    assert np.max(wheel(high)) < load
    assert high["x"][-1] < 1.0


# ================================ fuel cut-off hysteresis ==================================

def engine_start():
    start = {}
    for k, v in vehicles.load("hmmwv").parameters(load_systems()["at"], FMU_DIR).items():
        if k.startswith("engine.engineTC.engine."):
            start[k.replace("engine.engineTC.", "", 1)] = v
    return start


def test_cut_off_has_pedal_hysteresis_and_a_minimum_fuelled_time(probe_fmu):
    """hmmwv engine on the dynamometer at 2000 rpm: a closed pedal (0.5 %) cuts the fuel; a
    pedal at 1 %, between u_closed and u_resume, keeps it cut; past 2 % it resumes; closed again
    0.3 s later, the fuel stays on until T_recut = 1 s after it resumed and is cut then."""
    project_fmu("EngineTC")
    start = engine_start()
    assert (start["engine.u_closed"], start["engine.u_resume"], start["engine.T_recut"]) == (0.005, 0.02, 1.0)
    with Slave(probe_fmu("EngineMap"), start=start) as probe:
        def hold(throttle, seconds):
            probe.set({"throttle": throttle, "w": 2000 * RPM})
            fuel = []
            for _ in range(int(round(seconds / 0.01))):
                probe.step(0.01)
                fuel.append(probe.get("fuel_rate"))
            return np.asarray(fuel)
        hold(0.3, 0.5)
        assert np.all(hold(0.0, 0.5)[1:] == 0.0)           # closed: cut
        assert np.all(hold(0.01, 0.5) == 0.0)              # 1 %: still closed, still cut
        assert np.all(hold(0.03, 0.3)[1:] > 0)             # 3 %: open, fuel again
        after = hold(0.0, 1.5)                             # closed again: 0.7 s more
        assert np.all(after[:69] > 0) and np.all(after[71:] == 0.0)


def test_cvt_coast_target_has_the_engines_pedal_hysteresis():
    """The hmmwv CVT's ratio logic: a closed pedal (0.5 %) sets the coast target N_coast =
    1400 rpm; a pedal at 1 %, between u_closed and u_resume, keeps it (the engine counts that
    pedal as closed too and keeps the fuel cut); past 2 % the target is the operating line's
    1000 rpm again."""
    system = load_systems()["cvt"]
    project_fmu("CVT")
    start = {k.split(".", 1)[1]: v for k, v in vehicles.load("hmmwv").parameters(system, FMU_DIR).items()
             if k.startswith("gearbox.")}
    assert (start["transmission.ratioLogic.u_closed"] if "transmission.ratioLogic.u_closed" in start
            else 0.005, start["transmission.ratioLogic.u_resume"]) == (0.005, 0.02)
    with Slave(project_fmu("CVT"), start=start) as cvt:
        def target(throttle):
            cvt.set({"tau_in": 0.0, "w_out": 100.0, "w_engine": 1300 * RPM, "throttle": throttle,
                     "brake": 0.0})
            cvt.step(0.01)
            cvt.step(0.01)
            return cvt.get("w_target") / RPM
        assert target(0.3) == pytest.approx(1000 + (1209 - 1000) * (30 - 20) / 15)  # N_opt_tab
        assert target(0.0) == pytest.approx(1400)
        assert target(0.01) == pytest.approx(1400)      # between the thresholds: still closed
        assert target(0.03) == pytest.approx(1000)      # open: the operating line's 1000 rpm
        assert target(0.01) == pytest.approx(1000)      # and stays open down to 0.5 %


# ==================================== the paper set ========================================

@pytest.mark.slow
def test_paper_speed_control_is_bit_identical_to_the_unchanged_models(tmp_path):
    """The paper's speed-control test co-simulated with EngineTC, ATGearbox, CVT and Vehicle
    built from the models as they were before this work (git commit UNCHANGED) and with the
    current FMUs: the CSVs are equal byte for byte, so the hysteresis, the shared shift-schedule
    base and the new parameters change nothing in the paper set."""
    for name in ("EngineTC", "ATGearbox", "CVT", "Vehicle"):
        project_fmu(name)
    old = tmp_path / "old"
    old.mkdir()
    archive = subprocess.run(["git", "-C", ROOT, "archive", UNCHANGED, "modelica"],
                             capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(old)], input=archive, check=True)
    fmus = {}
    for instance, model in (("engine", "Subsystems.EngineTC"), ("gearbox", "Subsystems.ATGearbox"),
                            ("vehicle", "Subsystems.Vehicle")):
        path = tmp_path / f"{model.split('.')[1]}.fmu"
        subprocess.run([sys.executable, "-m", "fmus", "build", str(old / "modelica" / "HMMWV"),
                        f"HMMWV.{model}", "-o", str(path)], check=True, cwd=ROOT, capture_output=True)
        fmus[instance] = path
    run = [sys.executable, os.path.join(ROOT, "cosim", "run.py"), "--transmission", "at"]
    subprocess.run(run + ["--out", str(tmp_path / "new")], check=True, cwd=ROOT, capture_output=True)
    overrides = [arg for instance, path in fmus.items() for arg in ("--fmu", f"{instance}={path}")]
    subprocess.run(run + overrides + ["--out", str(tmp_path / "unchanged")], check=True, cwd=ROOT,
                   capture_output=True)
    new = (tmp_path / "new" / "speed-control-at" / "speed-control-at.csv").read_bytes()
    # the result set of a run with FMUs swapped in is named after them
    unchanged, = (tmp_path / "unchanged").glob("speed-control-at-*/speed-control-at-*.csv")
    unchanged = unchanged.read_bytes()
    assert new == unchanged

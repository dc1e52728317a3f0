"""The vehicle for real duty (issue 8): service brakes, overrun fuel cut-off, governor, lock-up
clutch, the CVT's strategy and losses, the vehicle parameter sets, the brake channel of the
speed controller, and the energy audit with brake and clutch dissipation. Checked against closed
forms (sliding friction, kinematics, the Willans line, the efficiency law) and invariants, on the
project FMUs with the `paper` and `hmmwv` sets applied as start values."""
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import FMU_DIR, ROOT, project_fmu, simulate_logged
from slave import Slave

from cosim import scenario as scenarios
from cosim import vehicles
from cosim.algorithm import CoSimulation
from cosim.system import load_systems

RPM = math.pi / 30
G = 9.81
R_WHEEL = 0.465
SURFACES = {"dry": "dry_tarmac", "wet": "wet_tarmac", "snow": "snow", "ice": "ice"}


def set_values(stem, vehicle):
    """{variable: value} of the vehicle set for build/fmus/<stem>.fmu (via systems.toml)."""
    project_fmu(stem)
    for system in load_systems().values():
        for instance, s in system.instances:
            if s == stem:
                values = vehicles.load(vehicle).parameters(system, FMU_DIR)
                return {k.split(".", 1)[1]: v for k, v in values.items()
                        if k.startswith(instance + ".")}
    raise KeyError(stem)


def magic_formula(lam, k):
    k0, k1, k2, k3 = k
    return k2 * np.sin(k1 * np.arctan(k0 * lam - k3 * (k0 * lam - np.arctan(k0 * lam))))


# ===================================== service brakes ======================================

@pytest.mark.parametrize("surface", list(SURFACES))
@pytest.mark.parametrize("vehicle", ["paper", "hmmwv"])
def test_full_brake_from_90_kmh(paper_tables, surface, vehicle):
    """Full pedal from 90 km/h, no drive torque: the capacity exceeds the tyres', so both axles
    lock (slip 1) and the vehicle slides. Its deceleration never exceeds k2 g plus the road load,
    equals the sliding friction mu(1) g of (7) plus road load once locked (with both axles locked
    the load transfer does not matter: mu(1) (Fz_f + Fz_r) = mu(1) m g), and the stopping
    distance is v^2/(2 a) of the simulated deceleration, integrated over the speed (on dry
    tarmac, where it is nearly constant, v0^2/(2 a_mean))."""
    start = set_values("Vehicle", vehicle)
    start.update({"brake": 1.0, "tau_prop": 0.0, "chassis.v_start": 25.0,
                  "surface": list(SURFACES).index(surface) + 1})
    k = paper_tables["table1_pacejka"][SURFACES[surface]]
    m = start["chassis.m"] + start["chassis.payload"]
    with Slave(project_fmu("Vehicle"), start=start) as car:
        r = car.run(40.0, 0.01, ["v", "a", "x", "slip_front", "slip_rear",
                                 "chassis.body.F_aero", "chassis.body.F_roll"])
    moving = r["v"] > 0.5
    road = (r["chassis.body.F_aero"] + r["chassis.body.F_roll"]) / m
    assert np.all(-r["a"][moving] <= k[2] * G + road[moving] + 1e-6)
    locked = moving & (r["slip_front"] > 0.999) & (r["slip_rear"] > 0.999)
    assert locked.sum() > 0.8 * moving.sum()          # locked for most of the stop
    sliding = magic_formula(1.0, k) * G + road
    assert np.allclose(-r["a"][locked], sliding[locked], rtol=2e-3)
    stop = np.argmax(r["v"] < 1e-3)
    assert stop > 0, "did not stop"
    distance = r["x"][stop]
    # v^2/(2 a) of the simulated deceleration, summed over the speed: d = integral v dv / a(v)
    v, a = r["v"][1:stop + 1], -r["a"][1:stop + 1]       # (a = 0 before the first step)
    expected = -np.trapezoid(v / a, v) + (r["x"][1] - r["x"][0])
    assert distance == pytest.approx(expected, rel=5e-3)
    if surface == "dry":   # nearly constant deceleration: d = v0^2/(2 a_mean)
        assert distance == pytest.approx(25.0 ** 2 / (2 * 25.0 / r["time"][stop]), rel=0.02)


def test_braked_vehicle_holds_on_a_30_percent_grade():
    """hmmwv set, full pedal at rest on a 30 % grade (dry): the regularised friction laws of
    brake and tyre let it creep by less than 1 mm/s, and it moves less than 5 mm in 8 s."""
    start = set_values("Vehicle", "hmmwv")
    start.update({"grade": math.atan(0.3), "brake": 1.0, "tau_prop": 0.0})
    with Slave(project_fmu("Vehicle"), start=start) as car:
        r = car.run(10.0, 0.01, ["v", "x"])
    late = r["time"] >= 2.0
    assert np.max(np.abs(r["v"][late])) < 1e-3
    assert abs(r["x"][-1] - r["x"][200]) < 5e-3
    # without the brake the same vehicle rolls away
    start["brake"] = 0.0
    with Slave(project_fmu("Vehicle"), start=start) as car:
        assert car.run(3.0, 0.01, ["v"])["v"][-1] < -1.0



# The work counters the FMUs log at the end of every fmi2DoStep (fmus/runtime/cosimulation.c).
WORK = re.compile(r"(\d+) steps, (\d+) rejected, (\d+) evaluations")


def test_vehicle_held_on_a_grade_against_the_drive_torque_is_at_rest_in_few_steps():
    """hmmwv set with 500 kg on 3 %, the cycle driver's hold brake (0.3) against the 100 N m the
    AT passes from the idling engine in first gear (98.8 N m in the UDDS run): the front axle's
    equilibrium is at w = 0, where the final drive's loss changes direction. With a loss law
    that jumped there by tau i (1/eta - eta), 36 N m at the axle, the axle chattered across 0
    (|a| up to 3e-3 m/s2) and Rosenbrock23 took about 10 700 steps per 10 ms resolving it;
    with the regularised direction (Mechanics.PartialGear) the vehicle is at rest (a = 0) in
    about one step per communication step. The torques balance at the wheels: what the brakes
    hold (T_max b tanh(w/w_reg) per axle) plus the grade and road load and the wheel friction
    is the drive torque, which lies between the forward and overrun laws of the final drives,
    tau i eta and tau i / eta; neither final drive makes power."""
    values = set_values("Vehicle", "hmmwv")
    tau, theta, brake, payload = 100.0, math.atan(0.03), 0.3, 500.0
    start = dict(values, tau_prop=tau, grade=theta, brake=brake)
    start["chassis.payload"] = payload
    result, log = simulate_logged(project_fmu("Vehicle"), fmi_type="CoSimulation",
                                  stop_time=10.0, output_interval=0.01, start_values=start,
                                  output=["v", "a", "w_front", "w_rear",
                                          "chassis.finalDriveFront.P_loss",
                                          "chassis.finalDriveRear.P_loss"], debug_logging=True)
    assert result is not None, log[-2000:]
    steps = int(WORK.findall(log)[-1][0])
    assert steps < 3 * 1000, f"{steps} integrator steps in 1000 communication steps"
    late = result["time"] >= 1.0
    assert np.max(np.abs(result["a"][late])) < 1e-9
    v, w_f, w_r = (result[name][-1] for name in ("v", "w_front", "w_rear"))
    assert max(abs(v), abs(w_f * R_WHEEL), abs(w_r * R_WHEEL)) < 1e-4      # held: < 0.1 mm/s

    m = values["chassis.m"] + payload
    t_brake, front, w_reg = values["chassis.T_brake_max"], values["chassis.brake_front"], 2e-3
    held = (front * t_brake * brake * math.tanh(w_f / w_reg)
            + (1 - front) * t_brake * brake * math.tanh(w_r / w_reg))
    road = (m * G * math.sin(theta)
            + m * G * (values["chassis.Cr"] + values["chassis.Cr_v2"] * v ** 2)
            * math.cos(theta) * math.tanh(v / 0.1)
            + 0.5 * 1.23 * values["chassis.A"] * values["chassis.Cd"] * v * abs(v))
    friction = 2 * 0.10 * (w_f + w_r)
    drive = held + R_WHEEL * road + friction
    i, eta = values["chassis.i_final"], values["chassis.eta_final"]
    assert tau * i * eta - 1e-6 <= drive <= tau * i / eta + 1e-6
    assert held > 0                                    # the brakes hold it back from rolling
    for gear in ("Front", "Rear"):
        assert np.all(result[f"chassis.finalDrive{gear}.P_loss"] >= 0)

def speed_control(transmission, vehicle, grade, duration, kmh, brake=True):
    scenario = scenarios.parse({"duration": duration, "grade": grade, "vehicle": vehicle,
                                "speed": {"time": [0.0], "kmh": [kmh]},
                                "controller": {"brake": brake}}, "<test>", "downhill")
    system = load_systems()[transmission]
    parameters = vehicles.load(vehicle).parameters(system, FMU_DIR)
    return CoSimulation(system, parameters=parameters).run(scenario)


@pytest.mark.slow
@pytest.mark.parametrize("transmission", ["at", "cvt"])
@pytest.mark.parametrize("vehicle", ["paper", "hmmwv"])
def test_downhill_10_percent_at_60_kmh_is_held_with_the_brake(transmission, vehicle):
    """Target 60 km/h down a 10 % grade: with the controller's brake channel the speed settles
    within 1 km/h of the target and the brake does the work (throttle closed). Without it the
    vehicle runs away."""
    for name in ("EngineTC", "ATGearbox", "CVT", "Vehicle"):
        project_fmu(name)
    grade = -math.atan(0.1)
    r = speed_control(transmission, vehicle, grade, 80.0, 60.0)
    late = r["time"] > 50.0
    assert np.max(np.abs(r["v"][late] * 3.6 - 60.0)) < 1.0
    assert np.mean(r["brake"][late]) > 0.5 and np.max(r["throttle"][late]) < 1e-9
    assert np.all((r["brake"] == 0) | (r["throttle"] == 0))    # never both
    assert np.all(np.diff(r["fuel_mass"]) >= 0)
    free = speed_control(transmission, vehicle, grade, 80.0, 60.0, brake=False)
    assert free["v"][-1] * 3.6 > 80.0


# ========================================== engine =========================================

def engine_point(probe, start, throttle, rpm, hold=0.3):
    probe.set({"throttle": throttle, "w": rpm * RPM})
    probe.step(hold)
    return probe.get("tau", "fuel_rate")


def test_overrun_cut_off_and_resume(probe_fmu):
    """hmmwv engine on the dynamometer, pedal closed from 2000 rpm: no fuel while the speed is
    above the resume speed (1000 rpm), the full motoring torque as brake torque; fuel again
    below it (the pedal is a torque demand, so a fuelled engine at closed pedal gives 0 N m), and
    cut again above the cut-in speed once the fuel has been on for the set's T_recut, after this
    resume the speed made as after one the pedal makes (without that dwell the converter pulls
    the fuelled engine back above N_cut within 0.1-0.2 s: docs/hmmwv.md)."""
    start = {k: v for k, v in set_values("EngineTC", "hmmwv").items()}
    start = {k.replace("engineTC.", "", 1): v for k, v in start.items() if k.startswith("engineTC.engine.")}
    c = [start["engine.c_fr0"], start["engine.c_fr1"], start["engine.c_fr2"]]
    with Slave(probe_fmu("EngineMap"), start=start) as probe:
        engine_point(probe, start, 0.3, 2000)                     # driving
        for rpm in (2000, 1600, 1200, 1050):
            tau, fuel = engine_point(probe, start, 0.0, rpm)
            assert fuel == 0.0, rpm
            friction = c[0] + c[1] * rpm / 1000 + c[2] * (rpm / 1000) ** 2
            assert tau == pytest.approx(-friction * math.tanh(rpm * RPM), rel=1e-9)
        tau, fuel = engine_point(probe, start, 0.0, 950)          # below the resume speed
        assert fuel > 0 and abs(tau) < 1e-9
        tau, fuel = engine_point(probe, start, 0.0, 1100)         # between resume and cut-in
        assert fuel > 0                                           # speeds: still fuelled
        tau, fuel = engine_point(probe, start, 0.0, 2000, hold=0.2)   # past N_cut again, pedal
        assert fuel > 0         # closed, 0.8 s after the resume the speed made: still fuelled
        tau, fuel = engine_point(probe, start, 0.0, 2000, hold=1.0)
        assert fuel == 0.0      # cut again, once T_recut (1 s) has passed since the resume


def test_full_load_governor_caps_the_speed(probe_fmu):
    """hmmwv engine at full pedal: the published torque up to rated speed (3400 rpm), then the
    governor's linear cut to no fuel at 3600 rpm, beyond which only the motoring torque acts."""
    start = {k.replace("engineTC.", "", 1): v for k, v in set_values("EngineTC", "hmmwv").items()
             if k.startswith("engineTC.engine.")}
    with Slave(probe_fmu("EngineMap"), start=start) as probe:
        assert engine_point(probe, start, 1.0, 1700)[0] == pytest.approx(393.0, rel=1e-9)
        assert engine_point(probe, start, 1.0, 3400)[0] == pytest.approx(335.0, rel=1e-9)
        tau, fuel = engine_point(probe, start, 1.0, 3650)
        assert tau < 0 and fuel == 0.0
        rpm = np.arange(3400, 3601, 20)
        torques = [engine_point(probe, start, 1.0, n)[0] for n in rpm]
        assert np.all(np.diff(torques) < 0)


def test_part_load_bsfc_of_the_hmmwv_map_is_an_idi_diesels(probe_fmu):
    """BSFC of the hmmwv fuel map against the band of naturally aspirated IDI diesels (Heywood
    1988, ch. 15: best about 240-270 g/kWh near peak torque, 300-450 g/kWh at a quarter load in
    the middle of the speed range, 1400-2000 rpm here). At 2400 rpm and a quarter load the map
    gives 482 g/kWh, above that band: the Millington-Hartles friction (a DI correlation) grows
    with speed; stated in the README, not hidden. The best point is the peak-torque point."""
    start = {k.replace("engineTC.", "", 1): v for k, v in set_values("EngineTC", "hmmwv").items()
             if k.startswith("engineTC.engine.")}
    bsfc = {}
    with Slave(probe_fmu("EngineMap"), start=start) as probe:
        for rpm in (1400, 1700, 2000, 2400):
            for load in (0.25, 0.5, 1.0):
                tau, fuel = engine_point(probe, start, load, rpm)
                bsfc[rpm, load] = fuel / (tau * rpm * RPM) * 3.6e9
    assert 240 <= bsfc[1700, 1.0] <= 270
    assert min(bsfc.values()) == bsfc[1700, 1.0] or min(bsfc.values()) >= 240
    for rpm in (1400, 1700, 2000):
        assert 300 <= bsfc[rpm, 0.25] <= 450, (rpm, bsfc[rpm, 0.25])
    for rpm in (1400, 1700, 2000, 2400):
        assert bsfc[rpm, 0.25] > bsfc[rpm, 0.5] > bsfc[rpm, 1.0]


# ================================ lock-up clutch, CVT strategy =============================

def steady(stem, vehicle, throttle, changes=None, stop=150.0):
    start = set_values(stem, vehicle)
    start.update(changes or {})
    start["throttle"] = throttle
    names = ["v", "w_engine", "w_turbine", "tau_engine", "lockup", "E_engine", "E_converter",
             "E_clutch", "fuel_mass", "ratio"] + (["w_target"] if stem == "VehicleCVT" else [])
    with Slave(project_fmu(stem), start=start) as car:
        return car.run(stop, 0.1, names)


@pytest.mark.slow
def test_at_lock_up_removes_converter_slip_and_loss():
    """hmmwv AT at a steady 30 % throttle in a high gear: locked up, the speed ratio is 1 within
    1e-3 and the converter (fluid and clutch) dissipates under 0.5 % of the engine power; with
    lock-up off the same run loses several per cent in the fluid."""
    locked = steady("VehicleAT", "hmmwv", 0.3)
    open_ = steady("VehicleAT", "hmmwv", 0.3, {"transmission.lockUpControl.lockUp": False})
    late = locked["time"] > 120
    assert np.all(locked["lockup"][late] == 1.0)
    assert np.max(np.abs(locked["w_turbine"][late] / locked["w_engine"][late] - 1)) < 1e-3

    def share(r, *terms):
        span = r["E_engine"][-1] - r["E_engine"][1200]
        return sum(r[t][-1] - r[t][1200] for t in terms) / span
    assert share(locked, "E_converter", "E_clutch") < 0.005
    assert share(open_, "E_converter") > 0.02
    assert np.all(open_["lockup"] == 0.0)


@pytest.mark.slow
def test_cvt_engine_speed_follows_the_ool_target():
    """hmmwv CVT at constant part throttle (below the power mode): once the ratio is free and
    the clutch locked, the engine speed is within 2 % of the strategy's target."""
    r = steady("VehicleCVT", "hmmwv", 0.5, stop=120.0)
    late = (r["time"] > 60) & (r["ratio"] > 0.62) & (r["ratio"] < 3.09)
    assert late.sum() > 100
    target = r["w_target"][late]
    assert np.max(np.abs(r["w_engine"][late] - target) / target) < 0.02
    assert target[0] == pytest.approx(1622 * RPM, rel=1e-9)        # hmmwv OOL at 50 %


def test_cvt_power_mode_reaches_rated_speed_at_full_throttle():
    """Full throttle with the power mode: the target is the rated speed (3400 rpm), and the
    engine runs there within 3 % while the ratio is free."""
    r = steady("VehicleCVT", "hmmwv", 1.0, stop=40.0)
    assert np.all(r["w_target"] == pytest.approx(3400 * RPM, rel=1e-12))
    free = (r["time"] > 5) & (r["ratio"] > 0.62) & (r["ratio"] < 3.09)
    assert free.sum() > 50
    assert np.max(np.abs(r["w_engine"][free] / (3400 * RPM) - 1)) < 0.03


@pytest.mark.parametrize("ratio", [0.8, 1.0, 1.6, 2.5])
def test_variator_efficiency_is_its_law_and_within_its_bounds(ratio):
    """CVT FMU with the hmmwv variator: output power / input power = (eta - k ln(r)^2) (1 -
    T_drag/T_in) (the drag slides at these speeds), between 0.97 (its peak) and 0.92 - drag."""
    start = set_values("CVT", "hmmwv")
    w_out = 2426 * RPM / ratio
    start.update({"throttle": 1.0, "w_out": w_out, "transmission.ratio_start": ratio,
                  "transmission.ratioLogic.powerMode": False,
                  "transmission.ratioLogic.N_opt_tab[10]": 2426.0})
    for tau_in in (30.0, 150.0, 400.0):
        start["tau_in"] = tau_in
        with Slave(project_fmu("CVT"), start=start) as cvt:
            cvt.step(0.5)
            tau_out, w_in, r = cvt.get("tau_out", "w_in", "ratio")
        efficiency = tau_out * w_out / (tau_in * w_in)
        law = (0.97 - 0.04 * math.log(r) ** 2) * (1 - 1.5 * math.tanh(w_in) / tau_in)
        assert efficiency == pytest.approx(law, rel=1e-9)
        assert 0.92 * (1 - 1.5 / tau_in) - 1e-9 <= efficiency <= 0.97


# ============================ accessories, rolling resistance, range ========================

def accessory_start(**changes):
    """Start values of the AccessoryDrive probe: the hmmwv set's accessories, with `changes`."""
    start = {k.replace("engineTC.", "", 1): v for k, v in set_values("EngineTC", "hmmwv").items()
             if k.startswith("engineTC.accessories.")}
    start.update({f"accessories.{k}": v for k, v in changes.items()})
    return start


@pytest.mark.parametrize("engagement,s_on,s_off", [(0.0, 1.0, 0.0), (1.0, 1.0, 0.0),
                                                   (1.0, 0.95, 0.3), (0.0, 0.95, 0.3),
                                                   (0.5, 0.95, 0.3)])
def test_accessory_power_is_the_fan_law_plus_alternator_and_pump(probe_fmu, engagement, s_on,
                                                                  s_off):
    """hmmwv accessories on a motoring dynamometer, on/off and viscous fan drives: the power the
    crankshaft gives is the fan law of SAE J1342, K N_o^3 + K N_o^2 (N_i - N_o) with the fan
    speed N_o = s N_i and K = P_fan_ref/N_ref^3, plus the alternator's P_el/eta above its
    minimum speed and the steering pump's constant torque; the engaged, locked fan takes
    P_fan_ref at N_ref and eight times less at half of it."""
    start = accessory_start(fanEngagement=engagement, s_fan_on=s_on, s_fan_off=s_off)
    a = {k.split(".", 1)[1]: v for k, v in start.items()}
    K = a["P_fan_ref"] / (a["N_fan_ref"] * RPM) ** 3
    s = s_off + engagement * (s_on - s_off)
    fans = {}
    with Slave(probe_fmu("AccessoryDrive"), start=start) as probe:
        for rpm in (600, 1000, 1700, 2400, 3400):
            w = rpm * RPM
            probe.set({"w": w})
            probe.step(0.01)
            tau, p_loss, p_fan = probe.get("tau", "P_loss", "P_fan")
            fan = K * (s * w) ** 3 + K * (s * w) ** 2 * (w - s * w)
            expected = fan + a["P_electric"] / a["eta_alternator"] + a["T_pump"] * w * math.tanh(w)
            assert tau * w == pytest.approx(expected, rel=1e-9)
            assert p_loss == pytest.approx(tau * w, rel=1e-12)
            assert p_fan == pytest.approx(fan, rel=1e-9, abs=1e-9)
            fans[rpm] = p_fan
    if engagement == 1.0 and s_on == 1.0:
        assert fans[3400] == pytest.approx(a["P_fan_ref"], rel=1e-9)
        assert fans[1700] == pytest.approx(a["P_fan_ref"] / 8, rel=1e-9)
    if s == 0.0:
        assert all(p == 0.0 for p in fans.values())


def test_alternator_torque_is_held_below_its_minimum_speed(probe_fmu):
    """Below N_alternator_min the alternator's torque stays at its value there (no pole at
    standstill) and every load fades out at rest."""
    start = accessory_start(P_fan_ref=0.0, T_pump=0.0)
    a = {k.split(".", 1)[1]: v for k, v in start.items()}
    held = a["P_electric"] / a["eta_alternator"] / (a["N_alternator_min"] * RPM)
    with Slave(probe_fmu("AccessoryDrive"), start=start) as probe:
        for rpm in (100, 300, 500):
            probe.set({"w": rpm * RPM})
            probe.step(0.01)
            assert probe.get("tau") == pytest.approx(held * math.tanh(rpm * RPM), rel=1e-9)
        probe.set({"w": 0.0})
        probe.step(0.01)
        assert probe.get("tau") == 0.0


def test_rolling_resistance_follows_the_pressure_and_speed_law():
    """hmmwv Vehicle coasting at several speeds: F_roll = m g (Cr + Cr_v2 v^2), and the set's
    coefficients are the stated law Cr = 0.005 + (1/p) (0.01 + 0.0095 (v/100 km/h)^2) at
    p = 1.72 bar (to 1e-4, the rounding of the set's values)."""
    start = set_values("Vehicle", "hmmwv")
    m = start["chassis.m"] + start["chassis.payload"]
    for kmh in (30.0, 60.0, 90.0, 113.0):
        v0 = kmh / 3.6
        start.update({"tau_prop": 0.0, "brake": 0.0, "chassis.v_start": v0})
        with Slave(project_fmu("Vehicle"), start=start) as car:
            car.step(0.01)
            v, force = car.get("v", "chassis.body.F_roll")
        law = start["chassis.Cr"] + start["chassis.Cr_v2"] * v ** 2
        assert force == pytest.approx(m * G * law * math.tanh(v / 0.1), rel=1e-9)
        published = 0.005 + (0.01 + 0.0095 * (v * 3.6 / 100) ** 2) / 1.72
        assert law == pytest.approx(published, rel=1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("transmission", ["at", "cvt"])
def test_hmmwv_highway_consumption_at_gvw_is_inside_the_published_band(transmission):
    """The published highway figures, 25 gal for 350 mi (16.8 L/100 km, Army fact file) and
    94.6 L for over 500 km (at most 18.9 L/100 km, military-today.com), say neither speed nor
    load. Held at 90 km/h at GVW (payload 1996 kg), the hmmwv set's consumption falls between
    them (both transmissions, fan released). With two crew it is below the band (README)."""
    for name in ("VehicleAT", "VehicleCVT"):
        project_fmu(name)
    system = load_systems()[f"{transmission}-monolithic"]
    parameters = vehicles.load("hmmwv").parameters(system, FMU_DIR)
    instance = system.instances[0][0]
    parameters[f"{instance}.chassis.payload"] = 1996.0
    scenario = scenarios.parse({"duration": 200.0, "speed": {"time": [0.0], "kmh": [90.0]}},
                               "<test>", "cruise")
    r = CoSimulation(system, parameters=parameters).run(scenario)
    late = r["time"] >= 120.0
    assert np.max(np.abs(r["v"][late] * 3.6 - 90.0)) < 0.5
    litres = (r["fuel_mass"][late][-1] - r["fuel_mass"][late][0]) / 0.832
    distance_km = np.trapezoid(r["v"][late], r["time"][late]) / 1e3
    assert 16.8 <= 100 * litres / distance_km <= 18.9


# ======================================= energy audit ======================================

@pytest.mark.slow
@pytest.mark.parametrize("stem", ["VehicleAT", "VehicleCVT"])
def test_energy_audit_with_brakes_and_clutch(stem):
    """hmmwv set: 40 s at 60 % throttle (the clutch locks up), then 20 s braking at 30 % to a
    stop: engine work = kinetic energy change + drag + rolling + every loss, brake, clutch and
    the engine-driven accessories included, to 1e-6 of the engine work at every sample; brake,
    clutch and accessories dissipate, the fuel never decreases (to its last bit)."""
    start = set_values(stem, "hmmwv")
    outputs = ["v", "w_front", "w_rear", "w_engine", "fuel_mass", "E_engine", "E_drag", "E_roll",
               "E_grade", "E_converter", "E_clutch", "E_brake", "E_slip", "E_wheel", "E_gears",
               "E_accessories", "E_losses"]
    with Slave(project_fmu(stem), start=start, tolerance=1e-8) as car:
        r = car.run(60.0, 0.01, outputs, inputs=lambda t: {"throttle": 0.6 if t < 40 else 0.0,
                                                           "brake": 0.0 if t < 40 else 0.3})
        mass = car.get("chassis.m") + car.get("chassis.payload")
        wheel = 2 * car.get("chassis.J_wheel")
        engine = car.get("engineTC.Ie") + car.get("engineTC.Ip")
    kinetic = (0.5 * mass * r["v"] ** 2 + 0.5 * wheel * (r["w_front"] ** 2 + r["w_rear"] ** 2)
               + 0.5 * engine * r["w_engine"] ** 2)
    sinks = kinetic - kinetic[0] + r["E_drag"] + r["E_roll"] + r["E_grade"] + r["E_losses"]
    assert np.max(np.abs(r["E_engine"] - sinks)[1:] / np.abs(r["E_engine"][1:]).clip(1.0)) < 1e-6
    assert r["v"][-1] < 0.01
    for term in ("E_brake", "E_clutch", "E_converter", "E_gears", "E_accessories"):
        assert r[term][-1] > 0, term
        assert np.all(np.diff(r[term]) >= -1e-6), term
    assert r["E_brake"][-1] > 0.5 * kinetic[4000]       # the brakes took most of the speed
    # The fuel mass never decreases by more than its last bit: with the fuel cut its derivative
    # is 0, and the implicit integrator's linear solve leaves round-off of one ulp.
    assert np.all(np.diff(r["fuel_mass"]) >= -np.spacing(r["fuel_mass"][1:]))


# ======================================= vehicle sets ======================================

@pytest.mark.slow
def test_paper_set_is_the_fmu_defaults():
    """Applying `paper` changes no start value of any FMU: the defaults are the paper's."""
    from fmpy import read_model_description
    variables = {}   # stem -> {name: variable}
    for system in load_systems().values():
        values = vehicles.load("paper").parameters(system, FMU_DIR)
        assert values
        for port, value in values.items():
            instance, name = port.split(".", 1)
            stem = dict(system.instances)[instance]
            if stem not in variables:
                variables[stem] = {x.name: x for x in
                                   read_model_description(project_fmu(stem)).modelVariables}
            v = variables[stem][name]
            default = {"Boolean": lambda s: s in ("true", "1"), "Integer": int}.get(v.type, float)(v.start)
            assert default == value, port


@pytest.mark.parametrize("text,named", [
    ("[chassis]\nmass = 3000.0\n", "[chassis] 'mass'"),
    ("[engine]\nengine.N_fl = [1.0, 2.0]\n", "[engine] 'engine.N_fl'"),
    ("[engine]\nengine.fuelCutOff = 1.0\n", "[engine] 'engine.fuelCutOff'"),
    ("[chassis]\nm = true\n", "[chassis] 'm'"),
    ("[gearbox]\neta = 0.9\n", "'gearbox'"),
    ("[chassis\nm = 1\n", "not valid TOML"),
    # physical bounds, declared once as min/max in the models (fuel -0.39 kg, Cd -0.54 ran)
    ("[engine]\nengine.eta_ind = -0.42\n",
     "[engine] 'engine.eta_ind': 'engineTC.engine.eta_ind' = -0.42 is below its minimum 0"),
    ("[engine]\nengine.eta_ind = 5.0\n", "'engineTC.engine.eta_ind' = 5.0 is above its maximum 1"),
    ("[chassis]\nCd = -0.54\n", "[chassis] 'Cd': 'chassis.Cd' = -0.54 is below its minimum 0"),
    ("[engine]\nengine.T_fl = [300.0, 350.0, 382.0, 393.0, 390.0, 380.0, 365.0, 350.0, 335.0, "
     "-335.0, 0.0]\n", "'engineTC.engine.T_fl[10]' = -335.0 is below its minimum 0"),
])
def test_bad_vehicle_set_is_rejected_naming_file_and_key(tmp_path, text, named):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(vehicles.VehicleSetError) as info:
        vehicles.load(str(path)).parameters(load_systems()["at"], FMU_DIR)
    assert str(path) in str(info.value) and named in str(info.value)


@pytest.mark.slow     # an end-to-end run (a whole run or a CLI process)
def test_cli_takes_a_vehicle_set_and_rejects_a_bad_one(tmp_path):
    for name in ("EngineTC", "ATGearbox", "Vehicle"):
        project_fmu(name)
    bad = subprocess.run([sys.executable, "cosim/run.py", "--transmission", "at", "--vehicle",
                          "no-such-set"], cwd=ROOT, capture_output=True, text=True)
    assert bad.returncode == 2 and "no such vehicle set" in bad.stderr
    scenario = tmp_path / "short.toml"
    scenario.write_text("duration = 5.0\nvehicle = 'hmmwv'\n[speed]\ntime = [0.0]\nkmh = [40.0]\n")
    ok = subprocess.run([sys.executable, "cosim/run.py", "--transmission", "at", "--scenario",
                         str(scenario), "--out", str(tmp_path)], cwd=ROOT, capture_output=True,
                        text=True)
    assert ok.returncode == 0, ok.stderr
    paper = subprocess.run([sys.executable, "cosim/run.py", "--transmission", "at", "--scenario",
                            str(scenario), "--vehicle", "paper", "--out", str(tmp_path / "p")],
                           cwd=ROOT, capture_output=True, text=True)
    assert paper.returncode == 0, paper.stderr
    from cosim.results import read_csv
    heavy = read_csv(str(tmp_path / "short-hmmwv-at" / "short-hmmwv-at.csv"))   # named after the set
    light = read_csv(str(tmp_path / "p" / "short-at" / "short-at.csv"))
    assert heavy["v"][-1] < light["v"][-1]          # the heavier, draggier vehicle is slower

"""Where the fuel's energy goes (cosim/energy.py): the terms the FMUs integrate add up to the
fuel energy (conservation of energy, the kinetic energy taken from the states), the road-load
terms are the closed forms of the recorded speed, and the couplings' terms are the coupling
error the sampled signals show; on a short run in the fast tier, on every whole cycle in the
slow one."""
import math
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import FMU_DIR, cycle_run_params, project_fmu, systems_with_old_gearbox_name

from cosim import cycles, energy, vehicles
from cosim import scenario as scenarios
from cosim.algorithm import CoSimulation
from cosim.cycle_table import STEP, TOLERANCE, fuel_switching, lockup_changes, resume_threshold, set_lockup
from cosim.simulation import simulate
from cosim.system import MasterError, load_systems

# as make cycles runs them (the integrators' tolerance: cosim/cycle_table.py)
ARGS = SimpleNamespace(fmu_dir=FMU_DIR, step=STEP, order="gauss-seidel", tolerance=TOLERANCE)
LHV = 42.8e6          # J/kg, the engine's lower heating value of diesel
RHO, G = 1.23, 9.81   # the body's air density and gravity


def needs_fmus(*stems):
    for stem in stems or ("EngineTC", "ATGearbox", "AT4Gearbox", "CVT", "Vehicle"):
        project_fmu(stem)


def run(system, cycle, vehicle, duration=None, lockup=None, args=ARGS):
    """(result, physical checks) of a cycle run (the first `duration` s), with the vehicle set's
    own lock-up setting unless `lockup` is given."""
    scenario = scenarios.load(cycle).with_changes(vehicle=vehicle)
    if duration:
        scenario = scenario.with_changes(duration=duration)
    on = set_lockup(vehicle) if lockup is None else lockup
    run = simulate(system, scenario, step=args.step, order=args.order, fmu_dir=args.fmu_dir,
                   tolerance=args.tolerance, changes=lockup_changes(on))
    return run.signals, run.checks


@pytest.mark.slow
@pytest.mark.parametrize("vehicle", ["paper", "hmmwv"])
@pytest.mark.parametrize("system", ["at4", "at", "cvt", "at-monolithic"])
def test_the_breakdown_of_a_short_run_closes(system, vehicle):
    """The first 150 s of UDDS (a launch, a cruise, braking to rest and a second hill): the fuel
    energy less all terms is below 1e-6 of the fuel energy; the fuel energy is the fuel mass
    times the lower heating value, and every loss is positive."""
    needs_fmus()
    if system == "at-monolithic":
        needs_fmus("VehicleAT")
    result, checks = run(system, "udds", vehicle, duration=150.0)
    balance = checks["energy"]
    assert balance is not None
    assert balance["fuel_J"] == pytest.approx(LHV * result["fuel_mass"][-1], rel=1e-12)
    assert balance["closure"] < energy.CLOSURE_LIMIT, balance
    for term in ("engine", "converter", "transmission", "final_drives", "brakes", "tyre_slip",
                 "wheel_friction", "rolling", "drag"):
        assert balance["terms"][term] >= -1e-12 * balance["fuel_J"], term   # (round-off of a zero)
    assert balance["terms"]["engine"] > 0.5 * balance["fuel_J"]   # a diesel, at part load


@pytest.mark.slow
def test_the_road_load_terms_are_the_closed_forms_of_the_speed():
    """Drag and rolling resistance of the hmmwv body, 1/2 rho Cd A v^3 and m g (Cr + Cr_v2 v^2)
    v (level road, above the 0.1 m/s the rolling resistance fades in over), integrated from
    the recorded speed with the trapezoidal rule, agree with the FMU's own integrals to the
    sampling's error."""
    needs_fmus()
    result, checks = run("at4", "udds", "hmmwv", duration=150.0)
    chassis = vehicles.load("hmmwv").values["chassis"]
    t, v = result["time"], result["v"]
    mass = chassis["m"] + chassis["payload"]
    drag = 0.5 * RHO * chassis["Cd"] * chassis["A"] * v ** 3
    rolling = mass * G * (chassis["Cr"] + chassis["Cr_v2"] * v ** 2) * np.tanh(v / 0.1) * v
    terms = checks["energy"]["terms"]
    assert terms["drag"] == pytest.approx(np.trapezoid(drag, t), rel=1e-3)
    assert terms["rolling"] == pytest.approx(np.trapezoid(rolling, t), rel=1e-3)
    assert terms["potential"] == 0.0


@pytest.mark.slow
def test_what_is_not_accounted_for_is_the_integrators_error():
    """The hmmwv 6-speed on 150 s of UDDS, converter locked: what the terms leave of the fuel
    energy sits in the engine FMU's own balance (fuel = its losses + turbine work + the crank's
    kinetic energy) and falls with the integrators' tolerance (measured -7.8 J at 1e-6, -3.2 J
    at 1e-7, -0.36 J at 1e-8), as an integration error does and a term left out would not;
    the coupling term, a property of the macro step, stays (-1008 J)."""
    needs_fmus()
    balances = [run("at", "udds", "hmmwv", 150.0, args=SimpleNamespace(**{**vars(ARGS), "tolerance": tol}))[1]
                ["energy"] for tol in (1e-6, 1e-8)]
    coarse, fine = balances
    assert abs(fine["residual_J"]) < 0.1 * abs(coarse["residual_J"]), (coarse, fine)
    assert fine["terms"]["coupling_engine"] == pytest.approx(
        coarse["terms"]["coupling_engine"], rel=0.01)


@pytest.mark.slow
def test_the_couplings_terms():
    """The energy the coupling engine -> transmission creates or destroys, from the two FMUs'
    own integrals (hmmwv 6-speed, 150 s of UDDS). With the converter open it is a coupling
    error of the macro step that shrinks with it (Sadjina et al. 2017; measured -106 J at
    10 ms, -37 J at 5 ms). With the converter locked it does not shrink (measured -1055,
    -1008, -786, -1044 J at 20, 10, 5, 2.5 ms): the stiff clutch (time constant 1e-4 s) takes
    the crank's inertia torque in a short spike after each jump of the held turbine speed, an
    impulse of J dw per step that the sampled torque never shows the transmission, so the
    work it carries, J w dw per step, adds up to an amount the step does not change.  Either
    way it stays far below the plausibility limit of 1 % of the work the bond carries (the
    sampled signals of cosim/plausibility.py do not see the spikes)."""
    needs_fmus()
    open_converter = []
    for lockup in (False, True):
        for step in (0.01, 0.005):
            _, checks = run("at", "udds", "hmmwv", 150.0, lockup=lockup,
                            args=SimpleNamespace(**{**vars(ARGS), "step": step}))
            coupling = checks["energy"]["terms"]["coupling_engine"]
            bond = next(b for b in checks["bonds"] if b["bond"].startswith("engine.tau_turbine"))
            assert abs(coupling) < 0.01 * abs(bond["energy_out_J"])
            if not lockup:
                open_converter.append(coupling)
    assert abs(open_converter[1]) < 0.5 * abs(open_converter[0]), open_converter


def test_a_system_of_other_fmus_has_no_breakdown(tmp_path):
    """An FMU swapped in (here a copy under another name) is not one of the project's: no
    energy signals are recorded, and the check says nothing rather than something wrong."""
    needs_fmus()
    system = load_systems()["at"]
    copy = tmp_path / "MyEngine.fmu"
    copy.write_bytes(open(project_fmu("EngineTC"), "rb").read())
    swapped = system.with_fmu("engine", str(copy))
    assert energy.recording(swapped, FMU_DIR) is swapped
    assert set(energy.recording(system, FMU_DIR).signals) > set(system.signals)
    assert energy.breakdown({"time": np.zeros(2)}) is None


def test_each_fmus_role_is_found_from_its_energies_whatever_its_instance_is_called():
    """Recorded energies (end less start) under any instance names: the terms are the
    differences the module's docstring gives, the same under the names ours used to have; a
    set of instances that is not one engine, one gearbox and one vehicle has no breakdown."""
    rng = np.random.default_rng(18)
    whats = {role: {what: float(rng.uniform(1e3, 1e6)) for what in outputs}
             for role, outputs in (("engine", energy._ENGINE), ("gearbox", energy._GEARBOX),
                                   ("vehicle", energy._VEHICLE))}

    def recorded(names):
        return {"time": np.array([0.0, 1.0]),
                **{f"{energy.PREFIX}{names[role]}.{what}": np.array([1.0, 1.0 + value])
                   for role, values in whats.items() for what, value in values.items()}}
    ours = energy.breakdown(recorded({"engine": "engine", "gearbox": "gearbox", "vehicle": "vehicle"}))
    for names in ({"engine": "engine", "gearbox": "transmission", "vehicle": "vehicle"},
                  {"engine": "motor", "gearbox": "box", "vehicle": "car"}):
        assert energy.breakdown(recorded(names)) == ours, names
    e, box, road = (whats[role] for role in ("engine", "gearbox", "vehicle"))
    terms = ours["terms"]
    assert terms["transmission"] == pytest.approx(box["transmission_in"] - box["transmission_out"])
    assert terms["coupling_engine"] == pytest.approx(e["turbine"] - box["transmission_in"])
    assert terms["coupling_transmission"] == pytest.approx(box["transmission_out"] - road["prop"])
    assert ours["fuel_J"] == pytest.approx(e["fuel"])
    assert ours["residual_J"] == pytest.approx(e["fuel"] - sum(terms.values()))
    base = recorded({"engine": "a", "gearbox": "b", "vehicle": "c"})
    two_engines = dict(base, **{k.replace(".a.", ".d."): v for k, v in base.items() if ".a." in k})
    assert energy.breakdown(two_engines) is None
    assert energy.breakdown({k: v for k, v in base.items() if ".c." not in k}) is None


@pytest.mark.slow
def test_the_breakdown_does_not_depend_on_the_instances_names(tmp_path):
    """A user's system file that calls the gearbox `transmission` (ours did before it became
    `gearbox`) still runs, to the bit as ours, and gives the same breakdown: each FMU's role
    is found from the energies it records, not from its instance's name."""
    needs_fmus()
    old = load_systems(systems_with_old_gearbox_name(tmp_path))["at"]
    assert ("transmission", "ATGearbox") in old.instances
    ours, theirs = (run(system, "udds", "hmmwv", duration=60.0) for system in ("at", old))
    assert {k.replace("gearbox.", "transmission."): v for k, v in ours[0].items()}.keys() == \
        theirs[0].keys()
    for name, values in ours[0].items():
        assert np.array_equal(values, theirs[0][name.replace("gearbox.", "transmission.")],
                              equal_nan=True), name
    assert ours[1]["energy"] is not None and theirs[1]["energy"] == ours[1]["energy"]
    assert ours[1]["energy"]["terms"]["transmission"] > 0


@pytest.mark.slow
@pytest.mark.parametrize("cycle,system,vehicle,lockup", cycle_run_params(
    (cycle, system, vehicle, lockup) for cycle in cycles.available() for system in ("at4", "at", "cvt")
    for vehicle in ("paper", "hmmwv") for lockup in (False, True)))
def test_every_cycle_run_closes_and_does_not_toggle_the_fuel(cycle_run, cycle, system, vehicle, lockup):
    """Every run of make cycles (each cycle, set, transmission and lock-up setting): fuel less
    all terms below 1e-6 of the fuel energy, and no cut-resume-cut or resume-cut-resume of the
    fuel within 1 s (the fuel cut-off's hysteresis and dwell; the hmmwv set used to switch it
    every 2-6 macro steps)."""
    run = cycle_run(cycle, system, vehicle, lockup)
    result, checks = run.signals, run.checks
    assert checks["energy"]["closure"] < energy.CLOSURE_LIMIT, checks["energy"]
    assert math.isfinite(checks["energy"]["fuel_J"])
    switching = fuel_switching(result, resume_threshold(vehicle))
    if vehicle == "hmmwv":     # it cuts the fuel on every overrun; the paper's engine never does
        assert switching["fuel_switches"] > 10, switching
        resumes = switching["fuel_resumes_pedal"] + switching["fuel_resumes_speed"]
        assert resumes in (switching["fuel_switches"] // 2, (switching["fuel_switches"] + 1) // 2)
    if switching["fuel_switch_period_min_s"] is not None:
        assert switching["fuel_switch_period_min_s"] >= 1.0, switching


def test_fuel_switching_counts_switches_periods_and_who_made_each_resume():
    """A recorded fuel rate cut over 1.0-2.0 s, 3.0-3.5 s and 4.5-6.0 s (0.1 s samples): six
    switches, the shortest same-direction period 1.5 s (resumed at 2.0 and 3.5 s, cut at 3.0 and
    4.5 s).  The throttle over the step each resume came in: 5 % at 2.0 s, 1 % at 3.5 s, 0 at
    6.0 s; with the hmmwv engine's u_resume (2 %) the pedal made one resume and the speed two
    (1 % is still a closed pedal), with u_resume = u_closed (0.5 %, no pedal hysteresis) the
    pedal two; without u_resume no resume is classified."""
    t = np.round(np.arange(0, 7.05, 0.1), 10)
    cut = ((t >= 1.0) & (t < 2.0)) | ((t >= 3.0) & (t < 3.5)) | ((t >= 4.5) & (t < 6.0))
    throttle = np.where(np.isclose(t, 2.0), 5.0, np.where(np.isclose(t, 3.5), 1.0, 0.0))
    result = {"time": t, "fuel_rate": np.where(cut, 0.0, 1e-3), "throttle": throttle}
    assert resume_threshold("hmmwv") == 0.02 and resume_threshold("paper") is None
    counted = fuel_switching(result, resume_threshold("hmmwv"))
    assert counted["fuel_switches"] == 6
    assert counted["fuel_switch_period_min_s"] == pytest.approx(1.5)
    assert (counted["fuel_resumes_pedal"], counted["fuel_resumes_speed"]) == (1, 2)
    no_hysteresis = fuel_switching(result, 0.005)
    assert (no_hysteresis["fuel_resumes_pedal"], no_hysteresis["fuel_resumes_speed"]) == (2, 1)
    assert set(fuel_switching(result)) == {"fuel_switches", "fuel_switch_period_min_s"}


@pytest.mark.parametrize("tolerance", [0.0, 1.0, -1e-7])
def test_a_tolerance_outside_0_1_is_refused(tolerance):
    """The integrators' tolerance the master hands the FMUs must lie in (0, 1): else a
    MasterError naming it, before any FMU is loaded."""
    with pytest.raises(MasterError, match="tolerance must lie between 0 and 1"):
        CoSimulation(load_systems()["at"], tolerance=tolerance)

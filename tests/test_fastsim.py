"""The road load against an independent tool: NREL's FASTSim 3 (pinned in requirements.txt),
given the hmmwv set's vehicle, drives its own copies of the EPA's UDDS and HWFET, and the work
against rolling resistance and drag at the wheels agrees with what the co-simulated HMMWV
(4-speed, make cycles' settings) integrates to 1 % (issue 21).

FASTSim's road load is m g Cr + 1/2 rho Cd A v^2 at its own constant air density; the set's is
m g (Cr + Cr_v2 v^2) + 1/2 rho Cd A v^2 (cosim/data/vehicles/hmmwv.toml), the same law once the
speed-squared rolling term is folded into FASTSim's drag coefficient:
Cd' = (1/2 rho Cd A + m g Cr_v2) / (1/2 rho_FASTSim A).  FASTSim follows the schedule exactly
on a 1 s grid, the co-simulation follows it with the cycle driver within the EPA tolerance."""
import numpy as np
import pytest
import yaml
from conftest import cycle_run_params

from cosim import vehicles

RHO, G = 1.23, 9.81       # the Vehicle FMU's air density and gravity
RPM = np.pi / 30
CYCLES = {"udds": "udds.csv", "hwfet": "hwfet.csv"}     # ours: FASTSim's resources


def fastsim_vehicle(drag_coef: float):
    """The fastsim.Vehicle of FASTSim's conventional 2012 Ford Fusion made the hmmwv set's vehicle where the road load
    is concerned: its mass with the payload, frontal area, rolling resistance coefficient and
    the given drag coefficient, and an engine of the set's rated power (so that it can follow
    the schedule as the co-simulated HMMWV does)."""
    import fastsim  # here, not at the top: importing it takes a second, in every collection

    values = vehicles.load("hmmwv").values
    chassis, engine = values["chassis"], values["engine"]
    rated = max(t * n * RPM for t, n in zip(engine["engine.T_fl"], engine["engine.N_fl"]))
    d = yaml.safe_load(fastsim.Vehicle.from_resource("2012_Ford_Fusion.yaml").to_yaml())
    d["name"] = "hmmwv set (road load)"
    d["mass_kilograms"] = chassis["m"] + chassis["payload"]
    d["chassis"].update(drag_coef=drag_coef, frontal_area_square_meters=chassis["A"],
                        wheel_rr_coef=chassis["Cr"])
    fc = d["pt_type"]["Conv"]["fc"]
    fc["pwr_out_max_watts"] = fc["pwr_out_max_init_watts"] = rated
    return fastsim.Vehicle.from_yaml(yaml.safe_dump(d))


def fastsim_road_load(cycle: str) -> float:
    """FASTSim's work against rolling resistance and drag [J] over its copy of `cycle`, with
    the set's road-load law (see the module's docstring); the schedule must be met.

    FASTSim 3.1's drag takes the density of fastsim.Air.get_density() at its defaults (22 C,
    180 m: 1.1728 kg/m3), whatever the cycle's elevation and SimParams' f2_const_air_density;
    the density its history reports (1.2 with f2_const_air_density, the cycle elevation's
    without) is not the one it uses (measured: the drag power is 1/2 rho Cd A v^3 of the step's
    mean speed with rho = 1.1728, never 1.2).  So the drag power is checked against that law at
    every step before its work is compared."""
    import fastsim

    chassis = vehicles.load("hmmwv").values["chassis"]
    mass = chassis["m"] + chassis["payload"]
    rho = fastsim.Air.get_density(None, None)
    drag_coef = (0.5 * RHO * chassis["Cd"] * chassis["A"] + mass * G * chassis["Cr_v2"]) \
        / (0.5 * rho * chassis["A"])
    sd = fastsim.SimDrive(fastsim_vehicle(drag_coef), fastsim.Cycle.from_resource(cycle))
    sd.run()
    veh = sd.to_dict()["veh"]
    assert veh["state"]["cyc_met_overall"]
    history = veh["history"]
    v = np.asarray(history["speed_ach_meters_per_second"])
    mean = np.r_[0.0, 0.5 * (v[1:] + v[:-1])]
    assert np.asarray(history["pwr_drag_watts"]) == pytest.approx(
        0.5 * rho * drag_coef * chassis["A"] * mean ** 3, rel=1e-9, abs=1e-9)
    return veh["state"]["energy_drag_joules"] + veh["state"]["energy_rr_joules"]


@pytest.mark.slow
@pytest.mark.parametrize("cycle,system,vehicle,lockup",
                         cycle_run_params((cycle, "at4", "hmmwv", None) for cycle in CYCLES))
def test_the_road_load_work_agrees_with_fastsim(cycle_run, cycle, system, vehicle, lockup):
    """Rolling resistance plus drag at the wheels over the whole cycle, the co-simulated hmmwv
    4-speed (the energy breakdown's terms) against FASTSim 3: within 1 %."""
    checks = cycle_run(cycle, system, vehicle, lockup).checks
    ours = checks["energy"]["terms"]["rolling"] + checks["energy"]["terms"]["drag"]
    assert ours == pytest.approx(fastsim_road_load(CYCLES[cycle]), rel=0.01)

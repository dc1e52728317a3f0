"""The paper's full-throttle verification test (100 % throttle, 100 s, flat dry tarmac, the
signals of Figure 13) on the whole-vehicle FMUs VehicleAT and VehicleCVT in Co-Simulation at a
10 ms communication step, checked against physics rather than against the paper's plots:
sanity (no NaN, monotonic speed, engine between idle and governor), a power-limited bound on the
top speed, an energy audit, the AT's gear sequence, an independent integrator (fmpy's CVode on
the same FMU in Model Exchange), and the files `cosim.verification` writes."""
import json
import math

import numpy as np
import pytest
from conftest import project_fmu
from fmpy import simulate_fmu

from cosim import verification
from cosim.results import read_csv

STEMS = ["VehicleAT", "VehicleCVT"]
KMH, RPM = 3.6, 30 / math.pi
N_IDLE, N_GOVERNOR = 800.0, 3600.0
# Design note full-load curve and Table 3 / design-note resistances (for the top-speed bound)
N_FL = [600, 800, 1200, 1600, 2000, 2400, 2800, 3033, 3200, 3400, 3600]
T_FL = [150, 200, 280, 315, 320, 320, 320, 320, 305, 280, 0]
AUDIT_TOLERANCE = 1e-4      # relative to the engine work: 100 times the solver's 1e-6


def power_limited_top_speed(tables):
    """The speed at which the engine's largest full-load power (design-note curve) equals the
    aerodynamic plus rolling resistance alone (Table 3, m = 2400 kg, A = 3.6 m2): no vehicle
    with these resistances can go faster, whatever its transmission losses."""
    t = tables["table3_vehicle"]
    n = np.linspace(600, 3600, 30001)
    p_max = np.max(np.interp(n, N_FL, T_FL) * n / RPM)
    lo, hi = 0.0, 100.0
    for _ in range(100):
        v = 0.5 * (lo + hi)
        demand = (0.5 * t["air_density_kg_m3"] * 3.6 * t["drag_coefficient"] * v**3
                  + 2400 * t["gravity_m_s2"] * t["rolling_resistance_coefficient"] * v)
        lo, hi = (v, hi) if demand < p_max else (lo, v)
    return v


@pytest.mark.parametrize("stem", STEMS)
def test_full_throttle_sanity(full_throttle, stem):
    r = full_throttle(stem)
    assert len(r["time"]) == 10001 and r["time"][-1] == pytest.approx(100.0)
    for name, values in r.items():
        if isinstance(values, np.ndarray):
            assert np.all(np.isfinite(values)), name
    assert np.all(np.diff(r["v"]) > 0)                    # speed rises monotonically
    assert np.all(r["a"][1:] > 0)
    n = r["w_engine"] * RPM
    assert np.all(n >= N_IDLE - 1e-6) and np.all(n < N_GOVERNOR)
    for axle in ("w_front", "w_rear"):                    # driving: the wheels turn faster
        assert np.all(r[axle][1:] * 0.465 > r["v"][1:])   # than the road (slip < 0)
    assert np.all(r["slip_front"][1:] < 0) and np.all(r["slip_rear"][1:] < 0)
    assert np.all(np.diff(r["fuel_mass"]) > 0)


@pytest.mark.parametrize("stem", STEMS)
def test_top_speed_is_plausible(full_throttle, paper_tables, stem):
    """After 100 s the speed is below the power-limited bound (187 km/h) and within 20 % of it
    (transmission and slip losses are a few per cent; the car is still accelerating slowly)."""
    r = full_throttle(stem)
    bound = power_limited_top_speed(paper_tables)
    assert 0.8 * bound < r["v"][-1] < bound
    assert 0 < r["a"][-1] < 0.1                            # m/s2: close to its top speed


def test_at_gears_go_up_one_by_one_at_the_full_throttle_shift_speeds(full_throttle, paper_tables):
    """1 -> 2 -> 3 -> 4 -> 5, never back; each upshift where the turbine speed in the old gear
    reaches the 3000 rpm full-throttle line, i.e. at the road speed 3000 rpm / (gear ratio x
    final drive) x R, within the wheel slip (a few per cent)."""
    r = full_throttle("VehicleAT")
    ratios = paper_tables["table3_vehicle"]["gear_ratios"]
    final, radius = (paper_tables["table3_vehicle"][k] for k in ("final_drive_ratio",
                                                                   "wheel_radius_m"))
    gear = r["gear"].astype(int)
    assert gear[0] == 1 and np.all(np.diff(gear) >= 0)
    shifts = np.nonzero(np.diff(gear))[0] + 1
    assert list(gear[shifts]) == [2, 3, 4, 5]
    for k in shifts:
        old = gear[k - 1]
        shift_speed = 3000 / RPM / (ratios[old - 1] * final) * radius
        assert r["v"][k] == pytest.approx(shift_speed, rel=0.03), old
        assert r["w_prop"][k - 1] * ratios[old - 1] * RPM < 3000 <= \
            r["w_prop"][k] * ratios[old - 1] * RPM + 1.0


@pytest.mark.slow
def test_cvt_ratio_follows_the_ool_target_inside_its_range(full_throttle):
    """The ratio stays inside the radii map's range and follows the wanted ratio within 1 %
    throughout (so the turbine runs within 1 % of the OOL speed once the ratio is free)."""
    r = full_throttle("VehicleCVT")
    assert r["ratio"].min() >= 44 / 72 - 1e-6 and r["ratio"].max() <= 3.10 + 1e-6
    assert r["r_driver"].min() >= 0.025 - 1e-6 and r["r_driver"].max() <= 0.072 + 1e-6
    assert r["r_driven"].min() >= 0.044 - 1e-6 and r["r_driven"].max() <= 0.0775 + 1e-6
    wanted = np.clip(r["ratio_ref"], 44 / 72, 3.10)
    assert np.max(np.abs(r["ratio"] - wanted) / wanted) < 0.01


@pytest.mark.parametrize("stem", STEMS)
def test_energy_audit_closes(full_throttle, paper_tables, stem):
    """Engine brake work = kinetic energy gained (body, axles, engine and pump, from the speeds
    and the Table 3 inertias) + drag + rolling + grade work + converter, tyre-slip, wheel-friction
    and gear losses, each integrated in the FMU from its own power. It closes at every sample to
    1e-4 of the engine work, far below the smallest term (tyre slip, 0.5 %), so leaving any term
    out fails. The losses are dissipation: non-negative and never decreasing."""
    r = full_throttle(stem)
    audit = verification.energy_audit(r)
    assert audit["relative"] < AUDIT_TOLERANCE
    for term in ("E_drag", "E_roll", "E_converter", "E_slip", "E_wheel"):
        assert audit[term] > 10 * AUDIT_TOLERANCE * audit["E_engine"], term
        assert np.all(np.diff(r[term]) >= -1e-9 * audit["E_engine"]), term
    assert audit["E_grade"] == 0.0                               # flat road
    assert abs(audit["E_gears"]) < 1e-9 * audit["E_engine"]      # ideal gears (eta = 1)
    assert audit["kinetic_energy_change"] > 0
    # the wheel friction is c w^2 for each of the four wheels (Table 3: c = 0.10 N m s/rad)
    c_wheel = paper_tables["table3_vehicle"]["viscous_wheel_friction_Nms_rad"]
    expected = np.trapezoid(2 * c_wheel * (r["w_front"] ** 2 + r["w_rear"] ** 2), r["time"])
    assert audit["E_wheel"] == pytest.approx(expected, rel=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("stem", STEMS)
def test_cosimulation_agrees_with_cvode(full_throttle, stem):
    """The same FMU in Model Exchange, integrated by fmpy's CVode (an independent integrator,
    relative tolerance 1e-6): the speed traces agree to 0.01 m/s (0.036 km/h) over 100 s, and
    the AT shifts at the same communication points (within 20 ms)."""
    cs = full_throttle(stem)
    outputs = ["v", "w_engine"] + (["gear"] if stem == "VehicleAT" else [])
    me = simulate_fmu(project_fmu(stem), fmi_type="ModelExchange", solver="CVode",
                      stop_time=100.0, output_interval=0.01, relative_tolerance=1e-6,
                      start_values={"throttle": 1.0}, output=outputs)
    v_me = np.interp(cs["time"], me["time"], me["v"])
    assert np.max(np.abs(v_me - cs["v"])) < 0.01
    n_me = np.interp(cs["time"], me["time"], me["w_engine"])
    assert np.max(np.abs(n_me - cs["w_engine"])[cs["time"] > 1]) * RPM < 50
    if stem == "VehicleAT":
        times_me = me["time"][np.nonzero(np.diff(me["gear"]))[0] + 1]
        times_cs = cs["time"][np.nonzero(np.diff(cs["gear"]))[0] + 1]
        assert len(times_me) == len(times_cs)
        assert np.max(np.abs(times_me - times_cs)) <= 0.02 + 1e-9


@pytest.mark.slow
def test_verification_writes_the_results(tmp_path):
    """python -m cosim.verification into a temporary directory: the result set full-throttle/
    with two CSV files with the Figure 13 signals in SI units (header 'name [unit]'), 10001 rows
    from 0 to 100 s, a PNG, and a summary whose figures are those of the CSV data."""
    for stem in STEMS:
        project_fmu(stem)
    assert verification.main(["--output-dir", str(tmp_path)]) == 0
    out = tmp_path / "full-throttle"
    names = {p.name for p in out.iterdir()}
    assert {"full-throttle-at.csv", "full-throttle-cvt.csv", "full-throttle.png",
            "full-throttle-summary.json"} <= names
    summary = json.loads((out / "full-throttle-summary.json").read_text())
    for key in ("at", "cvt"):
        path = out / f"full-throttle-{key}.csv"
        header = path.read_text().splitlines()[0].split(",")
        for column in ("time [s]", "v [m/s]", "w_front [rad/s]", "w_rear [rad/s]",
                       "w_engine [rad/s]", "tau_engine [N.m]", "ratio [1]", "a [m/s2]",
                       "fuel_mass [kg]", "E_engine [J]", "E_losses [J]"):
            assert column in header, (key, column)
        data = {k: np.array(v) for k, v in read_csv(str(path)).items()}
        assert len(data["time"]) == 10001
        assert data["time"][0] == 0 and data["time"][-1] == pytest.approx(100.0)
        assert np.allclose(np.diff(data["time"]), 0.01)
        s = summary[key]
        assert s["final_speed_kmh"] == pytest.approx(data["v"][-1] * KMH, rel=1e-8)
        assert s["fuel_kg"] == pytest.approx(data["fuel_mass"][-1], rel=1e-8)
        k60 = np.argmax(data["v"] * KMH >= 60)
        assert data["time"][k60 - 1] <= s["times_to_kmh_s"]["60"] <= data["time"][k60]
        assert s["energy_audit"]["relative"] < AUDIT_TOLERANCE
    assert "gear [1]" in (out / "full-throttle-at.csv").read_text().splitlines()[0]
    assert "ratio_ref [1]" in (out / "full-throttle-cvt.csv").read_text().splitlines()[0]
    png = (out / "full-throttle.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 50_000


@pytest.mark.parametrize("transmission", sorted(verification.TRANSMISSIONS))
@pytest.mark.parametrize("surface,row", [("wet", "wet_tarmac"), ("snow", "snow"), ("ice", "ice")])
def test_traction_limits_the_acceleration_on_every_surface(paper_tables, transmission, surface,
                                                           row):
    """Full throttle for 10 s on each low-friction surface: the tyre force of each axle is at
    most k2 (Table 1, the peak of (7)) times its load, and the loads sum to m g, so the body
    cannot accelerate faster than k2 g whatever the load transfer. On snow and ice the engine
    can spin the wheels past the peak, so the launch is traction-limited: the acceleration
    reaches 90 % of k2 g."""
    project_fmu(verification.TRANSMISSIONS[transmission])
    r = verification.run_full_throttle(transmission, duration=10.0, surface=surface)
    k2 = paper_tables["table1_pacejka"][row][2]
    limit = k2 * paper_tables["table3_vehicle"]["gravity_m_s2"]
    for name in ("v", "a", "w_front", "w_rear", "w_engine"):
        assert np.all(np.isfinite(r[name])), name
    assert np.max(r["a"]) <= limit * (1 + 1e-9)
    if surface in ("snow", "ice"):
        assert np.max(r["a"]) > 0.9 * limit
        # the wheels spin past the peak of (7), at lambda* = 0.31 (snow) and 0.39 (ice)
        assert np.min(r["slip_front"]) < -0.4 and np.min(r["slip_rear"]) < -0.4
    assert np.all(np.diff(r["v"]) > 0)

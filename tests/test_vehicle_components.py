"""Component physics against independent truths: the paper's equations and tables, the design
note's curves (shared/design/vehicle-model.md) and closed forms, never the model's own output.

Components that cannot be reached through a subsystem FMU are exercised through the probe
models of modelica/HMMWV/Tests (built per session by the `probe_fmu` fixture); the gearbox, the
CVT and the vehicle through their own FMUs in build/fmus. The reference formulas are written
out here in numpy, from the documents, so a change of the Modelica code that departs from them
fails."""
import math

import numpy as np
import pytest
from conftest import project_fmu
from slave import Slave

RPM = math.pi / 30          # rad/s per rpm
SURFACES = ["dry_tarmac", "wet_tarmac", "snow", "ice"]
PROBE_MU = ["mu_dry", "mu_wet", "mu_snow", "mu_ice"]

# ---- the design note's curves (shared/design/vehicle-model.md), written out once ----------
N_FL = [600, 800, 1200, 1600, 2000, 2400, 2800, 3033, 3200, 3400, 3600]      # rpm
T_FL = [150, 200, 280, 315, 320, 320, 320, 320, 305, 280, 0]                # N m
SR_TAB = [0, 0.2, 0.4, 0.6, 0.7, 0.8, 0.87, 0.92, 0.96, 0.99, 1.0]
K_TAB = [125, 126, 128, 132, 136, 145, 160, 200, 320, 900, 1e5]            # rpm/sqrt(N m)
TR_TAB = [2.20, 1.96, 1.72, 1.48, 1.36, 1.20, 1.00, 1.00, 1.00, 1.00, 1.00]
N_IDLE = 800.0              # rpm, idle governor set point
K_GOV = 0.02                # s/rad, governor gain (modelica/README: 0.21 %/rpm)
N_UP = (1700.0, 3000.0)     # rpm, upshift turbine speed at <= 20 % and >= 80 % throttle
N_DN = (850.0, 1500.0)      # rpm, downshift
U_CORNERS = (0.2, 0.8)
T_SHIFT = 0.4               # s
MASS, AREA = 2400.0, 3.6    # kg, m2: the design note's defaults (not in the paper)


def motoring_friction(n_rpm):
    """Design note: T_fric = 15 + 12 (N/1000) + 3 (N/1000)^2 N m."""
    x = np.asarray(n_rpm) / 1000
    return 15 + 12 * x + 3 * x**2


def magic_formula(lam, k):
    """Eq. (7): mu = k2 sin(k1 atan(k0 lam - k3 (k0 lam - atan(k0 lam))))."""
    k0, k1, k2, k3 = k
    return k2 * np.sin(k1 * np.arctan(k0 * lam - k3 * (k0 * lam - np.arctan(k0 * lam))))


def shift_line(u, low, high):
    """Flat below 20 %, linear to 80 %, flat above (design note, Figure 7)."""
    x = (np.clip(u, *U_CORNERS) - U_CORNERS[0]) / (U_CORNERS[1] - U_CORNERS[0])
    return low + (high - low) * x


# ======================================= tyres =============================================

@pytest.fixture(scope="module")
def tyre_curves(probe_fmu, paper_tables):
    """mu(lambda) of the four surfaces on a grid of step 1e-4 over [-1, 1], from the probe fed
    with Table 1's coefficients."""
    table = paper_tables["table1_pacejka"]
    start = {f"k[{row},{col}]": table[s][col - 1]
             for row, s in enumerate(SURFACES, start=1) for col in range(1, 5)}
    half = np.linspace(0.0, 1.0, 10001)
    lam = np.concatenate([-half[::-1], half[1:]])      # exactly symmetric about 0
    with Slave(probe_fmu("TyreCharacteristic"), start=start) as probe:
        mu = probe.run(len(lam) * 1e-3, 1e-3, PROBE_MU,
                       inputs=lambda t: {"lambda": lam[min(int(round(t / 1e-3)), len(lam) - 1)]})
    # the record after step k holds the input applied at its start, lam[k]
    return lam, {s: mu[name][1:] for s, name in zip(SURFACES, PROBE_MU)}, table


def expected_peak(k):
    """The peak of (7) over |lambda| <= 1 and where it is: sin reaches 1 if its argument
    k1 atan(X(lambda)) reaches pi/2 on the way (X is increasing for k3 <= 1), else the peak is
    k2 sin(argument at lambda = 1)."""
    k0, k1, k2, k3 = k

    def argument(lam):
        return k1 * math.atan(k0 * lam - k3 * (k0 * lam - math.atan(k0 * lam)))

    if argument(1.0) < math.pi / 2:
        return k2 * math.sin(argument(1.0)), 1.0
    lo, hi = 0.0, 1.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if argument(mid) < math.pi / 2 else (lo, mid)
    return k2, 0.5 * (lo + hi)


@pytest.mark.parametrize("surface", SURFACES)
def test_tyre_follows_eq7(tyre_curves, surface):
    lam, mu, table = tyre_curves
    assert np.max(np.abs(mu[surface] - magic_formula(lam, table[surface]))) < 1e-12


@pytest.mark.parametrize("surface", SURFACES)
def test_tyre_peak_is_table1_k2(tyre_curves, surface):
    """Every Table 1 set reaches the sin's maximum inside |lambda| <= 1 (argument pi/2 at
    lambda* = 0.18, 0.088, 0.31, 0.39), so the peak of mu is k2 itself; on a 1e-4 grid the
    sampled peak is within 1e-6 of it (the peak is quadratic) and sits at lambda*."""
    lam, mu, table = tyre_curves
    k = table[surface]
    peak, at = expected_peak(k)
    assert peak == k[2] and at < 1.0
    curve = mu[surface]
    assert abs(curve.max() - k[2]) < 1e-6 * k[2]
    assert abs(lam[np.argmax(curve)] - at) <= 1e-4
    assert abs(curve.min() + k[2]) < 1e-6 * k[2]          # braking side, -k2 at -lambda*
    assert curve[-1] < curve.max()                         # falling branch beyond the peak


@pytest.mark.parametrize("surface", SURFACES)
def test_tyre_is_odd_with_slope_k0_k1_k2_at_zero(tyre_curves, surface):
    lam, mu, table = tyre_curves
    curve = mu[surface]
    assert np.max(np.abs(curve + curve[::-1])) < 1e-15     # mu(-lambda) = -mu(lambda)
    assert curve[len(curve) // 2] == 0.0
    k0, k1, k2, _ = table[surface]
    slope = (curve[len(curve) // 2 + 1] - curve[len(curve) // 2 - 1]) / 2e-4
    assert slope == pytest.approx(k0 * k1 * k2, rel=1e-2)  # linear range: mu ~ k2 sin(k1 k0 lam)


@pytest.mark.parametrize("v,vw", [(10.0, 12.0), (12.0, 10.0), (20.0, 20.0), (5.0, 0.0),
                                  (0.0, 5.0), (30.0, 45.0), (0.05, 0.0), (0.0, 0.0)])
def test_slip_is_eq6_regularised(probe_fmu, v, vw):
    """(6) lambda = (V - wR)/max(V, wR), with the denominator floored at 0.1 m/s: negative
    while driving, positive while braking, -1 for a spinning wheel, +1 for a locked one."""
    with Slave(probe_fmu("TyreCharacteristic"), start={"v": v, "vw": vw}) as probe:
        probe.step(1e-3)
        slip = probe.get("slip")
    assert slip == pytest.approx((v - vw) / max(v, vw, 0.1), abs=1e-15)
    assert -1.0 <= slip <= 1.0


# =================================== load transfer =========================================

def vehicle_loads(vehicle):
    return vehicle.get("chassis.body.Fz_front", "chassis.body.Fz_rear")


class Chassis:
    """Table 3 geometry and the design note's resistances, from paper-tables.toml."""

    def __init__(self, tables):
        t = tables["table3_vehicle"]
        self.g, self.L, self.H = t["gravity_m_s2"], t["wheelbase_m"], t["cg_height_m"]
        self.a, self.b = t["front_axle_to_cg_m"], t["rear_axle_to_cg_m"]
        self.R, self.rho = t["wheel_radius_m"], t["air_density_kg_m3"]
        self.Cd, self.Cr = t["drag_coefficient"], t["rolling_resistance_coefficient"]
        self.k = tables["table1_pacejka"]["dry_tarmac"]

    def static_loads(self, theta):
        m, g, L, H = MASS, self.g, self.L, self.H
        return (m * g * (self.b * math.cos(theta) - H * math.sin(theta)) / L,
                m * g * (self.a * math.cos(theta) + H * math.sin(theta)) / L)

    def acceleration(self, v, slip_front, slip_rear, theta):
        """The load-transfer loop solved in closed form: m a = -mu_f Fz_f - mu_r Fz_r - drag
        with Fz_f = S_f - m a H/L and Fz_r = S_r + m a H/L is linear in a."""
        m, H, L = MASS, self.H, self.L
        s_f, s_r = self.static_loads(theta)
        mu_f, mu_r = magic_formula(slip_front, self.k), magic_formula(slip_rear, self.k)
        drag = (0.5 * self.rho * AREA * self.Cd * v * abs(v)
                + m * self.g * self.Cr * math.cos(theta) * math.tanh(v / 0.1)
                + m * self.g * math.sin(theta))
        return (-mu_f * s_f - mu_r * s_r - drag) / (m * (1 - mu_f * H / L + mu_r * H / L))


def test_static_axle_loads_follow_the_geometry(paper_tables):
    c = Chassis(paper_tables)
    with Slave(project_fmu("Vehicle")) as vehicle:
        assert vehicle.get("chassis.m") == MASS and vehicle.get("chassis.A") == AREA
        vehicle.step(1.0)
        front, rear = vehicle_loads(vehicle)
        assert vehicle.get("a") == 0 and vehicle.get("v") == 0
    assert front == pytest.approx(MASS * c.g * c.b / c.L, rel=1e-12)   # 15 914 N, 67.6 %
    assert rear == pytest.approx(MASS * c.g * c.a / c.L, rel=1e-12)
    assert front + rear == pytest.approx(MASS * c.g, rel=1e-12)


@pytest.mark.parametrize("tau_prop,theta,v_start", [
    (0.0, 0.15, 0.0),        # standing on a 15 % grade without brakes: rolls back
    (1500.0, 0.0, 0.0),      # accelerating from rest: load moves to the rear
    (2500.0, 0.05, 5.0),     # accelerating uphill
    (-2000.0, 0.0, 20.0),    # engine braking through the propeller shaft: load to the front
])
def test_axle_loads_and_acceleration_solve_the_loop(paper_tables, tau_prop, theta, v_start):
    """At every 50 ms for 3 s: the loads sum to m g cos(theta) whatever the acceleration, each
    equals the closed form with the FMU's acceleration, and that acceleration is the solution of
    the loop computed here from the FMU's slips and speed with eq. (7) and Table 1."""
    c = Chassis(paper_tables)
    start = {"tau_prop": tau_prop, "grade": theta, "chassis.v_start": v_start}
    checked = 0
    with Slave(project_fmu("Vehicle"), start=start) as vehicle:
        for _ in range(60):
            vehicle.step(0.05)
            front, rear = vehicle_loads(vehicle)
            a, v, s_f, s_r, w_f = vehicle.get("a", "v", "slip_front", "slip_rear", "w_front")
            static_f, static_r = c.static_loads(theta)
            assert front + rear == pytest.approx(MASS * c.g * math.cos(theta), rel=1e-10)
            assert front == pytest.approx(static_f - MASS * a * c.H / c.L, rel=1e-10)
            assert rear == pytest.approx(static_r + MASS * a * c.H / c.L, rel=1e-10)
            assert s_f == pytest.approx((v - w_f * c.R) / max(abs(v), abs(w_f * c.R), 0.1),
                                        abs=1e-12)
            assert a == pytest.approx(c.acceleration(v, s_f, s_r, theta), rel=1e-8, abs=1e-9)
            checked += abs(a) > 0.1
    assert checked > 10           # the loop was exercised with real load transfer
    if tau_prop > 0 and theta == 0:
        assert rear > c.static_loads(0)[1]
    if tau_prop < 0:
        assert front > c.static_loads(0)[0]


# ================================= torque converter ========================================

def converter(probe_fmu, pairs):
    """[(tau_pump, tau_turbine)] of the probe at the given (pump, turbine) speeds in rpm."""
    out = []
    with Slave(probe_fmu("ConverterCharacteristic")) as probe:
        for n_p, n_t in pairs:
            probe.set({"w_pump": n_p * RPM, "w_turbine": n_t * RPM})
            probe.step(1e-3)
            out.append(probe.get("tau_pump", "tau_turbine"))
    return np.array(out)


def test_converter_stall(probe_fmu):
    """SR = 0: torque ratio 2.2 and pump torque (N_e/K(0))^2 with K(0) = 125 rpm/sqrt(N m)."""
    speeds = [600, 800, 1200, 2000, 2500]
    torques = converter(probe_fmu, [(n, 0) for n in speeds])
    assert np.allclose(torques[:, 1] / torques[:, 0], 2.2, rtol=1e-12)
    assert np.allclose(torques[:, 0], (np.array(speeds) / 125.0) ** 2, rtol=1e-12)


def test_converter_characteristic_at_the_table_points(probe_fmu):
    """(13)-(15) at the design note's points below coupling: T_p = (N_e/K(SR))^2, TR(SR)."""
    n_p = 2000.0
    points = [(sr, k, tr) for sr, k, tr in zip(SR_TAB, K_TAB, TR_TAB) if sr < 1]
    torques = converter(probe_fmu, [(n_p, sr * n_p) for sr, _, _ in points])
    for (sr, k, tr), (t_p, t_t) in zip(points, torques):
        assert t_p == pytest.approx((n_p / k) ** 2, rel=1e-10), sr
        assert t_t / t_p == pytest.approx(tr, rel=1e-10), sr


def test_converter_coupling_point(probe_fmu):
    """TR = 1 from SR = 0.87 up (the coupling point); above 1 below it."""
    n_p = 2500.0
    coupled = [0.87, 0.88, 0.9, 0.95, 0.98, 0.995]
    converting = [0.0, 0.3, 0.5, 0.75, 0.85, 0.869]
    t = converter(probe_fmu, [(n_p, sr * n_p) for sr in coupled + converting])
    tr = t[:, 1] / t[:, 0]
    assert np.allclose(tr[:len(coupled)], 1.0, rtol=1e-12)
    assert np.all(tr[len(coupled):] > 1.0)
    assert np.all(np.diff(tr[len(coupled):]) < 0)        # TR falls towards coupling


def test_converter_overrun(probe_fmu):
    """Turbine faster than pump (coasting): the pump torque is negative, the turbine passes it
    1:1, magnitude (N_t/K(N_e/N_t))^2; the torque crosses zero continuously at SR = 1."""
    n_p = 1500.0
    turbine = [1510.0, 1560.0, 1700.0, 2000.0, 3000.0]
    t = converter(probe_fmu, [(n_p, n_t) for n_t in turbine])
    assert np.all(t[:, 0] < 0)
    assert np.allclose(t[:, 1], t[:, 0], rtol=1e-12)
    for n_t, t_p in zip(turbine, t[:, 0]):
        k = np.interp(n_p / n_t, SR_TAB, K_TAB)
        assert t_p == pytest.approx(-(n_t / k) ** 2, rel=1e-10)
    near = converter(probe_fmu, [(n_p, n_p * (1 + d)) for d in (-1e-3, 0.0, 1e-3)])
    assert np.all(np.abs(near) < 0.01)                    # N m, no step at coupling


def test_converter_never_creates_power_and_is_odd(probe_fmu):
    """T_p w_p >= T_t w_t over a grid of speeds (TR SR <= 1), and reversing both speeds
    reverses both torques; finite at standstill."""
    grid = [(n_p, n_t) for n_p in (0.0, 300.0, 800.0, 2000.0, 3500.0)
            for n_t in (0.0, 200.0, 790.0, 1000.0, 1990.0, 2100.0, 3600.0)]
    forward = converter(probe_fmu, grid)
    backward = converter(probe_fmu, [(-a, -b) for a, b in grid])
    speeds = np.array(grid) * RPM
    assert np.all(np.isfinite(forward))
    dissipated = forward[:, 0] * speeds[:, 0] - forward[:, 1] * speeds[:, 1]
    assert np.all(dissipated >= -1e-9)
    assert np.allclose(backward, -forward, rtol=0, atol=1e-12)


# ======================================== engine ===========================================

def engine_map(probe_fmu, points, hold=0.3):
    """[(tau, fuel_rate)] of the dynamometer probe, each point (throttle 0..1, rpm) held for
    30 lag time constants."""
    out = []
    with Slave(probe_fmu("EngineMap")) as probe:
        for u, n in points:
            probe.set({"throttle": u, "w": n * RPM})
            probe.step(hold)
            out.append(probe.get("tau", "fuel_rate"))
    return np.array(out)


def test_engine_full_load_curve(probe_fmu):
    """100 % throttle: the brake torque is the design note's full-load curve at its points."""
    torques = engine_map(probe_fmu, [(1.0, n) for n in N_FL])[:, 0]
    assert np.allclose(torques, T_FL, rtol=0, atol=1e-6)


@pytest.mark.parametrize("n_rpm", [1200, 2000, 2400, 3033])
def test_engine_throttle_map_reproduces_table2(probe_fmu, paper_tables, n_rpm):
    """T(u, N) = f(u) T_fl(N) - (1 - f(u)) T_fric(N), f(u) = T_spec(u)/320 at Table 2's
    throttle points (above idle, so the governor is off). Where T_fl = 320 N m (2000-3033 rpm)
    this is Table 2's specific maximum torque once the motoring friction is added back."""
    table = paper_tables["table2_ool"]
    throttle = np.array(table["throttle_percent"]) / 100
    spec = np.array(table["specific_max_torque_Nm"], dtype=float)
    f = spec / table["rated_torque_Nm"]
    torques = engine_map(probe_fmu, [(u, n_rpm) for u in throttle])[:, 0]
    full, friction = np.interp(n_rpm, N_FL, T_FL), motoring_friction(n_rpm)
    assert np.allclose(torques, f * full - (1 - f) * friction, rtol=0, atol=1e-6)
    if full == table["rated_torque_Nm"]:
        assert np.allclose(torques + (1 - f) * friction, spec, rtol=0, atol=1e-6)


def test_engine_throttle_lag_is_eq10(probe_fmu):
    """(10) tau_es d(mu_e)/dt = 0.01 u_t - mu_e with tau_es = 0.01 s: a throttle step from 0 to
    100 % gives mu_e = 1 - exp(-t/tau_es) (integrated with relative tolerance 1e-9, so that what
    is compared is the model, not the integration error)."""
    with Slave(probe_fmu("EngineMap"), start={"w": 2400 * RPM}, tolerance=1e-9) as probe:
        result = probe.run(0.05, 0.001, ["engine.mu_e"], inputs=lambda t: {"throttle": 1.0})
    t = result["time"]
    assert np.max(np.abs(result["engine.mu_e"] - (1 - np.exp(-t / 0.01)))) < 1e-5


def idle_equilibrium(tau_load):
    """Closed-loop idle speed [rpm] with the turbine held, from the design note's formulas:
    T_e(u_gov(N), N) = (N/K(0))^2 + tau_load, u_gov = k_gov (w_idle - w), zero throttle."""
    def excess(n):
        u = min(max(K_GOV * (N_IDLE - n) * RPM, 0.0), 1.0) * 100
        f = np.interp(u, [0, 10, 15, 20, 35, 50, 70, 85, 95, 100],
                      [32, 93, 175, 213, 248, 282, 310, 316, 319, 320]) / 320
        torque = f * np.interp(n, N_FL, T_FL) - (1 - f) * motoring_friction(n)
        return torque - (n / 125.0) ** 2 - tau_load
    lo, hi = 400.0, N_IDLE
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def test_idle_holds_against_the_stalled_converter():
    """EngineTC at zero throttle with the turbine held (vehicle stopped in gear): the governor
    holds the speed at its droop equilibrium (752 rpm) and the engine never stalls."""
    with Slave(project_fmu("EngineTC"), start={"throttle": 0.0, "w_turbine": 0.0}) as engine:
        result = engine.run(20.0, 0.01, ["w_engine", "tau_turbine"])
    n = result["w_engine"] / RPM
    expected = idle_equilibrium(0.0)
    assert 740 < expected < N_IDLE
    assert n.min() > 0.95 * expected
    assert abs(n[-1] - expected) < 0.5
    assert np.ptp(n[-500:]) < 1e-3                                 # settled, no oscillation
    assert result["tau_turbine"][-1] == pytest.approx(2.2 * (n[-1] / 125) ** 2, rel=1e-6)


@pytest.mark.parametrize("tau_load", [10.0, 25.0])
def test_idle_holds_with_an_accessory_load(probe_fmu, tau_load):
    """The same with an extra load on the crankshaft (probe EngineIdleLoad), applied at 2 s:
    the speed dips, recovers to the new, lower equilibrium, and stays there."""
    with Slave(probe_fmu("EngineIdleLoad"), start={"throttle": 0.0, "w_turbine": 0.0}) as engine:
        result = engine.run(20.0, 0.01, ["w_engine"],
                            inputs=lambda t: {"tau_load": tau_load if t >= 2.0 else 0.0})
    n = result["w_engine"] / RPM
    expected = idle_equilibrium(tau_load)
    assert expected < idle_equilibrium(0.0)
    assert n.min() > 0.95 * expected
    assert abs(n[-1] - expected) < 0.5
    assert np.ptp(n[-500:]) < 1e-3


def test_full_load_bsfc(probe_fmu):
    """Brake-specific fuel consumption at full load between idle (800 rpm) and the start of the
    governor fall-off (3200 rpm) lies in 190-300 g/kWh, a diesel's range (beyond 3200 rpm the
    torque falls to 0 at 3600 rpm, so BSFC grows without bound by definition)."""
    speeds = [n for n in N_FL if N_IDLE <= n <= 3200]
    values = engine_map(probe_fmu, [(1.0, n) for n in speeds])
    power = values[:, 0] * np.array(speeds) * RPM
    bsfc = values[:, 1] / power * 3.6e9                           # g/kWh
    assert np.all((bsfc >= 190) & (bsfc <= 300)), dict(zip(speeds, bsfc.round(1)))


# ============================== automatic transmission =====================================

THROTTLE_GRID = [0.0, 0.1, 0.2, 0.35, 0.5, 0.65, 0.8, 0.9, 1.0]


def ramp_with_holds(ratios, u, direction, rate=20.0, hold=1.0, h=0.01):
    """Drives ATGearbox with w_out ramping at `rate` [rad/s^2] (up from 0, or down from above
    the last upshift) at constant throttle u; after every gear change the output speed is held
    for `hold` s. Returns [(old gear, new gear, w_out at the shift, w_in and gear at the end of
    the hold)]."""
    top = 1.05 * N_UP[1] * RPM / ratios[4]
    w = 0.0 if direction > 0 else top
    start = {"throttle": u, "w_out": w, "tau_in": 100.0}
    if direction < 0:
        start["transmission.schedule.gear_start"] = 6
    shifts = []
    with Slave(project_fmu("ATGearbox"), start=start) as box:
        gear = box.get("gear")
        while 0.0 <= w <= top:
            box.set({"w_out": w})
            box.step(h)
            new = box.get("gear")
            if new != gear:
                for _ in range(int(round(hold / h))):
                    box.step(h)
                shifts.append((gear, new, w, box.get("w_in"), box.get("gear")))
                gear = new
            w += direction * rate * h
    return shifts


@pytest.fixture(scope="module")
def at_ratios(paper_tables):
    return paper_tables["table3_vehicle"]["gear_ratios"]


@pytest.mark.parametrize("u", THROTTLE_GRID)
def test_upshift_hysteresis(at_ratios, u):
    """Ramping the output speed up: gears 1->2->...->6 in order, each upshift where the turbine
    speed in the old gear reaches the upshift line, and after it (ratio ramp finished) the new
    gear's turbine speed is above that gear's downshift line, so it stays engaged."""
    shifts = ramp_with_holds(at_ratios, u, +1)
    assert [(a, b) for a, b, *_ in shifts] == [(g, g + 1) for g in range(1, 6)]
    up, down = shift_line(u, *N_UP) * RPM, shift_line(u, *N_DN) * RPM
    for old, new, w_out, w_in, gear in shifts:
        assert up <= w_out * at_ratios[old - 1] <= up + 20.0 * 0.01 * at_ratios[old - 1]
        assert gear == new
        assert w_in == pytest.approx(w_out * at_ratios[new - 1], rel=1e-12)
        assert w_in > down, (old, new, w_in / RPM, down / RPM)


@pytest.mark.parametrize("u", THROTTLE_GRID)
def test_downshift_hysteresis(at_ratios, u):
    """Ramping down from sixth: 6->5->...->1, each at the downshift line, and the lower gear's
    turbine speed stays below its upshift line."""
    shifts = ramp_with_holds(at_ratios, u, -1)
    assert [(a, b) for a, b, *_ in shifts] == [(g, g - 1) for g in range(6, 1, -1)]
    up, down = shift_line(u, *N_UP) * RPM, shift_line(u, *N_DN) * RPM
    for old, new, w_out, w_in, gear in shifts:
        assert down - 20.0 * 0.01 * at_ratios[old - 1] <= w_out * at_ratios[old - 1] <= down
        assert gear == new
        assert w_in < up, (old, new, w_in / RPM, up / RPM)


@pytest.mark.parametrize("gear", [1, 2, 3, 4, 5, 6])
def test_no_shift_at_constant_speed(at_ratios, gear):
    """Constant output speed and throttle for 60 s, on a grid of throttles and of speeds across
    the gear's band (just inside both shift lines, and well outside): at most one shift event
    (at t = 0, possibly over several gears), then nothing."""
    for u in (0.0, 0.3, 0.6, 1.0):
        up, down = shift_line(u, *N_UP) * RPM, shift_line(u, *N_DN) * RPM
        r = at_ratios[gear - 1]
        for w_out in (0.999 * up / r, 1.001 * down / r, 0.5 * down / r, 1.5 * up / r):
            start = {"throttle": u, "w_out": w_out, "transmission.schedule.gear_start": gear}
            with Slave(project_fmu("ATGearbox"), start=start) as box:
                record = box.run(60.0, 0.1, ["gear", "transmission.schedule.t_shift"])
            events = np.unique(record["transmission.schedule.t_shift"])
            assert len(events) <= 2, (u, w_out)       # the start value and at most one shift
            assert np.all(record["gear"][1:] == record["gear"][1]), (u, w_out)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["up", "down"])
def test_no_hunting_when_the_speed_wanders_around_a_shift_line(at_ratios, kind):
    """Output speed oscillating +-2 % (period 5 s) around each shift line for 60 s at constant
    throttle: the shift happens once and is not undone (the hysteresis band is wider)."""
    for u in (0.1, 0.5, 0.9):
        for gear in range(1, 6) if kind == "up" else range(2, 7):
            line = shift_line(u, *(N_UP if kind == "up" else N_DN)) * RPM
            centre = line / at_ratios[gear - 1]
            start = {"throttle": u, "w_out": centre, "transmission.schedule.gear_start": gear}
            with Slave(project_fmu("ATGearbox"), start=start) as box:
                record = box.run(60.0, 0.05, ["gear"], inputs=lambda t, centre=centre: {
                    "w_out": centre * (1 + 0.02 * math.sin(2 * math.pi * t / 5))})
            changes = np.count_nonzero(np.diff(record["gear"]))
            assert changes <= 1, (u, gear, kind)


@pytest.mark.slow
def test_no_hunting_in_the_vehicle_at_constant_throttle():
    """VehicleAT at constant part throttle for 300 s: the vehicle settles at the speed where
    drag balances the engine; gears only go up on the way, and no shift happens once the speed
    is steady (the last 150 s)."""
    for u in (0.1, 0.2, 0.35, 0.5, 0.7, 0.9):
        with Slave(project_fmu("VehicleAT"), start={"throttle": u}) as vehicle:
            record = vehicle.run(300.0, 0.1, ["gear", "v"])
        gear = record["gear"]
        assert np.all(np.diff(gear) >= 0), u
        assert np.all(gear[record["time"] >= 150] == gear[-1]), u
        assert abs(record["v"][-1] - record["v"][-201]) / 20.0 < 0.01, u  # quasi-steady: < 0.01 m/s2


# ================================== electro-mechanical CVT =================================

W_OPT_FULL = 2426 * RPM    # Table 2's optimal speed at 100 % throttle: ratio_ref = W/w_out
RATIO_MIN_MAP = 44 / 72    # smallest ratio of the radii map (both radii at their stops)
CVT_OUT = ["ratio", "ratio_ref", "r_driver", "r_driven",
           "transmission.driver.motor.V", "transmission.driven.motor.V",
           "transmission.driver.R_rate", "transmission.driven.R_rate"]


def cvt_run(wanted, stop, h=0.01, r0=3.10):
    """CVT FMU at full throttle with the output speed chosen so that the OOL logic asks for the
    ratio wanted(t); starts at rest at ratio r0."""
    start = {"transmission.ratio_start": r0, "throttle": 1.0, "w_out": W_OPT_FULL / r0}
    with Slave(project_fmu("CVT"), start=start) as cvt:
        return cvt.run(stop, h, CVT_OUT, inputs=lambda t: {"w_out": W_OPT_FULL / wanted(t)})


def settling_time(t, y, target, t_step, y_before, band=0.02):
    """Time after t_step from which |y - target| stays within band |target - y_before|."""
    outside = np.nonzero((t >= t_step) & (np.abs(y - target) > band * abs(target - y_before)))[0]
    return 0.0 if len(outside) == 0 else t[outside[-1]] + (t[1] - t[0]) - t_step


def hold_voltage(table, g):
    """Voltage that holds a pulley still against gravity: the sum of the gravity terms of
    (17)-(19) with theta1 = theta2 = theta3, through the screw (2 mm lead, nut on the arm tip
    l1) and the design note's motor (R_a 0.5 Ohm, K_t 0.05 N m/A)."""
    m1, m2, m3, m4, m5 = table["M"]
    l1, l2, l4 = table["l"]["l1"], table["l"]["l2"], table["l"]["l4"]
    gravity = g * ((m1 / 2 + m2 + m3 + m4 + m5) * l1 + (m2 / 2 + m3 + m4 - m5) * l2
                   - (m4 / 2 + m5) * l4)
    n = 2 * math.pi * l1 / 0.002
    return 0.5 * gravity / (n * 0.05)


# The settling requirement stated for the ratio actuator: 2 % of the step within 0.5 s, for any
# step of the wanted ratio inside its range, full range included (faster than an AT shift of
# 0.4 s plus margin, and far faster than the vehicle's speed changes).
CVT_SETTLING = 0.5


@pytest.mark.parametrize("r0,r1", [(3.10, 1.25), (3.10, 0.61), (0.61, 3.10), (1.25, 1.20),
                                   (2.00, 2.10), (0.80, 0.61)])
def test_cvt_ratio_step(r0, r1):
    """A step of the wanted ratio at 1 s: the ratio and both radii settle (2 %) within the
    stated 0.5 s, and the ratio never leaves [0.61, 3.10] nor overshoots the target by more
    than the 2 % band."""
    result = cvt_run(lambda t: r0 if t < 1.0 - 1e-9 else r1, 4.0, h=0.005, r0=r0)
    t = result["time"]
    assert np.allclose(result["ratio_ref"][t > 1.0 + 1e-9], np.clip(r1, 0.61, 3.10), rtol=1e-12)
    target = np.clip(r1, RATIO_MIN_MAP, 3.10)      # what the radii map can reach
    assert settling_time(t, result["ratio"], target, 1.0, r0) <= CVT_SETTLING
    for radius in ("r_driver", "r_driven"):
        before, after = result[radius][0], result[radius][-1]
        assert settling_time(t, result[radius], after, 1.0, before) <= CVT_SETTLING
    low, high = min(r0, target), max(r0, target)
    assert result["ratio"].min() >= low - 0.02 * (high - low)
    assert result["ratio"].max() <= high + 0.02 * (high - low)


def test_cvt_ranges_hold_over_a_full_range_sweep(paper_tables):
    """Wanted ratio swept 3.10 -> 0.61 in 2 s, held, swept back, then stepped across the whole
    range both ways: the ratio stays in [0.61, 3.10] and both radii inside Table ranges to
    1 um (the end stops are reached without being pushed into); the sweep is followed within
    0.05 (2 % of the range) and the ratio is within 2 % of the range 0.5 s after it ends."""
    c = paper_tables["cvt"]

    def wanted(t):
        if t < 1.0:
            return 3.10
        if t < 3.0:
            return 3.10 + (0.61 - 3.10) * (t - 1.0) / 2.0
        if t < 5.0:
            return 0.61
        if t < 7.0:
            return 0.61 + (3.10 - 0.61) * (t - 5.0) / 2.0
        if t < 9.0:
            return 3.10
        return 0.61 if t < 11.0 else 3.10

    result = cvt_run(wanted, 13.0)
    t, ratio = result["time"], result["ratio"]
    tol = 1e-6
    for name, (lo, hi) in (("r_driver", c["driver_radius_mm"]), ("r_driven", c["driven_radius_mm"])):
        assert result[name].min() >= lo / 1000 - tol, name
        assert result[name].max() <= hi / 1000 + tol, name
    assert ratio.min() >= c["ratio_range"][0] and ratio.max() <= c["ratio_range"][1] + 1e-4
    assert ratio.max() == pytest.approx(3.10, abs=1e-3)
    assert ratio.min() == pytest.approx(RATIO_MIN_MAP, abs=1e-3)     # the radii map's smallest ratio
    span = c["ratio_range"][1] - c["ratio_range"][0]
    sweeping = ((t > 1.0) & (t < 3.0)) | ((t > 5.0) & (t < 7.0))
    wanted_ratio = np.clip(result["ratio_ref"], RATIO_MIN_MAP, 3.10)
    assert np.max(np.abs(ratio - wanted_ratio)[sweeping]) < 0.02 * span
    for end in (3.0, 7.0):
        after = (t >= end + 0.5) & (t < end + 2.0)
        assert np.max(np.abs(ratio - wanted_ratio)[after]) < 0.02 * span


def test_cvt_actuator_settles_at_constant_wanted_ratio(paper_tables):
    """After a large step the wanted ratio is held for 20 s: both motor voltages go to the
    voltage that holds the linkage against gravity (computed from Tables 4/5 and (17)-(19)),
    the radius rates to zero, and they stay there (no limit cycle: the voltage keeps its sign
    and its ripple is below 1 mV; the rate does not oscillate)."""
    g = paper_tables["table3_vehicle"]["gravity_m_s2"]
    for r0, r1 in ((3.10, 1.25), (3.10, 0.61), (0.61, 3.10)):
        result = cvt_run(lambda t, r0=r0, r1=r1: r0 if t < 0.5 else r1, 20.5, r0=r0)
        late = result["time"] >= 10.5
        for pulley, table in (("driver", "table4_driver_pulley"), ("driven", "table5_driven_pulley")):
            voltage = result[f"transmission.{pulley}.motor.V"]
            rate = result[f"transmission.{pulley}.R_rate"]
            v_hold = hold_voltage(paper_tables[table], g)
            assert np.all(np.abs(voltage[late] - v_hold) < 1e-3), (r0, r1, pulley)
            assert np.count_nonzero(np.diff(np.sign(voltage[late]))) == 0
            assert np.ptp(voltage[late]) < 1e-3
            assert np.all(np.abs(rate[late]) < 1e-6)


@pytest.mark.parametrize("w_out", [60.0, 120.0, 250.0])
def test_cvt_ool_target_is_table2(paper_tables, w_out):
    """The wanted ratio is the Table 2 optimal speed (bounded below at 1000 rpm) over the CVT
    output speed, clamped to [0.61, 3.10], at each of Table 2's throttle points."""
    table = paper_tables["table2_ool"]
    with Slave(project_fmu("CVT"), start={"w_out": w_out}) as cvt:
        for u, n_opt in zip(table["throttle_percent"], table["optimal_speed_rpm"]):
            cvt.set({"throttle": u / 100})
            cvt.step(0.01)
            expected = np.clip(max(n_opt, 1000.0) * RPM / w_out, 0.61, 3.10)
            assert cvt.get("ratio_ref") == pytest.approx(expected, rel=1e-12), u

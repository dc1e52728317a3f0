"""The cycle driver against a vehicle of known physics (a point mass with a lagging,
non-linear pedal, a power limit and brakes): it follows every shipped cycle within the EPA
tolerance, also when what it knows of the vehicle is wrong, and never presses both pedals."""
import math

import numpy as np
import pytest

from cosim import cycles
from cosim.controller import CycleDriver, DriverKnowledge
from cosim.drive_quality import speed_tolerance

# The paper's throttle characteristic (Table 2): fraction of full-load torque per throttle.
PEDAL = ((0.0, 0.1, 0.15, 0.2, 0.35, 0.5, 0.7, 0.85, 0.95, 1.0),
         tuple(x / 320.0 for x in (32, 93, 175, 213, 248, 282, 310, 316, 319, 320)))
TRUE = DriverKnowledge(mass=2600.0, A=250.0, B=5.0, C=1.2, power=110e3, tractive_force=14e3,
                       brake_force=25e3, pedal=PEDAL)


def drive(cycle, knowledge, true=TRUE, h=0.02, lag=0.3, grade=0.0, substeps=4):
    """Runs the driver on the point-mass vehicle `true`; returns time, speed, throttle, brake."""
    driver = CycleDriver(knowledge, h)
    n = int(round(cycle.duration / h))
    t = h * np.arange(n + 1)
    v, drive_force, brake_force = 0.0, 0.0, 0.0
    speed, throttle, brake = np.zeros(n + 1), np.zeros(n + 1), np.zeros(n + 1)
    for k in range(n):
        u, b = driver.update(v, grade, float(cycle.speed_at(t[k])),
                             float(cycle.speed_at(t[k] + driver.preview)))
        throttle[k], brake[k] = u, b
        torque = float(np.interp(u, *true.pedal))
        dt = h / substeps
        for _ in range(substeps):
            wanted = torque * min(true.tractive_force, true.power / max(v, 0.1))
            drive_force += dt / lag * (wanted - drive_force)
            brake_force += dt / 0.1 * (b * true.brake_force - brake_force)
            resisting = (true.A * math.tanh(v / 0.05) + true.B * v + true.C * v * v
                         + true.mass * true.gravity * math.sin(grade))
            # the brake holds the vehicle at rest (static friction), it does not reverse it
            net = drive_force - resisting - brake_force * (1.0 if v > 0 else 0.0)
            if v <= 0.0 and net < 0.0:
                net = 0.0
            v = max(v + dt * net / true.mass, 0.0)
        speed[k + 1] = v
    return t, speed, throttle, brake


@pytest.mark.slow
@pytest.mark.parametrize("name", cycles.available())
def test_driver_follows_every_cycle_within_the_epa_tolerance(name):
    cycle = cycles.load(name)
    t, v, throttle, brake = drive(cycle, TRUE)
    result = speed_tolerance(cycle.time, cycle.speed, t, v)
    assert result["violations"] == 0, result["excursions"]
    assert np.all((throttle == 0) | (brake == 0))
    assert np.trapezoid(v, t) == pytest.approx(cycle.distance, rel=0.01)


@pytest.mark.parametrize("wrong", [
    dict(mass=2600.0 * 1.15), dict(mass=2600.0 * 0.85), dict(A=0.0, B=0.0, C=0.6),
    dict(power=140e3, brake_force=18e3)])
@pytest.mark.slow
def test_driver_keeps_the_tolerance_when_its_knowledge_is_wrong(wrong):
    cycle = cycles.load("udds")
    knowledge = DriverKnowledge(**{**TRUE.__dict__, **wrong})
    t, v, throttle, brake = drive(cycle, knowledge)
    result = speed_tolerance(cycle.time, cycle.speed, t, v)
    assert result["violations"] == 0, result["excursions"]


def test_driver_on_a_downhill_holds_with_the_brake():
    cycle = cycles.Cycle("hold", "", "", np.array([0.0, 40.0, 100.0]),
                         np.array([0.0, 50 / 3.6, 50 / 3.6]))
    t, v, throttle, brake = drive(cycle, TRUE, grade=-math.atan(0.06))
    late = t > 60.0
    assert np.abs(v[late] - 50 / 3.6).max() < 0.2
    assert brake[late][:-1].min() > 0.0 and throttle[late].max() == 0.0


@pytest.mark.slow
def test_driver_holds_the_vehicle_at_a_stop_and_never_uses_both_pedals():
    cycle = cycles.load("nedc")
    t, v, throttle, brake = drive(cycle, TRUE)
    stopped = (cycle.speed_at(t) == 0) & (cycle.speed_at(t + 1.0) == 0) & (v < 0.1)
    assert brake[stopped][:-1].min() > 0.0 and throttle[stopped].max() == 0.0
    assert not np.any((throttle > 0) & (brake > 0))


def test_driver_refuses_bad_settings():
    with pytest.raises(ValueError, match="sample time"):
        CycleDriver(TRUE, 0.0)
    with pytest.raises(ValueError, match="preview"):
        CycleDriver(TRUE, 0.01, preview=0.001)
    with pytest.raises(ValueError, match="pedal map"):
        CycleDriver(DriverKnowledge(**{**TRUE.__dict__, "pedal": ((0, 1), (0.5, 0.5))}), 0.01)

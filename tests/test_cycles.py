"""Driving cycles and trace quality: the shipped schedules against the figures of their README
(the published ones), a user's CSV checked line by line, the EPA speed tolerance and the SAE
J2951 metrics against closed forms."""
import math
import os
import re

import numpy as np
import pytest

from cosim import cycles
from cosim.drive_quality import EFFECTIVE_MASS, MPH, RoadLoad, j2951, smooth, speed_tolerance


def readme_table():
    """{file: {"duration", "points", "distance_km", "max_kmh"}} from cosim/data/cycles/README.md."""
    with open(os.path.join(cycles.CYCLE_DIR, "README.md"), encoding="utf-8") as f:
        text = f.read()
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 6 and cells[0].endswith(".csv"):
            number = r"([0-9.]+)"
            rows[cells[0]] = {
                "duration": float(re.match(number, cells[2]).group(1)),
                "points": int(cells[3]),
                "distance_km": float(re.match(number, cells[4]).group(1)),
                "max_kmh": float(re.match(number, cells[5]).group(1)),
                "notes": cells[4]}
    return rows


@pytest.mark.parametrize("name", cycles.available())
def test_shipped_cycle_matches_its_published_figures(name):
    cycle = cycles.load(name)
    published = readme_table()[cycles.SHIPPED[name]]
    assert len(cycle.time) == published["points"]
    assert cycle.duration == published["duration"]
    # the README gives the distance to 10 m and the speed to 0.01 km/h
    assert cycle.distance / 1000 == pytest.approx(published["distance_km"], abs=0.005 + 1e-9)
    assert cycle.max_speed * 3.6 == pytest.approx(published["max_kmh"], abs=0.005 + 1e-9)
    assert np.all(np.diff(cycle.time) == 1.0)     # 1 Hz schedules
    assert cycle.speed[0] == 0.0 and cycle.speed[-1] == 0.0
    assert cycle.description


def test_wltc_sum_of_speeds_is_the_gtr_figure():
    published = readme_table()["wltc3b.csv"]["notes"]
    total = float(re.search(r"sum of speeds ([0-9.]+)", published).group(1))
    assert float(np.sum(cycles.load("wltc").speed * 3.6)) == pytest.approx(total, abs=0.05)


def test_speed_and_acceleration_are_linear_between_points():
    cycle = cycles.load("udds")
    k = int(np.argmax(np.diff(cycle.speed)))          # the steepest rise
    t = cycle.time[k] + 0.25
    slope = (cycle.speed[k + 1] - cycle.speed[k]) / (cycle.time[k + 1] - cycle.time[k])
    assert cycle.speed_at(t) == pytest.approx(cycle.speed[k] + 0.25 * slope)
    assert cycle.acceleration_at(t) == pytest.approx(slope)
    assert cycle.acceleration_at(cycle.duration + 5.0) == 0.0
    assert cycle.speed_at(cycle.duration + 5.0) == cycle.speed[-1]


def write(tmp_path, text, name="my.csv", mode="w"):
    path = tmp_path / name
    if mode == "wb":
        path.write_bytes(text)
    else:
        path.write_text(text)
    return str(path)


GOOD = "# my schedule\ntime [s],speed [km/h]\n0,0\n1,3.6\n2,7.2\n3,0\n"


def test_a_users_cycle_file_is_read():
    import tempfile
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "mine.csv")
        with open(path, "w") as f:
            f.write(GOOD)
        cycle = cycles.load(path)
    assert cycle.name == "mine" and cycle.description == "my schedule"
    assert cycle.speed.tolist() == [0.0, 1.0, 2.0, 0.0]
    assert cycle.distance == pytest.approx(0.5 + 1.5 + 1.0)


@pytest.mark.parametrize("text,line,message", [
    ("# x\ntime,speed\n0,0\n1,1\n", 2, "header is 'time,speed'"),
    ("time [s],speed [km/h]\n0,0\n2,5\n2,6\n", 4, "time 2 s does not increase"),
    ("time [s],speed [km/h]\n0,0\n1,5\n0.5,6\n", 4, "time 0.5 s does not increase"),
    ("time [s],speed [km/h]\n0,0\n1,-0.5\n", 3, "negative speed -0.5 km/h"),
    ("time [s],speed [km/h]\n0,0\n1,fast\n", 3, "not two numbers"),
    ("time [s],speed [km/h]\n0,0\n1,nan\n", 3, "not finite"),
    ("time [s],speed [km/h]\n0,0\n1,2,3\n", 3, "expected two columns"),
    ("time [s],speed [km/h]\n1,0\n2,2\n", 2, "first point must be at time 0"),
    ("time [s],speed [km/h]\n0,0\n", 2, "at least two points"),
    ("", 1, "no header"),
])
def test_a_bad_cycle_file_is_refused_naming_file_and_line(tmp_path, text, line, message):
    path = write(tmp_path, text)
    with pytest.raises(cycles.CycleError) as info:
        cycles.load(path)
    assert str(info.value).startswith(f"{path}:{line}: ")
    assert message in str(info.value)


def test_unreadable_cycle_files_are_refused_by_name(tmp_path):
    for path, message in ((str(tmp_path / "none.csv"), "no such cycle file"),
                          (str(tmp_path), "is a directory"),
                          (write(tmp_path, b"time [s],speed [km/h]\n0,\xff\n", mode="wb"),
                           "not UTF-8")):
        with pytest.raises(cycles.CycleError, match=re.escape(path) + ".*" + message):
            cycles.load(path)



@pytest.mark.parametrize("special", ["/dev/zero", "fifo"])
def test_a_device_or_a_pipe_is_refused_before_it_is_read(tmp_path, special):
    """/dev/zero exhausted the memory and a FIFO blocked forever (its open() waits for a
    writer)."""
    path = special
    if special == "fifo":
        path = str(tmp_path / "cycle.csv")
        os.mkfifo(path)
    with pytest.raises(cycles.CycleError, match=re.escape(path) + ": not a regular file"):
        cycles.load(path)


@pytest.mark.slow
def test_a_cycle_file_too_large_or_too_long_is_refused_before_it_is_parsed(tmp_path):
    big = tmp_path / "big.csv"
    with open(big, "wb") as f:
        f.truncate(cycles.MAX_TABLE_BYTES + 1)
    with pytest.raises(cycles.CycleError, match="bytes, more than a cycle file may have"):
        cycles.load(str(big))
    rows = "\n".join(f"{k},1" for k in range(cycles.MAX_POINTS + 1))
    long = write(tmp_path, "time [s],speed [km/h]\n" + rows + "\n")
    with pytest.raises(cycles.CycleError, match=re.escape(long) + r":1: 1000001 rows, more than"):
        cycles.load(long)


def test_a_byte_order_mark_is_not_part_of_the_header(tmp_path):
    """Spreadsheets save UTF-8 CSV with a byte-order mark; it made the header differ from the
    expected one in a character the message could not show."""
    path = write(tmp_path, "\ufefftime [s],speed [km/h]\n0,0\n10,36\n")
    assert cycles.load(path).distance == pytest.approx(50.0)


# ---- the EPA speed tolerance ----

RAMP_T = np.array([0.0, 10.0, 20.0, 30.0, 40.0])
RAMP_V = np.array([0.0, 0.0, 10.0, 10.0, 0.0])     # 1 m/s² up, hold, 1 m/s² down


def test_tolerance_limits_are_the_schedule_extremes_within_one_second():
    t = np.array([5.0, 15.0, 20.0, 20.5, 25.0, 35.0])
    result = speed_tolerance(RAMP_T, RAMP_V, t, np.interp(t, RAMP_T, RAMP_V))
    band = 2 * MPH
    # on the ramp up the lowest point within 1 s is 1 s earlier, the highest 1 s later;
    # at the corner (20 s) the highest point is the corner itself.
    assert result["lower"].tolist() == pytest.approx([-band, 4.0 - band, 9.0 - band,
                                                      9.5 - band, 10.0 - band, 4.0 - band])
    assert result["upper"].tolist() == pytest.approx([band, 6.0 + band, 10.0 + band,
                                                      10.0 + band, 10.0 + band, 6.0 + band])
    assert result["violations"] == 0 and result["seconds_outside"] == 0.0


def test_a_trace_late_by_more_than_the_band_allows_is_counted_once_per_ramp():
    t = np.arange(0.0, 45.0, 0.01)
    # 3 s late on a 1 m/s² ramp: 3 m/s below the target, 2 m/s below the lowest point
    # within 1 s: outside by 2 - 0.894 m/s on both ramps (below going up, above going down).
    late = np.interp(t - 3.0, RAMP_T, RAMP_V)
    result = speed_tolerance(RAMP_T, RAMP_V, t, late)
    assert [kind for _, _, kind in result["excursions"]] == ["below", "above"]
    assert result["violations"] == 2 and result["long_violations"] == 2
    band = 2 * MPH
    # going up: below once v_t(t - 1) - band > v_t(t - 3), from 11 s + band until the
    # driven trace reaches the hold's lower limit 10 - band at 23 s - band
    (start, end, _), (start_down, end_down, _) = result["excursions"]
    assert start == pytest.approx(11.0 + band, abs=0.011)
    assert end == pytest.approx(23.0 - band, abs=0.011)
    # going down: above once 10 > v_t(t - 1) + band, until 43 - t falls below band
    assert start_down == pytest.approx(31.0 + band, abs=0.011)
    assert end_down == pytest.approx(43.0 - band, abs=0.011)
    # within 1 s late: never outside
    assert speed_tolerance(RAMP_T, RAMP_V, t, np.interp(t - 1.0, RAMP_T, RAMP_V))["violations"] == 0


def test_a_short_excursion_is_a_violation_but_not_a_long_one():
    t = np.arange(0.0, 40.0, 0.1)
    v = np.interp(t, RAMP_T, RAMP_V)
    v[(t >= 25.0) & (t < 26.0)] += 1.0        # 1 s of 1 m/s too fast on the hold
    result = speed_tolerance(RAMP_T, RAMP_V, t, v)
    assert result["violations"] == 1 and result["long_violations"] == 0
    assert result["seconds_outside"] == pytest.approx(1.0)


# ---- SAE J2951 ----

def test_smoothing_keeps_straight_lines_and_the_sum_of_a_pulse():
    line = 3.0 + 0.5 * np.arange(20)
    assert np.allclose(smooth(line), line)
    pulse = np.zeros(30)
    pulse[15] = 1.0
    filtered = smooth(pulse)
    assert filtered.sum() == pytest.approx(1.0)
    assert filtered[15] == pytest.approx(5 / 25)   # triangle of the two box filters


def trapezoid(scale=1.0, t=None):
    """Target: idle, 1 m/s² to 10 m/s, 20 s hold, 1 m/s² down, idle; driven: scaled speed."""
    times = np.array([0.0, 5.0, 15.0, 35.0, 45.0, 50.0])
    speeds = np.array([0.0, 0.0, 10.0, 10.0, 0.0, 0.0])
    t = np.arange(0.0, 50.0 + 1e-9, 0.01) if t is None else t
    return times, speeds, t, scale * np.interp(t, times, speeds)


def test_j2951_of_a_perfect_trace_is_zero():
    times, speeds, t, v = trapezoid()
    m = j2951(times, speeds, t, v, RoadLoad(A=150.0, B=2.0, C=0.8, etw=1500.0))
    for key in ("ER", "DR", "EER", "ASCR", "IWR", "RMSSE_kmh"):
        assert abs(m[key]) < 1e-9, key


def test_j2951_closed_forms_of_a_trace_two_percent_fast():
    """Driven 2 % faster everywhere: distance and speed change scale by 1.02, inertial work
    (Me ∫ a v dt over the rise) by 1.02², the speed error is 0.02 v."""
    times, speeds, t, v = trapezoid(scale=1.02)
    etw = 1500.0
    m = j2951(times, speeds, t, v, RoadLoad(A=150.0, B=0.0, C=0.0, etw=etw))
    assert m["D_target"] == pytest.approx(300.0, rel=1e-3)          # 50 + 200 + 50 m
    assert m["DR"] == pytest.approx(2.0, abs=1e-6)
    assert m["ASC_target"] == pytest.approx(20.0, rel=1e-3)         # up 10 m/s, down 10 m/s
    assert m["ASCR"] == pytest.approx(2.0, abs=1e-6)
    assert m["IW_target"] == pytest.approx(EFFECTIVE_MASS * etw * 10.0 ** 2 / 2, rel=2e-3)
    assert m["IWR"] == pytest.approx(100 * (1.02 ** 2 - 1), abs=0.05)
    # RMSSE: 0.02 v over the trace, v² averaged over the 10 Hz grid
    grid = np.arange(0.0, 50.0 + 1e-9, 0.1)
    rms = 0.02 * math.sqrt(np.mean(np.interp(grid, times, speeds) ** 2))
    assert m["RMSSE_kmh"] == pytest.approx(rms * 3.6, rel=5e-3)
    assert m["RMSSE_mph"] == pytest.approx(rms / MPH, rel=5e-3)


def test_j2951_energy_rating_counts_only_positive_tractive_work():
    """With a pure inertial road (A = B = C = 0) the cycle energy is the inertial work of the
    rise: the fall's negative force is not counted.  EER then follows from ER and DR."""
    times, speeds, t, v = trapezoid(scale=0.99)
    m = j2951(times, speeds, t, v, RoadLoad(A=0.0, B=0.0, C=0.0, etw=2000.0))
    assert m["CE_target"] == pytest.approx(m["IW_target"], rel=1e-12)
    assert m["ER"] == pytest.approx(100 * (0.99 ** 2 - 1), abs=0.05)
    assert m["EER"] == pytest.approx(100 * (1 - (1 + m["DR"] / 100) / (1 + m["ER"] / 100)))
    assert m["EER"] == pytest.approx(100 * (1 - 0.99 / 0.99 ** 2), abs=0.05)


def test_j2951_of_a_quadratic_drag_at_constant_speed():
    """At a steady speed only the road load works: CE = (A + B v + C v²) D."""
    times = np.array([0.0, 100.0])
    speeds = np.array([20.0, 20.0])
    t = np.arange(0.0, 100.0 + 1e-9, 0.05)
    road = RoadLoad(A=100.0, B=3.0, C=0.5, etw=2500.0)
    m = j2951(times, speeds, t, np.full_like(t, 20.0), road)
    assert m["CE_target"] == pytest.approx((100.0 + 60.0 + 200.0) * 20.0 * 100.0, rel=1e-9)
    assert m["ER"] == pytest.approx(0.0, abs=1e-9)
    assert math.isnan(m["ASCR"]) and math.isnan(m["IWR"])    # no speed change to rate


def test_j2951_refuses_traces_that_do_not_overlap_or_a_target_that_stands():
    times, speeds, t, v = trapezoid()
    road = RoadLoad(A=1.0, B=0.0, C=0.0, etw=1.0)
    with pytest.raises(ValueError, match="overlap"):
        j2951(times, speeds, t + 100.0, v, road)
    with pytest.raises(ValueError, match="moves"):
        j2951(times, 0 * speeds, t, v, road)

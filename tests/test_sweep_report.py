"""The study report (heat map, Pareto front, summary) from rows whose figures are made up, so
that what it shows can be worked out by hand."""
import os

import pytest
from conftest import project_fmu
from sweep_helpers import FMU_DIR, write_study

from cosim.sweep import load
from cosim.sweep.report import heatmap_cells, pareto_front, point_values, write_report


def test_pareto_front_is_the_points_no_other_beats_in_both():
    points = [(5.0, 0.30), (4.0, 0.32), (6.0, 0.25), (5.5, 0.31), (4.0, 0.35), (7.0, 0.25)]
    assert pareto_front(points) == [1, 0, 2]


@pytest.fixture
def study(tmp_path):
    project_fmu("Vehicle")
    return load(write_study(str(tmp_path), 'systems = ["at", "cvt"]\n[factors]\nsurface = ["dry", "ice"]\n'
                                           'grade_percent = [0, 6]\n"vehicle.chassis.m" = [2400.0, 3400.0]\n'),
                fmu_dir=FMU_DIR)


def rows_of(study, fuel, time):
    """Rows for every case with fuel(system, point) and time(system, point)."""
    rows = []
    for case in study.cases:
        rows.append({"case": case.key, "point": case.point, "system": case.system, **case.factors,
                     "status": "ok", "fuel_kg": fuel(case.system, study.points[case.point]),
                     "time_to_60_kmh_s": time(case.system, study.points[case.point]),
                     "wall_time_s": 0.1, "worker": "w", "error": ""})
    return rows


@pytest.mark.slow
def test_heatmap_is_the_mean_difference_over_the_other_factors(study, tmp_path):
    # AT burns 1 kg; the CVT 2 % less on dry, 4 % more on ice, and 1 % more again at 3400 kg
    def fuel(system, p):
        if system == "at":
            return 1.0
        return 1.0 + (-0.02 if p["surface"] == "dry" else 0.04) + (0.01 if p["vehicle.chassis.m"] == 3400.0 else 0.0)
    rows = rows_of(study, fuel, lambda system, p: 5.0 if system == "at" else 5.1)
    values = point_values(study, rows)
    assert len(values) == 8
    x_labels, y_labels, cells = heatmap_cells(study, values)
    assert (x_labels, y_labels) == (["dry", "ice"], ["0", "6"])
    for (i, _), vs in cells.items():
        expected = {0: [-2.0, -1.0], 1: [4.0, 5.0]}[i]
        assert sorted(vs) == pytest.approx(expected, abs=1e-12)
    written = write_report(study, rows, str(tmp_path))
    assert [os.path.basename(p) for p in written] == ["heatmap.png", "pareto.png", "summary.md"]
    summary = open(written[-1]).read()
    assert "| 0 | -1.50 (-2.00…-1.00) | +4.50 (+4.00…+5.00) |" in summary
    assert "`cvt` has the lower fuel_kg at 4 of 8 points" in summary


@pytest.mark.slow
def test_a_failed_case_leaves_its_point_out_and_is_listed(study, tmp_path):
    rows = rows_of(study, lambda system, p: 1.0 if system == "at" else 0.9, lambda system, p: 5.0)
    rows[1].update(status="failed", fuel_kg=None, error="FMU 'vehicle' (Vehicle) returned Error")
    assert len(point_values(study, rows)) == 7
    summary = open(write_report(study, rows, str(tmp_path))[-1]).read()
    assert "## Cases that failed" in summary and "| failed | FMU 'vehicle' (Vehicle) returned Error |" in summary

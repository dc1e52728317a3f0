"""What a study found, from its table: a heat map, a scatter with the Pareto front, a summary,
written as one result set, report/, beside the table (results/sweeps/<study>/report/).

- heatmap.png: over the two factors of [plots] heatmap (default: the study's first two), the
  difference of the metric between the two systems of [plots] difference, 100 (b - a) / a in %
  per design point (default: fuel, the study's first two systems; a study of one system shows
  the metric itself), each cell the mean over the points in it (the other factors), with the
  range where it holds several.  A numeric factor with more than 10 values is binned.
- pareto.png: the figures [plots] pareto = [x, y] (default: time to 60 km/h and fuel) of every
  case that succeeded, a colour per system, the cases no other case beats in both marked.
- summary.md: the counts, the heat map as a table, where and by how much b beats a (overall
  and per level of each factor), the Pareto front, the failed cases and their errors.
"""
from __future__ import annotations

import math
import os
import statistics

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..plots import COLORS  # noqa: E402
from ..results import atomic_write, publish, write_text  # noqa: E402

REPORT_SET = "report"      # the result set of the plots and the summary, beside the table
MAX_LEVELS = 10
BINS = 8


class ReportError(Exception):
    """A [plots] figure that the table does not have."""


def _levels(values):
    """(labels, index of each value): the distinct values in order, or bins of a numeric
    factor with many values."""
    distinct = list(dict.fromkeys(values))
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in distinct)
    if numeric:
        distinct.sort()
    if not numeric or len(distinct) <= MAX_LEVELS:
        position = {repr(v): k for k, v in enumerate(distinct)}
        return [_label(v) for v in distinct], [position[repr(v)] for v in values]
    low, high = distinct[0], distinct[-1]
    width = (high - low) / BINS
    edges = [low + k * width for k in range(BINS + 1)]
    labels = [f"{_label(edges[k])}–{_label(edges[k + 1])}" for k in range(BINS)]
    return labels, [min(int((v - low) / width), BINS - 1) for v in values]


def _label(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def point_values(study, rows) -> dict:
    """{design point: value} the heat map shows: the difference in % of the metric between the
    two systems of [plots] difference, or the metric of the study's one system."""
    metric = study.plots["metric"]
    by_point = {}
    for row in rows:
        if row["status"] == "ok" and row.get(metric) is not None:
            by_point.setdefault(row["point"], {})[row["system"]] = row[metric]
    if len(study.systems) == 1:
        return {p: v[study.systems[0]] for p, v in by_point.items() if study.systems[0] in v}
    a, b = study.plots["difference"]
    return {p: 100.0 * (v[b] - v[a]) / v[a] for p, v in by_point.items()
            if a in v and b in v and v[a] != 0}


def _what(study) -> tuple:
    """(title, colour bar label) of the heat map."""
    metric = study.plots["metric"]
    if len(study.systems) == 1:
        return f"{metric} of {study.systems[0]}", metric
    a, b = study.plots["difference"]
    return f"{metric}: {b} against {a}", f"100 ({b} − {a}) / {a} [%]"


def heatmap_cells(study, values: dict) -> tuple:
    """(x labels, y labels, {(i, j): [values]}) over the heat map's factors."""
    names = study.plots["heatmap"]
    points = [study.points[p] for p in values]
    x_labels, x_index = _levels([pt[names[0]] for pt in points])
    if len(names) > 1:
        y_labels, y_index = _levels([pt[names[1]] for pt in points])
    else:
        y_labels, y_index = [""], [0] * len(points)
    cells = {}
    for value, i, j in zip(values.values(), x_index, y_index):
        cells.setdefault((i, j), []).append(value)
    return x_labels, y_labels, cells


def plot_heatmap(study, values: dict, path: str) -> None:
    import numpy as np
    names = study.plots["heatmap"]
    x_labels, y_labels, cells = heatmap_cells(study, values)
    grid = np.full((len(y_labels), len(x_labels)), np.nan)
    for (i, j), vs in cells.items():
        grid[j, i] = statistics.fmean(vs)
    fig, ax = plt.subplots(figsize=(1.6 * len(x_labels) + 3, 0.9 * len(y_labels) + 2.5))
    title, label = _what(study)
    if len(study.systems) > 1:
        limit = float(np.nanmax(np.abs(grid))) if np.isfinite(grid).any() else 1.0
        image = ax.imshow(grid, cmap="RdBu_r", vmin=-limit, vmax=limit, origin="lower", aspect="auto")
    else:
        image = ax.imshow(grid, cmap="viridis", origin="lower", aspect="auto")
    fig.colorbar(image, ax=ax, label=label)
    for (i, j), vs in cells.items():
        text = f"{statistics.fmean(vs):+.2f}" if len(study.systems) > 1 else f"{statistics.fmean(vs):.4g}"
        if len(vs) > 1:
            text += f"\n{min(vs):+.2f}…{max(vs):+.2f}" if len(study.systems) > 1 else f"\n{min(vs):.4g}…{max(vs):.4g}"
        ax.text(i, j, text, ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(x_labels)), x_labels)
    ax.set_yticks(range(len(y_labels)), y_labels)
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1] if len(names) > 1 else "")
    others = [f for f in study.factor_names() if f not in names]
    ax.set_title(f"{study.name}: {title}" + (f"\nmean (range) over {', '.join(others)}" if others else ""))
    _save(fig, path)


def pareto_front(points: list) -> list:
    """The indices of the (x, y) points no other point beats in both (both minimised), by x."""
    order = sorted(range(len(points)), key=lambda k: points[k])
    front, best = [], math.inf
    for k in order:
        if points[k][1] < best:
            front.append(k)
            best = points[k][1]
    return front


def _figure_pairs(study, rows) -> tuple:
    x, y = study.plots["pareto"]
    chosen = [r for r in rows if r["status"] == "ok" and r.get(x) is not None and r.get(y) is not None]
    return chosen, [(r[x], r[y]) for r in chosen]


def plot_pareto(study, rows, path: str) -> None:
    x, y = study.plots["pareto"]
    chosen, pairs = _figure_pairs(study, rows)
    front = pareto_front(pairs)
    fig, ax = plt.subplots(figsize=(8, 6))
    for system, color in zip(study.systems, COLORS * len(study.systems)):
        mine = [p for r, p in zip(chosen, pairs) if r["system"] == system]
        ax.scatter([p[0] for p in mine], [p[1] for p in mine], s=18, color=color, alpha=0.7,
                   label=system)
    ax.step([pairs[k][0] for k in front], [pairs[k][1] for k in front], where="post", color="k",
            lw=1.0, label="Pareto front")
    ax.scatter([pairs[k][0] for k in front], [pairs[k][1] for k in front], s=60,
               facecolors="none", edgecolors="k")
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.grid(True, alpha=0.3)
    ax.legend()
    left_out = sum(r["status"] == "ok" for r in rows) - len(chosen)
    ax.set_title(f"{study.name}: {y} against {x}, both minimised"
                 + (f"\n({left_out} cases without a value left out)" if left_out else ""))
    _save(fig, path)


def _save(fig, path):
    fig.tight_layout()
    with atomic_write(path, "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)


def _check_columns(study, rows):
    present = {key for row in rows for key in row}
    for key in [study.plots["metric"]] + list(study.plots["pareto"]):
        if rows and any(r["status"] == "ok" for r in rows) and key not in present:
            raise ReportError(f"{study.path}: [plots] figure '{key}' is not a column of the table "
                              f"(figures: {', '.join(sorted(present))})")


def summary_markdown(study, rows, values: dict) -> str:
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] != "ok"]
    lines = [f"# Study `{study.name}`", "", study.description, "",
             f"{len(study.points)} design points ({study.design}) × {len(study.systems)} systems "
             f"({', '.join(study.systems)}) = {len(study.cases)} cases; in the table {len(rows)}: "
             f"{len(ok)} ok, {len(failed)} failed or not physically plausible. Factors: "
             + ", ".join(f"`{f}`" for f in study.factor_names()) + "."]
    title, label = _what(study)
    if values:
        x_labels, y_labels, cells = heatmap_cells(study, values)
        names = study.plots["heatmap"]
        lines += ["", f"## {title}: {label}", "",
                  "Mean over the points of each cell (the other factors), range in brackets.", "",
                  f"| {names[1] if len(names) > 1 else ''} \\ {names[0]} | " + " | ".join(x_labels) + " |",
                  "|---|" + "---|" * len(x_labels)]
        for j, y_label in enumerate(y_labels):
            row_cells = []
            for i in range(len(x_labels)):
                vs = cells.get((i, j))
                row_cells.append("–" if not vs else f"{statistics.fmean(vs):+.2f}"
                                 + (f" ({min(vs):+.2f}…{max(vs):+.2f})" if len(vs) > 1 else ""))
            lines.append(f"| {y_label} | " + " | ".join(row_cells) + " |")
        if len(study.systems) > 1:
            a, b = study.plots["difference"]
            wins = [v for v in values.values() if v < 0]
            lines += ["", f"`{b}` has the lower {study.plots['metric']} at {len(wins)} of "
                      f"{len(values)} points; the difference is {min(values.values()):+.2f} … "
                      f"{max(values.values()):+.2f} % (median {statistics.median(values.values()):+.2f} %).",
                      "", "| factor | level | points | lower | mean difference [%] |", "|---|---|---|---|---|"]
            for name in study.factor_names():
                labels, index = _levels([study.points[p][name] for p in values])
                for k, level in enumerate(labels):
                    vs = [v for v, i in zip(values.values(), index) if i == k]
                    lines.append(f"| {name} | {level} | {len(vs)} | {sum(v < 0 for v in vs)} | "
                                 f"{statistics.fmean(vs):+.2f} |")
    chosen, pairs = _figure_pairs(study, rows)
    if pairs:
        x, y = study.plots["pareto"]
        lines += ["", f"## Pareto front of `{x}` and `{y}` (both minimised)", "",
                  "| system | " + " | ".join(study.factor_names()) + f" | {x} | {y} |",
                  "|---|" + "---|" * (len(study.factor_names()) + 2)]
        for k in pareto_front(pairs):
            r = chosen[k]
            lines.append(f"| {r['system']} | " + " | ".join(_label(r[f]) for f in study.factor_names())
                         + f" | {pairs[k][0]:.4g} | {pairs[k][1]:.4g} |")
    if failed:
        lines += ["", "## Cases that failed or are not physically plausible", "",
                  "| system | " + " | ".join(study.factor_names()) + " | status | error |",
                  "|---|" + "---|" * (len(study.factor_names()) + 2)]
        for r in failed:
            error = (r.get("error") or "").replace("|", "/")
            lines.append(f"| {r['system']} | " + " | ".join(_label(r[f]) for f in study.factor_names())
                         + f" | {r['status']} | {error[:300]} |")
    return "\n".join(lines) + "\n"


def write_report(study, rows, directory: str) -> list:
    """Writes heatmap.png, pareto.png (when there is something to show) and summary.md as the
    result set <directory>/report/ (cosim.results.publish: the three of one table, replaced
    whole); returns their paths.  Raises ReportError for a [plots] figure the table lacks,
    ResultsError for a directory that cannot take the set."""
    _check_columns(study, rows)
    values = point_values(study, rows)
    names = []
    with publish(directory, REPORT_SET) as staging:
        if values:
            names.append("heatmap.png")
            plot_heatmap(study, values, os.path.join(staging, names[-1]))
        if _figure_pairs(study, rows)[1]:
            names.append("pareto.png")
            plot_pareto(study, rows, os.path.join(staging, names[-1]))
        names.append("summary.md")
        write_text(os.path.join(staging, names[-1]), summary_markdown(study, rows, values))
    return [os.path.join(directory, REPORT_SET, name) for name in names]

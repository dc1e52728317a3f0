"""Writing results: CSV time series with units in the header, written atomically so that a
failed run never leaves a file that looks complete."""
from __future__ import annotations

import csv
import json
import os
import tempfile
from contextlib import contextmanager


@contextmanager
def atomic_write(path: str, mode: str = "w"):
    """Opens a temporary file next to `path`; renames it to `path` only if the block succeeds."""
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, partial = tempfile.mkstemp(dir=directory, prefix=".partial-", suffix=os.path.basename(path))
    try:
        with os.fdopen(fd, mode, newline="" if "b" not in mode else None) as f:
            yield f
        os.replace(partial, path)
    except BaseException:
        os.unlink(partial)
        raise


def write_csv(path: str, columns: dict) -> None:
    """Writes columns {name: (values, unit)} as CSV; the header cells read 'name [unit]'.
    All value sequences must have the same length (raises ValueError otherwise)."""
    lengths = {len(values) for values, _ in columns.values()}
    if len(lengths) != 1:
        raise ValueError(f"{path}: columns of different lengths {sorted(lengths)}")
    header = [f"{name} [{unit}]" for name, (_, unit) in columns.items()]
    with atomic_write(path) as f:
        writer = csv.writer(f)
        writer.writerow(header)
        for row in zip(*(values for values, _ in columns.values())):
            writer.writerow([f"{v:.10g}" if isinstance(v, float) else v for v in row])


def read_csv(path: str) -> dict:
    """{name: [float values]} of a CSV written by write_csv (units stripped from the names)."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        names = [cell.rsplit(" [", 1)[0] for cell in next(reader)]
        rows = [[float(v) for v in row] for row in reader]
    return {name: [row[k] for row in rows] for k, name in enumerate(names)}


def write_json(path: str, data) -> None:
    with atomic_write(path) as f:
        json.dump(data, f, indent=2, sort_keys=False)
        f.write("\n")


def write_text(path: str, text: str) -> None:
    with atomic_write(path) as f:
        f.write(text)

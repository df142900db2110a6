"""The sweep CSV: one row per lane, floats written with ``repr`` so they read back bit-exact."""

from __future__ import annotations

import csv

import numpy as np

from vibro_ros.sweep.runner import SweepResult

def write_csv(result: SweepResult, path: str) -> None:
    """One row per lane: lane, the swept values, natural frequencies, BatchResult.COLUMNS."""
    names = list(result.columns)
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(names)
        for i in range(len(result.columns["lane"])):
            row = []
            for n in names:
                v = result.columns[n][i]
                row.append(repr(float(v)) if isinstance(v, (float, np.floating)) else
                           (str(bool(v)).lower() if isinstance(v, (bool, np.bool_)) else v))
            writer.writerow(row)


def read_csv(path: str) -> dict[str, np.ndarray]:
    """A sweep CSV back as columns (numbers as floats, flags as bools, status as text)."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    out = {}
    for name in rows[0] if rows else []:
        col = [r[name] for r in rows]
        if name == "status":
            out[name] = np.array(col, dtype=object)
        elif name in ("valid", "detached"):
            out[name] = np.array([c == "true" for c in col])
        else:
            out[name] = np.array([float(c) for c in col])
    return out

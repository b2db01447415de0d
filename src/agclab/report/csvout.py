"""CSV output of report tables (raw values, full precision)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from agclab.report.doc import Table

__all__ = ["write_csv"]


def _raw(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isnan(v):
            return ""
        return repr(v)
    return str(v)


def write_csv(table: Table, root: str | Path) -> Path:
    """Write ``table`` to ``root/tables/<id>.csv``; returns the path."""
    p = Path(root) / table.csv
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(table.columns)
        for r in table.rows:
            w.writerow([_raw(v) for v in r])
    return p

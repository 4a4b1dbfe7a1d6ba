"""Read a SITL walker's ground truth (`NAME.truth.csv`) and find it at a PDR's footfalls.

`index,t_s,x_m,y_m,heading_rad,region[,sample]` (written by sitl/record_io.py): one row per
true footfall, row 0 the standstill at the start; `x_m`, `y_m` where the foot stood (the
building's frame, m), `heading_rad` the heading of the stride that ended there (row 0: the
first stride's), `sample` (IMU walkers only) the IMU sample, as the data row of
`NAME.imu.csv`, at which the foot landed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hde_link.core.types import MAX_POSE_M, MAX_POSE_THETA_RAD
from hde_link.io.errors import InputError
from hde_link.io.imu_csv import csv_records
from hde_link.io.intervals_csv import MAX_INDEX
from hde_link.io.text import finite_cells, read_text

COLUMNS = ("index", "x_m", "y_m", "heading_rad")


@dataclass
class WalkerTruth:
    """index: true footfall numbers, increasing from the start row; x_m, y_m: where the foot
    stood, m; heading_rad: the stride's heading, rad; sample: the IMU data row of each
    landing, increasing (None: a footfall-level walker's truth, which has none)."""

    index: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    heading_rad: np.ndarray
    sample: np.ndarray | None


def read_walker_truth(path: str | Path) -> WalkerTruth:
    """Read `path` (module docstring).

    Raises:
        InputError: a missing column, a truncated row, a cell that is not a finite number
            (or, for index and sample, not a whole number), an index or sample that does not
            increase, a position or heading beyond any building, no row at all; naming the
            line. OSError: the file cannot be read.
    """
    name = str(path)
    records = csv_records(read_text(path), Path(path))
    head_line, row = next(records, (1, []))
    header = [h.strip() for h in row]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise InputError(name, head_line, f"missing column(s) {', '.join(missing)}: not a "
                                          "walker's truth (index,t_s,x_m,y_m,heading_rad,...)")
    columns = COLUMNS + (("sample",) if "sample" in header else ())
    idx = [header.index(c) for c in columns]
    rows: list[list[float]] = []
    for line, cells in records:
        if not cells or all(not c.strip() for c in cells):
            continue
        rows.append(_parse_row(cells, columns, idx, rows[-1] if rows else None, line, name))
    if not rows:
        raise InputError(name, 0, "no row: a walker's truth starts with its standstill")
    a = np.asarray(rows, dtype=float)
    return WalkerTruth(a[:, 0].astype(np.int64), a[:, 1], a[:, 2], a[:, 3],
                       a[:, 4].astype(np.int64) if len(columns) > 4 else None)


def _parse_row(cells: list[str], columns: tuple[str, ...], idx: list[int],
               prev: list[float] | None, line: int, name: str) -> list[float]:
    out = finite_cells(cells, columns, idx, line, name)
    for col, v in zip(columns, out, strict=True):
        if col in ("index", "sample"):
            if not (v == int(v) and 0 <= v <= MAX_INDEX):
                raise InputError(name, line, f"{col} is not a whole number 0 .. 2^53 ({v:g})")
            if prev is not None and v <= prev[columns.index(col)]:
                raise InputError(name, line, f"{col} does not increase ({v:g} after "
                                             f"{prev[columns.index(col)]:g})")
        elif abs(v) > (MAX_POSE_THETA_RAD if col == "heading_rad" else MAX_POSE_M):
            raise InputError(name, line, f"{col} is beyond any building ({v:g})")
    return out


def rows_at_samples(truth: WalkerTruth, sample: np.ndarray) -> np.ndarray:
    """The truth's row at each footfall given by its IMU sample (`NAME.imu.csv` data row):
    the last landing at or before that sample, where the foot stands until it lifts again
    (row 0, the standstill, for a sample before the first stride's landing).

    Raises:
        ValueError: the truth has no `sample` column (a footfall-level walker's).
    """
    if truth.sample is None:
        raise ValueError("the truth has no sample column: it is not an IMU walker's")
    return np.maximum(np.searchsorted(truth.sample, sample, side="right") - 1, 0)

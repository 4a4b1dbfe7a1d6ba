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
from hde_link.io.imu_csv import ImuRecording, csv_with_columns
from hde_link.io.intervals_csv import MAX_INDEX
from hde_link.io.text import finite_cells

COLUMNS = ("index", "t_s", "x_m", "y_m", "heading_rad")
#: how far a landing's time may be from the IMU's at its sample, s, at least (the truth's
#: times are the IMU's to half a sample period; `tolerance_s` allows one)
TIME_TOLERANCE_S = 0.05
#: a stance the PDR splits in two is two footfalls on one landing; more: the truth lacks some
#: (and more than one on the last: the truth was cut at its end)
MAX_FOOTFALLS_PER_LANDING = 2


@dataclass
class WalkerTruth:
    """index: true footfall numbers 0, 1, 2, ...; t_s: landing times, s, increasing; x_m,
    y_m: where the foot stood, m; heading_rad: the stride's heading, rad; sample: the IMU
    data row of each landing, increasing (None: a footfall-level walker's truth)."""

    index: np.ndarray
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    heading_rad: np.ndarray
    sample: np.ndarray | None


def read_walker_truth(path: str | Path) -> WalkerTruth:
    """Read `path` (module docstring).

    Raises:
        InputError: a missing column, a truncated row, a cell that is not a finite number
            (or, for index and sample, not a whole number), an index that is not 0, 1, 2,
            ..., a t_s or sample that does not increase, a position or heading beyond any
            building, no row at all; naming the line. OSError: the file cannot be read.
    """
    name = str(path)
    header, records = csv_with_columns(
        path, COLUMNS, ": not a walker's truth (index,t_s,x_m,y_m,heading_rad,...)")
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
    return WalkerTruth(a[:, 0].astype(np.int64), a[:, 1], a[:, 2], a[:, 3], a[:, 4],
                       a[:, 5].astype(np.int64) if len(columns) > 5 else None)


def _parse_row(cells: list[str], columns: tuple[str, ...], idx: list[int],
               prev: list[float] | None, line: int, name: str) -> list[float]:
    out = finite_cells(cells, columns, idx, line, name)
    for col, v in zip(columns, out, strict=True):
        if col in ("index", "sample") and not (v == int(v) and 0 <= v <= MAX_INDEX):
            raise InputError(name, line, f"{col} is not a whole number 0 .. 2^53 ({v:g})")
        if col == "index" and v != (0 if prev is None else prev[0] + 1):
            raise InputError(name, line, f"index {v:g} where footfall "
                                         f"{0 if prev is None else prev[0] + 1:g} belongs "
                                         "(a row missing, or not the start first?)")
        if col in ("t_s", "sample") and prev is not None and v <= prev[columns.index(col)]:
            raise InputError(name, line, f"{col} does not increase ({v:g} after "
                                         f"{prev[columns.index(col)]:g})")
        if col in ("x_m", "y_m", "heading_rad") and abs(v) > (
                MAX_POSE_THETA_RAD if col == "heading_rad" else MAX_POSE_M):
            raise InputError(name, line, f"{col} is beyond any building ({v:g})")
    return out


def rows_at_samples(truth: WalkerTruth, sample: np.ndarray, t_s: np.ndarray) -> np.ndarray:
    """The truth's row at each footfall given by its IMU sample (`NAME.imu.csv` data row)
    and time: the last landing at or before that sample, where the foot stands until it
    lifts again (row 0, the standstill, for a sample before the first stride's landing).

    Raises:
        ValueError: the truth has no `sample` column (a footfall-level walker's), a
            footfall's time does not lie between that landing's and the next's (within
            `tolerance_s`: the truth is not this recording's, or rows were dropped from
            either), or more than MAX_FOOTFALLS_PER_LANDING footfalls fall on one landing
            (more than one on the last).
    """
    if truth.sample is None:
        raise ValueError("the truth has no sample column: it is not an IMU walker's")
    rows = np.maximum(np.searchsorted(truth.sample, sample, side="right") - 1, 0)
    landed = np.where(rows > 0, truth.t_s[rows], -np.inf)  # the standstill: since the start
    after = np.append(truth.t_s[1:], np.inf)[rows]
    tol = tolerance_s(truth)
    bad = np.flatnonzero((t_s < landed - tol) | (t_s > after + tol))
    if len(bad):
        i = int(bad[0])
        raise ValueError(f"the footfall at {t_s[i]:.3f} s (IMU data row {int(sample[i])}) "
                         f"falls on the truth's footfall {int(truth.index[rows[i]])}, which "
                         f"landed at {truth.t_s[rows[i]]:.3f} s: the truth is not this "
                         "recording's, or rows were dropped from one of them")
    most = np.full(len(truth.index), MAX_FOOTFALLS_PER_LANDING)
    most[-1] = 1  # the walk ends with that stance
    crowded = np.flatnonzero(np.bincount(rows, minlength=len(most)) > most)
    if len(crowded):
        k = int(crowded[0])
        raise ValueError(f"{int(np.sum(rows == k))} footfalls of the walk fall on the truth's "
                         f"footfall {int(truth.index[k])} (landed at {truth.t_s[k]:.3f} s): "
                         "footfalls are missing from the truth (cut from its end?)")
    return rows


def check_recording(truth: WalkerTruth, rec: ImuRecording) -> None:
    """That `truth` is the truth of `rec`: each landing's time is the recording's at its
    sample (within `tolerance_s`), and no landing lies beyond the recording.

    Raises:
        ValueError: not so (another walk's truth; rows dropped from or added to either), or
            the truth has no `sample` column.
    """
    if truth.sample is None:
        raise ValueError("the truth has no sample column: it is not an IMU walker's")
    assert rec.file_row is not None
    last = int(rec.file_row[-1])
    beyond = np.flatnonzero(truth.sample > last)
    if len(beyond):
        k = int(beyond[0])
        raise ValueError(f"footfall {int(truth.index[k])} landed at IMU data row "
                         f"{int(truth.sample[k])}, beyond the recording (its last row is "
                         f"{last}): not this recording's truth")
    at = np.minimum(np.searchsorted(rec.file_row, truth.sample), len(rec.t_s) - 1)
    off = np.flatnonzero(np.abs(rec.t_s[at] - truth.t_s) > tolerance_s(truth))
    if len(off):
        k = int(off[0])
        raise ValueError(f"footfall {int(truth.index[k])} landed at {truth.t_s[k]:.3f} s by "
                         f"the truth, but IMU data row {int(truth.sample[k])} is at "
                         f"{rec.t_s[at[k]]:.3f} s: not this recording's truth, or rows were "
                         "dropped from one of them")


def tolerance_s(truth: WalkerTruth) -> float:
    """How far a landing's time may be from the IMU's at its sample (and a footfall from its
    landing's interval), s: TIME_TOLERANCE_S, or one sample period of the walk's IMU (from
    the truth's own samples and times) if that is longer."""
    assert truth.sample is not None
    rows = float(truth.sample[-1] - truth.sample[0])
    period = (truth.t_s[-1] - truth.t_s[0]) / rows if rows > 0 else 0.0
    return max(TIME_TOLERANCE_S, float(period))


def in_start_frame(truth: WalkerTruth, rows: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, heading) of these rows turned and moved onto the start: the start at (0, 0),
    the first heading 0. The simulator's frame is its first stride's: its IMU walker starts
    with the sensor along it, so this is the frame of the walk's own dead reckoning."""
    turn = -truth.heading_rad[0]
    c, sn = np.cos(turn), np.sin(turn)
    dx, dy = truth.x_m[rows] - truth.x_m[0], truth.y_m[rows] - truth.y_m[0]
    return c * dx - sn * dy, sn * dx + c * dy, truth.heading_rad[rows] + turn

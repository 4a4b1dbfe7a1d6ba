"""Read a 6-axis IMU CSV into an `ImuRecording`, with counted repairs of bad samples.

Default layout: a header row, then `t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2`
(extra columns are ignored; blank and `#` comment lines before the header are skipped).
Other layouts and units map through `column_map` and the unit arguments. Repairs and
findings are counted in `ImuRecording.repairs`; see `read_imu_csv`.
"""

from __future__ import annotations

import bisect
import csv
import io
import math
import re
import warnings
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hde_link.core.types import real_array, real_number
from hde_link.io.errors import InputError
from hde_link.io.text import longer_than_header, parse_number, read_text

FIELDS = ("t", "gx", "gy", "gz", "ax", "ay", "az")
DEFAULT_COLUMNS = {
    "t": "t_s", "gx": "gx_rad_s", "gy": "gy_rad_s", "gz": "gz_rad_s",
    "ax": "ax_m_s2", "ay": "ay_m_s2", "az": "az_m_s2",
}
TIME_UNITS_S = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}  # ns: ROS stamps
GYRO_UNITS_RAD_S = {"rad/s": 1.0, "deg/s": np.pi / 180.0}
ACCEL_UNITS_M_S2 = {"m/s2": 1.0, "g": 9.80665}
# A held sample repeats a value twice, so clipping is a run of 3 at the extreme.
# Smallest full scales sold (+-125 deg/s, +-2 g): a clipped extreme is at least this large.
MIN_GYRO_RANGE_RAD_S = 2.0
MIN_ACCEL_RANGE_M_S2 = 19.0
# No sensor measures more (largest ranges sold: +-20000 deg/s = 349 rad/s, +-500 g = 4900 m/s^2):
# a larger cell is a corrupt one and is treated like a NaN cell.
MAX_GYRO_RAD_S = 1000.0
MAX_ACCEL_M_S2 = 10000.0
# A foot turns by at most a few rad/s from one sample to the next (the real walks: 4.6 at
# 200 Hz; a lone sample stands at most 2.5 rad/s off both neighbours): one 50 rad/s off
# both, while they agree, is a corrupt sample (a flipped bit) and is treated as a NaN cell.
MAX_GYRO_SPIKE_RAD_S = 50.0
REPAIR_KEYS = (
    "duplicate_rows",        # exact copies of the previous row, dropped first (always, lossless)
    "repeated_timestamps",   # same time as the previous sample, other values: dropped
    "backward_timestamps",   # earlier than the last kept sample: dropped
    "time_outliers",         # a time ahead of the samples kept after it (lenient): dropped
    "after_clock_reset",     # from where the clock went back for good on (lenient): dropped
    "short_rows",            # fewer cells than the columns read (truncated): dropped
    "long_rows",             # more cells than the header (a decimal comma?): dropped (lenient)
    "invalid_values",        # inf or beyond MAX_GYRO_RAD_S / MAX_ACCEL_M_S2: treated as NaN
    "gyro_spikes",           # a lone gyro sample MAX_GYRO_SPIKE_RAD_S off both neighbours: NaN
    "nan_interpolated",      # isolated NaN / empty / invalid cells filled from their neighbours
    "nan_rows_dropped",      # rows with a NaN / invalid cell that could not be interpolated
    "dropouts",              # steps longer than 2.5 median steps (missed samples), kept
    "gaps",                  # steps longer than max_gap_s, kept (lenient only)
    "saturated_samples",     # samples at a channel's clipping value (reported, kept)
)


@dataclass
class ImuRecording:
    """A 6-axis IMU recording in SI units, sensor frame, accelerometer including gravity.

    t_s: sample times, s, strictly increasing, (N,).
    gyro_rad_s: angular rate, rad/s, (N, 3).
    accel_m_s2: specific force, m/s^2, (N, 3).
    repairs: counts of what was repaired or found while reading (keys: `REPAIR_KEYS`).
    saturated: True where any channel sits at its clipping value, (N,).
    source: where the samples came from (file name or a description).
    file_row: for each sample, the data row of the file it was read from (0-based, the rows
        after the header), which differs from the sample index once a row was dropped;
        None: the same as the sample index.
    max_gap_s: longest step between samples integrated as it is, s; the PDR closes up a
        longer one (a gap let through by lenient reading) to one ordinary step: the motion
        during a gap is lost, none is invented.
    unused_columns: the file's named columns that were not read (a magnetometer, a
        temperature, a column the map did not name), for a note.
    """

    t_s: np.ndarray
    gyro_rad_s: np.ndarray
    accel_m_s2: np.ndarray
    repairs: dict[str, int] = field(default_factory=lambda: dict.fromkeys(REPAIR_KEYS, 0))
    saturated: np.ndarray | None = None
    source: str = ""
    file_row: np.ndarray | None = None
    max_gap_s: float = 0.05
    unused_columns: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        """Checks what the compiled PDR will read without bounds checks: at least 2 samples,
        times finite and increasing, gyro and accel (N, 3) finite real numbers (taken as
        float64), saturated and file_row (N,). Raises ValueError naming the field."""
        self.t_s = real_array("t_s", self.t_s, 1)
        n = len(self.t_s)
        if n < 2 or not (np.isfinite(self.t_s).all() and (np.diff(self.t_s) > 0).all()):
            raise ValueError(f"t_s: {n} sample time(s): at least 2 needed, finite and "
                             "strictly increasing")
        for name in ("gyro_rad_s", "accel_m_s2"):
            a = real_array(name, getattr(self, name), 2)
            if a.shape != (n, 3) or not np.isfinite(a).all():
                raise ValueError(f"{name}: shape {a.shape}, must be ({n}, 3) finite numbers "
                                 "(one row of x, y, z per sample time)")
            setattr(self, name, a)
        if self.saturated is None:
            self.saturated = np.zeros(n, dtype=bool)
        if self.file_row is None:
            self.file_row = np.arange(n)
        for name in ("saturated", "file_row"):
            if np.shape(getattr(self, name)) != (n,):
                raise ValueError(f"{name}: shape {np.shape(getattr(self, name))}, must be "
                                 f"({n},), one per sample")
        if not 0 < real_number("max_gap_s", self.max_gap_s) < math.inf:
            raise ValueError(f"max_gap_s: {self.max_gap_s!r} must be a finite number > 0")

    def __len__(self) -> int:
        return len(self.t_s)


def parse_column_map(text: str, fields: tuple[str, ...] = FIELDS,
                     what: str = "an IMU CSV") -> dict[str, str]:
    """Parse `t=time,gx=GyroX,...` into {field: column}. Unnamed fields keep their defaults.

    fields: the fields a map may name (`what`'s, which the error names).

    Raises ValueError for an unknown field or a malformed item.
    """
    out: dict[str, str] = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        key, sep, col = item.partition("=")
        key = key.strip()
        if not sep or key not in fields or not col.strip():
            raise ValueError(f"column map item {item!r}: expected FIELD=COLUMN with FIELD in "
                             f"{', '.join(fields)} ({what}'s fields)")
        if key in out:
            raise ValueError(f"column map: field {key} given twice")
        out[key] = col.strip()
    return out


def mapped_columns(column_map: dict[str, str] | str | None, defaults: dict[str, str],
                   what: str = "an IMU CSV") -> dict[str, str]:
    """{field: column} of `defaults` (whose keys are the fields) with `column_map` (a dict,
    or text for `parse_column_map`) over it.

    Raises ValueError: a bad map, or two fields reading one column.
    """
    cmap = dict(defaults)
    cmap.update(parse_column_map(column_map, tuple(defaults), what)
                if isinstance(column_map, str) else column_map or {})
    read_by: dict[str, str] = {}
    for f in defaults:
        if cmap[f] in read_by:
            raise ValueError(f"column map: {read_by[cmap[f]]} and {f} both read column "
                             f"{cmap[f]!r} (each field needs its own column)")
        read_by[cmap[f]] = f
    return cmap


def unit_scale(quantity: str, unit: str, table: dict[str, float]) -> float:
    """`table[unit]`, the factor to SI of `unit`; ValueError naming `quantity` and the units
    of `table` if it has none."""
    if unit not in table:
        raise ValueError(f"unknown {quantity} unit {unit!r}: use one of {', '.join(table)}")
    return table[unit]


#: repairs whose key alone says too little to a user
_SAID = {"dropouts": "dropouts (steps over 2.5 median steps: samples missed, kept)",
         "after_clock_reset": "after clock reset (from where the clock went back for good: "
                              "not read; a second recording, or the tracker restarted? "
                              "Replay them as a file of their own)"}


def reading_notes(rec: ImuRecording) -> list[str]:
    """What reading found that a user should hear of: `IMU samples repaired or found: 2 x
    gaps; ...` and the columns not read; [] when there is nothing to say."""
    found = [f"{rec.repairs[k]} x {_SAID.get(k, k.replace('_', ' '))}" for k in REPAIR_KEYS
             if rec.repairs.get(k)]
    notes = [f"IMU samples repaired or found: {'; '.join(found)}"] if found else []
    if rec.unused_columns:
        notes.append(unused_note(rec.unused_columns, "only the time, gyro and accelerometer "
                                                     "columns are; --column-map picks them"))
    return notes


def unused_columns(header: list[str], read: Iterable[str]) -> tuple[str, ...]:
    """The header's named columns that are not in `read` (an empty name, as a trailing
    comma makes, is no column)."""
    used = set(read)
    return tuple(h for h in header if h and h not in used)


def unused_note(columns: tuple[str, ...], hint: str) -> str:
    """The note for columns a reader does not read: unknown fields are reported."""
    shown = ", ".join(columns[:8]) + (f" and {len(columns) - 8} more" if len(columns) > 8 else "")
    return f"column(s) {shown} not read ({hint})"


def csv_records(text: str, path: Path, first_line: int = 1
                ) -> Iterator[tuple[int, list[str]]]:
    """(1-based file line where it starts, cells) of every CSV record in text, whose first
    line is line `first_line` of the file.

    Raises ValueError naming path and line for a record the csv module cannot read (a quote
    left open or followed by more than a comma, a cell longer than the module's field limit).
    """
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    while True:
        line = reader.line_num + first_line
        try:
            row = next(reader)
        except StopIteration:
            return
        except csv.Error as exc:
            raise ValueError(f"{path}: line {line}: not a CSV record ({exc}; a quote left open "
                             "runs on over the following lines)") from None
        yield line, row


def csv_with_columns(path: str | Path, columns: tuple[str, ...],
                     what: str | Callable[[list[str]], str], lenient: bool = False
                     ) -> tuple[list[str], Iterator[tuple[int, list[str]]]]:
    """(header, the records after it) of a UTF-8 CSV file that must name `columns` in its
    header row (its first record after any blank and `#` comment lines).

    Raises:
        InputError: no header (an empty file, or only blank and comment lines), a column
            missing (naming the header's line; `what`, or what it says of the header,
            follows the list of missing columns in the message), a file that is not UTF-8
            (`lenient`: its bytes read as U+FFFD, `read_text`). OSError: it cannot be read.
    """
    text, first = _skip_preamble(read_text(path, lenient))
    records = csv_records(text, Path(path), first)
    head_line, row = next(records, (first, []))
    if not row:
        raise InputError(str(path), 0, "no header: the file is empty or holds only blank and "
                                       "# comment lines")
    header = [h.strip() for h in row]
    missing = [c for c in columns if c not in header]
    if missing:
        said = what(header) if callable(what) else what
        raise InputError(str(path), head_line, f"missing column(s) {', '.join(missing)}{said}")
    twice = _twice(header, columns)
    if twice:
        raise InputError(str(path), head_line, twice)
    return header, records


def _twice(header: list[str], columns: Iterable[str]) -> str:
    """Why the header cannot be read when a column that is read stands twice in it (which
    of the two holds the values is anyone's guess), else ""."""
    twice = [c for c in dict.fromkeys(columns) if header.count(c) > 1]
    return f"column(s) {', '.join(twice)} stand twice in the header" if twice else ""


def read_imu_csv(
    path: str | Path,
    column_map: dict[str, str] | str | None = None,
    time_unit: str = "s",
    gyro_unit: str = "rad/s",
    accel_unit: str = "m/s2",
    lenient: bool = False,
    max_gap_s: float = 0.05,
    gyro_range_rad_s: float | None = None,
    accel_range_m_s2: float | None = None,
) -> ImuRecording:
    """Read an IMU CSV file.

    column_map: {field: column name} or `t=time,gx=GyroX,...` for fields t,gx,gy,gz,ax,ay,az.
    time_unit: s, ms, us or ns. gyro_unit: rad/s or deg/s. accel_unit: m/s2 or g.
    lenient: False = truncated rows, repeated/backward timestamps, NaN that cannot be filled
        and gaps longer than max_gap_s raise ValueError; True = they are repaired (dropped /
        interpolated) and counted in `repairs` (the errors say `--lenient`, the command
        line's name for it). Exact duplicate rows are dropped and counted in both modes.
        A cell that is inf or beyond any sensor (|gyro| > MAX_GYRO_RAD_S, |accel| >
        MAX_ACCEL_M_S2, after unit conversion) counts as `invalid_values` and is then
        treated as a NaN cell; so is an inf time (a missing time).
    max_gap_s: longest step between samples accepted without a `gaps` count / error, s
        (finite, > 0).
    gyro_range_rad_s, accel_range_m_s2: the sensor's full scale, when known; samples within
        0.5 % of it count as saturated. Without it, a run of >= 3 samples at exactly a
        channel's extreme value counts as clipping when that extreme is at least the smallest
        full scale sold (MIN_GYRO_RANGE_RAD_S, MIN_ACCEL_RANGE_M_S2).

    Raises ValueError naming the file line (1-based) and column for a missing column, a
    non-numeric cell, a record the csv module cannot read, or (not lenient) a bad timestamp /
    NaN / gap; InputError (a ValueError) for a file that is not UTF-8; ValueError for
    unknown units, a column map reading one column twice, a bad max_gap_s or fewer than 2
    samples.
    """
    cmap = mapped_columns(column_map, DEFAULT_COLUMNS)
    if not (math.isfinite(max_gap_s) and max_gap_s > 0):
        raise ValueError(f"max_gap_s: {max_gap_s!r} must be a finite number > 0")
    scales = _unit_scales(time_unit, gyro_unit, accel_unit)
    path = Path(path)
    repairs = dict.fromkeys(REPAIR_KEYS, 0)
    data, lines, all_lines, unused = _read_table(path, cmap, lenient, repairs)
    if len(data) < 2:
        dropped = "; ".join(f"{repairs[k]} {k.replace('_', ' ')} dropped"
                            for k in ("short_rows", "long_rows") if repairs[k])
        raise ValueError(f"{path}: fewer than 2 usable samples: {len(data)} data rows after "
                         "the header" + (f" ({dropped})" if dropped else ""))
    data *= scales
    copy = np.r_[False, _same_rows(data[1:], data[:-1])]  # lossless to drop, both modes
    repairs["duplicate_rows"] = int(copy.sum())
    data, lines = data[~copy], lines[~copy]
    data, lines = _repair_invalid(data, lines, cmap, lenient, repairs, path)
    data, lines = _repair_time(data, lines, cmap["t"], lenient, repairs, path)
    if len(data) < 2:
        raise ValueError(f"{path}: fewer than 2 usable samples")
    _check_gaps(data[:, 0], lines, max_gap_s, lenient, repairs, path)
    saturated = _saturation(data[:, 1:4], gyro_range_rad_s, MIN_GYRO_RANGE_RAD_S) | _saturation(
        data[:, 4:7], accel_range_m_s2, MIN_ACCEL_RANGE_M_S2)
    repairs["saturated_samples"] = int(saturated.sum())
    return ImuRecording(
        t_s=data[:, 0], gyro_rad_s=data[:, 1:4], accel_m_s2=data[:, 4:7], repairs=repairs,
        saturated=saturated, source=str(path), file_row=np.searchsorted(all_lines, lines),
        max_gap_s=max_gap_s, unused_columns=unused)


def _unit_scales(time_unit: str, gyro_unit: str, accel_unit: str) -> np.ndarray:
    return np.array([unit_scale("time", time_unit, TIME_UNITS_S)]
                    + [unit_scale("gyro", gyro_unit, GYRO_UNITS_RAD_S)] * 3
                    + [unit_scale("accel", accel_unit, ACCEL_UNITS_M_S2)] * 3)


def _read_table(path: Path, cmap: dict[str, str], lenient: bool, repairs: dict[str, int]
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[str, ...]]:
    """Rows of the 7 fields as floats (empty / 'nan' cells -> NaN), their file line numbers,
    the line numbers of all data rows (the short rows, which lenient drops, too) and the
    header's columns not read."""
    text, first = _skip_preamble(read_text(path, lenient))
    end = _LINE.match(text).end()  # type: ignore[union-attr]  # (it matches "" too)
    one_line = '"' not in text[:end]  # a quoted header cell may run on over lines
    records = csv_records(text[:end] if one_line else text, path, first)
    head_line, row = next(records, (1, []))  # the preamble gone, the first record is it
    header = [h.strip() for h in row]
    if not any(header):
        raise ValueError(f"{path}: line {head_line}: the header names no column (only "
                         "commas)" if row else f"{path}: no header: the file is empty or "
                         "holds only blank and # comment lines")
    missing = [cmap[f] for f in FIELDS if cmap[f] not in header]
    if missing:
        raise ValueError(f"{path}: line {head_line}: missing column(s) {', '.join(missing)} "
                         f"(header has: {', '.join(header)}; --column-map t=...,gx=...,az=... "
                         "names the file's own columns)")
    twice = _twice(header, (cmap[f] for f in FIELDS))
    if twice:
        raise ValueError(f"{path}: line {head_line}: {twice}")
    idx = [header.index(cmap[f]) for f in FIELDS]
    need = max(idx) + 1
    unused = unused_columns(header, cmap.values())
    table = _all_at_once(path, head_line, text, end, need, len(header)) if one_line else None
    if table is not None:
        lines_at = np.arange(head_line + 1, head_line + 1 + len(table))
        return np.ascontiguousarray(table[:, idx]), lines_at, lines_at.copy(), unused
    if one_line:
        records = csv_records(text[end:], path, head_line + 1)
    rows: list[list[float]] = []
    lines: list[int] = []
    all_lines: list[int] = []
    for line, row in records:
        if not row or all(not c.strip() for c in row):
            continue
        all_lines.append(line)
        if len(row) < need:
            if not lenient:
                raise ValueError(f"{path}: line {line}: a truncated row ({len(row)} cells, "
                                 f"column {header[need - 1]} is cell {need}; --lenient drops "
                                 "the row)")
            repairs["short_rows"] += 1
            continue
        longer = longer_than_header(row, len(header))
        if longer:
            if not lenient:
                raise ValueError(f"{path}: line {line}: {longer}; --lenient drops the row")
            repairs["long_rows"] += 1
            continue
        rows.append(_parse_row(row, idx, line, path, cmap, lenient))
        lines.append(line)
    return (np.array(rows, dtype=float).reshape(-1, 7), np.array(lines, dtype=int),
            np.array(all_lines, dtype=int), unused)


def _all_at_once(path: Path, head_line: int, text: str, start: int,
                 need: int, width: int) -> np.ndarray | None:
    """Every data row at once, by numpy's C reader (a fifth of the time and a tenth of the
    memory of reading row by row: an hour at 400 Hz is 1.4 M rows), when the rows are
    plain: one line each, a finite number in every cell, at least `need` cells and at
    most the header's `width`, no quote, no underscore, no blank line (the rows: `text`
    from `start`, the file after line
    `head_line`). Else None: they are read row by row, which names what is wrong or
    repairs it. Where both read a cell they read the same double (both round correctly);
    numpy refuses what Python's float() alone takes (digits of other scripts), and that
    goes row by row. numpy reads the file again rather than `text` (from the page cache:
    a StringIO of the text held 300 MB for a 50 MB file); the row count taken from `text`
    makes sure both saw the same lines."""
    if (_NOT_SPACE.search(text, start) is None or text.find('"', start) >= 0
            or text.find("_", start) >= 0):
        return None
    rows = text.count("\n", start) + (not text.endswith("\n"))  # as numpy counts lines
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # e.g. "input contained no data"
            table = np.loadtxt(path, delimiter=",", comments=None, dtype=np.float64,
                               ndmin=2, skiprows=head_line, encoding="utf-8-sig")
    except (ValueError, UnicodeError, Warning):
        return None
    if (table.shape[0] != rows or not need <= table.shape[1] <= width
            or not np.isfinite(table).all()):
        # a blank line numpy skipped (the lines would not be the file's), short rows, rows
        # longer than the header (a decimal comma), or NaN / inf cells, which the row
        # reader counts or refuses (and a cell of 200,000 digits, inf here, it refuses as
        # the csv module does)
        return None
    return table


def _skip_preamble(text: str) -> tuple[str, int]:
    """text from its first line that is not blank or a `#` comment, and that line's number.

    The lines are skipped as lines, as the format guess reads them: as CSV, a quote in a
    comment (`# site,"lab 3`) would open a cell that runs on over the header.
    """
    pos, line = 0, 1
    for m in _LINE.finditer(text):  # \n, \r\n or \r ends a line, as for the csv module
        stripped = m.group().strip()
        if (stripped and not stripped.startswith("#")) or m.end() == pos:
            break
        pos, line = m.end(), line + 1
    return text[pos:], line


_LINE = re.compile(r"[^\r\n]*(?:\r\n|\r|\n|$)")
_NOT_SPACE = re.compile(r"\S")


def _parse_row(row: list[str], idx: list[int], line: int, path: Path,
               cmap: dict[str, str], lenient: bool) -> list[float]:
    out = []
    for f, i in zip(FIELDS, idx, strict=True):
        cell = row[i].strip()
        try:
            # a byte that is not UTF-8, read leniently (U+FFFD): an invalid cell, as NaN
            out.append(math.nan if lenient and "\ufffd" in cell else parse_number(cell))
        except ValueError:
            raise ValueError(f"{path}: line {line}, column {cmap[f]}: not a number: "
                             f"{cell!r}") from None
    return out


def _repair_invalid(data: np.ndarray, lines: np.ndarray, cmap: dict[str, str], lenient: bool,
                    repairs: dict[str, int], path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Interpolate isolated NaN / invalid cells; refuse (or, lenient, drop) the others."""
    limits = np.array([np.inf] + [MAX_GYRO_RAD_S] * 3 + [MAX_ACCEL_M_S2] * 3)
    bad = ~np.isfinite(data) | (np.abs(data) > limits)
    spikes = _gyro_spikes(data[:, 1:4], ~bad[:, 1:4])
    if not (bad.any() or spikes.any()):
        return data, lines
    repairs["invalid_values"] = int((bad & ~np.isnan(data)).sum())
    repairs["gyro_spikes"] = int(spikes.sum())
    bad[:, 1:4] |= spikes
    if bad[:, 0].any() and not lenient:
        k = np.argmax(bad[:, 0])
        raise ValueError(f"{path}: line {lines[k]}, column {cmap['t']}: missing time "
                         f"({data[k, 0]}; --lenient drops the row)")
    n = len(data)
    left = bad.copy()
    for c in range(1, 7):
        for k in np.flatnonzero(bad[:, c]):
            single = 0 < k < n - 1 and not bad[k - 1, c] and not bad[k + 1, c]
            if single and not bad[k - 1:k + 2, 0].any():
                w = (data[k, 0] - data[k - 1, 0]) / (data[k + 1, 0] - data[k - 1, 0] or 1.0)
                data[k, c] = data[k - 1, c] + w * (data[k + 1, c] - data[k - 1, c])
                left[k, c] = False
                repairs["nan_interpolated"] += 1
            elif not lenient:
                raise ValueError(f"{path}: line {lines[k]}, column {cmap[FIELDS[c]]}: "
                                 f"{_describe(data[k, c], c)} that cannot be interpolated (not "
                                 "isolated; --lenient drops the row)")
    keep = ~left.any(axis=1)
    repairs["nan_rows_dropped"] += int((~keep).sum())
    return data[keep], lines[keep]


def _gyro_spikes(gyro: np.ndarray, usable: np.ndarray) -> np.ndarray:
    """True at a lone gyro sample more than MAX_GYRO_SPIKE_RAD_S from both neighbours,
    which agree with each other within that (a corrupt sample, not a rotation), (N, 3).
    The neighbours are the nearest `usable` cells of that channel (past a NaN or an
    impossible cell beside a spike)."""
    out = np.zeros(gyro.shape, dtype=bool)
    for c in range(3):
        rows = np.flatnonzero(usable[:, c])
        v = gyro[rows, c]
        if len(v) >= 3:
            lone = ((np.abs(v[1:-1] - v[:-2]) > MAX_GYRO_SPIKE_RAD_S)
                    & (np.abs(v[1:-1] - v[2:]) > MAX_GYRO_SPIKE_RAD_S)
                    & (np.abs(v[2:] - v[:-2]) < MAX_GYRO_SPIKE_RAD_S))
            out[rows[1:-1][lone], c] = True
    return out


def _describe(value: float, column: int) -> str:
    """Why a cell of FIELDS[column] (SI units) is unusable: NaN, not finite or beyond range."""
    if math.isnan(value):
        return "NaN"
    if math.isinf(value):
        return f"{value} (not finite)"
    limit, unit = (MAX_GYRO_RAD_S, "rad/s") if column < 4 else (MAX_ACCEL_M_S2, "m/s^2")
    if abs(value) <= limit:
        return (f"{value:g} {unit} (a lone spike: more than {MAX_GYRO_SPIKE_RAD_S:g} {unit} "
                "off both neighbours)")
    return f"{value:g} {unit} (beyond any sensor: more than {limit:g} {unit})"


def _same_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per row, whether rows of a and b hold the same values (NaN the same as NaN)."""
    return ((a == b) | (np.isnan(a) & np.isnan(b))).all(axis=1)


def _repair_time(data: np.ndarray, lines: np.ndarray, t_col: str, lenient: bool,
                 repairs: dict[str, int], path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Samples in increasing time. A time that repeats or goes back is an error. Lenient
    reading ends the recording where its clock went back for good (`_clock_reset`: what
    follows may be another recording; after_clock_reset), keeps the most samples in
    increasing time before that (`_most_in_order`) and counts each one dropped by how it
    stands to the sample kept before it: the same time and values (duplicate_rows), the
    same time (repeated), earlier (backward), or later, so ahead of those kept after it
    (time_outliers)."""
    t = data[:, 0]
    if len(t) < 2 or np.all(np.diff(t) > 0):
        return data, lines
    if not lenient:
        k = int(np.argmax(np.diff(t) <= 0)) + 1
        if k >= 2 and t[k - 2] < t[k] < t[k - 1]:  # the sample before is the odd one
            raise ValueError(f"{path}: line {lines[k - 1]}, column {t_col}: timestamp "
                             f"{float(t[k - 1])!r} is ahead of the samples on both sides "
                             f"({float(t[k - 2])!r} at line {lines[k - 2]}, {float(t[k])!r} "
                             f"at line {lines[k]}; --lenient drops such samples)")
        kind = "repeated" if t[k] == t[k - 1] else "backward"
        raise ValueError(f"{path}: line {lines[k]}, column {t_col}: {kind} timestamp "
                         f"{float(t[k])!r} after {float(t[k - 1])!r} at line {lines[k - 1]} "
                         "(--lenient drops such samples)")
    cut = _clock_reset(t)
    repairs["after_clock_reset"] += len(t) - cut
    keep = np.zeros(len(t), dtype=bool)
    keep[:cut] = _most_in_order(t[:cut])
    kept, dropped = np.flatnonzero(keep), np.flatnonzero(~keep[:cut])
    at = np.searchsorted(kept, dropped) - 1
    has = at >= 0
    before = kept[np.maximum(at, 0)]
    same_t = has & (t[dropped] == t[before])
    same_row = same_t & _same_rows(data[dropped], data[before])
    backward = has & (t[dropped] < t[before])
    repairs["duplicate_rows"] += int(same_row.sum())
    repairs["repeated_timestamps"] += int((same_t & ~same_row).sum())
    repairs["backward_timestamps"] += int(backward.sum())
    repairs["time_outliers"] += int((~same_t & ~backward).sum())
    return data[keep], lines[keep]


#: The clock went back for good (a logger started again) where a sample is behind nine in
#: ten of the RESET_SAMPLES before it and nine in ten of the RESET_SAMPLES from it stay
#: behind the time nine in ten of those before reached (so a corrupt time among them hides
#: nothing), and it is behind the middle of the recording so far (it does not end a run of
#: corrupt times far ahead); fewer samples behind, or a lone one far behind,
#: `_most_in_order` drops.
RESET_SAMPLES = 256


def _clock_reset(t: np.ndarray) -> int:
    """The first sample at which the clock went back for good, or len(t) if it never did."""
    w = RESET_SAMPLES
    for k in np.flatnonzero(np.diff(t) < 0) + 1:
        if k < w:
            continue
        before, after = t[k - w:k], t[k:k + w]
        if ((before > t[k]).mean() >= 0.9 and (after < np.quantile(before, 0.9)).mean() >= 0.9
                and t[k] < np.median(t[:k:max(1, k // 1000)])):  # not after a run far ahead
            return int(k)
    return len(t)


def _most_in_order(t: np.ndarray) -> np.ndarray:
    """True at the samples of a longest run in strictly increasing time. Of runs as long,
    the one that keeps the earlier of two samples out of order (the later one stepped back,
    as strict reading says), and of equal times the first."""
    # a longest decreasing run of the times read backwards: of equally long ones it keeps
    # the highest times, the earlier samples
    u = (-t[::-1]).tolist()
    tails: list[float] = []  # the smallest last value of an increasing run of each length
    ends: list[int] = []  # the sample (reversed) that ends it
    prev = np.full(len(u), -1)
    for k, v in enumerate(u):
        pos = bisect.bisect_left(tails, v)
        prev[k] = ends[pos - 1] if pos else -1
        if pos == len(tails):
            tails.append(v)
            ends.append(k)
        else:  # also for an equal value: the later one reversed is the earlier sample
            tails[pos], ends[pos] = v, k
    keep = np.zeros(len(u), dtype=bool)
    k = ends[-1]
    while k >= 0:
        keep[k] = True
        k = prev[k]
    return keep[::-1].copy()


def _check_gaps(t: np.ndarray, lines: np.ndarray, max_gap_s: float, lenient: bool,
                repairs: dict[str, int], path: Path) -> None:
    dt = np.diff(t)
    repairs["dropouts"] = int((dt > 2.5 * np.median(dt)).sum())
    gaps = np.flatnonzero(dt > max_gap_s)
    if len(gaps) > len(dt) // 4:  # not gaps but the sample period: none to close up
        raise ValueError(f"{path}: the samples are {float(np.median(dt)):.3g} s apart "
                         f"(median), {len(gaps)} of {len(dt)} steps more than max_gap_s="
                         f"{max_gap_s} s: are the times in ms, us or ns (--time-unit), or is "
                         "the IMU that slow (--max-gap-s)?")
    if len(gaps) and not lenient:
        k = gaps[0] + 1
        raise ValueError(f"{path}: line {lines[k]}: gap of {dt[gaps[0]]:.3f} s in time "
                         f"(more than max_gap_s={max_gap_s} s; --lenient accepts and counts "
                         "gaps)")
    repairs["gaps"] = len(gaps)


def _saturation(x: np.ndarray, full_scale: float | None, min_range: float) -> np.ndarray:
    """True where a channel is clipped: near the known full scale, else a run at its extreme."""
    if full_scale is not None:
        return (np.abs(x) >= 0.995 * full_scale).any(axis=1)
    sat = np.zeros(len(x), dtype=bool)
    for c in range(x.shape[1]):
        for extreme in (x[:, c].max(), x[:, c].min()):
            if abs(extreme) < min_range:
                continue
            at = x[:, c] == extreme
            if (at[2:] & at[1:-1] & at[:-2]).any():
                sat |= at
    return sat

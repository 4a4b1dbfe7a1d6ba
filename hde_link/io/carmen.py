"""CARMEN log reader: ODOM lines -> arrays of poses.

Only `ODOM x y theta tv rv accel timestamp host logger_timestamp` lines are read; comments
(`#`) and other message types are skipped. Timestamps are kept but never trusted: some logs
repeat them or stand still, so the robot adapter works on travel, not time.
"""

from __future__ import annotations

import math
import re
from array import array
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hde_link.core.types import (
    MAX_DURATION_S,
    MAX_POSE_GAP_S,
    MAX_POSE_M,
    MAX_POSE_THETA_RAD,
    pose_jump,
)
from hde_link.io.errors import InputError, SkipCounter
from hde_link.io.text import header_sizes, parse_number, read_text, regular_file, row_values

#: Largest |x|, |y| (m), |theta| (rad) and |timestamp| (s) taken for a pose (the core's
#: bounds of an odometry pose).
MAX_ABS = {"x": MAX_POSE_M, "y": MAX_POSE_M, "theta": MAX_POSE_THETA_RAD, "timestamp": 1e12}
#: Largest x_m, y_m, theta_rad of a reference pose: those of an ODOM pose.
REFERENCE_MAX_ABS = (MAX_ABS["x"], MAX_ABS["y"], MAX_ABS["theta"])
#: Largest odom_index of a reference pose: beyond it a float no longer holds whole numbers
#: (and no log has so many lines).
MAX_ODOM_INDEX = float(2**53)
#: Fields of an ODOM line, its name included (`ODOM x y theta tv rv accel timestamp host
#: logger_timestamp`): the reader needs the first 8; more are unknown fields, noted.
ODOM_FIELDS = 10


@dataclass
class OdomLog:
    """Poses of one CARMEN log: one entry per accepted ODOM line.

    line_index: 0-based ODOM line number (counting ODOM lines only, as the reference does).
    x_m, y_m, theta_rad: raw odometry pose; t_s: the recorded timestamp, s (not trusted).
    skips: what was skipped in lenient mode, with the reasons.
    notes: what reading found that is worth a word: timestamps that go backwards, stand
    still or jump (not used), ODOM lines with more fields than an ODOM message has.
    restart: per pose, True where lenient reading took up the odometry again after a
    skipped jump (a reset): this pose continues from the skipped line's, not the previous
    accepted one's. restart_from: per pose, the skipped line's pose and time (x m, y m,
    theta rad, t s) where `restart` is True, NaN elsewhere: the step from it is travel, the
    jump to it not.
    """

    line_index: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    theta_rad: np.ndarray
    t_s: np.ndarray
    skips: SkipCounter = field(default_factory=SkipCounter)
    file_line: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    notes: list[str] = field(default_factory=list)
    restart: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    restart_from: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))


Pose = tuple[float, float, float, float]  # x m, y m, theta rad, t s


def _parse_odom(fields: list[str], lineno: int, path: str, log_fields: int) -> Pose:
    """The pose of an ODOM line; `log_fields`: how many fields the log's first accepted ODOM
    line has, up to ODOM_FIELDS (0 before it): a line with fewer was cut short (a last line
    the logger did not finish), even where what is left would parse."""
    if len(fields) < 8:
        raise InputError(path, lineno, f"ODOM line has too few fields ({len(fields)}, "
                                       "expected at least 8)")
    if len(fields) < log_fields:
        raise InputError(path, lineno, f"ODOM line has {len(fields)} fields, the log's first "
                                       f"has {log_fields}: a truncated line")
    values = []
    for name, column, most in _ODOM_CELLS:
        cell = fields[column]
        try:
            v = parse_number(cell)
        except ValueError:
            raise InputError(path, lineno, f"ODOM {name} is not a number ({cell!r})") from None
        if not abs(v) <= most:  # NaN fails it too
            if not math.isfinite(v):
                raise InputError(path, lineno, "ODOM pose or timestamp is not finite")
            raise InputError(path, lineno, f"ODOM {name} is out of range ({v:g}; |{name}| "
                                           f"<= {most:g})")
        values.append(v)
    x, y, th, t = values
    return x, y, th, t


#: (name, field, largest |value|) of the cells of an ODOM line that the reader takes.
_ODOM_CELLS = tuple(zip(MAX_ABS, (1, 2, 3, 7), MAX_ABS.values(), strict=True))


class PoseRows:
    """Poses taken from a file, one record at a time, into an `OdomLog`, with the rule for
    a pose that jumps from the last one taken (`pose_jump`; the CARMEN reader's and the
    pose CSV reader's): strict, an `InputError` naming the line; lenient, the record is
    skipped and counted, and a record that follows on from it (an odometry reset) is taken
    as a restart, so a reset costs one record, not the rest.

    path: the file, for messages. since: what a jump is from, for messages ("the previous
    ODOM line"). timed: the records' times are trusted where they increase (within a
    week), so a step up to MAX_SPEED_M_S times the time since the last pose is travel too
    (`pose_jump`'s dt_s). turn_hint, gap_hint: said after the reason of a heading jump ("; a
    heading in degrees ...?") and of a pose jump over a gap ("; is t_s in ms ...?").
    """

    def __init__(self, path: str, lenient: bool, since: str, timed: bool = False,
                 turn_hint: str = "", gap_hint: str = "") -> None:
        self.path, self.lenient, self.since, self.timed = path, lenient, since, timed
        self.turn_hint, self.gap_hint = turn_hint, gap_hint
        self.skips = SkipCounter()
        # plain typed arrays, not lists of tuples: 8 bytes a number (millions of records)
        self._cols = [array("d") for _ in range(4)]  # x, y, theta, t
        self._index, self._file_lines, self._restart = array("q"), array("q"), array("b")
        self._restart_from = array("d")  # x, y, theta, t of the skipped pose a restart follows
        self.last: Pose | None = None
        self._jumped: Pose | None = None  # the last pose skipped for a jump (lenient)

    def _jump(self, prev: Pose, cur: Pose) -> str | None:
        """Why `cur` does not follow `prev` as wheel odometry does, or None."""
        dt_s = cur[3] - prev[3] if self.timed else 0.0
        dt_s = dt_s if 0.0 < dt_s <= MAX_DURATION_S else 0.0
        jump = pose_jump(cur[0] - prev[0], cur[1] - prev[1], cur[2] - prev[2], self.since,
                         dt_s)
        if jump is None:
            return None
        if jump.startswith("heading"):
            return jump + self.turn_hint
        return jump + (self.gap_hint if dt_s > MAX_POSE_GAP_S else "")

    def add(self, cur: Pose, number: int, lineno: int) -> bool:
        """Takes pose `cur`, record `number` (the output's index) on file line `lineno`;
        False when it was skipped for a jump (lenient; counted in `skips`).

        Raises InputError: a jump, when not lenient.
        """
        jump = self._jump(self.last, cur) if self.last is not None else None
        if jump is not None and not self.lenient:
            raise InputError(self.path, lineno, jump)
        jumped = self._jumped
        # a copy of the skipped record (written twice) is no sign of a reset: skipped too
        is_restart = (jump is not None and jumped is not None and cur != jumped
                      and self._jump(jumped, cur) is None)
        if jump is not None and not is_restart:
            self.skips.add(InputError(self.path, lineno, jump))
            self._jumped = cur
            return False
        self._restart_from.extend(jumped if is_restart and jumped else (math.nan,) * 4)
        self._jumped = None
        self.last = cur
        for col, v in zip(self._cols, cur, strict=True):
            col.append(v)
        self._restart.append(is_restart)
        self._index.append(number)
        self._file_lines.append(lineno)
        return True

    def log(self) -> OdomLog:
        """The poses taken (at least one: `last` is not None)."""
        x, y, theta, t = (np.frombuffer(c, dtype=np.float64) for c in self._cols)
        return OdomLog(np.frombuffer(self._index, dtype=np.int64), x, y, theta, t, self.skips,
                       np.frombuffer(self._file_lines, dtype=np.int64),
                       restart=np.frombuffer(self._restart, dtype=np.int8).astype(bool),
                       restart_from=np.frombuffer(self._restart_from,
                                                  dtype=np.float64).reshape(-1, 4))


def _odom_name(word: str) -> bool:
    """ODOM, or a damaged ODOM: one letter changed, added, lost or swapped with the next
    (no other CARMEN message name is that close), in any case, or ODOM with more after it."""
    w = word.upper()
    if w.startswith("ODOM"):
        return True
    if abs(len(w) - 4) > 1:
        return False
    if len(w) == 4:
        diff = [i for i in range(4) if w[i] != "ODOM"[i]]
        return len(diff) <= 1 or (len(diff) == 2 and diff[1] == diff[0] + 1
                                  and w[diff[0]] == "ODOM"[diff[1]]
                                  and w[diff[1]] == "ODOM"[diff[0]])
    short, long_ = (w, "ODOM") if len(w) == 3 else ("ODOM", w)
    return any(long_[:i] + long_[i + 1:] == short for i in range(len(long_)))


#: The first word of a CARMEN message line: its name (ODOM, FLASER, ROBOTLASER1, PARAM, ...).
_MESSAGE_NAME = re.compile(r"[A-Z][A-Z0-9_]*")


def read_carmen(path: str | Path, *, lenient: bool = False, strict_time: bool = False) -> OdomLog:
    """Read the ODOM lines of a CARMEN log.

    A bad line (a damaged message name: ODOM with a letter changed, added, lost or swapped;
    too few fields, or fewer than the log's first ODOM line (a truncated line), a cell that
    is not a number, not finite or out of range, a pose or heading jump since the previous
    accepted line; any line that is not UTF-8) raises `InputError` naming it; with
    `lenient=True` it is skipped and counted in `skips`, and the ODOM numbering
    (`line_index`) still counts it. A line that is no CARMEN message at all (it starts with
    neither a message name nor `#`) is named or skipped the same way, but not numbered: if it
    was an ODOM line, the numbering after it is one short, as the reason says. After a line
    skipped for a jump, a line that follows on from the skipped one (an odometry reset) is
    taken, marked in `restart` (and the skipped line's pose in `restart_from`), so a reset
    costs one line. A timestamp that goes backwards or stands still is counted in
    `notes`, or raises with `strict_time=True`; so are ODOM lines with fields after the
    10th (unknown fields, not read).

    Raises:
        InputError: a bad line (strict mode), or no ODOM line at all.
        OSError: the file cannot be read.
    """
    name = str(path)
    rows = PoseRows(name, lenient, "the previous ODOM line")
    skips = rows.skips
    odom_no = -1
    log_fields = 0  # fields of the first accepted ODOM line, up to ODOM_FIELDS
    longer: list[tuple[int, int]] = []  # (line, fields) of accepted lines with unknown fields
    with open(regular_file(path), "rb") as fh:
        for lineno, raw in enumerate(fh, start=1):
            codec = "utf-8-sig" if lineno == 1 else "utf-8"  # a BOM, as spreadsheets write
            try:
                line = raw.decode(codec)
            except UnicodeDecodeError as e:
                err = InputError(name, lineno, f"not UTF-8 text (byte 0x{raw[e.start]:02x})")
                if not lenient:
                    raise err from None
                line = raw.decode(codec, errors="replace")
            else:
                err = None
            fields = line.split()
            if not fields or fields[0].startswith("#"):
                continue
            if not _odom_name(fields[0]):
                if err is None and not _MESSAGE_NAME.fullmatch(fields[0]):
                    err = InputError(name, lineno, "not a CARMEN message; if it was an ODOM "
                                     "line, the ODOM numbering after it is one short (it "
                                     f"starts {fields[0][:20]!r})")
                    if not lenient:
                        raise err
                if err is not None:
                    skips.add(err)
                continue  # other message types
            odom_no += 1  # a damaged ODOM line still counts as one
            try:
                if err is not None:
                    raise err
                if fields[0] != "ODOM":
                    raise InputError(name, lineno, f"message name is not ODOM ({fields[0]!r})")
                cur = _parse_odom(fields, lineno, name, log_fields)
            except InputError as err:
                if not lenient:
                    raise
                skips.add(err)
                continue
            if not rows.add(cur, odom_no, lineno):
                continue
            log_fields = log_fields or min(len(fields), ODOM_FIELDS)  # unknown ones aside
            if len(fields) > ODOM_FIELDS:
                longer.append((lineno, len(fields)))
    if rows.last is None:
        raise InputError(name, 0, f"no usable ODOM line in the file ({skips.report()})"
                         if skips.total else "no ODOM line in the file")
    log = rows.log()
    log.notes = check_time(log, strict_time, name)
    if longer:
        log.notes.append(f"{len(longer)} ODOM line(s) have more than the {ODOM_FIELDS} fields "
                         f"of an ODOM message, first at line {longer[0][0]} ({longer[0][1]} "
                         f"fields): the fields after the {ODOM_FIELDS}th are not read")
    return log


def check_time(log: OdomLog, strict: bool, path: str,
               records: str = "ODOM line(s)") -> list[str]:
    """Backwards, frozen or week-long steps of the timestamps: an error when `strict`, else
    a counted note (of so many `records`).

    The robot adapter works on travel, so a bad clock costs nothing but the `t_s` column
    (replay takes a step back as 0 s, one of more than a week as a week).
    """
    dt = np.diff(log.t_s)
    notes = []
    kinds = [(bad, what) for bad, what in (
        (dt < 0, "goes backwards"), (dt == 0, "stands still"),
        (dt > MAX_DURATION_S, f"jumps ahead more than {MAX_DURATION_S:g} s")) if bad.any()]
    if strict and kinds:  # the first line that is wrong, whichever way
        bad, what = min(kinds, key=lambda k: int(np.argmax(k[0])))
        raise InputError(path, int(log.file_line[int(np.argmax(bad)) + 1]), f"timestamp {what}")
    for bad, what in kinds:
        first = int(np.argmax(bad)) + 1
        notes.append(f"timestamp {what} at {int(bad.sum())} {records}, first at line "
                     f"{log.file_line[first]} (not used: intervals are of travel)")
    return notes


def read_reference(path: str | Path, *, with_time: bool = False) -> dict[str, np.ndarray]:
    """Read `odom_index,x_m,y_m,theta_rad` (a SLAM reference) into arrays; other columns are
    not read, except, `with_time`, a fifth column `t_s` (the simulator's truth: the time of
    each record), as "t_s".

    Raises:
        InputError: a missing column, a cell that is not a finite number or is out of an
            ODOM pose's range (MAX_ABS), an odom_index that is not a line number after the
            previous row's, no row at all, or a file that is not UTF-8 text.
    """
    name = str(path)
    lines = read_text(path).splitlines()
    want = ["odom_index", "x_m", "y_m", "theta_rad"]
    if not lines:
        raise InputError(name, 0, f"empty file; a reference starts with the header "
                                  f"{','.join(want)}")
    header = [h.strip() for h in lines[0].split(",")]
    if header[:4] != want:
        raise InputError(name, 1, f"the header is {','.join(header)[:80]!r}, not "
                                  f"{','.join(want)}")
    timed = with_time and header[4:5] == ["t_s"]
    cols = (*want, "t_s") if timed else tuple(want)
    vals: list[list[float]] = []
    sizes = header_sizes(lines[0].split(","))  # a row may not outgrow it (a decimal comma)
    for lineno, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        row = row_values(line.split(","), sizes, cols, list(range(len(cols))), lineno, name)
        for col, v, limit in zip(want, row, (MAX_ODOM_INDEX, *REFERENCE_MAX_ABS), strict=False):
            if abs(v) > limit:
                raise InputError(name, lineno, f"{col} is out of range ({v:g}; |{col}| <= "
                                               f"{limit:g})")
        if row[0] != int(row[0]) or row[0] < 0 or (vals and row[0] <= vals[-1][0]):
            raise InputError(name, lineno, f"odom_index {row[0]:g} is not a record number (an "
                                           "ODOM line's or a wheel CSV row's) after the previous "
                                           "row's (0, 1, ... increasing)")
        vals.append(row)
    if not vals:
        raise InputError(name, 0, "no reference pose in the file")
    arr = np.asarray(vals, dtype=float).reshape(-1, len(cols))
    out = {"odom_index": arr[:, 0].astype(np.int64), "x_m": arr[:, 1], "y_m": arr[:, 2],
           "theta_rad": arr[:, 3]}
    if timed:
        out["t_s"] = arr[:, 4]
    return out

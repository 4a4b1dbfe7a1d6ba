"""Offline replay: a recorded file through the live path (Tracker), as fast as it goes."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hde_link.adapters.wheel_odometry import PoseOdometry, TravelIntervals
from hde_link.core import Correction, Settings, initial_state
from hde_link.core.types import MAX_DURATION_S
from hde_link.io.carmen import read_carmen
from hde_link.tracker import Health, Tracker

if TYPE_CHECKING:
    from hde_link.io.carmen import OdomLog
    from hde_link.io.odometry_csv import OdometryCsvOptions
    from hde_link.io.pose_csv import PoseCsvOptions

Progress = Callable[[int, int], None]
CHUNK = 65536  # ODOM lines converted to Python floats at a time


@dataclass
class Track:
    """A replayed track: one row per output record (ODOM line or footfall)."""

    index: np.ndarray
    t_s: np.ndarray
    heading_rad: np.ndarray
    raw_heading_rad: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    raw_x_m: np.ndarray
    raw_y_m: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    health: Health | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def distance_m(self) -> np.ndarray:
        """Distance travelled up to each row (raw odometry), m."""
        step = np.hypot(np.diff(self.raw_x_m), np.diff(self.raw_y_m))
        return np.concatenate([[0.0], np.cumsum(step)])


def correction_columns(corrections: list[Correction], which: list[int] | np.ndarray,
                       settings: Settings) -> dict[str, np.ndarray]:
    """The core's outputs as of each output row, as extra columns of the output CSV: those
    of the last interval corrected by then (`which`: its position in `corrections`, -1
    before the first interval ends; then no drift is removed, no fix made, and the grid is
    not known yet unless the settings give it). The drift the correction removes is in
    deg/m for a drift per metre (`progress_unit` m: wheel odometry) and in deg/h for one
    per second (a gyro's)."""
    unknown = settings.method != "none" and initial_state(settings).grid_rad is None
    before = (0.0, 0.0, 0.0, 0.0, 1.0 if unknown else 0.0)
    table = np.array([(c.drift_rad_per_unit, c.attenuation, c.straight, c.compliant,
                       c.suspended) for c in corrections] + [before], dtype=float)
    rows = table[np.asarray(which, dtype=np.int64)]  # -1: the last row, `before`
    per_m = settings.progress_unit == "m"
    drift = np.degrees(rows[:, 0]) * (1.0 if per_m else 3600.0)
    flags = rows[:, 2:].astype(np.int64)
    return {"drift_deg_per_m" if per_m else "drift_deg_per_h": drift,
            "attenuation": rows[:, 1], "straight": flags[:, 0], "compliant": flags[:, 1],
            "suspended": flags[:, 2]}


class _CorrectionsByRow:
    """Which of a Tracker's corrections each output row is as of (`correction_columns`)."""

    def __init__(self, health: Health, rows: int) -> None:
        self.health = health
        self.made: list[Correction] = []
        self.which = [-1] * rows

    def row(self, k: int) -> None:
        """Row k comes after the records pushed so far (and `Tracker.finish`, if called)."""
        if self.health.intervals != len(self.made):
            assert self.health.last is not None
            self.made.append(self.health.last)
        self.which[k] = len(self.made) - 1

    def columns(self, settings: Settings) -> dict[str, np.ndarray]:
        return correction_columns(self.made, self.which, settings)


def rows_at(track: Track, index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The track's rows at these record numbers (a reference's `odom_index`), and `keep`:
    True where the track has a row with that number. Both are as long as `index`; where
    `keep` is False the row is a neighbour's (the record was skipped or is past the end), so
    callers use `rows[keep]` against `reference[keep]`. `track.index` must increase.
    """
    rows = np.clip(np.searchsorted(track.index, index), 0, len(track.index) - 1)
    return rows, track.index[rows] == index


def replay_carmen(path: str | Path, settings: Settings, *, interval_m: float = 0.3,
                  interval_deg: float = 15.0, lenient: bool = False,
                  strict_time: bool = False, progress: Progress | None = None) -> Track:
    """Replay the ODOM lines of a CARMEN log; one row per accepted ODOM line.

    Raises:
        InputError: a bad line (see `read_carmen`), unless `lenient`; a timestamp going
            backwards or standing still when `strict_time`.
    """
    log = read_carmen(path, lenient=lenient, strict_time=strict_time)
    return replay_poses(log, settings, interval_m=interval_m, interval_deg=interval_deg,
                        progress=progress, records="ODOM line(s)")


def replay_pose_csv(path: str | Path, settings: Settings, *,
                    options: PoseCsvOptions | None = None, interval_m: float = 0.3,
                    interval_deg: float = 15.0, lenient: bool = False,
                    progress: Progress | None = None) -> Track:
    """Replay a pose CSV (`hde_link.io.pose_csv`, its own names and units in `options`) as
    a CARMEN log's poses; one row per row taken, `index` its 0-based data row.

    Raises:
        InputError: a bad row (see `read_pose_csv`), unless `lenient`.
        ValueError: a bad option (`read_pose_csv`).
    """
    from hde_link.io.pose_csv import read_pose_csv

    log = read_pose_csv(path, lenient=lenient, options=options)
    return replay_poses(log, settings, interval_m=interval_m, interval_deg=interval_deg,
                        progress=progress, records="row(s)")


def replay_poses(log: OdomLog, settings: Settings, *, interval_m: float, interval_deg: float,
                 progress: Progress | None, records: str) -> Track:
    """Replay the poses of a file (`read_carmen`, `read_pose_csv`) through `PoseOdometry`
    and a Tracker; one row per pose, `records` naming them in the notes."""
    n = len(log.x_m)
    psi0 = float(log.theta_rad[0])
    tracker = Tracker(settings, TravelIntervals(interval_m, interval_deg), psi0,
                      float(log.x_m[0]), float(log.y_m[0]))
    cols = np.empty((6, n))
    cols[:, 0] = psi0, psi0, log.x_m[0], log.y_m[0], log.x_m[0], log.y_m[0]
    odom = PoseOdometry()
    odom.push(float(log.x_m[0]), float(log.y_m[0]), psi0)
    by_row = _CorrectionsByRow(tracker.health, n)
    every = max(n // 100, 1)
    for start in range(1, n, CHUNK):  # Python floats a chunk at a time: lists cost 4x arrays
        stop = min(start + CHUNK, n)
        xs, ys, ths, ts, index, restart = (a[start - 1:stop].tolist() for a in (
            log.x_m, log.y_m, log.theta_rad, log.t_s, log.line_index, log.restart))
        for k in range(1, stop - start + 1):
            since_s = ts[k] - ts[k - 1]
            if restart[k]:
                # an odometry reset (lenient): the jump to the skipped line's pose is not
                # travel, the step on from it is; its time counts from the line kept before
                # or, where the clock was set back with the odometry, from the skipped line
                *pose, skipped_t_s = log.restart_from[start - 1 + k].tolist()
                odom.reset(*pose)
                since_s = max(since_s, ts[k] - skipped_t_s)
            dt_s = min(max(since_s, 0.0), MAX_DURATION_S)  # noted by the reader
            inc = odom.push(xs[k], ys[k], ths[k], dt_s)
            assert inc is not None
            p = tracker.push(inc, index[k])
            j = start - 1 + k
            cols[:, j] = p.heading_rad, p.raw_heading_rad, p.x_m, p.y_m, p.raw_x_m, p.raw_y_m
            by_row.row(j)
            if progress is not None and j % every == 0:
                progress(j, n)
    p = tracker.finish(int(log.line_index[-1]))
    cols[0, -1] = p.heading_rad
    by_row.row(n - 1)
    notes = [log.skips.report()] if log.skips.total else []
    if log.restart.any():
        first = int(log.file_line[int(np.argmax(log.restart))])
        notes.append(f"odometry taken up again after a jump at {int(log.restart.sum())} "
                     f"{records}, first at line {first} (the track continues without the jump)")
    notes += log.notes
    return Track(log.line_index, log.t_s, *cols, extra=by_row.columns(settings),
                 health=tracker.health, notes=notes)


def replay_odometry_csv(path: str | Path, settings: Settings, layout: str, *,
                        track_width_m: float | None = None,
                        options: OdometryCsvOptions | None = None, interval_m: float = 0.3,
                        interval_deg: float = 15.0, lenient: bool = False,
                        progress: Progress | None = None) -> Track:
    """Replay a wheel-odometry CSV (`hde_link.io.odometry_csv`: layout "wheels", which needs
    `track_width_m`, or "speed-yaw"; its own names and units in `options`) through its
    wheel adapter and a Tracker, as a live stream would go; one row per row taken, `index`
    its 0-based data row. Heading and position start at 0 (the rows carry no pose).

    Raises:
        InputError: a bad row (`read_odometry_csv`), unless `lenient` (then dropped and
            counted: its motion is lost).
        ValueError: an unknown layout; `track_width_m` missing for "wheels", given for
            "speed-yaw", or outside 1 cm .. 100 m; a bad option (`read_odometry_csv`).
    """
    from hde_link.adapters.wheel_odometry import SpeedYawRate, WheelDistances
    from hde_link.io.errors import InputError
    from hde_link.io.odometry_csv import read_odometry_csv

    rec = read_odometry_csv(path, layout, track_width_m=track_width_m, lenient=lenient,
                            options=options)
    src = SpeedYawRate() if track_width_m is None else WheelDistances(track_width_m)
    n = len(rec.row)
    tracker = Tracker(settings, TravelIntervals(interval_m, interval_deg))
    cols = np.zeros((6, n))
    by_row = _CorrectionsByRow(tracker.health, n)
    every = max(n // 100, 1)
    for start in range(1, n, CHUNK):  # Python floats a chunk at a time: lists cost 4x arrays
        stop = min(start + CHUNK, n)
        rows, durations = rec.row[start:stop].tolist(), rec.duration_s[start:stop].tolist()
        first, second = rec.values[start:stop].T.tolist()
        for j in range(stop - start):
            k = start + j
            try:  # the reader took only rows a wheeled base makes: a refusal here is a bug
                inc = src.push(first[j], second[j], durations[j])
            except ValueError as exc:
                raise InputError(str(path), int(rec.file_line[k]), f"refused by the {layout} "
                                 f"adapter ({exc})") from None
            p = tracker.push(inc, rows[j])
            cols[:, k] = p.heading_rad, p.raw_heading_rad, p.x_m, p.y_m, p.raw_x_m, p.raw_y_m
            by_row.row(k)
            if progress is not None and k % every == 0:
                progress(k, n)
    cols[0, -1] = tracker.finish(int(rec.row[-1])).heading_rad
    by_row.row(n - 1)
    cost = ("the next row kept takes up their travel (wheel totals), except where a total "
            "went on from a dropped row's (a wrap or reset there: noted)" if rec.wheel_totals
            else "their motion is lost")
    notes = [f"{rec.skips.report()}; {cost}"] if rec.skips.total else []
    return Track(rec.row, rec.t_s, *cols, extra=by_row.columns(settings),
                 health=tracker.health, notes=notes + rec.notes)


def too_fine_note(mean_length_m: float, settings: Settings) -> str:
    """What intervals of `mean_length_m` on average (those that move) cost the core, "" if
    nothing: it judges straight travel on its last RING - 1 interval ends, which must span
    a straight run (`run_max_m`), and hold at least half a window (`window_m`) for any
    window to count."""
    from hde_link.core.layout import RING

    span_m = (RING - 1) * mean_length_m
    if span_m >= settings.run_max_m:
        return ""
    cost = ("no window can be judged straight: no correction at all"
            if span_m < 0.5 * settings.window_m else
            f"straight runs are measured over at most that (window_m {settings.window_m:g} m, "
            f"run_max_m {settings.run_max_m:g} m): weaker corrections")
    return (f"the intervals are {mean_length_m:.3g} m long on average: the core looks back "
            f"over its last {RING - 1} ({span_m:.3g} m), so {cost}; intervals of "
            f"{settings.run_max_m / (RING - 1):.2g} m or more avoid it (the wheel adapter "
            "groups odometry into a profile's interval_m, 0.3 or 0.5 m)")


def replay_intervals_csv(path: str | Path, settings: Settings, *, lenient: bool = False,
                         progress: Progress | None = None) -> Track:
    """Replay an intervals CSV (`hde_link.io.intervals_csv`); one row per row of the file.

    The heading starts at 0 (intervals carry no absolute heading); positions are rebuilt
    from each interval's length along its heading at the end (eq. 15), from (0, 0).

    Raises:
        InputError: a bad row (see `read_intervals_csv`), unless `lenient`.
    """
    from hde_link.adapters.foot_pdr import dead_reckon
    from hde_link.core import Interval, run
    from hde_link.io.imu_csv import unused_note
    from hde_link.io.intervals_csv import COLUMNS, read_intervals_csv

    rec = read_intervals_csv(path, lenient=lenient)
    intervals = [Interval(int(i), float(d), float(a), float(L)) for i, d, a, L in zip(
        rec.index[1:], rec.duration_s[1:], rec.dpsi_rad[1:], rec.length_m[1:], strict=True)]
    corr = run(settings, intervals)
    if progress is not None:
        progress(1, 1)
    heading = np.r_[0.0, [c.heading_rad for c in corr]]
    raw = np.r_[0.0, np.cumsum(rec.dpsi_rad[1:])]
    x, y = dead_reckon(rec.length_m[1:], heading[1:])
    raw_x, raw_y = dead_reckon(rec.length_m[1:], raw[1:])
    health = Health.of_run(len(rec.index), corr)
    notes = [rec.skips.report() + "; their heading changes are lost"] if rec.skips.total else []
    turned = np.flatnonzero(np.abs(rec.dpsi_rad) > 2.0 * np.pi)
    if len(turned):
        notes.append(f"dpsi_rad turns more than a full turn in one interval at {len(turned)} "
                     f"row(s), first at index {int(rec.index[turned[0]])}: is it radians "
                     "(not degrees)?")
    if rec.clock_restarts:
        notes.append(f"t_s went back or jumped more than a week at {len(rec.clock_restarts)} "
                     f"row(s), first at line {rec.clock_restarts[0]}: taken for a clock set "
                     "again, those intervals kept with a duration of 0 s")
    if rec.unused_columns:
        notes.append(unused_note(rec.unused_columns, f"an intervals CSV has {', '.join(COLUMNS)}"))
    moving = rec.length_m[1:][rec.length_m[1:] > 0]  # turns on the spot hold no travel
    fine = too_fine_note(float(moving.mean()), settings) if len(moving) else ""
    if fine:
        notes.append(fine)
    return Track(rec.index, rec.t_s, heading, raw, x, y, raw_x, raw_y,
                 extra=correction_columns(corr, np.arange(-1, len(corr)), settings),
                 health=health, notes=notes)

"""Offline replay of a foot-mounted IMU recording: IMU CSV -> PDR footfalls -> HDE -> track.

One row per footfall: `index` = stride number (0 = the standstill before the first stride),
`extra["sample"]` = the IMU sample of that footfall, as the file's data row (0-based, after
the header: rows the reader dropped still count). Headings are stride headings (direction
of travel over the stride that ends at the footfall) in the PDR's navigation frame; row 0
takes stride 1's heading, the frame the first stride defines. Positions are rebuilt from
stride lengths and headings (eq. 15): corrected ones with the core's headings, raw ones with
the PDR's own.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hde_link.adapters.foot_pdr import DEFAULTS as PDR_DEFAULTS
from hde_link.adapters.foot_pdr import (
    MIN_FOOT_IMU_HZ,
    Footfalls,
    PdrResult,
    PdrSettings,
    footfalls_to_intervals,
    rebuild_trajectory,
    run_pdr,
)
from hde_link.core import IntervalRefusedError, Settings, run
from hde_link.io.errors import InputError
from hde_link.io.imu_csv import ImuRecording, read_imu_csv, reading_notes
from hde_link.replay import Progress, Track, correction_columns
from hde_link.tracker import Health


@dataclass(frozen=True)
class ImuCsvOptions:
    """How to read the CSV (see `read_imu_csv`) and what to do to it before the PDR.

    drift_deg_h: gyro bias drift to inject, deg/h (0 = none; `adapters.gyro_drift`).
    seed: seed of the injected drift.
    """

    column_map: str | None = None
    time_unit: str = "s"
    gyro_unit: str = "rad/s"
    accel_unit: str = "m/s2"
    max_gap_s: float = 0.05
    drift_deg_h: float = 0.0
    seed: int = 0


#: A walking foot's gyro passes this in every swing, rad/s (about 3 to 10 at the toe-off):
#: a walk whose gyro never does was read in the wrong unit.
MIN_SWING_RATE_RAD_S = 1.0


def replay_imu_csv(path: str | Path, settings: Settings, pdr: PdrSettings = PDR_DEFAULTS,
                   options: ImuCsvOptions | None = None, *, lenient: bool = False,
                   progress: Progress | None = None) -> Track:
    """Replay a foot IMU CSV; one row per footfall (see the module docstring).

    Raises:
        ValueError: a bad file (naming the line and column), no standstill at the start
            (naming the file).
        InputError: the walk has no footfall.
    """
    rec, notes = read_for_replay(path, options, lenient=lenient)
    _tick(progress, 1)
    return replay_recording(rec, path, settings, pdr, notes, progress=progress)


def read_for_replay(path: str | Path, options: ImuCsvOptions | None = None, *,
                    lenient: bool = False) -> tuple[ImuRecording, list[str]]:
    """The recording `replay_imu_csv` replays (read with `options`, drift injected) and its
    notes; read once, it can be replayed with other settings (`replay_recording`).

    Raises:
        ValueError: a bad file (naming the line and column).
    """
    o = options or ImuCsvOptions()
    rec = read_imu_csv(path, o.column_map, o.time_unit, o.gyro_unit, o.accel_unit,
                       lenient=lenient, max_gap_s=o.max_gap_s)
    notes = reading_notes(rec)
    if o.drift_deg_h:
        from hde_link.adapters.gyro_drift import inject_gyro_drift

        rec = inject_gyro_drift(rec, o.drift_deg_h, o.seed)
        notes.append(f"injected gyro bias drift {o.drift_deg_h:g} deg/h (seed {o.seed})")
    return rec, notes


def replay_recording(rec: ImuRecording, path: str | Path, settings: Settings,
                     pdr: PdrSettings = PDR_DEFAULTS, notes: list[str] | None = None, *,
                     progress: Progress | None = None) -> Track:
    """Dead-reckon and correct a recording read from `path` (`read_for_replay`); one row
    per footfall, as `replay_imu_csv`.

    Raises:
        ValueError: no standstill at the start (naming the file).
        InputError: the walk has no footfall.
    """
    notes = list(notes or [])
    try:
        result = run_pdr(rec, pdr)
    except ValueError as exc:  # no standstill at the start: name the file, as eval foot does
        raise ValueError(f"{path}: {exc}") from None
    ff = result.footfalls
    if not len(ff):
        raise InputError(str(path), 0, "no footfall found (no stance phase after the start)")
    notes += pdr_notes(result, rec)
    _tick(progress, 2)
    intervals, psi0 = footfalls_to_intervals(ff, pdr.min_stride_m)
    try:
        corr = run(settings, intervals, psi0)
    except IntervalRefusedError as exc:
        raise InputError(str(path), 0, refused_stride(exc, ff, rec)) from None
    raw = psi0 + np.cumsum([iv.dpsi_rad for iv in intervals])
    heading = np.array([c.heading_rad for c in corr])
    x, y = rebuild_trajectory(ff, heading)
    raw_x, raw_y = rebuild_trajectory(ff, raw)
    health = Health.of_run(len(rec), corr)
    if int(ff.saturated.sum()):
        strides = int(np.count_nonzero(ff.saturated))
        notes.append(f"{strides} stride(s) hold saturated IMU samples: they may be wrong")
    _tick(progress, 3)
    return Track(ff.stride, ff.t_s, np.r_[psi0, heading], np.r_[psi0, raw], x, y, raw_x, raw_y,
                 extra={"sample": rec.file_row[ff.sample],
                        **correction_columns(corr, np.arange(-1, len(corr)), settings)},
                 health=health, notes=notes)


def pdr_notes(result: PdrResult, rec: ImuRecording) -> list[str]:
    """What a user should know of a walk the PDR ran through: an IMU too slow, a gyro that
    never turns like a foot (a unit mistake), no stride at all, gaps closed up."""
    notes = []
    rate_hz = 1.0 / float(np.median(np.diff(rec.t_s)))
    if rate_hz < MIN_FOOT_IMU_HZ:
        notes.append(f"IMU at {rate_hz:.0f} Hz, below the {MIN_FOOT_IMU_HZ:g} Hz the foot PDR "
                     "is meant for: footfalls may be missed or merged")
    peak_rad_s = float(np.abs(rec.gyro_rad_s).max())
    strides = len(result.footfalls) - 1
    if strides > 1 and peak_rad_s < MIN_SWING_RATE_RAD_S:
        notes.append(f"the gyro never reads more than {peak_rad_s:.2f} rad/s over {strides} "
                     "strides, where a foot swings at several rad/s: is it in rad/s already "
                     "(--gyro-unit)?")
    if strides == 0:
        still_s = float(rec.t_s[-1] - rec.t_s[0])
        notes.append(f"no stride found in {still_s:.1f} s: the foot never left the ground "
                     "(standing only, or a sensor not on a foot)")
    if result.gaps_closed:
        notes.append(f"{result.gaps_closed} gap(s) in time closed up by the PDR "
                     f"({result.gap_time_lost_s:.3g} s in all): motion during them is lost")
    return notes


def refused_stride(exc: IntervalRefusedError, footfalls: Footfalls, rec: ImuRecording) -> str:
    """What to say of a stride the core refused (beyond its bounds: more than 1 km, which
    a broken accelerometer can make; gaps in time are closed up, `Footfalls.tc_s`): its
    number, the data row it ends at and why."""
    row = int(rec.file_row[footfalls.sample[np.searchsorted(footfalls.stride, exc.index)]])
    return f"stride {exc.index}, ending at data row {row}, is beyond any walker: {exc.why}"


def _tick(progress: Progress | None, done: int) -> None:
    if progress is not None:
        progress(done, 3)

"""A replayed track as a PNG: trajectory, heading over distance, heading error or correction.

matplotlib is imported only here and only when a plot is asked for (Agg backend: no display).
"""

from __future__ import annotations

import os
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hde_link.io.paths import beside, written
from hde_link.replay import Track, rows_at

if TYPE_CHECKING:
    from matplotlib.axes import Axes

RAW, HDE, REF = "#d62728", "#1f77b4", "#444444"


@dataclass
class Reference:
    """A reference at some rows of a track, in the track's frame (headings rad, x/y m), and
    the errors of the raw and the corrected track there, as the error panel shows them."""

    rows: np.ndarray
    heading_rad: np.ndarray | None  # None: positions only (a foot walk's reference strides)
    x_m: np.ndarray
    y_m: np.ndarray
    label: str
    error_axis: str  # y label of the error panel
    errors: dict[str, tuple[np.ndarray, str]]  # "raw", "corrected": (error at rows, legend)


def reference_beside(path: str | Path, track: Track, fmt: str) -> Reference | None:
    """The reference beside a replayed file, None when there is none.

    NAME: the file's name less `.odom.log`, `.imu.csv` or `.intervals.csv`, else its stem
    (`io.paths.recording_name`). CARMEN: `NAME.truth.csv` (SITL: already in the odometry
    frame) or `NAME.reference.csv` (SLAM: turned onto raw odometry by the median heading
    offset over its first 50 m, the data README's rule; the legend gives the figures of
    `hde-link eval robot`). Foot IMU: `NAME.reference.csv` (`stride,x_m,y_m`), turned
    about the start onto the raw track; the legend gives the final errors of
    `hde-link eval foot`; else (a SITL IMU walker's)
    `NAME.truth.csv`, turned onto the start. Intervals (SITL): `NAME.truth.csv`, turned onto
    the start.

    Raises:
        InputError, ValueError: a reference file that cannot be read or does not fit the
            track (naming the file and line).
    """
    found = _reference_file(Path(path), fmt)
    if found is None:
        return None
    ref, kind = found
    if kind == "footprints":
        return _footprints(ref, track)
    if kind == "walker":
        return _walker_truth(ref, track, fmt)
    return _odometry_reference(ref, track, aligned=kind == "slam")


def check_reference_beside(path: str | Path, fmt: str) -> None:
    """Reads the reference `reference_beside` would read, on its own: a bad file is then an
    error before a replay rather than after it (it is read again with the track, a few kB;
    what needs the track, such as a stride beyond the walk, is checked then).

    Raises:
        InputError, ValueError: the reference cannot be read (naming the file and line).
    """
    from hde_link.eval_foot import read_stride_reference
    from hde_link.io.carmen import read_reference
    from hde_link.io.walker_truth import read_walker_truth

    found = _reference_file(Path(path), fmt)
    if found is not None:
        ref, kind = found
        if kind == "footprints":
            read_stride_reference(ref)
        elif kind == "walker":
            read_walker_truth(ref)
        else:
            read_reference(ref, with_time=kind == "truth")


#: How far a simulator's truth time may be from the record's, s (the files round to 0.1 ms)
TRUTH_TIME_TOLERANCE_S = 1e-3
#: formats whose records are a wheeled base's, numbered as a robot reference's odom_index
ODOMETRY_FORMATS = ("carmen", "wheels", "speed-yaw", "poses")


def _reference_file(path: Path, fmt: str) -> tuple[Path, str] | None:
    """(file, kind) of the reference beside `path` (`reference_beside`): kind "truth" (a
    SITL robot's, in the odometry frame), "slam" (a SLAM reference, to be turned onto the
    track), "footprints" (a foot walk's strides) or "walker" (a SITL walker's truth)."""
    truth, reference = beside(path, ".truth.csv"), beside(path, ".reference.csv")
    for f in (truth, reference):  # one that is there but no file is not passed over
        if os.path.lexists(f) and not f.is_file():
            raise ValueError(f"{f}: not a file (a folder, a pipe or a broken link), where "
                             "--plot reads the reference beside the input")
    if fmt in ODOMETRY_FORMATS:
        return next(((f, k) for f, k in ((truth, "truth"), (reference, "slam")) if f.is_file()),
                    None)
    if fmt == "imu-csv" and reference.is_file():
        return reference, "footprints"
    return (truth, "walker") if truth.is_file() else None


def _walker_truth(path: Path, track: Track, fmt: str) -> Reference:
    """A SITL walker's truth in the track's frame, turned so that its first heading is the
    track's frame's 0 (the simulator's frame is its first stride's: the IMU walker starts
    with the sensor along it, the footfall walker's intervals start at 0) and moved to the
    track's start. Its rows: by index (`fmt` "intervals"), or the truth's footfall at each
    of the track's IMU samples."""
    from hde_link.io.errors import InputError
    from hde_link.io.walker_truth import in_start_frame, read_walker_truth, rows_at_samples

    truth = read_walker_truth(path)
    if fmt == "intervals":
        row, keep = rows_at(track, truth.index)
        row, at = row[keep], np.flatnonzero(keep)
        if not len(at):
            raise InputError(str(path), 0, "no truth row at an index of the track")
    else:
        try:
            at = rows_at_samples(truth, track.extra["sample"], track.t_s)
        except ValueError as exc:
            raise InputError(str(path), 0, str(exc)) from None
        row = np.arange(len(track.index))
    x, y, th = in_start_frame(truth, at)
    x, y = x + track.raw_x_m[0], y + track.raw_y_m[0]
    errors: dict[str, tuple[np.ndarray, str]] = {}
    for name, heading in (("raw", track.raw_heading_rad), ("corrected", track.heading_rad)):
        err = np.abs(_wrap_deg(heading[row] - th))
        errors[name] = (err, f"{name}: mean {err.mean():.1f} deg")
    return Reference(row, th, x, y, f"truth ({path.name}, turned onto the start)",
                     "|heading error|, deg", errors)


def _odometry_reference(path: Path, track: Track, aligned: bool) -> Reference:
    from hde_link.eval_robot import ALIGN_M, IGNORE_M, fit_frame, score
    from hde_link.io.carmen import read_reference
    from hde_link.io.errors import InputError

    ref = read_reference(path, with_time=not aligned)  # a simulator's truth has times
    row, keep = rows_at(track, ref["odom_index"])
    if not keep.any():
        raise InputError(str(path), 0, f"none of its {len(keep)} poses is at a record of the "
                         "log (odom_index counts its records from 0: ODOM lines, or a wheel "
                         "CSV's data rows)")
    row, x, y, th = row[keep], ref["x_m"][keep], ref["y_m"][keep], ref["theta_rad"][keep]
    if "t_s" in ref:  # the same records at the same times
        off = np.abs(ref["t_s"][keep] - track.t_s[row])
        if off.max() > TRUTH_TIME_TOLERANCE_S:
            k = int(np.argmax(off > TRUTH_TIME_TOLERANCE_S))
            raise InputError(str(path), 0, f"not this recording's truth: at odom_index "
                             f"{int(ref['odom_index'][keep][k])} its t_s is "
                             f"{ref['t_s'][keep][k]:.4f} s, the log's {track.t_s[row][k]:.4f} "
                             "s (another recording's, or rows dropped from one of them)")
    label = f"truth ({path.name})"
    legends = {"raw": "", "corrected": ""}
    first = track.distance_m[row] <= ALIGN_M
    if aligned and first.sum() < 2:  # a SLAM reference is in its own frame: no errors
        raise InputError(str(path), 0, f"cannot align it on the log: {first.sum()} of its "
                         f"poses in the log's first {ALIGN_M:g} m (2 needed; {keep.sum()} "
                         "at its records in all)")
    if aligned:
        rot, tx, ty = fit_frame(track.raw_heading_rad[row][first], track.raw_x_m[row][first],
                                track.raw_y_m[row][first],
                                {"theta_rad": th[first], "x_m": x[first], "y_m": y[first]})
        c, sn = np.cos(rot), np.sin(rot)
        x, y, th = c * x - sn * y + tx, sn * x + c * y + ty, th + rot
        label = (f"reference ({path.name}, turned by the median heading offset over the "
                 f"first {ALIGN_M:.0f} m)")
        try:
            s = score(track, ref)
            legends = {
                "raw": f"mean {s['raw_heading_deg']:.1f} deg after {IGNORE_M:.0f} m",
                "corrected": f"mean {s['hde_heading_deg_raw_frame']:.1f} deg after "
                             f"{IGNORE_M:.0f} m in raw's frame, as drawn; "
                             f"{s['hde_heading_deg']:.1f} in its own frame (eval robot)"}
        except ValueError:
            pass  # too short to score: the legend gives the plain mean
    errors: dict[str, tuple[np.ndarray, str]] = {}
    for name, heading in (("raw", track.raw_heading_rad), ("corrected", track.heading_rad)):
        err = np.abs(_wrap_deg(heading[row] - th))
        errors[name] = (err, f"{name}: {legends[name] or f'mean {err.mean():.1f} deg'}")
    return Reference(row, th, x, y, label, "|heading error|, deg", errors)


def _footprints(path: Path, track: Track) -> Reference:
    from hde_link.eval_foot import fit_rotation, read_stride_reference

    strides, ref = read_stride_reference(path, int(track.index[-1]))
    rows, _ = rows_at(track, strides)  # every stride is in the walk (read_stride_reference)
    dist = track.distance_m[rows]
    errors: dict[str, tuple[np.ndarray, str]] = {}
    for name, x, y in (("raw", track.raw_x_m, track.raw_y_m), ("corrected", track.x_m, track.y_m)):
        xy = np.column_stack([x[rows] - x[0], y[rows] - y[0]])
        m, _ = fit_rotation(xy, ref)  # as eval foot: each track turned onto the reference
        err = np.linalg.norm(xy @ m.T - ref, axis=1)
        if name == "raw":
            shown = ref @ m + [x[0], y[0]]  # the reference turned onto the raw track
        errors[name] = (err, f"{name}: final {err[-1]:.2f} m, "
                             f"{100 * err[-1] / max(dist[-1], 1e-9):.2f} % of distance")
    label = f"reference ({path.name}, turned about the start)"
    return Reference(rows, None, shown[:, 0], shown[:, 1], label, "position error, m", errors)


#: wrapped headings run from here over 360 deg: the seam sits off the 45-degree directions a
#: building's corridors follow (in the input frame a log usually starts along one)
SEAM_DEG = -157.5


def _wrap_deg(rad: np.ndarray, seam_deg: float = -180.0) -> np.ndarray:
    return np.asarray((np.degrees(rad) - seam_deg) % 360.0 + seam_deg, dtype=float)


def _broken(values_deg: np.ndarray) -> np.ndarray:
    """Wrapped degrees with NaN where they jump across the seam (no vertical lines)."""
    out = values_deg.astype(float).copy()
    out[1:][np.abs(np.diff(values_deg)) > 180.0] = np.nan
    return out


def check_can_plot(option: str) -> None:
    """Raise ValueError naming `option` when matplotlib is not installed (said before a
    replay or simulation runs, not after it)."""
    import importlib.util

    if importlib.util.find_spec("matplotlib") is None:
        raise ValueError(f"{option}: plots need matplotlib, which is not installed here "
                         "(python3 -m pip install matplotlib; the README's install has it)")


def plot_track(track: Track, out_png: str | Path, title: str,
               reference: Reference | None = None) -> Path:
    """Write the plot of `track` (with `reference` if given) to `out_png`; returns the path.

    Raises:
        OSError: the file cannot be written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(14, 7), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=(1.1, 1.0))
    _trajectory(fig.add_subplot(grid[:, 0]), track, reference)
    dist = track.distance_m
    ax_h = fig.add_subplot(grid[0, 1])
    _headings(ax_h, dist, track, reference)
    ax_e = fig.add_subplot(grid[1, 1], sharex=ax_h)
    if reference is not None:
        _errors(ax_e, dist, reference)
    else:
        _correction(ax_e, dist, track)
    fig.suptitle(title, fontsize=13)
    out = Path(out_png)
    try:
        with written(out, "wb") as fh:
            fig.savefig(fh, dpi=110, format="png")
    finally:
        plt.close(fig)
    return out


def _trajectory(ax: Axes, track: Track, ref: Reference | None) -> None:
    if ref is not None:
        ax.plot(ref.x_m, ref.y_m, color=REF, lw=4.0, alpha=0.3, label=ref.label.split(" (")[0])
    ax.plot(track.raw_x_m, track.raw_y_m, color=RAW, lw=1.0, label="raw (input)")
    ax.plot(track.x_m, track.y_m, color=HDE, lw=1.4, label="corrected (HDE)")
    ax.plot(track.x_m[:1], track.y_m[:1], "o", color="black", ms=7, label="start")
    ax.plot(track.raw_x_m[-1:], track.raw_y_m[-1:], "s", color=RAW, ms=6, label="raw end")
    ax.plot(track.x_m[-1:], track.y_m[-1:], "s", color=HDE, ms=6, label="corrected end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x, m (input frame)")
    ax.set_ylabel("y, m (input frame)")
    ax.set_title("Trajectory")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=9)


def _headings(ax: Axes, dist: np.ndarray, track: Track, ref: Reference | None) -> None:
    """Heading at the rows where the mover travelled (turns in place would be vertical lines);
    dots for long tracks, so the corridor directions show as horizontal bands."""
    step = np.diff(dist)
    typical = float(np.median(step[step > 0])) if (step > 0).any() else 0.0
    moved = np.r_[True, step > 0.2 * typical]  # turning in place moves the wheels a little
    style: dict[str, Any] = {"ls": "-", "lw": 0.9, "marker": ".", "ms": 3}
    if moved.sum() >= 1000:
        style = {"ls": "none", "marker": ".", "ms": 1.5}
    if ref is not None and ref.heading_rad is not None:
        on = moved[ref.rows]
        ax.plot(dist[ref.rows][on], _broken(_wrap_deg(ref.heading_rad[on], SEAM_DEG)),
                color=REF, ls="none",
                marker="o", ms=3, alpha=0.45, label=ref.label.split(" (")[0])
    for name, heading, color in (("raw", track.raw_heading_rad, RAW),
                                 ("corrected", track.heading_rad, HDE)):
        ax.plot(dist[moved], _broken(_wrap_deg(heading[moved], SEAM_DEG)), color=color,
                label=name, **style)
    ax.set_ylim(SEAM_DEG - 3, SEAM_DEG + 363)
    ax.set_yticks(range(-135, 181, 45))
    ax.set_ylabel("heading, deg (CCW, wrapped)")
    ax.set_title("Heading while travelling", loc="left")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=3, fontsize=9,
              frameon=False, markerscale=3)
    ax.tick_params(labelbottom=False)


def _errors(ax: Axes, dist: np.ndarray, ref: Reference) -> None:
    style = {"marker": "o", "ms": 4} if len(ref.rows) < 200 else {}
    for name, color in (("raw", RAW), ("corrected", HDE)):
        err, legend = ref.errors[name]
        ax.plot(dist[ref.rows], err, color=color, lw=1.0, label=textwrap.fill(legend, 64),
                **style)
    ax.set_ylim(bottom=0.0)
    ax.set_ylabel(ref.error_axis)
    what = "Heading" if ref.heading_rad is not None else "Position"
    # the label's details in brackets on a line of their own: the panel is half the width
    ax.set_title(f"{what} error against the {ref.label}".replace(" (", "\n(", 1), fontsize=10)
    _distance_axis(ax)


def _correction(ax: Axes, dist: np.ndarray, track: Track) -> None:
    corr = np.degrees(track.heading_rad - track.raw_heading_rad)
    ax.plot(dist, corr, color=HDE, lw=1.0, label=f"final {corr[-1]:+.1f} deg")
    ax.axhline(0.0, color="black", lw=0.6)
    ax.set_ylabel("corrected - raw, deg")
    ax.set_title("Correction applied (drift removed; no reference beside the input)",
                 fontsize=10)
    _distance_axis(ax)


def _distance_axis(ax: Axes) -> None:
    ax.set_xlabel("distance travelled, m (raw)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=9)

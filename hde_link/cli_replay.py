"""`hde-link replay INPUT ...`: a recorded file through the live path, to CSV, plot, summary."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from hde_link.adapters.gyro_drift import MAX_DRIFT_DEG_H
from hde_link.adapters.wheel_odometry import MAX_TRACK_WIDTH_M, MIN_TRACK_WIDTH_M
from hde_link.cli_args import between, drift_deg_h, file_path, positive_s, whole_number
from hde_link.io.imu_csv import GYRO_UNITS_RAD_S, TIME_UNITS_S
from hde_link.io.odometry_csv import (
    MAX_COUNTER_BITS,
    MAX_METRES_PER_TICK,
    MIN_COUNTER_BITS,
    MIN_METRES_PER_TICK,
)
from hde_link.io.pose_csv import HEADING_UNITS_RAD
from hde_link.io.sniff import FORMATS, guess_format
from hde_link.profiles import profile_names
from hde_link.progress import ProgressBar

if TYPE_CHECKING:
    from hde_link.plot import Reference
    from hde_link.profiles_load import Profile
    from hde_link.replay import Track

DEFAULT_PROFILE = {"carmen": "robot", "imu-csv": "foot", "intervals": "foot",
                   "wheels": "robot", "speed-yaw": "segway", "poses": "robot"}
#: the options of some formats only (by their argparse names), and those formats
FORMAT_OPTIONS = {
    "column_map": ("imu-csv", "wheels", "speed-yaw", "poses"),
    "time_unit": ("imu-csv", "wheels", "speed-yaw", "poses"),
    "gyro_unit": ("imu-csv", "speed-yaw"), "heading_unit": ("poses",),
    "accel_unit": ("imu-csv",), "max_gap_s": ("imu-csv",),
    "inject_gyro_drift_deg_h": ("imu-csv",), "seed": ("imu-csv",),
    "track_width_m": ("wheels",), "wheel_totals": ("wheels",), "metres_per_tick": ("wheels",),
    "counter_bits": ("wheels",)}


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "replay", help="correct a recorded file offline (CARMEN odometry, foot IMU CSV, "
                       "intervals, wheel-odometry and pose CSVs)",
        description="Replay a recorded file through the same path as the live service. "
                    "Without --out, prints a summary. Errors in the file name the line.")
    p.add_argument("input", type=Path, metavar="INPUT", help="recorded file")
    p.add_argument("--format", choices=FORMATS, help="input format (default: guessed "
                   "from the content: ODOM lines = carmen, a header naming t_s and gz_rad_s = "
                   "imu-csv, an index,t_s,dpsi_rad,length_m header = intervals, "
                   "t_s,left_m,right_m = wheels (each wheel's travel since the row before; "
                   "needs --track-width-m), t_s,speed_m_s,yaw_rate_rad_s = speed-yaw, "
                   "t_s,x_m,y_m,theta_rad = poses (odometry poses, as CARMEN's); with "
                   "--column-map, the names it gives, and the format whose fields it names)")
    p.add_argument("--profile", help=f"profile name ({', '.join(profile_names())}) or path of "
                   "a .toml file (default: robot for carmen, wheels and poses, segway for "
                   "speed-yaw, foot for imu-csv and intervals)")
    p.add_argument("--method", choices=_methods(), help="core method (default: the profile's)")
    p.add_argument("--out", type=file_path, metavar="OUT.csv",
                   help="write the corrected track to this CSV (- for standard output): one "
                        "row per ODOM line, CSV row or footfall, headings in degrees (README: "
                        "Output CSV)")
    p.add_argument("--plot", type=file_path, metavar="OUT.png",
                   help="write a plot of the track to this PNG, with the errors against "
                        "NAME.reference.csv or NAME.truth.csv when one sits beside INPUT")
    p.add_argument("--lenient", action="store_true",
                   help="skip (and count) bad records instead of stopping at the first")
    p.add_argument("--strict-time", action="store_true",
                   help="carmen only: a timestamp going backwards, standing still or jumping "
                   "ahead more than a week is an error (in IMU CSVs, intervals, wheel and pose "
                   "CSVs it always is, unless --lenient)")
    c = p.add_argument_group("CSV layout and units (imu-csv, wheels, speed-yaw, poses)")
    c.add_argument("--column-map", metavar="MAP",
                   help="the file's column of each field it names, the others keeping their "
                        "default names: imu-csv t,gx,gy,gz,ax,ay,az (t=time,gx=GyroX,...); "
                        "wheels t,left,right (t=stamp,left=l_enc,right=r_enc); speed-yaw "
                        "t,speed,yaw_rate; poses t,x,y and theta, or a quaternion's qz,qw "
                        "(and qx,qy)")
    c.add_argument("--time-unit", choices=tuple(TIME_UNITS_S),
                   help="unit of t (default: s; ns for ROS stamps)")
    c.add_argument("--gyro-unit", choices=tuple(GYRO_UNITS_RAD_S),
                   help="of the gyro (imu-csv) or the yaw rate (speed-yaw); default: rad/s")
    w = p.add_argument_group("wheels options")
    w.add_argument("--track-width-m", type=between(MIN_TRACK_WIDTH_M, MAX_TRACK_WIDTH_M, "m"),
                   metavar="W",
                   help="distance between the wheels' contact points, m (0.01 .. 100): "
                        "needed for a wheels CSV")
    w.add_argument("--wheel-totals", action="store_true",
                   help="the wheel columns are totals (an odometer, encoder counts since "
                        "power-on; need not start at 0), not travel since the row before: "
                        "differenced row to row. Both totals 0 after others are counters reset "
                        "(no travel); a total that jumps faster than any wheel (50 m/s, 5 m a "
                        "row: a wide counter's wrap) is an error, or with --lenient a dropped "
                        "row; without --counter-bits, a slower jump (a 16-bit counter's wrap "
                        "between rows a second apart) reads as travel: give it for counters "
                        "that wrap")
    w.add_argument("--metres-per-tick", type=between(MIN_METRES_PER_TICK, MAX_METRES_PER_TICK,
                                                     "m"), metavar="M",
                   help="the wheel columns count encoder ticks of M metres (the wheel's "
                        "circumference over the ticks per turn; its radius, m, for wheel "
                        "angles in rad); default: they are metres")
    w.add_argument("--counter-bits", type=counter_bits, metavar="N",
                   help=f"with --wheel-totals and --metres-per-tick: the wheel columns are "
                        "N-bit counters "
                        f"({MIN_COUNTER_BITS} .. {MAX_COUNTER_BITS}; 16 for an STM32 timer) "
                        "that wrap: each wheel's difference of the counts, in ticks, is taken "
                        "modulo 2**N into -2**(N-1) .. 2**(N-1)-1, then scaled by "
                        "--metres-per-tick. A count is a whole number 0 .. 2**N-1, or read "
                        "signed -2**(N-1) .. 2**(N-1)-1; others are bad rows. Counts in plain "
                        "digits are exact at any N; written as decimals or with an exponent "
                        "(65535.0) only up to 2**53. Both counts 0 after others are still a "
                        "reset; a difference faster than any wheel after the unwrap is still "
                        "an error")
    o = p.add_argument_group("poses options")
    o.add_argument("--heading-unit", choices=tuple(HEADING_UNITS_RAD),
                   help="of the theta column (default: rad)")
    g = p.add_argument_group("imu-csv options")
    g.add_argument("--accel-unit", choices=("m/s2", "g"), help="default: m/s2")
    g.add_argument("--max-gap-s", type=positive_s, metavar="S", help="longest step between "
                   "samples, s, > 0 (default: 0.05; longer is an error unless --lenient)")
    g.add_argument("--inject-gyro-drift-deg-h", type=drift_deg_h, metavar="R",
                   help=f"add a wandering gyro bias of R deg/h, 0 to {MAX_DRIFT_DEG_H:g} (a "
                        "poor gyro; docs/foot-pdr.md)")
    g.add_argument("--seed", type=whole_number, metavar="S",
                   help="seed of the injected drift, a whole number >= 0 (default: 0)")
    p.set_defaults(run=run_replay)


def counter_bits(text: str) -> int:
    """argparse type of --counter-bits: a whole number MIN_COUNTER_BITS .. MAX_COUNTER_BITS."""
    try:
        value = whole_number(text)
    except argparse.ArgumentTypeError:
        value = -1
    if not MIN_COUNTER_BITS <= value <= MAX_COUNTER_BITS:
        raise argparse.ArgumentTypeError(f"must be a whole number of bits, {MIN_COUNTER_BITS} "
                                         f".. {MAX_COUNTER_BITS}, got {text!r}")
    return value


def _methods() -> tuple[str, ...]:
    from hde_link.core import METHODS

    return METHODS


def replay_file(path: Path, fmt: str | None = None, profile: str | None = None,
                method: str | None = None, *, lenient: bool = False, strict_time: bool = False,
                options: dict[str, object] | None = None,
                progress: bool = True) -> tuple[Track, str, Profile]:
    """Replay one file; returns (track, format, the profile with the method applied).

    options: the options of some formats (`FORMAT_OPTIONS`) by their argparse names; None
    and False values are left at defaults. A wheels CSV needs `track_width_m`.

    Raises:
        InputError, ValueError: a bad file, profile or option (naming the line or key).
        OSError: the file cannot be read.
    """
    from hde_link.profiles_load import load_profile

    given = {k: v for k, v in (options or {}).items() if v is not None and v is not False}
    fmt = fmt or guess_format(path, given.get("column_map"), lenient)  # type: ignore[arg-type]
    wrong: dict[tuple[str, ...], list[str]] = {}
    for k in given:
        if fmt not in FORMAT_OPTIONS[k]:
            wrong.setdefault(FORMAT_OPTIONS[k], []).append("--" + k.replace("_", "-"))
    if wrong:
        raise ValueError("; ".join(f"{', '.join(names)}: only for --format {' or '.join(fmts)}"
                                   for fmts, names in wrong.items()) + f" (this input is {fmt})")
    if "seed" in given and not given.get("inject_gyro_drift_deg_h"):
        raise ValueError("--seed: the seed of the injected drift, only with "
                         "--inject-gyro-drift-deg-h R (R > 0)")
    if fmt != "carmen" and strict_time:  # an IMU CSV's clock is always checked
        raise ValueError(f"--strict-time: only for --format carmen (this input is {fmt})")
    prof = load_profile(profile or DEFAULT_PROFILE[fmt]).with_method(method)
    with ProgressBar(f"replay {path.name}") as bar:
        callback = bar if progress else None
        if fmt == "carmen":
            from hde_link.replay import replay_carmen

            track = replay_carmen(path, prof.core, interval_m=prof.intervals.interval_m,
                                  interval_deg=prof.intervals.interval_deg, lenient=lenient,
                                  strict_time=strict_time, progress=callback)
        elif fmt == "poses":
            from hde_link.io.pose_csv import PoseCsvOptions
            from hde_link.replay import replay_pose_csv

            track = replay_pose_csv(
                path, prof.core, options=PoseCsvOptions(**given),  # type: ignore[arg-type]
                interval_m=prof.intervals.interval_m, interval_deg=prof.intervals.interval_deg,
                lenient=lenient, progress=callback)
        elif fmt == "intervals":
            from hde_link.replay import replay_intervals_csv

            track = replay_intervals_csv(path, prof.core, lenient=lenient, progress=callback)
        elif fmt in ("wheels", "speed-yaw"):
            from hde_link.io.odometry_csv import OdometryCsvOptions
            from hde_link.replay import replay_odometry_csv

            # a wheels CSV without a track width: replay_odometry_csv says what it needs
            width = given.pop("track_width_m", None)
            track = replay_odometry_csv(
                path, prof.core, fmt, track_width_m=width,  # type: ignore[arg-type]
                options=OdometryCsvOptions(**given),  # type: ignore[arg-type]
                interval_m=prof.intervals.interval_m, interval_deg=prof.intervals.interval_deg,
                lenient=lenient, progress=callback)
        else:
            from hde_link.replay_foot import ImuCsvOptions, replay_imu_csv

            drift = given.pop("inject_gyro_drift_deg_h", 0.0)
            opts = ImuCsvOptions(**given, drift_deg_h=drift)  # type: ignore[arg-type]
            track = replay_imu_csv(path, prof.core, prof.pdr, opts, lenient=lenient,
                                   progress=callback)
    note = profile_unit_note(fmt, prof)
    if note:
        track.notes.append(note)
    return track, fmt, prof


def profile_unit_note(fmt: str, prof: Profile) -> str:
    """A note when the profile's drift unit (per second or per metre) is not the one of
    `fmt`'s usual heading source, saying when it is right; "" when it is that one."""
    gyro = ("whose heading comes from a gyro (a Segway's); wheel odometry's heading "
            "drifts per metre (profile robot)")
    why = {("carmen", "s"): f"right for a log {gyro}", ("poses", "s"): f"right for poses {gyro}",
           ("imu-csv", "m"): "a foot IMU's gyro drifts per second (profile foot)",
           ("wheels", "s"): "wheel odometry's heading drifts per metre (profile robot)",
           ("speed-yaw", "m"): "right where the yaw rate comes from the wheels; a gyro's "
                               "drifts per second (profile segway)",
           }.get((fmt, prof.core.progress_unit))
    if why is None:
        return ""
    unit = {"s": "second", "m": "metre"}[prof.core.progress_unit]
    return f"profile {prof.name} takes drift per {unit}: {why}"


def summary(track: Track, path: Path, fmt: str, profile: str, method: str) -> str:
    """A few lines a person reads after a replay."""
    dist = float(track.distance_m[-1])
    h = track.health
    n = len(track.index)
    if fmt == "carmen":
        records = f"{n} ODOM line{'s' * (n != 1)}, {dist:.1f} m travelled (raw odometry)"
    elif fmt == "intervals":
        records = f"{n - 1} interval{'s' * (n != 2)}, {dist:.1f} m travelled"
    elif fmt in ("wheels", "speed-yaw", "poses"):
        records = f"{n} row{'s' * (n != 1)}, {dist:.1f} m travelled (raw odometry)"
    else:
        samples = f"{h.records} IMU samples -> " if h else ""
        records = (f"{samples}{len(track.index)} footfalls ({len(track.index) - 1} strides), "
                   f"{dist:.1f} m walked")
    first, raw, cor = (math.degrees(float(a[i])) for a, i in
                       ((track.heading_rad, 0), (track.raw_heading_rad, -1),
                        (track.heading_rad, -1)))
    lines = [f"{path.name}: {fmt}, profile {profile}, method {method}",
             f"  records   {records}",
             f"  heading   first {first:.2f} deg; final raw {raw:.2f} deg, corrected "
             f"{cor:.2f} deg (correction {cor - raw:+.2f} deg; unwrapped, CCW)"]
    if h is not None:
        lines.append(f"  core      {h.intervals} intervals: {h.compliant_intervals} compliant, "
                     f"{h.suspended_intervals} suspended"
                     + (f"; {h.rejected} records rejected" if h.rejected else ""))
    skips = [n for n in track.notes if n.startswith("skipped")]
    repaired = any(n.startswith("IMU samples repaired") for n in track.notes)
    skipped = skips[0].removeprefix("skipped ") if skips else (
        "IMU samples repaired or found: see the note" if repaired else "nothing")
    lines.append(f"  skipped   {skipped}")
    lines += [f"  note      {n}" for n in track.notes if not n.startswith("skipped")]
    return "\n".join(lines)


def references_beside(path: Path) -> list[Path]:
    """The reference and truth files that `--plot` reads beside a recorded file
    (`NAME.reference.csv`, `NAME.truth.csv`; NAME as `io.paths.recording_name`)."""
    from hde_link.io.paths import beside

    return [beside(path, suffix) for suffix in (".reference.csv", ".truth.csv")]


def format_options(args: argparse.Namespace) -> dict[str, object]:
    """The options of some formats only that `args` holds, for `replay_file`."""
    return {k: getattr(args, k) for k in FORMAT_OPTIONS}


def run_replay(args: argparse.Namespace) -> int:
    from hde_link.io.paths import all_or_none, check_output, profile_read

    to_stdout = args.out is not None and str(args.out) in ("-", "/dev/stdout")
    # the input, the references beside it (`--plot` reads them) and a profile's file are
    # never written
    inputs = (("INPUT", args.input), *(("the reference beside INPUT", p) for p in
                                       references_beside(args.input)),
              *profile_read(args.profile))
    if args.out is not None and not to_stdout:
        check_output("--out", args.out, inputs)
    if args.plot is not None:
        others = (*inputs, *([("--out", args.out)] if args.out else []))
        check_output("--plot", args.plot, others, suffix=".png")
        from hde_link.plot import check_can_plot

        check_can_plot("--plot")
    options = format_options(args)
    fmt = args.format or guess_format(args.input, args.column_map, args.lenient)
    if args.plot is not None:  # a bad reference is said before the replay, not after it
        from hde_link.plot import check_reference_beside

        check_reference_beside(args.input, fmt)
    track, fmt, prof = replay_file(args.input, fmt, args.profile, args.method,
                                   lenient=args.lenient, strict_time=args.strict_time,
                                   options=options)
    profile, method = prof.name, prof.core.method
    ref = None
    if args.plot is not None:  # what needs the track too, before anything is written
        from hde_link.plot import reference_beside

        ref = reference_beside(args.input, track, fmt)
    if args.out is None:
        print(summary(track, args.input, fmt, profile, method))
    said: list[str] = []
    with all_or_none():  # the CSV and the plot, or neither
        if args.out is not None:
            from hde_link.io.track_csv import write_rows, write_track_csv

            rows = write_rows(sys.stdout, track) if to_stdout else \
                write_track_csv(args.out, track)
            said.append(f"wrote {'standard output' if to_stdout else args.out} ({rows} rows)")
            said += [f"note: {note}" for note in track.notes]
        if args.plot is not None:
            write_plot(track, args.input, fmt, profile, method, args.plot, ref)
            said.append(f"wrote {args.plot}")
    for line in said:  # the CSV on standard output: what is said about it goes to stderr
        print(line, file=sys.stderr if to_stdout else sys.stdout)
    return 0


def write_plot(track: Track, path: Path, fmt: str, profile: str, method: str,
               out_png: Path, ref: Reference | None) -> Path:
    """The replay's plot, with `ref` (the reference beside the input, `reference_beside`)
    when there is one."""
    from hde_link.plot import plot_track

    title = f"{path.name}: {fmt}, profile {profile}, method {method}"
    title += "".join(f"; {n}" for n in track.notes if n.startswith("injected"))
    return plot_track(track, out_png, title, ref)

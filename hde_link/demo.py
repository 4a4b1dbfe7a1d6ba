"""`hde-link demo`: a simulated robot with drifting odometry, corrected, scored against truth.

The SITL's office robot scenario (`sitl/scenarios/office_robot.toml`: a Pioneer-class
differential-drive base touring an orthogonal office floor) is driven for ten minutes; its
recording (CARMEN ODOM log + truth) is written to DIR and goes through `hde-link replay`'s
own path. No data files are needed.
"""

from __future__ import annotations

import argparse
import math
import shlex
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hde_link.angles import wrap_rad_array
from hde_link.cli_args import between, whole_number

if TYPE_CHECKING:
    from hde_link.replay import Track
    from hde_link.sitl.scenario import Scenario

SCENARIO = "office_robot"
NAME = "demo_robot"


#: The demo drives at least a minute and at most a day (20 ODOM lines a second are kept in
#: memory: a day is about 1.7 million).
MIN_DURATION_S, MAX_DURATION_S = 60.0, 86400.0


def _description() -> str:
    """The module docstring without its `hde-link demo: ` and backticks, for --help."""
    text = (__doc__ or "").split(": ", 1)[-1].replace("`", "")
    return text[:1].upper() + text[1:]


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("demo", help="simulate a robot with drifting odometry and correct it",
                       description=_description())
    p.add_argument("--out", type=Path, default=Path("hde-link-demo"), metavar="DIR",
                   help="folder for the recording, CSV and plot (default: ./hde-link-demo)")
    p.add_argument("--seed", type=whole_number, default=0, help="seed of route and odometry errors "
                   "(a whole number >= 0; default 0)")
    p.add_argument("--duration-s", type=between(MIN_DURATION_S, MAX_DURATION_S, "s"),
                   default=600.0,
                   help=f"simulated driving time, s (default: 600; {MIN_DURATION_S:g} to "
                        f"{MAX_DURATION_S:g}): the route is planned for about this long and "
                        "ends at the start; the recording also holds the standstill before")
    from hde_link.core import METHODS

    p.add_argument("--method", choices=METHODS, help="core method (default: the robot "
                   "profile's)")
    p.set_defaults(run=run_demo)


def scenario(seed: int, duration_s: float) -> Scenario:
    """The shipped office robot scenario, renamed, with this seed and duration."""
    from dataclasses import replace

    from hde_link.sitl.scenario import load_scenario

    return replace(load_scenario(SCENARIO), name=NAME, seed=seed, duration_s=duration_s)


def errors(track: Track, truth: dict[str, np.ndarray]) -> dict[str, float]:
    """Mean |heading error| (deg) and final position error (m), raw and corrected.

    The truth is in the odometry frame (its first pose is the raw odometry's 0 0 0), so no
    alignment is needed; rows are matched by ODOM line number.
    """
    from hde_link.replay import rows_at

    row, ok = rows_at(track, truth["odom_index"])
    row, th = row[ok], truth["theta_rad"][ok]
    tx, ty = truth["x_m"][ok][-1], truth["y_m"][ok][-1]
    out = {}
    for name, h, x, y in (("raw", track.raw_heading_rad, track.raw_x_m, track.raw_y_m),
                          ("hde", track.heading_rad, track.x_m, track.y_m)):
        err = np.abs(wrap_rad_array(h[row] - th))
        out[f"{name}_heading_deg"] = float(np.degrees(err.mean()))
        out[f"{name}_final_m"] = math.hypot(x[row][-1] - tx, y[row][-1] - ty)
    return out


def run_demo(args: argparse.Namespace) -> int:
    from hde_link.cli_replay import replay_file, write_plot
    from hde_link.io.carmen import read_reference
    from hde_link.io.paths import all_or_none, check_output_folder
    from hde_link.io.track_csv import write_track_csv
    from hde_link.plot import check_can_plot, reference_beside
    from hde_link.sitl.record_io import write_recording
    from hde_link.sitl.run import replay_plot
    from hde_link.sitl.simulation import simulate

    out: Path = args.out
    check_output_folder("--out", out)
    check_can_plot("demo")
    rec = simulate(scenario(args.seed, args.duration_s))
    meta = write_recording(rec, out)
    log = Path(meta["files"]["odom"])
    track, fmt, prof = replay_file(log, "carmen", "robot", args.method)
    csv_path, png_path = out / f"{NAME}.hde.csv", out / f"{NAME}.png"
    with all_or_none():
        write_track_csv(csv_path, track)
        write_plot(track, log, fmt, prof.name, prof.core.method, png_path,
                   reference_beside(log, track, fmt))
    e = errors(track, read_reference(meta["files"]["truth"]))
    print(f"hde-link demo: simulated {SCENARIO} (seed {args.seed}): "
          f"{meta['distance_m']:.0f} m, a recording of {meta['duration_s'] / 60:.1f} min "
          f"(the standstill at the start and the way back to it included), "
          f"{len(track.index)} ODOM lines; method {prof.core.method}")
    print(f"{'':<22}{'raw odometry':>14}{'corrected':>12}")
    print(f"{'mean |heading error|':<22}{e['raw_heading_deg']:>10.1f} deg"
          f"{e['hde_heading_deg']:>8.1f} deg")
    print(f"{'final position error':<22}{e['raw_final_m']:>12.2f} m{e['hde_final_m']:>10.2f} m")
    print(f"wrote {log} (input), {csv_path}, {png_path}")
    print(f"next: hde-link replay {shlex.quote(str(log))} --plot "
          f"{shlex.quote(str(replay_plot(meta)))}")
    return 0

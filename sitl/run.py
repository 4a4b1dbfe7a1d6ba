"""`run_scenario` and the `hde-link sitl run` entry point."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from hde_link.sitl.record_io import write_recording
from hde_link.sitl.scenario import scenario_names
from hde_link.sitl.simulation import simulate

from hde_link.io.paths import check_output_folder


def run_scenario(path_or_name: str | Path, out_dir: str | Path) -> dict[str, Any]:
    """Simulate a scenario (name in `sitl/scenarios/` or path) and write its recording.

    Returns the summary written to `NAME.meta.json` (files, distance, duration, dominant
    directions per region, ...). The same scenario and seed give identical files.

    Raises:
        ValueError: unknown scenario or building, bad key or value (named in the message).
    """
    started = time.perf_counter()
    meta = write_recording(simulate(str(path_or_name)), out_dir)
    meta["elapsed_s"] = round(time.perf_counter() - started, 3)
    return meta


def main_run(argv: list[str] | None = None) -> int:
    """`hde-link sitl run SCENARIO --out DIR [--list]`: returns the exit code."""
    ap = argparse.ArgumentParser(prog="hde-link sitl run",
                                 description="Simulate a scenario and write its recording.")
    ap.add_argument("scenario", nargs="?", metavar="SCENARIO",
                    help="scenario name (--list shows them) or path to a .toml file")
    ap.add_argument("--out", default="out/sitl", metavar="DIR",
                    help="output directory (default: ./out/sitl, under the current folder)")
    ap.add_argument("--list", action="store_true", help="list the packaged scenarios")
    args = ap.parse_args(argv)
    if args.list:
        print("\n".join(scenario_names()))
        return 0
    if not args.scenario:
        ap.error("SCENARIO required (--list shows them)")
    out = Path(args.out)
    try:
        check_output_folder("--out", out)
    except ValueError as exc:
        ap.error(str(exc))
    try:
        meta = run_scenario(args.scenario, out)
    except (ValueError, OSError) as exc:
        from hde_link.cli import print_error

        print_error(exc)
        return 2
    print(json.dumps({k: meta[k] for k in ("name", "distance_m", "duration_s", "files",
                                           "elapsed_s")}, indent=2))
    print(f"next: {next_replay(meta)}", file=sys.stderr)  # stdout stays JSON
    return 0


def next_replay(meta: dict[str, Any]) -> str:
    """The command that replays what the recording holds, the wheels' track width given."""
    files = {k: shlex.quote(v) for k, v in meta["files"].items()}
    plot = shlex.quote(str(replay_plot(meta)))
    if "wheels" in files:
        width = meta["odometry_params"]["track_width_m"]
        return (f"hde-link replay {files['wheels']} --track-width-m {width:g} --plot "
                f"{plot} (or its CARMEN log: hde-link replay {files['odom']})")
    if "speed-yaw" in files:
        return (f"hde-link replay {files['speed-yaw']} --plot {plot} (or its CARMEN log: "
                f"hde-link replay {files['odom']} --profile segway)")
    main = files.get("imu") or files["intervals"]
    return f"hde-link replay {main} --plot {plot}"


def replay_plot(meta: dict[str, Any]) -> Path:
    """Where the `next:` command's plot goes: NAME.replay.png beside the recording (one per
    recording, so that following the commands of several keeps every plot)."""
    return Path(meta["files"]["truth"]).parent / f"{meta['name']}.replay.png"


if __name__ == "__main__":
    raise SystemExit(main_run())

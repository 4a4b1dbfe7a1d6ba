"""Benchmark of the offline replay: CPU seconds to replay every CARMEN log in a folder.

`hde-link bench replay [DIR] [--repeat R]` (DIR: folder of `*.odom.log`, default the
recorded robot logs in `../shared/data/robot` beside the project). Each log goes through
`hde-link replay`'s own path (read, wheel adapter, core, track), with the default profile.
Two figures: the replay alone once the compiled core is loaded (best of R, a first replay
of the first log is not counted), and the CPU of a fresh Python process that replays every
log once, its start-up (imports, numba's load or compile of the core) included.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import time
from pathlib import Path

from hde_link.io.paths import recorded_data_dir

DEFAULT_DIR = recorded_data_dir() / "robot"
TARGET_CPU_S = 2.0  # the four robot logs of ../shared/data/robot together, in CPU seconds


def replay_all(paths: list[Path]) -> list[float]:
    """Replay each log with the default robot profile; CPU seconds per log."""
    from hde_link.core import settings_for
    from hde_link.replay import replay_carmen

    settings = settings_for("robot")
    times = []
    for p in paths:
        t0 = time.process_time()
        replay_carmen(p, settings)
        times.append(time.process_time() - t0)
    return times


def fresh_process_cpu_s(paths: list[Path]) -> float:
    """CPU seconds of a new Python process that imports hde-link and replays the logs once,
    run as the `hde-link` program runs (`run_as_command`)."""
    code = ("import sys; from pathlib import Path; from hde_link.bench_replay import "
            "replay_all; from hde_link.cli import run_as_command; run_as_command(lambda: "
            "replay_all([Path(a) for a in sys.argv[1:]]))")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-c", code, *map(str, paths)], check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv: list[str] | None = None) -> int:
    """Print CPU seconds per log and in all (once loaded), and of a fresh process."""
    from hde_link.cli_args import bench_inputs

    paths, repeat = bench_inputs("replay", __doc__ or "", DEFAULT_DIR,
                                 "timed replays of the whole folder", argv)
    replay_all(paths[:1])  # loads (or compiles) the core: not counted
    best = min((replay_all(paths) for _ in range(repeat)), key=sum)
    for p, t in zip(paths, best, strict=True):
        print(f"{p.name:<24}{t:8.2f} s CPU")
    total = sum(best)
    print(f"{'all ' + str(len(paths)) + ' logs':<24}{total:8.2f} s CPU (best of {repeat}; "
          "the compiled core loaded)")
    fresh = fresh_process_cpu_s(paths)
    print(f"{'a fresh process':<24}{fresh:8.2f} s CPU (Python's start, the imports, numba's "
          "load of the core, the replays)")
    for what, cpu_s in (("once loaded", total), ("from a fresh process", fresh)):
        verdict = "met" if cpu_s < TARGET_CPU_S else "NOT met"
        print(f"target: under {TARGET_CPU_S:g} s of CPU for the four robot logs, {what}: "
              f"{verdict}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

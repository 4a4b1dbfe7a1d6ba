"""argparse types of the command line: a value that is not what an option takes is a usage
error naming the option (exit status 2), before anything runs."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path

from hde_link.adapters.gyro_drift import MAX_DRIFT_DEG_H


def finite(text: str) -> float:
    """argparse type: a finite number, as the file readers take one (not Python's `1_000`,
    nor digits of other scripts)."""
    try:
        if not text.isascii() or "_" in text:
            raise ValueError(text)
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def positive_s(text: str) -> float:
    """argparse type: a duration in seconds, finite and > 0."""
    value = finite(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0 s, got {text!r}")
    return value


def drift_deg_h(text: str) -> float:
    """argparse type: a gyro drift rate in deg/h, 0 to MAX_DRIFT_DEG_H."""
    value = finite(text)
    if not 0 <= value <= MAX_DRIFT_DEG_H:
        raise argparse.ArgumentTypeError(f"must be between 0 and {MAX_DRIFT_DEG_H:g} deg/h, "
                                         f"got {text!r}")
    return value


def file_path(text: str) -> Path:
    """argparse type: the path of a file to write; a name ending in a slash is a folder's
    (Path would drop the slash and write a file of the folder's name)."""
    if text.endswith(("/", "\\")) and text not in ("/", "\\"):
        raise argparse.ArgumentTypeError(f"{text!r} names a folder: give a file name")
    return Path(text)


def whole_number(text: str) -> int:
    """argparse type: a whole number >= 0 (a seed, a count), in plain digits 0-9 (not
    Python's `1_000`, `+5`, ` 5 ` or digits of other scripts)."""
    value = int(text) if text.isascii() and text.isdigit() else -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 0, got {text!r}")
    return value


def count(text: str) -> int:
    """argparse type: a whole number >= 1 (how many of something), in plain digits."""
    try:
        value = whole_number(text)
    except argparse.ArgumentTypeError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}")
    return value


#: what each bench times: its files, and the bench for the other kind
BENCH_FILES = {"pdr": ("*.imu.csv", "foot walks"), "replay": ("*.odom.log", "CARMEN logs")}


def bench_inputs(bench: str, doc: str, default_dir: Path, repeat_help: str,
                 argv: list[str] | None) -> tuple[list[Path], int]:
    """`hde-link bench BENCH [DIR] [--repeat R]`: the files it times, sorted, and R.

    Raises:
        ValueError: DIR holds none of its files (naming the other bench when DIR holds
            that one's).
    """
    from hde_link.io.paths import no_input

    pattern, what = BENCH_FILES[bench]
    other = next(b for b in BENCH_FILES if b != bench)
    ap = argparse.ArgumentParser(prog=f"hde-link bench {bench}",
                                 description=doc.split("\n\n")[0])
    ap.add_argument("data_dir", nargs="?", type=Path, default=default_dir, metavar="DIR",
                    help=f"folder of {what} ({pattern}; default: the recorded ones, "
                         f"{default_dir}; under $HDE_LINK_DATA if that is set)")
    ap.add_argument("--repeat", type=count, default=3,
                    help=f"{repeat_help}, the best one counts (default: 3)")
    args = ap.parse_args(argv)
    paths = sorted(args.data_dir.glob(pattern))
    if not paths:
        hint = (f" (it holds {BENCH_FILES[other][0]}: `hde-link bench {other} DIR` times "
                "those)" if any(args.data_dir.glob(BENCH_FILES[other][0])) else "")
        raise no_input(args.data_dir, pattern + hint)
    return paths, args.repeat


def between(low: float, high: float, unit: str) -> Callable[[str], float]:
    """argparse type: a finite number from `low` to `high` (in `unit`)."""
    def parse(text: str) -> float:
        value = finite(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be between {low:g} and {high:g} {unit}, "
                                             f"got {text!r}")
        return value

    return parse


def distance_m(text: str) -> float:
    """argparse type: a distance, m, finite and >= 0."""
    value = finite(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a distance >= 0 m, got {text!r}")
    return value

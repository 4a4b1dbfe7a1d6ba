"""The `hde-link` command: replay, demo, eval, bench, sitl.

A bad input file or option ends with `hde-link: error: <message naming the line or key>` on
stderr and exit status 2, never a traceback. Set HDE_LINK_DEBUG=1 to see the traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import os
import sys
from collections.abc import Callable, Sequence
from typing import TypeVar

from hde_link import __version__

Main = Callable[[list[str] | None], int]
T = TypeVar("T")


def _sitl_run(argv: list[str] | None) -> int:
    from hde_link.sitl.run import main_run

    return int(main_run(argv))


def _sitl_eval(argv: list[str] | None) -> int:
    from hde_link.sitl.evaluate import main_eval

    return int(main_eval(argv))


def _bench_pdr(argv: list[str] | None) -> int:
    from hde_link.bench_pdr import main as bench_pdr_main

    return bench_pdr_main(argv)


def _bench_replay(argv: list[str] | None) -> int:
    from hde_link.bench_replay import main as bench_replay_main

    return bench_replay_main(argv)


def _bench_core(argv: list[str] | None) -> int:
    from hde_link.bench_core import main as bench_core_main

    return bench_core_main(argv)


#: subcommands with their own argument parser: everything after them is handed over
DELEGATED: dict[tuple[str, str], tuple[Main, str]] = {
    ("eval", "sitl"): (_sitl_eval, "Table-3-like evaluation on simulated walks (and robots)"),
    ("sitl", "run"): (_sitl_run, "simulate a scenario and write its recording"),
    ("bench", "core"): (_bench_core, "interval updates/s of the HDE core, per method"),
    ("bench", "pdr"): (_bench_pdr, "IMU samples/s of the foot PDR: compiled vs NumPy"),
    ("bench", "replay"): (_bench_replay, "CPU seconds to replay the CARMEN logs of a folder"),
}


#: the delegated subcommands that run the core (every other subcommand does)
USE_CORE = {("eval", "sitl"), ("bench", "core"), ("bench", "replay")}


def build_parser() -> argparse.ArgumentParser:
    from hde_link import cli_eval, cli_replay, demo

    ap = argparse.ArgumentParser(
        prog="hde-link", description="Heuristic Drift Elimination: removes the slow drift "
        "of gyro or odometry heading in buildings with dominant directions.")
    ap.add_argument("--version", action="version", version=f"hde-link {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    cli_replay.add_parser(sub)
    demo.add_parser(sub)
    groups = {
        "eval": sub.add_parser("eval", help="score recorded or simulated data"),
        "bench": sub.add_parser("bench", help="speed benchmarks (ratios measured in one run)"),
        "sitl": sub.add_parser("sitl", help="the software-in-the-loop simulator"),
    }
    subs = {name: p.add_subparsers(dest="what", metavar="WHAT", required=True)
            for name, p in groups.items()}
    cli_eval.add_parsers(subs["eval"])
    for (group, name), (_, text) in DELEGATED.items():
        subs[group].add_parser(name, help=text, add_help=False)  # never parsed here
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line `argv` (default: sys.argv[1:]); returns the exit status."""
    args_in = list(sys.argv[1:] if argv is None else argv)
    try:
        _no_empty_argument(args_in)
        delegated = DELEGATED.get((args_in[0], args_in[1])) if len(args_in) >= 2 else None
        if delegated is not None:
            if tuple(args_in[:2]) in USE_CORE and not {"-h", "--help"} & set(args_in):
                note_first_compile()
            return delegated[0](args_in[2:])
        args = build_parser().parse_args(args_in)
        if getattr(args, "run", None) is None:
            build_parser().print_help(sys.stderr)
            return 2
        note_first_compile()
        return int(args.run(args))
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # `hde-link ... | head`: the reader left; say nothing more
        _silence_stdout()
        return 1
    except MemoryError:  # a file or a count far beyond any recording
        if os.environ.get("HDE_LINK_DEBUG"):
            raise
        print("hde-link: error: out of memory: an input file, or a count or duration given, "
              "is larger than this machine can hold", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:  # InputError is a ValueError
        if os.environ.get("HDE_LINK_DEBUG"):
            raise
        print_error(exc)
        return 2


def _no_empty_argument(args: list[str]) -> None:
    """A usage error (SystemExit 2) for an empty argument: argparse would take `--scenario ''`
    for no scenario (the whole set), `--out ''` for the current folder, `''` for a file."""
    for k, arg in enumerate(args):
        if arg.startswith("--") and arg.endswith("="):  # --out=
            where = arg.rstrip("=")
        elif arg == "":
            before = args[k - 1] if k else ""
            if before.startswith("-"):  # --out ''
                where = before
            else:
                where = f"argument {k + 1}" + (f" (after {before})" if before else "")
        else:
            continue
        print(f"hde-link: error: {where}: empty; give a value", file=sys.stderr)
        raise SystemExit(2)


def command() -> int:
    """The `hde-link` program (its console script): `main`, run as `run_as_command` says."""
    return run_as_command(main)


def run_as_command(work: Callable[[], T]) -> T:
    """Runs `work` in a process that ends when it returns, as the `hde-link` program does.

    numpy's BLAS gets one thread (OPENBLAS_NUM_THREADS, unless set; before numpy is
    imported, which this module does not do): hde-link does no linear algebra that threads
    would speed up, and OpenBLAS starting a pool costs 0.1 s of CPU. At the end every
    object alive is taken out of the garbage collector's sight (`gc.freeze`), so that the
    interpreter's teardown does not walk them for cycles: with numba loaded, 100,000
    objects and 0.2-0.3 s of CPU. Together a quarter of what replaying the four robot logs
    costs from a fresh process (`bench replay`). Files are closed by then; nothing is lost.
    """
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    try:
        return work()
    finally:
        gc.freeze()


def note_first_compile() -> None:
    """On a terminal, a line on stderr before the first run of a new version compiles the
    core (numba, into `~/.cache/hde-link/core-HASH`): a minute of silence otherwise."""
    if not getattr(sys.stderr, "isatty", lambda: False)() or os.environ.get("NUMBA_CACHE_DIR"):
        return
    from hde_link.core._cache import cache_folder

    with contextlib.suppress(OSError, RuntimeError):
        if not any(cache_folder().rglob("*.nbi")):
            print("hde-link: compiling the core for this version (once; up to a minute)",
                  file=sys.stderr, flush=True)


def print_error(exc: BaseException) -> None:
    """`hde-link: error: MESSAGE` on stderr: how every command ends on bad input."""
    print(f"hde-link: error: {_message(exc)}", file=sys.stderr)


def _silence_stdout() -> None:
    with contextlib.suppress(OSError, ValueError, AttributeError):  # not a real file (tests)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


#: Longest error message shown, characters: a 5,000-character value in a file is quoted
#: in its message, and one line should still say what is wrong
MAX_MESSAGE = 600


def _message(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.filename is not None:
        text = f"{exc.filename}: {exc.strerror or exc}"
    else:
        text = str(exc)
    if len(text) <= MAX_MESSAGE:
        return text
    half = MAX_MESSAGE // 2
    return f"{text[:half]} [... {len(text) - 2 * half} characters ...] {text[-half:]}"


if __name__ == "__main__":
    raise SystemExit(command())

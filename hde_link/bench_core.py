"""Benchmark of the HDE core: interval updates/s of `run_arrays`, of `Corrector.push` (the
live path: one interval per call, state kept in place) and of the functional `step`.

`hde-link bench core [--intervals N] [--step-intervals N] [--repeat R] [--seed S]`. The input
is a synthetic robot stream (0.3 m intervals along a grid, 90-degree turns in place, odometry
drift and noise), the same for every method. Every figure comes from this run: the first
call (JIT compile or cache load) is timed and printed apart, then each method is timed (best
of R) and compared with the `none` method, which does no correction (the cost of the loop).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

TARGET_PER_S = 200_000  # issue 2: at least this many interval updates/s in one process


def synthetic_stream(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(duration_s, dpsi_rad, length_m) of n robot intervals.

    Straight 0.3 m intervals at 0.5 m/s; one in 40 is a 90-degree turn in place (half to the
    left, a quarter each to the right and around); drift 0.2 deg/m plus 0.2 deg noise.
    """
    rng = np.random.default_rng(seed)
    turn = rng.random(n) < 1 / 40
    angle = rng.choice([np.pi / 2, np.pi / 2, -np.pi / 2, np.pi], n)
    length = np.where(turn, 0.0, 0.3)
    dpsi = np.where(turn, angle, 0.0) + np.radians(0.2) * length \
        + rng.normal(0.0, np.radians(0.2), n)
    duration = np.where(turn, 1.5, length / 0.5)
    return duration, dpsi, length


def _best(fn: object, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()  # type: ignore[operator]
        best = min(best, time.perf_counter() - t0)
    return best


def _time_api(api: str, settings: object, arrays: tuple[np.ndarray, ...], repeat: int) -> float:
    """Seconds (best of `repeat`) to push the intervals one by one through `api`: "push"
    (Corrector.push, state in place) or "step" (the functional step, a state per call)."""
    from hde_link.core import Corrector, Interval, initial_state, step

    items = [Interval(i, float(d), float(a), float(L))
             for i, (d, a, L) in enumerate(zip(*arrays, strict=True))]

    def loop_push() -> None:
        core = Corrector(settings)  # type: ignore[arg-type]
        for iv in items:
            core.push(iv)

    def loop_step() -> None:
        state = initial_state(settings)  # type: ignore[arg-type]
        for iv in items:
            state, _ = step(settings, state, iv)  # type: ignore[arg-type]

    return _best(loop_push if api == "push" else loop_step, repeat)


def main(argv: list[str] | None = None) -> int:
    """Print updates/s per method for both APIs, with ratios against `none`."""
    from hde_link.cli_args import count, whole_number
    from hde_link.core import METHODS, run_arrays, settings_for

    ap = argparse.ArgumentParser(prog="hde-link bench core",
                                 description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--intervals", type=count, default=1_000_000,
                    help="intervals in the run_arrays stream (default: 1,000,000)")
    ap.add_argument("--step-intervals", type=count, default=100_000,
                    help="intervals pushed one by one through Corrector.push and step() "
                         "(default: 100,000)")
    ap.add_argument("--repeat", type=count, default=3,
                    help="timed runs per figure, the best one counts (default: 3)")
    ap.add_argument("--seed", type=whole_number, default=0,
                    help="seed of the synthetic stream (default: 0)")
    args = ap.parse_args(argv)
    stream = synthetic_stream(args.intervals, args.seed)
    short = tuple(a[: args.step_intervals] for a in stream)
    t0 = time.perf_counter()
    warm = (stream[0][:1000], stream[1][:1000], stream[2][:1000])
    for m in METHODS:  # compiles (or loads from the cache) both entry points of the kernel
        run_arrays(settings_for("robot", m), *warm)
        for api in ("push", "step"):
            _time_api(api, settings_for("robot", m), tuple(a[:10] for a in warm), 1)
    print(f"warm-up (JIT compile or cache load): {time.perf_counter() - t0:.2f} s, not timed")
    print(f"stream: {args.intervals:,} intervals for run_arrays, {args.step_intervals:,} for "
          f"push() and step(); best of {args.repeat}\n")
    rows: list[tuple[str, tuple[float, float, float]]] = []
    for m in METHODS:
        s = settings_for("robot", m)
        t_arr = _best(lambda s=s: run_arrays(s, *stream), args.repeat)
        t_push = _time_api("push", s, short, args.repeat)
        t_step = _time_api("step", s, short, args.repeat)
        rows.append((m, (args.intervals / t_arr, args.step_intervals / t_push,
                         args.step_intervals / t_step)))
    base = next(rates for m, rates in rows if m == "none")
    print(f"{'method':<8}{'run_arrays /s':>16}{'x none':>8}{'push() /s':>14}{'x none':>8}"
          f"{'step() /s':>14}{'x none':>8}")
    for m, rates in rows:
        print(f"{m:<8}" + "".join(f"{v:>{w},.0f}{v / b:>8.2f}" for v, b, w in
                                  zip(rates, base, (16, 14, 14), strict=True)))
    print(f"\ntarget: {TARGET_PER_S:,} interval updates/s in one process, every method")
    for k, api in enumerate(("run_arrays", "push()", "step()")):
        slowest = min(rates[k] for _, rates in rows)
        verdict = "met" if slowest >= TARGET_PER_S else "NOT met"
        print(f"  {api:<11} {verdict} (slowest method {slowest:,.0f}/s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark of the foot PDR: the compiled kernel against the same filter in plain NumPy.

`python -m hde_link.bench_pdr [DIR] [--repeat N]` (DIR: folder of `*.imu.csv`, default the
project's sibling `../shared/data/foot`). CSV reading is excluded; the stance detector, the
filter and the footfall extraction are timed. The compile (or cache load) time of the kernel
is measured on the first call and printed, not counted.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from hde_link.adapters.foot_pdr import run_pdr
from hde_link.adapters.zupt_kernel import zupt_filter
from hde_link.adapters.zupt_numpy import zupt_filter_numpy
from hde_link.cli_args import bench_inputs
from hde_link.io.imu_csv import read_imu_csv
from hde_link.io.paths import recorded_data_dir

DEFAULT_DIR = recorded_data_dir() / "foot"


def _pdr(path: Path, rec, filter_fn=zupt_filter):
    """The PDR of one walk; a walk it refuses (no standstill at the start) is named."""
    try:
        return run_pdr(rec, filter_fn=filter_fn)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def _time_all(paths: list[Path], recs: list, filter_fn, repeat: int) -> tuple[float, list]:
    best, results = float("inf"), []
    for _ in range(repeat):
        t0 = time.perf_counter()
        results = [_pdr(p, r, filter_fn) for p, r in zip(paths, recs, strict=True)]
        best = min(best, time.perf_counter() - t0)
    return best, results


def main(argv: list[str] | None = None) -> int:
    """Print samples/s of both implementations, their ratio and their largest difference."""
    paths, repeat = bench_inputs("pdr", __doc__ or "", DEFAULT_DIR, "timed runs of the kernel",
                                 argv)
    recs = [read_imu_csv(p, lenient=True) for p in paths]
    n = sum(len(r) for r in recs)
    t0 = time.perf_counter()
    _pdr(paths[0], recs[0])
    print(f"kernel compile/cache load + first walk: {time.perf_counter() - t0:.2f} s (not timed)")
    t_nb, res_nb = _time_all(paths, recs, zupt_filter, repeat)
    t_np, res_np = _time_all(paths, recs, zupt_filter_numpy, 1)
    diff = max(float(np.abs(a.pos_m - b.pos_m).max()) for a, b in zip(res_nb, res_np, strict=True))
    same_ff = all(np.array_equal(a.footfalls.sample, b.footfalls.sample)
                  for a, b in zip(res_nb, res_np, strict=True))
    print(f"{len(paths)} walks, {n} samples")
    print(f"numba kernel : {n / t_nb:12,.0f} samples/s ({t_nb:.3f} s)")
    print(f"numpy filter : {n / t_np:12,.0f} samples/s ({t_np:.3f} s)")
    print(f"ratio        : {t_np / t_nb:12.1f} x")
    print(f"largest position difference: {diff:.2e} m; same footfalls: {same_ff}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

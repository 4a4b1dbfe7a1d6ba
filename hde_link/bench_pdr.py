"""Benchmark of the foot PDR: the compiled kernel against the same filter in plain NumPy.

`python -m hde_link.bench_pdr [DIR] [--repeat N]` (DIR: folder of `*.imu.csv`, default the
project's sibling `../shared/data/foot`). CSV reading is excluded; the stance detector, the
filter and the footfall extraction are timed. The compile (or cache load) time of the kernel
is measured on the first call and printed, not counted. The live stream (`FootPdrStream`) is
timed on the same walks, pushed in chunks of 100 samples and one sample at a time (the best of
N runs each, as the kernel; the NumPy filter runs once).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from hde_link.adapters.foot_pdr import run_pdr
from hde_link.adapters.foot_stream import FootPdrStream, footfalls_of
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


def _stream(rec, chunk: int):
    """The footfalls of a walk pushed into a stream `chunk` samples at a time (1: push)."""
    st, out = FootPdrStream(max_gap_s=rec.max_gap_s), []
    t, g, a, sat = rec.t_s, rec.gyro_rad_s, rec.accel_m_s2, rec.saturated
    if chunk == 1:
        for k in range(len(t)):
            out += st.push(t[k], g[k], a[k], sat[k])
    else:
        for k in range(0, len(t), chunk):
            out += st.push_many(t[k:k + chunk], g[k:k + chunk], a[k:k + chunk],
                                sat[k:k + chunk])
    return footfalls_of(out + st.finish())


def _time_stream(recs: list, chunk: int, repeat: int) -> tuple[float, list]:
    best, results = float("inf"), []
    for _ in range(repeat):
        t0 = time.perf_counter()
        results = [_stream(r, chunk) for r in recs]
        best = min(best, time.perf_counter() - t0)
    return best, results


def main(argv: list[str] | None = None) -> int:
    """Print samples/s of the kernel, the NumPy filter and the stream, their ratios, and
    whether they give the same footfalls."""
    paths, repeat = bench_inputs("pdr", __doc__ or "", DEFAULT_DIR,
                                 "timed runs of the kernel and the stream", argv)
    recs = [read_imu_csv(p, lenient=True) for p in paths]
    n = sum(len(r) for r in recs)
    t0 = time.perf_counter()
    _pdr(paths[0], recs[0])
    print(f"kernel compile/cache load + first walk: {time.perf_counter() - t0:.2f} s (not timed)")
    t_nb, res_nb = _time_all(paths, recs, zupt_filter, repeat)
    t_np, res_np = _time_all(paths, recs, zupt_filter_numpy, 1)
    _stream(recs[0], 100)  # the stream's own kernels compiled or loaded, not timed
    _stream(recs[0], 1)  # push has one of its own
    t_many, res_many = _time_stream(recs, 100, repeat)
    t_one, res_one = _time_stream(recs, 1, repeat)
    diff = max(float(np.abs(a.pos_m - b.pos_m).max()) for a, b in zip(res_nb, res_np, strict=True))
    same_ff = all(np.array_equal(a.footfalls.sample, b.footfalls.sample)
                  for a, b in zip(res_nb, res_np, strict=True))
    same_stream = all(np.array_equal(f.sample, r.footfalls.sample)
                      and max(np.abs(f.x_m - r.footfalls.x_m).max(),
                              np.abs(f.y_m - r.footfalls.y_m).max()) < 1e-9
                      for res in (res_many, res_one) for f, r in zip(res, res_nb, strict=True))
    print(f"{len(paths)} walks, {n} samples")
    print(f"numba kernel : {n / t_nb:12,.0f} samples/s ({t_nb:.3f} s)")
    print(f"numpy filter : {n / t_np:12,.0f} samples/s ({t_np:.3f} s)")
    print(f"ratio        : {t_np / t_nb:12.1f} x")
    for name, t_s in (("stream, push_many of 100", t_many), ("stream, push one by one ", t_one)):
        print(f"{name}: {n / t_s:12,.0f} samples/s ({t_s:.3f} s): {t_np / t_s:.1f} x the "
              f"numpy filter, {t_nb / t_s:.3f} x the kernel")
    print(f"largest position difference: {diff:.2e} m; same footfalls: {same_ff}; the "
          f"stream's footfalls are run_pdr's: {same_stream}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

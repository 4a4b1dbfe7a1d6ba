"""One particle's Kalman filter on x = (a, b, k) (and, in another building, that building's
turn g as a fourth state), and counter-based random numbers.

Helpers of the pf method (hde_link/core/pf.py); layout of a particle in layout.py.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hde_link.core.layout import (
    C_AA,
    C_AB,
    C_AK,
    C_BB,
    C_BK,
    C_GA,
    C_GB,
    C_GK,
    C_KK,
    P_Q_DRIFT,
    P_Q_HEAD,
    P_Q_SCALE,
    P_Q_TURN,
    X_A,
    X_B,
    X_G,
    X_GV,
    X_K,
    X_NOISE,
)

LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


# --- counter-based random numbers: the state stays a plain vector, runs are reproducible ---

@njit(cache=True)
def mix64(x: np.uint64) -> np.uint64:
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


@njit(cache=True)
def uniform(seed: float, epoch: float, i: int) -> float:
    """A number in (0, 1) that depends only on (seed, epoch, i)."""
    x = (np.uint64(int(seed)) * np.uint64(0x9E3779B97F4A7C15)
         + np.uint64(int(epoch)) * np.uint64(0xD1B54A32D192ED03) + np.uint64(i))
    return (float(mix64(x) >> np.uint64(11)) + 0.5) / 9007199254740992.0


# --- one particle's Kalman filter -------------------------------------------------------------

@njit(cache=True)
def predict(p: np.ndarray, x: np.ndarray, gu: float, grot: float, gabs: float) -> None:
    """x moves by the travel since the last epoch: a += b U + k R (F = [[1,U,R],I]); the
    random walks are scaled by the particle's noise scale. Another building's turn g (when
    the particle is in one) stays, its covariance with a follows a's move."""
    if not math.isnan(x[X_G]):
        x[C_GA] += gu * x[C_GB] + grot * x[C_GK]
    x[X_A] += x[X_B] * gu + x[X_K] * grot
    ab = x[C_AB] + gu * x[C_BB] + grot * x[C_BK]
    ak = x[C_AK] + gu * x[C_BK] + grot * x[C_KK]
    x[C_AA] += (2.0 * gu * x[C_AB] + 2.0 * grot * x[C_AK] + gu * gu * x[C_BB]
                + 2.0 * gu * grot * x[C_BK] + grot * grot * x[C_KK]
                + x[X_NOISE] * (p[P_Q_HEAD] ** 2 * gu + p[P_Q_TURN] ** 2 * gabs))
    x[C_AB], x[C_AK] = ab, ak
    x[C_BB] += x[X_NOISE] * p[P_Q_DRIFT] ** 2 * gu
    x[C_KK] += x[X_NOISE] * p[P_Q_SCALE] ** 2 * gabs


@njit(cache=True)
def ph(x: np.ndarray, h0: float, h1: float, h2: float) -> tuple[float, float, float]:
    """P H^T for a measurement row H = (h0, h1, h2)."""
    return (x[C_AA] * h0 + x[C_AB] * h1 + x[C_AK] * h2,
            x[C_AB] * h0 + x[C_BB] * h1 + x[C_BK] * h2,
            x[C_AK] * h0 + x[C_BK] * h1 + x[C_KK] * h2)


@njit(cache=True)
def correct(x: np.ndarray, h0: float, h1: float, h2: float, resid: float,
             var: float) -> None:
    """Kalman update by one scalar measurement with residual `resid` and noise `var`."""
    pa, pb, pk = ph(x, h0, h1, h2)
    _update(x, pa, pb, pk, h0 * pa + h1 * pb + h2 * pk + var, resid)


@njit(cache=True)
def ph_g(x: np.ndarray, h0: float, h1: float, h2: float,
         hg: float) -> tuple[float, float, float, float]:
    """P H^T for a measurement row H = (h0, h1, h2, hg) on (a, b, k, g), in another building."""
    pa, pb, pk = ph(x, h0, h1, h2)
    return (pa + x[C_GA] * hg, pb + x[C_GB] * hg, pk + x[C_GK] * hg,
            x[C_GA] * h0 + x[C_GB] * h1 + x[C_GK] * h2 + x[X_GV] * hg)


@njit(cache=True)
def correct_g(x: np.ndarray, h0: float, h1: float, h2: float, hg: float, resid: float,
              var: float) -> None:
    """`correct` on (a, b, k, g), in another building (g, X_G, is wrapped by the caller)."""
    pa, pb, pk, pg = ph_g(x, h0, h1, h2, hg)
    innov = h0 * pa + h1 * pb + h2 * pk + hg * pg + var
    _update(x, pa, pb, pk, innov, resid)
    x[X_G] += pg / innov * resid
    x[C_GA] -= pg * pa / innov
    x[C_GB] -= pg * pb / innov
    x[C_GK] -= pg * pk / innov
    x[X_GV] -= pg * pg / innov


@njit(cache=True)
def _update(x: np.ndarray, pa: float, pb: float, pk: float, innov: float,
            resid: float) -> None:
    """(a, b, k) and their covariance updated by a measurement whose P H^T rows are
    (pa, pb, pk) and whose innovation variance is `innov`."""
    x[X_A] += pa / innov * resid
    x[X_B] += pb / innov * resid
    x[X_K] += pk / innov * resid
    x[C_AA] -= pa * pa / innov
    x[C_AB] -= pa * pb / innov
    x[C_AK] -= pa * pk / innov
    x[C_BB] -= pb * pb / innov
    x[C_BK] -= pb * pk / innov
    x[C_KK] -= pk * pk / innov


@njit(cache=True)
def gauss(resid: float, var: float) -> float:
    return math.exp(-0.5 * resid * resid / var - 0.5 * math.log(var) - LOG_SQRT_2PI)

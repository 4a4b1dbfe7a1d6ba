"""Method "paper": Borenstein & Ojeda's HDE, eqs. (5)-(15), per interval."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hde_link.core.layout import (
    O_ATTEN,
    P_ACQUIRE,
    P_DRIFT_MEMORY,
    P_EXCURSION,
    P_IC,
    P_STEP_THR,
    P_TAU,
    P_WINDOW,
    S_ABS_E,
    S_ABS_W,
    S_ARMED,
    S_CALM_U,
    S_COMPLY_M,
    S_DRIFT,
    S_DRIFT_SLOW,
    S_EXCESS,
    S_GRID,
    S_HELD_U,
    S_HOLD,
    S_LOCKED,
    S_NDIRS,
    S_OMEGA_PREV,
    S_OMEGA_STAR_PREV,
    S_PSI,
    S_RAW,
    S_RUN_M,
    S_SUSPENDED,
    S_W1,
    S_W2,
    S_WIN_PSI,
)
from hde_link.core.track import wrap_rad


@njit(cache=True)
def paper_update(p: np.ndarray, s: np.ndarray, u: float, dpsi: float, length_m: float,
                 straight: bool, out: np.ndarray) -> float:
    """One interval of the paper's method; returns the corrected heading change, rad.

    The paper starts with 8 steps along a corridor, which define a dominant direction;
    without a given grid, the first straight run of acquire_m plays that part here.
    """
    if not s[S_LOCKED] and straight and s[S_RUN_M] >= p[P_ACQUIRE]:
        s[S_GRID] = wrap_rad(s[S_WIN_PSI], 2.0 * math.pi / s[S_NDIRS])
        s[S_LOCKED] = 1.0
        s[S_SUSPENDED] = 0.0
    if u <= 1e-9:  # no progress: no rate to filter; the rate correction adds nothing
        return dpsi
    tau = p[P_TAU]
    # eq. (11a), (11b): double low-pass of the measured rate
    s[S_W1] = (dpsi + tau * s[S_W1]) / (u + tau)
    s[S_W2] = (s[S_W1] * u + tau * s[S_W2]) / (u + tau)
    # eq. (12): travel-size attenuator
    thr = p[P_STEP_THR]
    atten = 1.0 if thr <= 0.0 or length_m >= thr else length_m / thr
    if not s[S_LOCKED]:
        atten = 0.0
    out[O_ATTEN] = atten
    # eqs. (5)-(7): the prose, not the printed set point (../shared/paper/NOTES.md item 1):
    # the nearest dominant direction attracts, so e = wrap(psi - Psi_nearest) and
    # I -= sign(e) i_c A. psi is psi_{i-1} of eq. (10): the heading of eq. (14), the one
    # heading the refined algorithm defines ("rewriting equation (3)", the basic loop's);
    # its Figure 4, the final loop, is not in the text. (Until 2026-12-21 the loop's
    # heading was the integral of the filtered rate before de-lagging: that kept the
    # filter's lag in the loop, and every turn left a swing that never decayed.)
    if s[S_LOCKED]:
        e = wrap_rad(s[S_PSI] - s[S_GRID], 2.0 * math.pi / s[S_NDIRS])
        if s[S_HOLD]:
            atten = 0.0
            _hold(p, s, u, length_m, e, straight)
        sign = 1.0 if e > 0.0 else (-1.0 if e < 0.0 else 0.0)
        s[S_DRIFT] -= sign * p[P_IC] * atten
        if p[P_EXCURSION] > 0.0 and not s[S_HOLD]:
            _guard(p, s, u, straight)
        if s[S_HOLD]:  # held, or this interval's correction undone with the rest
            out[O_ATTEN] = 0.0
    omega = s[S_W2] + s[S_DRIFT]  # eq. (9)
    # eq. (13a), (13b): de-lagging inverts the two filter stages
    omega_star = omega + tau / u * (omega - s[S_OMEGA_PREV])
    omega_d = omega_star + tau / u * (omega_star - s[S_OMEGA_STAR_PREV])
    s[S_OMEGA_PREV] = omega
    s[S_OMEGA_STAR_PREV] = omega_star
    # eq. (14) read as psi_i = psi_{i-1} + omega_d T_i (../shared/paper/NOTES.md item 2)
    return float(omega_d * u)


@njit(cache=True)
def _guard(p: np.ndarray, s: np.ndarray, u: float, straight: bool) -> None:
    """The core's guard on the paper's controller (not in the paper; excursion_max_deg).

    A binary I-controller takes a long curved corridor for drift: it turns the drift until
    the heading stays on the grid line while the mover goes round, and each pass slips the
    heading a quarter turn. Drift is a property of the sensor and changes slowly, so once
    the heading has been seen to follow the grid with the drift settled, a correction that
    runs away from the settled drift is the surroundings, not the sensor: past the bound
    it is undone and the controller holds (`_hold`).
    """
    k = min(u / p[P_DRIFT_MEMORY], 1.0)
    bound = p[P_EXCURSION]
    s[S_EXCESS] = s[S_EXCESS] * (1.0 - k) + (s[S_DRIFT] - s[S_DRIFT_SLOW]) * u
    calm = abs(s[S_EXCESS]) < 0.5 * bound
    if calm or not s[S_ARMED]:  # an excursion does not move the drift it is measured from
        s[S_DRIFT_SLOW] += (s[S_DRIFT] - s[S_DRIFT_SLOW]) * k
    if straight:  # a mean over the straight travel so far, then over the last memory
        # of the straight window's chord, corrected, off the grid: a base weaves within its
        # lane, and its heading, 2-4 deg off the corridor at any moment, would never pass
        # (docs/methods.md, "The guard on a weaving base")
        e_chord = wrap_rad(s[S_WIN_PSI] + s[S_PSI] - s[S_RAW] - s[S_GRID],
                           2.0 * math.pi / s[S_NDIRS])
        s[S_ABS_W] += (1.0 - s[S_ABS_W]) * k
        s[S_ABS_E] += (abs(e_chord) - s[S_ABS_E]) * k / s[S_ABS_W]
    s[S_CALM_U] = s[S_CALM_U] + u if calm else 0.0
    # following the grid: over drift_memory_u of straight travel at least, its runs' mean
    # offset within 0.4 of the bound (4 deg: the real robots' 4 m windows veer 2.3-4.3 deg
    # off their corridors, robust spread, a mean offset of 1.8-3.4)
    follows = s[S_ABS_W] > 1.0 - 1.0 / math.e and s[S_ABS_E] < 0.4 * bound
    s[S_ARMED] = 1.0 if follows and (s[S_ARMED] or s[S_CALM_U] >= p[P_DRIFT_MEMORY]) else 0.0
    if s[S_ARMED] and abs(s[S_EXCESS]) > bound:
        step = s[S_DRIFT_SLOW] - s[S_DRIFT]
        s[S_DRIFT] = s[S_DRIFT_SLOW]
        # the de-lagging (eq. 13) added tau times the rise to each of its two stages: taken
        # back here with the rest, its memory moved by the same step (no kick in the rate)
        s[S_PSI] -= s[S_EXCESS] - 2.0 * p[P_TAU] * step
        s[S_OMEGA_PREV] += step
        s[S_OMEGA_STAR_PREV] += step
        s[S_EXCESS] = 0.0
        s[S_HOLD] = s[S_SUSPENDED] = 1.0
        s[S_HELD_U] = s[S_COMPLY_M] = s[S_CALM_U] = 0.0


@njit(cache=True)
def _hold(p: np.ndarray, s: np.ndarray, u: float, length_m: float, e: float,
          straight: bool) -> None:
    """While the guard holds: it ends once the heading has run straight within the bound
    of a dominant direction for window_m, or after drift_memory_u of progress."""
    s[S_HELD_U] += u
    s[S_COMPLY_M] = s[S_COMPLY_M] + length_m if straight and abs(e) < p[P_EXCURSION] else 0.0
    if s[S_COMPLY_M] >= p[P_WINDOW] or s[S_HELD_U] >= p[P_DRIFT_MEMORY]:
        s[S_HOLD] = s[S_SUSPENDED] = 0.0

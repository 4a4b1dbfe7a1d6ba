"""One interval of the core, compiled with numba: the same function serves `step` and `run`.

Layout of the settings and state vectors: hde_link.core.layout.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hde_link.core.layout import (
    M_NONE,
    M_PAPER,
    M_PF,
    O_ATTEN,
    O_COMPLIANT,
    O_DPSI,
    O_DRIFT,
    O_HEADING,
    O_RAW,
    O_STRAIGHT,
    O_SUSPENDED,
    OUT_SIZE,
    P_GRID,
    P_METHOD,
    P_NDIRS,
    P_UNIT,
    PARTICLES_SIZE,
    RING,
    S_COUNT,
    S_DRIFT,
    S_GRID,
    S_GRID_TURN,
    S_LOCKED,
    S_NDIRS,
    S_PSI,
    S_RAW,
    S_RING_HEAD,
    S_RING_PSI,
    S_SUSPENDED,
    STATE_SIZE,
    U_SECONDS,
)
from hde_link.core.paper import paper_update
from hde_link.core.pf import pf_init, pf_update
from hde_link.core.track import push_ring, track_straight
from hde_link.core.types import MAX_DPSI_RAD, MAX_DURATION_S, MAX_LENGTH_M


@njit(cache=True)
def init_state(p: np.ndarray, psi0_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """(state vector, particles): the particles are empty unless the method is pf."""
    s = np.zeros(STATE_SIZE)
    q = np.zeros(PARTICLES_SIZE if int(p[P_METHOD]) == M_PF else 0)
    s[S_PSI] = s[S_RAW] = psi0_rad
    # every ring entry not yet written stands for the start (path, progress and position 0):
    # its raw heading is the start's too, or a window reaching back to one (the first 63
    # intervals) would count psi0_rad as rotation (S_WIN_ROT)
    s[S_RING_PSI:S_RING_PSI + RING] = psi0_rad
    s[S_NDIRS] = 4.0 if p[P_NDIRS] == 0 else p[P_NDIRS]
    s[S_GRID_TURN] = math.nan  # the first building's grid (pf: until another one's)
    if not math.isnan(p[P_GRID]):
        s[S_LOCKED] = 1.0
        s[S_GRID] = p[P_GRID]
    s[S_SUSPENDED] = 0.0 if s[S_LOCKED] else 1.0  # until the grid is known
    if int(p[P_METHOD]) == M_PF:
        pf_init(p, s, q)
    return s, q


#: what `_advance` and `step_into` return
REFUSED, DONE, DONE_INTO_COPY, NEEDS_COPY, NOT_A_STATE = 0, 1, 2, 3, -1


@njit(cache=True)
def _advance(p: np.ndarray, s: np.ndarray, q: np.ndarray, duration_s: float, dpsi_rad: float,
             length_m: float, out: np.ndarray, copy_on_write: bool, copy_to: np.ndarray) -> int:
    """One interval: updates `s` and the particles `q` in place and fills `out`; DONE.
    REFUSED, with `s` and `q` untouched, if the interval is not finite, negative or beyond
    the bounds of `types.Interval`. With `copy_on_write`, `q` is never written: an epoch
    that changes the particles writes them into `copy_to` (DONE_INTO_COPY), or, if
    `copy_to` is not of their size, stops with NEEDS_COPY (`s` then half-updated)."""
    if not (math.isfinite(duration_s) and math.isfinite(dpsi_rad) and math.isfinite(length_m)):
        return REFUSED
    if not (0.0 <= duration_s <= MAX_DURATION_S and 0.0 <= length_m <= MAX_LENGTH_M
            and abs(dpsi_rad) <= MAX_DPSI_RAD):
        return REFUSED
    method = int(p[P_METHOD])
    u = duration_s if int(p[P_UNIT]) == U_SECONDS else length_m
    out[O_ATTEN] = 0.0
    s[S_RAW] += dpsi_rad
    push_ring(s, length_m, u)
    straight, epoch = track_straight(p, s, length_m)
    done = DONE
    if method == M_PAPER:
        dpsi_c = paper_update(p, s, u, dpsi_rad, length_m, straight, out)
    elif method == M_PF:
        if epoch and copy_on_write:
            if copy_to.shape[0] != q.shape[0]:
                return NEEDS_COPY
            copy_to[:] = q
            q = copy_to
            done = DONE_INTO_COPY
        dpsi_c = pf_update(p, s, q, u, dpsi_rad, straight, epoch, out)
    else:
        dpsi_c = dpsi_rad
    s[S_PSI] += dpsi_c
    s[S_COUNT] += 1.0
    out[O_HEADING] = s[S_PSI]
    out[O_RAW] = s[S_RAW]
    out[O_DPSI] = dpsi_c
    out[O_DRIFT] = s[S_DRIFT]
    out[O_STRAIGHT] = 1.0 if straight else 0.0
    out[O_COMPLIANT] = 1.0 if out[O_ATTEN] > 0.5 else 0.0
    out[O_SUSPENDED] = s[S_SUSPENDED] if method != M_NONE else 0.0
    return done


@njit(cache=True)
def update(p: np.ndarray, s: np.ndarray, q: np.ndarray, duration_s: float, dpsi_rad: float,
           length_m: float, out: np.ndarray) -> bool:
    """One interval on `s` and `q` in place (`Corrector.push`, `run_arrays`); False, nothing
    written, if the interval is refused (not finite, negative, too large)."""
    return _advance(p, s, q, duration_s, dpsi_rad, length_m, out, False, q) == DONE


@njit(cache=True)
def is_state(p: np.ndarray, known: np.ndarray, s: np.ndarray, q: np.ndarray) -> bool:
    """Whether (p, s, q) can be a state the core made with the packed settings `known`: p
    equal to them (NaN to NaN), s and q of the core's sizes, and the one number of s used as
    an index into s itself (the ring's head, unchecked in compiled code) a whole number
    0 .. RING-1. Else the kernel would run other settings, or read and write out of the
    arrays' bounds (and crash the process)."""
    if p.shape[0] != known.shape[0]:
        return False
    for i in range(p.shape[0]):
        if p[i] != known[i] and not (math.isnan(p[i]) and math.isnan(known[i])):
            return False
    if s.shape[0] != STATE_SIZE:
        return False
    if q.shape[0] != (PARTICLES_SIZE if int(p[P_METHOD]) == M_PF else 0):
        return False
    head: float = s[S_RING_HEAD]
    return 0.0 <= head < RING and head == math.floor(head)


@njit(cache=True)
def step_into(p: np.ndarray, known: np.ndarray, s: np.ndarray, q: np.ndarray,
              s_new: np.ndarray, q_new: np.ndarray, duration_s: float, dpsi_rad: float,
              length_m: float, out: np.ndarray) -> int:
    """`step`: NOT_A_STATE unless `is_state(p, known, s, q)`; else one interval on `s_new`,
    a copy of `s` (of its size), `s` and `q` never written (see `_advance`, `q_new` its
    `copy_to`)."""
    if not is_state(p, known, s, q) or s_new.shape[0] != STATE_SIZE:
        return NOT_A_STATE
    s_new[:] = s
    return _advance(p, s_new, q, duration_s, dpsi_rad, length_m, out, True, q_new)


@njit(cache=True)
def run_arrays(p: np.ndarray, s: np.ndarray, q: np.ndarray, duration_s: np.ndarray,
               dpsi_rad: np.ndarray, length_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Runs `update` over arrays; returns (outputs (n, OUT_SIZE), accepted (n,) bools)."""
    n = duration_s.shape[0]
    out = np.full((n, OUT_SIZE), np.nan)
    ok = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        ok[i] = update(p, s, q, duration_s[i], dpsi_rad[i], length_m[i], out[i])
    return out, ok

"""The per-interval update, compiled with numba: one function serves `step` and `run`.

State and settings are float vectors so that one compiled loop can run a whole log; the
index names below are the only way to read them. Angles rad, distances m, progress u (s or m).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# settings vector (hde_link.core.settings.pack)
(P_METHOD, P_UNIT, P_NDIRS, P_GRID, P_BAND, P_STRAIGHT_MIN, P_ACQUIRE, P_COMP_WIN,
 P_COMP_RAD, P_COMP_MIN, P_DIAG_SWITCH, P_IC, P_TAU, P_STEP_THR, P_SIGMA_Z, P_MEAS_EVERY,
 P_GATE, P_GATE_SIGMAS, P_Q_HEAD, P_Q_TURN, P_DRIFT0, P_Q_DRIFT, P_SCALE0, P_Q_SCALE,
 P_WOBBLE) = range(25)
M_NONE, M_PAPER, M_KALMAN = 0, 1, 2
U_SECONDS = 0

# state vector
(S_PSI, S_RAW, S_DRIFT, S_SCALE, S_UNUSED0, S_UNUSED1, S_UNUSED2, S_UNUSED3, S_UNUSED4,
 S_UNUSED5, S_W1, S_W2, S_OMEGA_PREV, S_OMEGA_STAR_PREV, S_PSI_LOOP,
 S_LOCKED, S_GRID, S_NDIRS, S_RING_HEAD, S_WINDOW_PSI, S_SINCE_MEAS_M,
 S_PAIRS_OK, S_PAIRS_ALL, S_PAIRS_DIAG, S_SUSPENDED, S_COUNT,
 S_IN_RUN, S_HAVE_RUN, S_RUN_PSI, S_GAP_U, S_GAP_ROT, S_GAP_ABS_ROT) = range(32)
NX = 4  # kalman error state: heading error e, drift b, turn scale k, grid offset g
X_E, X_B, X_K, X_G = range(NX)
S_COV = 32  # NX x NX covariance, row-major
RING = 64  # recent intervals kept to judge straightness: heading and length of each
S_RING_PSI = S_COV + NX * NX
S_RING_LEN = S_RING_PSI + RING
STATE_SIZE = S_RING_LEN + RING

# output vector per interval
(O_HEADING, O_RAW, O_DPSI, O_DRIFT, O_ATTEN, O_STRAIGHT, O_COMPLIANT, O_SUSPENDED) = range(8)
OUT_SIZE = 8


@njit(cache=True)
def wrap_rad(a: float, period: float) -> float:
    """a mapped into [-period/2, period/2)."""
    return a - period * math.floor(a / period + 0.5)


@njit(cache=True)
def init_state(p: np.ndarray, psi0_rad: float) -> np.ndarray:
    s = np.zeros(STATE_SIZE)
    s[S_PSI] = psi0_rad
    s[S_RAW] = psi0_rad
    s[S_PSI_LOOP] = psi0_rad
    s[S_NDIRS] = 4.0 if p[P_NDIRS] == 0 else p[P_NDIRS]
    if not math.isnan(p[P_GRID]):
        s[S_LOCKED] = 1.0
        s[S_GRID] = p[P_GRID]
    s[S_SUSPENDED] = 0.0 if s[S_LOCKED] else 1.0  # until the grid is known
    cov = _cov(s)
    cov[X_B, X_B] = p[P_DRIFT0] ** 2
    cov[X_K, X_K] = p[P_SCALE0] ** 2
    if s[S_LOCKED]:
        cov[X_G, X_G] = p[P_SIGMA_Z] ** 2  # a given grid is known to how well one walks it
    return s


@njit(cache=True)
def _cov(s: np.ndarray) -> np.ndarray:
    """A view of the kalman covariance inside the state vector."""
    return s[S_COV:S_COV + NX * NX].reshape((NX, NX))


@njit(cache=True)
def _remember(s: np.ndarray, length_m: float) -> None:
    """Pushes this interval's end heading and length into the ring of recent intervals."""
    head = int(s[S_RING_HEAD] + 1) % RING
    s[S_RING_HEAD] = head
    s[S_RING_PSI + head] = s[S_PSI]
    s[S_RING_LEN + head] = length_m


@njit(cache=True)
def _straight_over(p: np.ndarray, s: np.ndarray, window_m: float) -> bool:
    """True when the last `window_m` of travel went straight on average: the mean headings
    of its two halves differ by less than the turn limit and it wobbles less than the wobble
    limit about its mean. The window's mean heading goes to S_WINDOW_PSI."""
    head = int(s[S_RING_HEAD])
    newest = s[S_RING_PSI + head]
    total = sum_dev = sum_dev2 = half_dev = half_len = 0.0
    for k in range(RING):
        j = (head - k) % RING
        length = min(s[S_RING_LEN + j], window_m - total)
        dev = s[S_RING_PSI + j] - newest
        total += length
        sum_dev += length * dev
        sum_dev2 += length * dev * dev
        if total <= 0.5 * window_m:
            half_dev += length * dev
            half_len += length
        if total >= window_m - 1e-9:
            mean = sum_dev / total
            if half_len <= 0.0 or half_len >= total:
                return False
            late = half_dev / half_len
            early = (sum_dev - half_dev) / (total - half_len)
            wobble = math.sqrt(max(sum_dev2 / total - mean * mean, 0.0))
            s[S_WINDOW_PSI] = newest + mean
            return abs(late - early) <= p[P_BAND] and wobble <= p[P_WOBBLE]
    return False


@njit(cache=True)
def _judge_turn(p: np.ndarray, s: np.ndarray) -> None:
    """A new straight run began: was the turn from the last run a multiple of the grid?

    The test is relative (two runs, the turn between them), so it needs neither the grid
    nor a working correction, and it stays fair while the correction is suspended. The
    allowed residual grows with what drift and scale error could have added in the gap.
    """
    turn = s[S_WINDOW_PSI] - s[S_RUN_PSI]
    cov = _cov(s)
    gap_var = (p[P_Q_HEAD] ** 2 * s[S_GAP_U] + p[P_Q_TURN] ** 2 * s[S_GAP_ABS_ROT]
               + cov[X_B, X_B] * s[S_GAP_U] ** 2 + cov[X_K, X_K] * s[S_GAP_ROT] ** 2)
    allowed = p[P_COMP_RAD] + 2.0 * math.sqrt(gap_var)
    if abs(turn) <= allowed or allowed > math.pi / 8.0:
        return  # no turn to judge, or too uncertain to tell
    keep = math.exp(-1.0 / p[P_COMP_WIN])
    s[S_PAIRS_ALL] = s[S_PAIRS_ALL] * keep + 1.0
    on_axes = abs(wrap_rad(turn, math.pi / 2.0)) <= allowed
    on_diagonals = not on_axes and abs(wrap_rad(turn, math.pi / 4.0)) <= allowed
    s[S_PAIRS_DIAG] = s[S_PAIRS_DIAG] * keep + (1.0 if on_diagonals else 0.0)
    if p[P_NDIRS] == 0 and s[S_NDIRS] == 4.0 and s[S_PAIRS_DIAG] >= p[P_DIAG_SWITCH]:
        s[S_NDIRS] = 8.0
    ok = on_axes or (on_diagonals and s[S_NDIRS] == 8.0)
    s[S_PAIRS_OK] = s[S_PAIRS_OK] * keep + (1.0 if ok else 0.0)
    judged = s[S_PAIRS_ALL] >= 3.0
    s[S_SUSPENDED] = 1.0 if judged and s[S_PAIRS_OK] < p[P_COMP_MIN] * s[S_PAIRS_ALL] else 0.0


@njit(cache=True)
def _update_grid(p: np.ndarray, s: np.ndarray, straight: bool, u: float, dpsi: float) -> float:
    """Acquires the grid, judges compliance at each new straight run; returns the error of
    the recent mean heading to the nearest dominant direction (NaN when not straight)."""
    if not straight:
        s[S_IN_RUN] = 0.0
        s[S_GAP_U] += u
        s[S_GAP_ROT] += dpsi
        s[S_GAP_ABS_ROT] += abs(dpsi)
        return math.nan
    if not s[S_IN_RUN] and s[S_HAVE_RUN]:
        _judge_turn(p, s)
    s[S_IN_RUN] = s[S_HAVE_RUN] = 1.0
    s[S_RUN_PSI] = s[S_WINDOW_PSI]
    s[S_GAP_U] = s[S_GAP_ROT] = s[S_GAP_ABS_ROT] = 0.0
    if not s[S_LOCKED]:
        if _straight_over(p, s, max(p[P_ACQUIRE], p[P_STRAIGHT_MIN])):
            s[S_GRID] = wrap_rad(s[S_WINDOW_PSI], math.pi / 2.0)
            s[S_LOCKED] = 1.0
            s[S_SUSPENDED] = 0.0
            _init_grid_covariance(p, s)
        _straight_over(p, s, p[P_STRAIGHT_MIN])  # restore the window heading
        return math.nan
    return wrap_rad(s[S_WINDOW_PSI] - s[S_GRID], 2.0 * math.pi / s[S_NDIRS])


@njit(cache=True)
def _paper(p: np.ndarray, s: np.ndarray, u: float, dpsi: float, length_m: float,
           out: np.ndarray) -> float:
    """Borenstein & Ojeda, eqs. (5)-(15); returns the corrected heading change, rad."""
    if u <= 1e-9:  # no progress: no rate to filter; the rate correction adds nothing
        s[S_PSI_LOOP] += dpsi
        return dpsi
    tau = p[P_TAU]
    # eq. (11a), (11b): double low-pass of the measured rate
    s[S_W1] = (dpsi + tau * s[S_W1]) / (u + tau)
    s[S_W2] = (s[S_W1] * u + tau * s[S_W2]) / (u + tau)
    # eq. (12): travel-size attenuator
    thr = p[P_STEP_THR]
    atten = 1.0 if thr <= 0.0 or length_m >= thr else length_m / thr
    if s[S_SUSPENDED] or not s[S_LOCKED]:
        atten = 0.0
    out[O_ATTEN] = atten
    # eqs. (5)-(7): the prose, not the printed set point (NOTES 1): the nearest dominant
    # direction attracts, so e = wrap(psi - Psi_nearest) and I -= sign(e) i_c A.
    if s[S_LOCKED]:
        e = wrap_rad(s[S_PSI_LOOP] - s[S_GRID], 2.0 * math.pi / s[S_NDIRS])
        sign = 1.0 if e > 0.0 else (-1.0 if e < 0.0 else 0.0)
        s[S_DRIFT] -= sign * p[P_IC] * atten
    omega = s[S_W2] + s[S_DRIFT]  # eq. (9)
    # eq. (13a), (13b): de-lagging inverts the two filter stages
    omega_star = omega + tau / u * (omega - s[S_OMEGA_PREV])
    omega_d = omega_star + tau / u * (omega_star - s[S_OMEGA_STAR_PREV])
    s[S_OMEGA_PREV] = omega
    s[S_OMEGA_STAR_PREV] = omega_star
    s[S_PSI_LOOP] += omega * u  # the loop integrates the filtered, corrected rate (Fig. 1)
    return omega_d * u  # eq. (14) read as psi_i = psi_{i-1} + omega_d T_i (NOTES 2)


@njit(cache=True)
def _init_grid_covariance(p: np.ndarray, s: np.ndarray) -> None:
    """The grid was just read off the heading: g = psi_c - e - v, so its error is -e - v."""
    cov = _cov(s)
    for j in range(NX):
        cov[X_G, j] = cov[j, X_G] = -cov[X_E, j]
    cov[X_G, X_G] = cov[X_E, X_E] + p[P_SIGMA_Z] ** 2


@njit(cache=True)
def _kalman_predict(p: np.ndarray, s: np.ndarray, u: float, dpsi: float) -> float:
    """Removes the estimated drift and scale error; grows the covariance.

    The error e = psi_c - psi_true starts at 0 (the first heading is the frame) and grows
    as e_i = e_{i-1} + b u + k dpsi: F = I + (u, dpsi) in the first row.
    """
    dpsi_c = dpsi - s[S_DRIFT] * u - s[S_SCALE] * dpsi
    cov = _cov(s)
    f_row = cov[X_E] + u * cov[X_B] + dpsi * cov[X_K]  # row e of F P
    f_ee = f_row[X_E] + u * f_row[X_B] + dpsi * f_row[X_K]
    cov[X_E, :] = f_row
    cov[:, X_E] = f_row
    cov[X_E, X_E] = f_ee + p[P_Q_HEAD] ** 2 * u + p[P_Q_TURN] ** 2 * abs(dpsi)
    cov[X_B, X_B] += p[P_Q_DRIFT] ** 2 * u
    cov[X_K, X_K] += p[P_Q_SCALE] ** 2 * abs(dpsi)
    return dpsi_c


@njit(cache=True)
def _kalman_measure(p: np.ndarray, s: np.ndarray, err: float, out: np.ndarray) -> float:
    """Heading = nearest dominant direction, as a gated measurement; returns the fix, rad.

    The mover is along g + n Delta to within v, so z = wrap(psi_c - g_hat) = e + dg + v with
    dg = g - g_hat: H = (1, 0, 0, 1).
    """
    cov = _cov(s)
    ph = cov[:, X_E] + cov[:, X_G]  # P H^T
    innov_var = ph[X_E] + ph[X_G] + p[P_SIGMA_Z] ** 2
    gate = p[P_GATE] * (4.0 / s[S_NDIRS])
    if abs(err) > gate or err * err > p[P_GATE_SIGMAS] ** 2 * innov_var:
        return 0.0
    out[O_ATTEN] = 1.0
    gain = ph / innov_var
    for i in range(NX):
        for j in range(NX):
            cov[i, j] -= gain[i] * ph[j]
    # remove the heading error, move drift, scale and grid by what explains it
    s[S_DRIFT] += gain[X_B] * err
    s[S_SCALE] += gain[X_K] * err
    s[S_GRID] += gain[X_G] * err
    return -gain[X_E] * err


@njit(cache=True)
def _kalman(p: np.ndarray, s: np.ndarray, u: float, dpsi: float, length_m: float,
            straight: bool, err: float, out: np.ndarray) -> float:
    dpsi_c = _kalman_predict(p, s, u, dpsi)
    if s[S_SUSPENDED] or math.isnan(err):
        return dpsi_c
    s[S_SINCE_MEAS_M] += length_m
    if s[S_SINCE_MEAS_M] < p[P_MEAS_EVERY]:
        return dpsi_c
    s[S_SINCE_MEAS_M] = 0.0
    return dpsi_c + _kalman_measure(p, s, err, out)


@njit(cache=True)
def update(p: np.ndarray, s: np.ndarray, duration_s: float, dpsi_rad: float, length_m: float,
           out: np.ndarray) -> bool:
    """One interval: updates `s` in place and fills `out`; False (s untouched) if not finite."""
    if not (math.isfinite(duration_s) and math.isfinite(dpsi_rad) and math.isfinite(length_m)):
        return False
    if duration_s < 0.0 or length_m < 0.0:
        return False
    method = int(p[P_METHOD])
    u = duration_s if int(p[P_UNIT]) == U_SECONDS else length_m
    out[O_ATTEN] = 0.0
    s[S_RAW] += dpsi_rad
    _remember(s, length_m)  # judged on the heading before this interval's correction
    s[S_RING_PSI + int(s[S_RING_HEAD])] += dpsi_rad
    straight = _straight_over(p, s, p[P_STRAIGHT_MIN])
    err = _update_grid(p, s, straight, u, dpsi_rad) if method != M_NONE else math.nan
    if method == M_PAPER:
        dpsi_c = _paper(p, s, u, dpsi_rad, length_m, out)
    elif method == M_KALMAN:
        dpsi_c = _kalman(p, s, u, dpsi_rad, length_m, straight, err, out)
    else:
        dpsi_c = dpsi_rad
    s[S_PSI] += dpsi_c
    s[S_RING_PSI + int(s[S_RING_HEAD])] = s[S_PSI]
    s[S_COUNT] += 1.0
    out[O_HEADING] = s[S_PSI]
    out[O_RAW] = s[S_RAW]
    out[O_DPSI] = dpsi_c
    out[O_DRIFT] = s[S_DRIFT]
    out[O_STRAIGHT] = 1.0 if straight else 0.0
    out[O_COMPLIANT] = 1.0 if out[O_ATTEN] > 0.0 else 0.0
    out[O_SUSPENDED] = s[S_SUSPENDED] if method != M_NONE else 0.0
    return True


@njit(cache=True)
def run_arrays(p: np.ndarray, s: np.ndarray, duration_s: np.ndarray, dpsi_rad: np.ndarray,
               length_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Runs `update` over arrays; returns (outputs (n, OUT_SIZE), accepted (n,) bools)."""
    n = duration_s.shape[0]
    out = np.full((n, OUT_SIZE), np.nan)
    ok = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        ok[i] = update(p, s, duration_s[i], dpsi_rad[i], length_m[i], out[i])
    return out, ok

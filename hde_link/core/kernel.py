"""The per-interval update, compiled with numba: one function serves `step` and `run`.

State and settings are float vectors so that one compiled loop can run a whole log; the
index names below are the only way to read them. Angles rad, distances m, progress u (s or m).
The reasoning behind the kalman method is in docs/methods.md.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# settings vector (hde_link.core.settings.pack)
(P_METHOD, P_UNIT, P_NDIRS, P_GRID, P_STRAIGHT_TURN, P_STRAIGHT_RATIO, P_WINDOW, P_ACQUIRE,
 P_COMP_RAD, P_COMP_TURNS, P_COMP_MIN, P_DIAG_TURNS, P_IC, P_TAU, P_STEP_THR,
 P_SIGMA_Z, P_SIGMA_TURN, P_MEAS_EVERY, P_GATE, P_HUBER, P_Q_HEAD, P_Q_TURN, P_DRIFT0,
 P_Q_DRIFT, P_SCALE0, P_Q_SCALE, P_GRID0) = range(27)
N_PARAMS = 27
M_NONE, M_PAPER, M_KALMAN = 0, 1, 2
U_SECONDS = 0

# state vector
(S_PSI, S_RAW, S_X, S_Y, S_DRIFT, S_SCALE, S_GRID, S_LOCKED, S_NDIRS, S_SUSPENDED, S_COUNT,
 S_W1, S_W2, S_OMEGA_PREV, S_OMEGA_STAR_PREV, S_PSI_LOOP,
 S_WIN_PSI, S_WIN_TURN, S_WIN_U, S_WIN_ROT, S_SINCE_MEAS_M,
 S_IN_RUN, S_HAVE_RUN, S_RUN_PSI, S_GAP_U, S_GAP_ROT, S_GAP_ABS_ROT,
 S_TURNS_OK, S_TURNS_ALL, S_TURNS_DIAG, S_RING_HEAD) = range(31)
NX = 4  # kalman error state: heading error e, drift b, turn scale k, grid offset g
X_E, X_B, X_K, X_G = range(NX)
S_COV = 31  # NX x NX covariance, row-major
RING = 64  # recent interval ends: path (m), progress (u), heading, position
S_RING_PATH = S_COV + NX * NX
S_RING_U = S_RING_PATH + RING
S_RING_PSI = S_RING_U + RING
S_RING_X = S_RING_PSI + RING
S_RING_Y = S_RING_X + RING
STATE_SIZE = S_RING_Y + RING

# output vector per interval
(O_HEADING, O_RAW, O_DPSI, O_DRIFT, O_ATTEN, O_STRAIGHT, O_COMPLIANT, O_SUSPENDED) = range(8)
OUT_SIZE = 8


@njit(cache=True)
def wrap_rad(a: float, period: float) -> float:
    """a mapped into [-period/2, period/2)."""
    return a - period * math.floor(a / period + 0.5)


@njit(cache=True)
def _cov(s: np.ndarray) -> np.ndarray:
    """A view of the kalman covariance inside the state vector."""
    return s[S_COV:S_COV + NX * NX].reshape((NX, NX))


@njit(cache=True)
def init_state(p: np.ndarray, psi0_rad: float) -> np.ndarray:
    s = np.zeros(STATE_SIZE)
    s[S_PSI] = s[S_RAW] = s[S_PSI_LOOP] = psi0_rad
    s[S_NDIRS] = 4.0 if p[P_NDIRS] == 0 else p[P_NDIRS]
    cov = _cov(s)
    cov[X_B, X_B] = p[P_DRIFT0] ** 2
    cov[X_K, X_K] = p[P_SCALE0] ** 2
    if not math.isnan(p[P_GRID]):
        s[S_LOCKED] = 1.0
        s[S_GRID] = p[P_GRID]
        cov[X_G, X_G] = p[P_SIGMA_Z] ** 2  # a given grid is known to how well one follows it
    s[S_SUSPENDED] = 0.0 if s[S_LOCKED] else 1.0  # until the grid is known
    s[S_RING_PSI + 0] = psi0_rad
    return s


# --- the core's own track and the straight-travel window -----------------------------------

@njit(cache=True)
def _push_ring(s: np.ndarray, length_m: float, u: float) -> None:
    """Appends this interval's end (provisional: raw heading) to the ring."""
    head = int(s[S_RING_HEAD])
    path, prog = s[S_RING_PATH + head] + length_m, s[S_RING_U + head] + u
    head = (head + 1) % RING
    s[S_RING_HEAD] = head
    s[S_RING_PATH + head] = path
    s[S_RING_U + head] = prog
    _set_end(s, length_m)


@njit(cache=True)
def _set_end(s: np.ndarray, length_m: float) -> None:
    """Puts the end of the newest interval where the heading S_PSI says (mid-interval)."""
    head = int(s[S_RING_HEAD])
    prev = (head - 1) % RING
    mid = 0.5 * (s[S_RING_PSI + prev] + s[S_PSI])
    s[S_X] = s[S_RING_X + prev] + length_m * math.cos(mid)
    s[S_Y] = s[S_RING_Y + prev] + length_m * math.sin(mid)
    s[S_RING_PSI + head] = s[S_PSI]
    s[S_RING_X + head] = s[S_X]
    s[S_RING_Y + head] = s[S_Y]


@njit(cache=True)
def _straight_over(p: np.ndarray, s: np.ndarray, window_m: float) -> bool:
    """True when the last `window_m` of the track went straight: its chord is nearly as long
    as the path (no wiggles) and the chords of its two halves point the same way (no turn).

    Leaves in the state: the chord direction (the travel direction, S_WIN_PSI), the turn
    between the halves (S_WIN_TURN), and the window's progress and rotation.
    """
    head = int(s[S_RING_HEAD])
    path_now = s[S_RING_PATH + head]
    mid = -1
    for k in range(1, RING):
        j = (head - k) % RING
        travelled = path_now - s[S_RING_PATH + j]
        if mid < 0 and travelled >= 0.5 * window_m:
            mid = j
        if travelled >= window_m:
            x0, y0 = s[S_RING_X + j], s[S_RING_Y + j]
            xm, ym = s[S_RING_X + mid], s[S_RING_Y + mid]
            dx, dy = s[S_X] - x0, s[S_Y] - y0
            if math.hypot(dx, dy) < p[P_STRAIGHT_RATIO] * travelled:
                return False
            late = math.atan2(s[S_Y] - ym, s[S_X] - xm)
            early = math.atan2(ym - y0, xm - x0)
            s[S_WIN_PSI] = math.atan2(dy, dx)
            s[S_WIN_TURN] = wrap_rad(late - early, 2.0 * math.pi)
            s[S_WIN_U] = s[S_RING_U + head] - s[S_RING_U + j]
            s[S_WIN_ROT] = s[S_PSI] - s[S_RING_PSI + j]
            return abs(s[S_WIN_TURN]) <= p[P_STRAIGHT_TURN]
    return False


# --- the grid: acquisition and compliance --------------------------------------------------

@njit(cache=True)
def _judge_turn(p: np.ndarray, s: np.ndarray) -> None:
    """A new straight run began: was the turn from the last run a multiple of the grid?

    The test is relative (two runs and the turn between them), so it needs neither the grid
    nor a working correction, and it stays fair while the correction is suspended. The
    allowed residual grows with what drift and scale error could have added in the gap.
    """
    turn = s[S_WIN_PSI] - s[S_RUN_PSI]
    cov = _cov(s)
    gap_var = (p[P_Q_HEAD] ** 2 * s[S_GAP_U] + p[P_Q_TURN] ** 2 * s[S_GAP_ABS_ROT]
               + cov[X_B, X_B] * s[S_GAP_U] ** 2 + cov[X_K, X_K] * s[S_GAP_ROT] ** 2)
    allowed = p[P_COMP_RAD] + 2.0 * math.sqrt(gap_var)
    if abs(wrap_rad(turn, 2.0 * math.pi)) <= allowed or allowed > math.pi / 8.0:
        return  # no turn to judge, or too uncertain to tell
    keep = math.exp(-1.0 / p[P_COMP_TURNS])
    on_axes = abs(wrap_rad(turn, math.pi / 2.0)) <= allowed
    on_diagonals = not on_axes and abs(wrap_rad(turn, math.pi / 4.0)) <= allowed
    s[S_TURNS_ALL] = s[S_TURNS_ALL] * keep + 1.0
    s[S_TURNS_DIAG] = s[S_TURNS_DIAG] * keep + (1.0 if on_diagonals else 0.0)
    if p[P_NDIRS] == 0 and s[S_NDIRS] == 4.0 and s[S_TURNS_DIAG] >= p[P_DIAG_TURNS]:
        s[S_NDIRS] = 8.0
    ok = on_axes or (on_diagonals and s[S_NDIRS] == 8.0)
    s[S_TURNS_OK] = s[S_TURNS_OK] * keep + (1.0 if ok else 0.0)
    judged = s[S_TURNS_ALL] >= 3.0
    s[S_SUSPENDED] = 1.0 if judged and s[S_TURNS_OK] < p[P_COMP_MIN] * s[S_TURNS_ALL] else 0.0


@njit(cache=True)
def _init_grid_covariance(p: np.ndarray, s: np.ndarray) -> None:
    """The grid was just read off one window's heading, which becomes the frame: from here
    on e is the error relative to the heading at lock (e = 0 now). The first straight
    window of a log need not follow the grid, so the grid starts uncertain and is refined
    by the windows that follow."""
    cov = _cov(s)
    for j in range(NX):
        cov[X_E, j] = cov[j, X_E] = 0.0
        cov[X_G, j] = cov[j, X_G] = 0.0
    cov[X_G, X_G] = p[P_GRID0] ** 2


@njit(cache=True)
def _update_grid(p: np.ndarray, s: np.ndarray, straight: bool, u: float, dpsi: float) -> bool:
    """Acquires the grid and judges compliance at each new straight run. Returns True when
    the window can be used as a measurement (straight, grid known)."""
    if not straight:
        s[S_IN_RUN] = 0.0
        s[S_GAP_U] += u
        s[S_GAP_ROT] += dpsi
        s[S_GAP_ABS_ROT] += abs(dpsi)
        return False
    if not s[S_IN_RUN] and s[S_HAVE_RUN]:
        _judge_turn(p, s)
    s[S_IN_RUN] = s[S_HAVE_RUN] = 1.0
    s[S_RUN_PSI] = s[S_WIN_PSI]
    s[S_GAP_U] = s[S_GAP_ROT] = s[S_GAP_ABS_ROT] = 0.0
    if s[S_LOCKED]:
        return True
    if p[P_ACQUIRE] > p[P_WINDOW] and not _straight_over(p, s, p[P_ACQUIRE]):
        _straight_over(p, s, p[P_WINDOW])
        return False
    s[S_GRID] = wrap_rad(s[S_WIN_PSI], math.pi / 2.0)
    s[S_LOCKED] = 1.0
    s[S_SUSPENDED] = 0.0
    _init_grid_covariance(p, s)
    _straight_over(p, s, p[P_WINDOW])
    return False


# --- method "paper" --------------------------------------------------------------------------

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


# --- method "kalman" -------------------------------------------------------------------------

@njit(cache=True)
def _kalman_predict(p: np.ndarray, s: np.ndarray, u: float, dpsi: float) -> float:
    """Removes the estimated drift and scale error; grows the covariance.

    The error e = psi_c - psi_true starts at 0 (the first heading is the frame) and grows
    as e_i = e_{i-1} + db u + dk dpsi: F = I + (0, u, dpsi, 0) in the first row.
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
def _kalman_update(p: np.ndarray, s: np.ndarray, h: np.ndarray, z: float,
                   r: float) -> np.ndarray:
    """Scalar measurement z = h . dx + v (variance r), Huber-bounded. Applies the drift,
    scale and grid parts of the estimated error dx and returns dx (its e part is for the
    caller to take off the heading)."""
    cov = _cov(s)
    ph = cov @ h
    innov_var = h @ ph + r
    bound = p[P_HUBER] * math.sqrt(innov_var)
    if abs(z) > bound:  # an outlier pulls like one at the bound, and says less
        innov_var = h @ ph + r * abs(z) / bound
        z = math.copysign(bound, z)
    gain = ph / innov_var
    for i in range(NX):
        for j in range(NX):
            cov[i, j] -= gain[i] * ph[j]
    dx = gain * z
    s[S_DRIFT] += dx[X_B]
    s[S_SCALE] += dx[X_K]
    s[S_GRID] += dx[X_G]
    return dx


@njit(cache=True)
def _kalman_measure(p: np.ndarray, s: np.ndarray, out: np.ndarray) -> float:
    """Two measurements from a straight window; returns the heading fix, rad.

    Straight: the window's halves point the same way, so their turn is the drift over half
    the window: z = db U/2 + v. Grid: the chord, the heading at mid-window, lies along a
    dominant direction: z = wrap(chord - g_hat) = e - db U/2 - dk R/2 + dg + v.
    """
    half_u, half_rot = 0.5 * s[S_WIN_U], 0.5 * s[S_WIN_ROT]
    h_turn = np.zeros(NX)
    h_turn[X_B] = half_u
    dx = _kalman_update(p, s, h_turn, s[S_WIN_TURN], p[P_SIGMA_TURN] ** 2)
    h = np.array([1.0, -half_u, -half_rot, 1.0])
    # the grid residual, against the state as the first update left it
    z = wrap_rad(s[S_WIN_PSI] - s[S_GRID] + dx[X_G], 2.0 * math.pi / s[S_NDIRS]) - h @ dx
    if abs(z) > p[P_GATE] * (4.0 / s[S_NDIRS]):
        return -dx[X_E]
    out[O_ATTEN] = 1.0
    return -dx[X_E] - _kalman_update(p, s, h, z, p[P_SIGMA_Z] ** 2)[X_E]


@njit(cache=True)
def _kalman(p: np.ndarray, s: np.ndarray, u: float, dpsi: float, length_m: float,
            usable: bool, out: np.ndarray) -> float:
    dpsi_c = _kalman_predict(p, s, u, dpsi)
    if not usable or s[S_SUSPENDED]:
        return dpsi_c
    s[S_SINCE_MEAS_M] += length_m
    if s[S_SINCE_MEAS_M] < p[P_MEAS_EVERY]:
        return dpsi_c
    s[S_SINCE_MEAS_M] = 0.0
    return dpsi_c + _kalman_measure(p, s, out)


# --- one interval ----------------------------------------------------------------------------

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
    s[S_PSI] += dpsi_rad  # provisional, to judge the track before this interval's correction
    _push_ring(s, length_m, u)
    straight = _straight_over(p, s, p[P_WINDOW])
    usable = _update_grid(p, s, straight, u, dpsi_rad) if method != M_NONE else False
    s[S_PSI] -= dpsi_rad
    if method == M_PAPER:
        dpsi_c = _paper(p, s, u, dpsi_rad, length_m, out)
    elif method == M_KALMAN:
        dpsi_c = _kalman(p, s, u, dpsi_rad, length_m, usable, out)
    else:
        dpsi_c = dpsi_rad
    s[S_PSI] += dpsi_c
    _set_end(s, length_m)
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

"""Method "pf": a Rao-Blackwellised particle filter. Each particle is a small Kalman filter
on x = (a, b, k) and one guess of which straight windows ran along the grid.

a is the raw heading's offset to the grid: on a straight stretch along the grid, the raw
chord minus a is a multiple of the grid spacing. b is the drift (rad per progress unit u),
k the turn scale error. Between epochs nothing is touched; at an epoch (a straight window)
every particle moves by the travel since the last epoch, then guesses, in proportion to how
well each explains the window, whether the window ran along an axis, along a diagonal or
off the grid, or along the grid of another building turned by any angle (whose turn is
then a fourth state: its first run teaches the turn alone, later ones how the heading moved
since), and whether it was truly straight, and updates its filter by that guess. The share
of windows on a grid is learnt, so a building that is no grid counts for little. Reasoning
and alternatives: docs/methods.md.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hde_link.core.layout import (
    C_AA,
    C_BB,
    C_GA,
    C_GB,
    C_GK,
    C_KK,
    N_PARTICLES,
    O_ATTEN,
    P_DRIFT0,
    P_EVIDENCE_MIN,
    P_FIX_MAX,
    P_FRAME_REFINE,
    P_GRID,
    P_LOCK_FRAME_SD,
    P_LOCK_M,
    P_MIX_WINDOWS,
    P_MODE_RAD,
    P_MOVE,
    P_NDIRS,
    P_NOISE_MAX,
    P_NOISE_MIN,
    P_ON0,
    P_OTHER_DRIFT,
    P_SCALE0,
    P_SEED,
    P_SIGMA_TURN,
    P_SIGMA_Z,
    P_STRAIGHT_TURN,
    P_WANDER,
    PARTICLE,
    S_DRIFT,
    S_DRIFTED,
    S_DRIFTED_VAR,
    S_EPOCHS,
    S_EVIDENCE,
    S_FRAME,
    S_FRAME_START,
    S_FRAME_VAR,
    S_GAP_ABS_ROT,
    S_GAP_ROT,
    S_GAP_U,
    S_GRID,
    S_GRID0,
    S_GRID0_VAR,
    S_GRID_TURN,
    S_LOCKED,
    S_MODE_WEIGHT,
    S_OFFSET_VAR,
    S_P_DIAG,
    S_P_ON,
    S_P_STRAIGHT,
    S_PSI,
    S_RAW,
    S_RUN_EPOCHS,
    S_SCALE,
    S_SUSPENDED,
    S_WIN_M,
    S_WIN_PSI,
    S_WIN_ROT,
    S_WIN_TURN,
    S_WIN_U,
    X_A,
    X_A0,
    X_B,
    X_G,
    X_GR,
    X_GRV,
    X_GV,
    X_K,
    X_NOISE,
    X_W,
)
from hde_link.core.pkf import correct, correct_g, gauss, ph, ph_g, predict, uniform
from hde_link.core.track import wrap_rad

N = N_PARTICLES
QUARTER = 0.5 * math.pi
EIGHTH = 0.25 * math.pi
LEAD_WEIGHT = 0.5  # weight the leading hypothesis needs before it sets the heading
ON_TO_FIX = 0.7  # on-grid probability a window needs before it moves the heading
# in another building, the chance that the next run is on the first grid: far above that of
# entering another building, for the first grid is known and the other one only a guess
# from a few runs (runs in a room can agree by chance), so a wrong guess is given up soon
BACK = 0.25


# --- the filter ------------------------------------------------------------------------------

@njit(cache=True)
def _particle(q: np.ndarray, i: int) -> np.ndarray:
    return q[i * PARTICLE:(i + 1) * PARTICLE]


@njit(cache=True)
def pf_init(p: np.ndarray, s: np.ndarray, q: np.ndarray) -> None:
    """Offsets spread evenly over one grid period (or at the given grid: raw = true at the
    start, so a = the grid direction), drift and scale at 0 with their priors, every
    particle in the first building."""
    given = not math.isnan(p[P_GRID])
    spacing = QUARTER / N
    for i in range(N):
        x = _particle(q, i)
        x[X_A] = x[X_A0] = p[P_GRID] if given else -0.5 * QUARTER + (i + 0.5) * spacing
        x[C_AA] = p[P_SIGMA_Z] ** 2 if given else spacing ** 2
        x[C_BB] = p[P_DRIFT0] ** 2
        x[C_KK] = p[P_SCALE0] ** 2
        x[X_W] = 1.0 / N
        x[X_G], x[X_GV] = math.nan, 0.0
        x[C_GA] = x[C_GB] = x[C_GK] = 0.0
        x[X_GR], x[X_GRV] = math.nan, 0.0
        # noise scales spread log-evenly, out of step with the offsets (golden ratio)
        x[X_NOISE] = p[P_NOISE_MIN] * (p[P_NOISE_MAX] / p[P_NOISE_MIN]) ** (
            (i * 0.6180339887498949) % 1.0)
    s[S_P_ON] = s[S_P_STRAIGHT] = p[P_ON0]
    s[S_P_DIAG] = 0.5 if p[P_NDIRS] == 8 else (0.1 if p[P_NDIRS] == 0 else 0.0)
    if given:
        s[S_LOCKED] = s[S_FRAME_START] = 1.0
        s[S_FRAME] = p[P_GRID]


@njit(cache=True)
def _weigh(p: np.ndarray, s: np.ndarray, x: np.ndarray, draw: float,
           draw_turn: float, seen: float) -> tuple[float, float, float, float, float, float]:
    """One particle meets the window: picks an explanation for it in proportion to its
    likelihood and updates its filter by that (`seen`: the window's chord as the heading
    sees it, less the frame, rad). Returns (likelihood, the shares of it that
    were on the first grid, on its diagonal, and straight, the likelihood of the chord
    alone, and the share on any building's grid)."""
    half_u, half_rot = 0.5 * s[S_WIN_U], 0.5 * s[S_WIN_ROT]
    # straight: the halves turn by the drift over half the window
    var_t = half_u * half_u * x[C_BB] + p[P_SIGMA_TURN] ** 2
    l_st = s[S_P_STRAIGHT] * gauss(s[S_WIN_TURN] - x[X_B] * half_u, var_t)
    l_turn = l_st + (1.0 - s[S_P_STRAIGHT]) / (2.0 * p[P_STRAIGHT_TURN])
    in_other = not math.isnan(x[X_G])
    joint = in_other and p[P_OTHER_DRIFT] > 0.0  # that building's turn a state of the filter
    if draw_turn * l_turn < l_st:
        if joint:
            correct_g(x, 0.0, half_u, 0.0, 0.0, s[S_WIN_TURN] - x[X_B] * half_u,
                      p[P_SIGMA_TURN] ** 2)
        else:
            correct(x, 0.0, half_u, 0.0, s[S_WIN_TURN] - x[X_B] * half_u, p[P_SIGMA_TURN] ** 2)
    # grid: the chord, the heading at mid-window, is a multiple of the spacing off a
    h1, h2 = -half_u, -half_rot
    pa, pb, pk = ph(x, 1.0, h1, h2)
    # a short run (crossing a room, dodging) follows a corridor less well than a long one
    var_z = x[X_NOISE] * (p[P_SIGMA_Z] ** 2 + (p[P_WANDER] / max(s[S_WIN_M], 1e-3)) ** 2)
    var = pa + h1 * pb + h2 * pk + var_z
    r = s[S_WIN_PSI] - (x[X_A] + h1 * x[X_B] + h2 * x[X_K])
    axis, diag = wrap_rad(r, QUARTER), wrap_rad(r - EIGHTH, QUARTER)
    p_on, p_diag = s[S_P_ON], s[S_P_DIAG]
    # the nearest direction and its neighbours on either side, along an axis or a diagonal
    k, norm = 0.5 / var, 1.0 / math.sqrt(2.0 * math.pi * var)
    w_axis, w_diag = p_on * (1.0 - p_diag) * norm, p_on * p_diag * norm
    a0 = w_axis * math.exp(-k * (axis - QUARTER) ** 2)
    a1 = w_axis * math.exp(-k * axis * axis)
    a2 = w_axis * math.exp(-k * (axis + QUARTER) ** 2)
    d0 = d1 = d2 = 0.0
    if w_diag > 0.0:
        d0 = w_diag * math.exp(-k * (diag - QUARTER) ** 2)
        d1 = w_diag * math.exp(-k * diag * diag)
        d2 = w_diag * math.exp(-k * (diag + QUARTER) ** 2)
    l_axis, l_diag = a0 + a1 + a2, d0 + d1 + d2
    # or along another building's grid, turned by any angle (campus): where the particle
    # is (or back on the first grid, BACK), or entered with this run (building_change_per_run;
    # the first run there sets that grid). With other_building_drift that grid's turn g is
    # a fourth state of the filter: the first run tells g alone, and later runs tell how the
    # heading moved since (drift and scale, as on the first grid); else they tell g alone (a
    # scalar filter of its own). Never where the heading is: only the first grid does
    move = p[P_MOVE]
    if in_other:
        resid_g = wrap_rad(r - x[X_G], QUARTER)
        if joint:
            qa, qb, qk, qg = ph_g(x, 1.0, h1, h2, 1.0)
            var_g = qa + h1 * qb + h2 * qk + qg + var_z
        else:
            var_g = var + x[X_GV]
        l_other = (1.0 - BACK) * p_on * gauss(resid_g, var_g)
        first = BACK
    else:  # the run would set g: its error is the run's noise, less H times x's error if
        # g is a state of the filter
        resid_g, var_g = axis, (var if p[P_OTHER_DRIFT] > 0.0 else var_z)
        l_other = move * p_on / QUARTER
        first = 1.0 - move
    l_on = first * (l_axis + l_diag)
    l_grid = l_on + l_other + (1.0 - p_on) / QUARTER
    pick = draw * l_grid
    if pick < l_on:
        pick /= first
        if pick < l_axis:
            resid = axis - QUARTER if pick < a0 else (axis if pick < a0 + a1 else axis + QUARTER)
        else:
            pick -= l_axis
            resid = diag - QUARTER if pick < d0 else (diag if pick < d0 + d1 else diag + QUARTER)
        correct(x, 1.0, h1, h2, resid, var_z)
        x[X_G] = math.nan
    elif pick < l_on + l_other:
        if in_other:
            if joint:  # the turn of this building's grid and the filter, from its runs
                correct_g(x, 1.0, h1, h2, 1.0, resid_g, var_z)
                x[X_G] = wrap_rad(x[X_G], QUARTER)
            else:  # the turn of this building's grid alone
                gain = x[X_GV] / var_g
                x[X_G] = wrap_rad(x[X_G] + gain * resid_g, QUARTER)
                x[X_GV] *= 1.0 - gain
            # what is reported of that grid (State.grid_rad): its runs as the heading sees
            # them (X_GRV grows as the offset's variance does, `_epoch`), and a run more than
            # two sigma off starts it afresh (the next building: a walkway into a building
            # kept its turn in X_G, which only the weights use)
            resid_r = wrap_rad(seen - x[X_GR], QUARTER)
            if resid_r * resid_r > 4.0 * (x[X_GRV] + var_z):
                x[X_GR], x[X_GRV] = wrap_rad(seen, QUARTER), var_z
            else:
                gain_r = x[X_GRV] / (x[X_GRV] + var_z)
                x[X_GR] = wrap_rad(x[X_GR] + gain_r * resid_r, QUARTER)
                x[X_GRV] *= 1.0 - gain_r
        else:
            x[X_G], x[X_GV] = resid_g, var_g
            if p[P_OTHER_DRIFT] > 0.0:
                x[C_GA], x[C_GB], x[C_GK] = -pa, -pb, -pk
            x[X_GR], x[X_GRV] = wrap_rad(seen, QUARTER), var_z
    return (l_turn * l_grid, l_on / l_grid, first * l_diag / l_grid, l_st / l_turn, l_grid,
            (l_on + l_other) / l_grid)


@njit(cache=True)
def _resample(p: np.ndarray, s: np.ndarray, q: np.ndarray) -> None:
    """Systematic resampling when the effective sample size falls below N / 2."""
    sum_sq = 0.0
    for i in range(N):
        sum_sq += _particle(q, i)[X_W] ** 2
    if sum_sq * N < 2.0:
        return
    old = q.copy()
    start = uniform(p[P_SEED], s[S_EPOCHS], 3 * N) / N
    cum = old[X_W]
    j = 0
    for i in range(N):
        while cum < start + i / N and j < N - 1:
            j += 1
            cum += old[j * PARTICLE + X_W]
        x = _particle(q, i)
        x[:] = old[j * PARTICLE:(j + 1) * PARTICLE]
        x[X_W] = 1.0 / N


@njit(cache=True)
def _epoch(p: np.ndarray, s: np.ndarray, q: np.ndarray, seen: float) -> float:
    """All particles move, meet the window and are reweighed; the shares are learnt, and
    so is the evidence for the grid: how much better the filter predicted the window's
    direction than a building with corridors every way would (log Bayes factor, with
    forgetting). `seen`: the window's chord as the heading sees it, less the frame. Returns
    the probability that the window ran along the grid."""
    total = on = diag = straight = chord = any_grid = 0.0
    for i in range(N):
        x = _particle(q, i)
        c_aa = x[C_AA]
        predict(p, x, s[S_GAP_U], s[S_GAP_ROT], s[S_GAP_ABS_ROT])
        x[X_GRV] += x[C_AA] - c_aa  # the reported grid, seen through the heading, as uncertain
        lik, l_on, l_diag, l_st, l_grid, l_any = _weigh(
            p, s, x, uniform(p[P_SEED], s[S_EPOCHS], i), uniform(p[P_SEED], s[S_EPOCHS], N + i),
            seen)
        chord += x[X_W] * l_grid
        x[X_W] *= lik
        total += x[X_W]
        on += x[X_W] * l_on
        any_grid += x[X_W] * l_any
        diag += x[X_W] * l_diag
        straight += x[X_W] * l_st
    s[S_GAP_U] = s[S_GAP_ROT] = s[S_GAP_ABS_ROT] = 0.0
    if not (total > 0.0 and math.isfinite(total)):
        for i in range(N):
            _particle(q, i)[X_W] = 1.0 / N
        return 0.0
    for i in range(N):
        _particle(q, i)[X_W] /= total
    on, diag, straight, any_grid = on / total, diag / total, straight / total, any_grid / total
    rate = 1.0 / p[P_MIX_WINDOWS]
    if s[S_RUN_EPOCHS] == 0.0:  # later windows of a run go the way any model expects
        s[S_EVIDENCE] = (1.0 - rate) * s[S_EVIDENCE] + math.log(max(chord * QUARTER, 1e-300))
    s[S_P_ON] = min(0.95, max(0.05, s[S_P_ON] + rate * (any_grid - s[S_P_ON])))
    s[S_P_STRAIGHT] = min(0.95, max(0.05, s[S_P_STRAIGHT] + rate * (straight - s[S_P_STRAIGHT])))
    if p[P_NDIRS] == 0 and on > 0.0:
        s[S_P_DIAG] = min(0.5, max(0.02, s[S_P_DIAG] + rate * (diag / on - s[S_P_DIAG])))
    return on


@njit(cache=True)
def _mode(p: np.ndarray, s: np.ndarray, q: np.ndarray) -> tuple[float, float]:
    """The leading hypothesis: the particles whose grid offset (modulo the grid spacing)
    is near the heaviest one's. Puts their mean drift and scale in S_DRIFT, S_SCALE, the
    spread of their offset in S_OFFSET_VAR, the grid direction they started from in
    S_GRID0, how far the raw heading has drifted since the start by their histories
    (S_DRIFTED: a - a0, not wrapped) and the heaviest one's building (S_GRID_TURN: its
    reported grid, X_GR, NaN on the first);
    returns (their mean offset, wrapped to the grid spacing, and their weight)."""
    per = _spacing(p)
    best = 0
    for i in range(1, N):
        if _particle(q, i)[X_W] > _particle(q, best)[X_W]:
            best = i
    a0, start0 = _particle(q, best)[X_A], _particle(q, best)[X_A0]
    w_sum = a_sum = a_sq = b_sum = k_sum = b_sq = k_sq = start_sum = start_sq = 0.0
    t_sum = t_sq = 0.0
    for i in range(N):
        x = _particle(q, i)
        da = wrap_rad(x[X_A] - a0, per)
        if abs(da) < p[P_MODE_RAD]:
            w = x[X_W]
            w_sum += w
            a_sum += w * da
            a_sq += w * (x[C_AA] + da * da)
            d0 = wrap_rad(x[X_A0] - start0, per)
            start_sum += w * d0
            start_sq += w * d0 * d0
            dt = (x[X_A] - x[X_A0]) - (a0 - start0)  # drift since the start, unwrapped
            t_sum += w * dt
            t_sq += w * (x[C_AA] + dt * dt)
            b_sum += w * x[X_B]
            k_sum += w * x[X_K]
            b_sq += w * (x[C_BB] + x[X_B] ** 2)
            k_sq += w * (x[C_KK] + x[X_K] ** 2)
    b_mean, k_mean = b_sum / w_sum, k_sum / w_sum
    # a drift or scale that the data do not yet tell from zero is not applied (shrinkage)
    s[S_DRIFT] = b_mean * _shrink(b_mean, b_sq / w_sum - b_mean ** 2)
    s[S_SCALE] = k_mean * _shrink(k_mean, k_sq / w_sum - k_mean ** 2)
    a_mean = a_sum / w_sum
    s[S_OFFSET_VAR] = a_sq / w_sum - a_mean ** 2
    s[S_GRID0] = wrap_rad(start0 + start_sum / w_sum, per)
    s[S_GRID0_VAR] = start_sq / w_sum - (start_sum / w_sum) ** 2
    s[S_DRIFTED] = a0 - start0 + t_sum / w_sum
    s[S_DRIFTED_VAR] = t_sq / w_sum - (t_sum / w_sum) ** 2
    xb = _particle(q, best)
    s[S_GRID_TURN] = xb[X_GR] if not math.isnan(xb[X_G]) else math.nan
    return wrap_rad(a0 + a_mean, per), w_sum


@njit(cache=True)
def _spacing(p: np.ndarray) -> float:
    """The grid's period: a quarter turn, or an eighth with eight dominant directions (the
    particles at offsets a and a + 45 deg then stand for the same grid, one hypothesis)."""
    return EIGHTH if p[P_NDIRS] == 8 else QUARTER


@njit(cache=True)
def _agree(var: float, per: float) -> bool:
    """The particles agree on an angle of spread `var` to within half the grid spacing
    `per`, two sigma (one sigma within a quarter of it): which grid direction it is cannot
    be mistaken."""
    return 4.0 * var < (0.5 * per) ** 2


@njit(cache=True)
def _shrink(mean: float, var: float) -> float:
    """Factor 0..1 that keeps a mean only as far as it stands out of its own spread."""
    sq = mean * mean
    return sq / (sq + max(var, 0.0)) if sq > 0.0 else 0.0


@njit(cache=True)
def _at_epoch(p: np.ndarray, s: np.ndarray, q: np.ndarray, psi: float, raw: float,
              out: np.ndarray) -> float:
    """The filter meets the straight window that ends where the heading is `psi` (raw
    heading `raw`); returns the fix to apply to the heading there, rad. The heading is
    only moved by a window the data say ran along the grid (on-grid probability at least
    ON_TO_FIX): where the filter cannot tell, it leaves the heading alone."""
    on = _epoch(p, s, q, s[S_WIN_PSI] + psi - raw - s[S_FRAME])
    out[O_ATTEN] = on
    per = _spacing(p)
    offset, weight = _mode(p, s, q)
    s[S_MODE_WEIGHT] = weight
    _resample(p, s, q)
    s[S_EPOCHS] += 1.0
    no_grid = s[S_EVIDENCE] <= p[P_EVIDENCE_MIN]
    s[S_SUSPENDED] = 1.0 if no_grid or not s[S_LOCKED] else 0.0
    if weight < LEAD_WEIGHT:
        return 0.0
    if not s[S_LOCKED] and not no_grid and s[S_WIN_M] >= p[P_LOCK_M]:
        s[S_LOCKED] = 1.0
        s[S_SUSPENDED] = 0.0
        # the frame is the input's, the grid direction the hypothesis started from, so that
        # drift before the lock is taken out too (approached by bounded fixes); unless the
        # start is ambiguous (the particles that agree now started so far apart that two
        # sigma exceed half the spacing: drift no model explains), then the heading keeps
        # its frame at the lock and does not jump; so too where that start is known less
        # well than lock_frame_sigma_deg (a walker's first minutes in rooms)
        if _agree(s[S_GRID0_VAR], per) and s[S_GRID0_VAR] < p[P_LOCK_FRAME_SD] ** 2:
            s[S_FRAME] = s[S_GRID0]
            s[S_FRAME_VAR] = s[S_GRID0_VAR]
            s[S_FRAME_START] = 1.0
        else:
            s[S_FRAME] = psi - raw + offset
        s[S_GRID] = wrap_rad(s[S_FRAME], per)
    elif s[S_LOCKED] and s[S_FRAME_START] and s[S_GRID0_VAR] < p[P_FRAME_REFINE] * s[S_FRAME_VAR]:
        # the start's grid known better than when the frame was set: the frame follows it
        # (the fixes below then bring the heading there, fix_max_deg at a time), unless the
        # estimate has moved beyond two sigma of the old one (another hypothesis leads)
        step = wrap_rad(s[S_GRID0] - s[S_FRAME], per)
        if step * step < 4.0 * s[S_FRAME_VAR]:
            s[S_FRAME] += step
            s[S_FRAME_VAR] = s[S_GRID0_VAR]
            s[S_GRID] = wrap_rad(s[S_FRAME], per)
    if not s[S_LOCKED] or s[S_SUSPENDED] or on < ON_TO_FIX:
        return 0.0
    fix = wrap_rad(raw - offset + s[S_FRAME] - psi, per)
    turns = 0.0
    if s[S_FRAME_START] and _agree(s[S_DRIFTED_VAR], per):
        # in the start's frame the heading is the raw one less the drift since the start:
        # the hypothesis' history tells which of the grid directions that is, also when the
        # drift before the lock passed half the spacing
        turns = per * round((raw - s[S_DRIFTED] - psi - fix) / per)
    fix *= _shrink(fix, s[S_OFFSET_VAR])  # a fix within the offset's own spread is noise
    fix += turns
    return float(max(-p[P_FIX_MAX], min(p[P_FIX_MAX], fix)))


@njit(cache=True)
def pf_update(p: np.ndarray, s: np.ndarray, q: np.ndarray, u: float, dpsi: float,
              straight: bool, epoch: bool, out: np.ndarray) -> float:
    """One interval; returns the corrected heading change, rad.

    Between epochs the heading moves with the raw increments less the leading hypothesis'
    drift and scale; once locked, while suspended (the grid no longer holds), the raw
    increments alone. Before the lock no fix is made. At an epoch, once one
    hypothesis holds most of the weight, the heading is moved towards the direction its
    grid offset implies, modulo the grid spacing, nearest to where the heading is (the
    absolute heading is kept by continuity, from the input's first heading on), by at most
    fix_max_deg. An epoch that ends a run (this interval is no longer straight) is about
    the heading before this interval.
    """
    fix = 0.0
    if epoch and not straight:
        fix = _at_epoch(p, s, q, s[S_PSI], s[S_RAW] - dpsi, out)
    s[S_GAP_U] += u
    s[S_GAP_ROT] += dpsi
    s[S_GAP_ABS_ROT] += abs(dpsi)
    dpsi_c = dpsi
    # drift and scale hold unless the grid, once found, has stopped holding: before the
    # first lock nothing says it does not, and the straight windows' own turn teaches the
    # drift without a grid (else odometry drifting 3 deg/m, as intel's, would keep all of
    # it until the first lock, 50 m in, where the output frame is set)
    if not (s[S_LOCKED] and s[S_SUSPENDED]):
        dpsi_c -= s[S_DRIFT] * u + s[S_SCALE] * dpsi
    if epoch and straight:
        fix = _at_epoch(p, s, q, s[S_PSI] + dpsi_c, s[S_RAW], out)
    return fix + dpsi_c

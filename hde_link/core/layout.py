"""Where each number lives in the settings vector and in the state vectors.

The core runs compiled (numba) over plain float vectors so that one loop can run a whole
log; these names are the only way to read them. Angles rad, distances m, progress u (s or m).
"""

from __future__ import annotations

# settings vector (hde_link.core.settings.pack)
(P_METHOD, P_UNIT, P_NDIRS, P_GRID, P_STRAIGHT_TURN, P_STRAIGHT_RATIO, P_WINDOW,
 P_RUN_MAX, P_ACQUIRE, P_IC, P_TAU, P_STEP_THR, P_EXCURSION, P_DRIFT_MEMORY,
 P_SIGMA_Z, P_SIGMA_TURN, P_Q_HEAD, P_Q_TURN, P_DRIFT0, P_Q_DRIFT, P_SCALE0, P_Q_SCALE,
 P_ON0, P_MIX_WINDOWS, P_MODE_RAD, P_SEED, P_FIX_MAX, P_WANDER, P_EVIDENCE_MIN,
 P_NOISE_MIN, P_NOISE_MAX, P_MOVE, P_FRAME_REFINE, P_OTHER_DRIFT, P_LOCK_M,
 P_LOCK_FRAME_SD) = range(36)
N_PARAMS = 36

M_NONE, M_PAPER, M_PF = 0, 1, 2
U_SECONDS = 0

# state vector: scalars
(S_PSI, S_RAW, S_COUNT, S_NDIRS, S_LOCKED, S_GRID, S_SUSPENDED, S_DRIFT, S_SCALE,
 # paper
 S_W1, S_W2, S_OMEGA_PREV, S_OMEGA_STAR_PREV,
 # straight window (raw track)
 S_WIN_PSI, S_WIN_TURN, S_WIN_U, S_WIN_ROT, S_RUN_M, S_OFFSET_VAR,
 # pf: travel since the last epoch, mixture weights, output frame
 S_GAP_U, S_GAP_ROT, S_GAP_ABS_ROT, S_P_ON, S_P_DIAG, S_P_STRAIGHT, S_FRAME, S_EPOCHS,
 S_MODE_WEIGHT, S_RING_HEAD, S_WIN_M, S_EVIDENCE, S_RUN_EPOCHS, S_IN_RUN, S_RUN_COUNT,
 S_GRID0, S_GRID0_VAR,
 # pf: the leading particle's building: its grid's turn against the first, NaN on the first
 S_GRID_TURN,
 # pf: the leading hypothesis' drift of the raw heading since the start (unwrapped: a - a0)
 # and its spread; 1 when the output frame is the start's (the lock took the start grid)
 S_DRIFTED, S_DRIFTED_VAR, S_FRAME_START,
 # paper's guard: the settled drift, the correction beyond it, the mean offset from the
 # grid on straight stretches and the weight of the straight travel that mean has seen
 # (1 - exp(-travel / memory)), progress calm (excess under half the bound), progress
 # held, armed (1/0), holding (1/0), travel straight along the grid while holding
 S_DRIFT_SLOW, S_EXCESS, S_ABS_E, S_ABS_W, S_CALM_U, S_HELD_U, S_ARMED, S_HOLD,
 S_COMPLY_M,
 # pf: the variance of the start-grid estimate when the output frame was last set from it
 S_FRAME_VAR) = range(50)
N_SCALARS = 50

RING = 64  # recent interval ends of the raw track: path (m), progress (u), heading, position
S_RING_PATH = N_SCALARS
S_RING_U = S_RING_PATH + RING
S_RING_PSI = S_RING_U + RING
S_RING_X = S_RING_PSI + RING
S_RING_Y = S_RING_X + RING

STATE_SIZE = S_RING_Y + RING

# pf: the particles, a vector of their own (only an epoch writes it, so `step` copies it only
# then). Each particle is a Kalman filter on x = (grid offset a, drift b, turn scale k): its
# mean, its covariance (upper triangle: aa, ab, ak, bb, bk, kk), its weight, the offset it
# started with (its guess of the grid direction in the input's frame), its noise scale, and
# the building it is in: NaN on the first grid, else that building's grid turned against the
# first (X_G, rad, as its runs are seen from the offset a), its variance (X_GV) and its
# covariances with a, b and k (C_GA, C_GB, C_GK: X_G is a fourth state of the filter there);
# and what it reports of that grid (X_GR, X_GRV: its runs as the heading sees them, starting
# afresh at a run that does not fit; never weighed)
N_PARTICLES = 512
PARTICLE = 19
(X_A, X_B, X_K, C_AA, C_AB, C_AK, C_BB, C_BK, C_KK, X_W, X_A0, X_NOISE, X_G,
 X_GV, X_GR, X_GRV, C_GA, C_GB, C_GK) = range(PARTICLE)
PARTICLES_SIZE = N_PARTICLES * PARTICLE

# output vector per interval
(O_HEADING, O_RAW, O_DPSI, O_DRIFT, O_ATTEN, O_STRAIGHT, O_COMPLIANT, O_SUSPENDED) = range(8)
OUT_SIZE = 8

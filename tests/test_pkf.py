"""A particle's Kalman filter (hde_link/core/pkf.py) against the textbook equations."""

from __future__ import annotations

import numpy as np

from hde_link.core import layout as lay
from hde_link.core.pkf import correct_g, predict

# (a, b, k, g) and their covariance in a particle's slots (g: another building's turn)
_MEAN = (lay.X_A, lay.X_B, lay.X_K, lay.X_G)
_COV = ((lay.C_AA, lay.C_AB, lay.C_AK, lay.C_GA), (lay.C_AB, lay.C_BB, lay.C_BK, lay.C_GB),
        (lay.C_AK, lay.C_BK, lay.C_KK, lay.C_GK), (lay.C_GA, lay.C_GB, lay.C_GK, lay.X_GV))


def _particle(mean: np.ndarray, cov: np.ndarray) -> np.ndarray:
    x = np.zeros(lay.PARTICLE)
    x[lay.X_NOISE] = 1.0
    x[list(_MEAN)] = mean
    for i in range(4):
        for j in range(4):
            x[_COV[i][j]] = cov[i, j]
    return x


def _read(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return x[list(_MEAN)], np.array([[x[c] for c in row] for row in _COV])


def _random_filter(seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(4, 4))
    return rng.normal(size=4), a @ a.T + 0.1 * np.eye(4)


def test_a_run_in_another_building_updates_the_four_states_as_a_kalman_filter() -> None:
    mean, cov = _random_filter(1)
    x = _particle(mean, cov)
    h, resid, noise = np.array([1.0, -3.0, -0.7, 1.0]), 0.3, 0.05
    correct_g(x, *h, resid, noise)
    gain = cov @ h / (h @ cov @ h + noise)
    got_mean, got_cov = _read(x)
    np.testing.assert_allclose(got_mean, mean + gain * resid, atol=1e-12)
    np.testing.assert_allclose(got_cov, cov - np.outer(gain, cov @ h), atol=1e-12)


def test_the_travel_between_epochs_moves_the_offset_and_its_covariances() -> None:
    mean, cov = _random_filter(2)
    x = _particle(mean, cov)
    travel_u, turned_rad = 2.0, 0.5
    predict(np.zeros(lay.N_PARAMS), x, travel_u, turned_rad, abs(turned_rad))  # no noise
    f = np.eye(4)
    f[0, 1], f[0, 2] = travel_u, turned_rad  # a += b U + k R; b, k and g stay
    got_mean, got_cov = _read(x)
    np.testing.assert_allclose(got_mean, f @ mean, atol=1e-12)
    np.testing.assert_allclose(got_cov, f @ cov @ f.T, atol=1e-12)

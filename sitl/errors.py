"""Sensor error processes: Gauss-Markov bias, angle random walk, temperature, g-sensitivity.

Two ways to apply the same model: `GyroErrors.rate_error_rad_s` per sample (raw IMU), and
`GyroErrors.interval_error_rad` integrated over footfall intervals (the virtual gyro, fast).
All draws come from the `numpy.random.Generator` handed in, so a seed reproduces a run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from hde_link.sitl.presets import ImuParams
from numba import njit

G_M_S2 = 9.80665
_DEG = math.pi / 180.0


@dataclass(frozen=True)
class Temperature:
    """Sensor temperature over a run: settles from `start_c` to `end_c`, plus slow wander.

    start_c, end_c: deg C; settle_s: time constant of the settling, s;
    wander_c: 1-sigma of a slow (Gauss-Markov, 300 s) wander, deg C.
    """

    start_c: float = 25.0
    end_c: float = 30.0
    settle_s: float = 900.0
    wander_c: float = 1.0


@njit(cache=True)
def _ar1_from_rest(w: np.ndarray, a: float, b: float) -> np.ndarray:
    """y_k = a y_{k-1} + b w_k from y_{-1} = 0 (a first-order recursive filter, as
    scipy.signal.lfilter([b], [1, -a], w) computes it, to the bit)."""
    y = np.empty_like(w)
    prev = 0.0
    for k in range(w.shape[0]):
        prev = b * w[k] + a * prev
        y[k] = prev
    return y


def gauss_markov(t_s: np.ndarray, sigma: float, tau_s: float, rng: np.random.Generator,
                 ) -> np.ndarray:
    """First-order Gauss-Markov process sampled at times t_s (exact discretisation)."""
    n = len(t_s)
    out = np.zeros(n)
    if sigma == 0 or n == 0:
        return out
    w = rng.standard_normal(n)
    dt = np.diff(t_s, prepend=t_s[0])
    if n > 2 and np.allclose(dt[1:], dt[1]):
        a = math.exp(-dt[1] / tau_s)
        x = _ar1_from_rest(w[1:], a, sigma * math.sqrt(1 - a * a))
        out[0] = sigma * w[0]
        out[1:] = x + out[0] * a ** np.arange(1, n)
        return out
    out[0] = sigma * w[0]
    a = np.exp(-dt / tau_s)
    q = sigma * np.sqrt(1 - a * a)
    for k in range(1, n):
        out[k] = a[k] * out[k - 1] + q[k] * w[k]
    return out


class GyroErrors:
    """One realisation of the gyro error model of `params` (all three axes).

    The constants are drawn at construction: turn-on bias (3), temperature coefficient (3),
    scale factor (3), and the g-sensitivity matrix (3x3; entries +-g_sens, random sign,
    magnitude uniform in [0.5, 1] g_sens).
    """

    def __init__(self, params: ImuParams, rng: np.random.Generator,
                 temperature: Temperature | None = None) -> None:
        self.p = params
        self.rng = rng
        self.temperature = temperature or Temperature()
        self.turn_on_rad_s = rng.standard_normal(3) * params.turn_on_bias_deg_s * _DEG
        self.temp_coef_rad_s_c = rng.standard_normal(3) * params.temp_coef_deg_s_c * _DEG
        self.scale = rng.standard_normal(3) * params.scale_factor_ppm * 1e-6
        sign = rng.choice([-1.0, 1.0], size=(3, 3))
        self.g_sens_rad_s_g = sign * rng.uniform(0.5, 1.0, (3, 3)) * params.g_sens_deg_s_g * _DEG
        self._temp_seed = int(rng.integers(2**31))

    def temperature_c(self, t_s: np.ndarray) -> np.ndarray:
        """Sensor temperature at times t_s, deg C (same wander for the same run)."""
        tp = self.temperature
        base = tp.end_c + (tp.start_c - tp.end_c) * np.exp(-np.asarray(t_s) / tp.settle_s)
        wander = gauss_markov(np.asarray(t_s, float), tp.wander_c, 300.0,
                              np.random.default_rng(self._temp_seed))
        return base + wander

    def _slow_bias(self, t_s: np.ndarray, axes: int) -> np.ndarray:
        """Gauss-Markov bias + temperature term at t_s, shape (n, axes), rad/s."""
        sigma = self.p.bias_instability_deg_h * _DEG / 3600.0
        gm = np.stack([gauss_markov(t_s, sigma, self.p.bias_corr_time_s, self.rng)
                       for _ in range(axes)], axis=1)
        temp = self.temperature_c(t_s) - self.temperature.start_c
        return gm + temp[:, None] * self.temp_coef_rad_s_c[None, 3 - axes:]

    def rate_error_rad_s(self, t_s: np.ndarray, rate_rad_s: np.ndarray,
                         accel_m_s2: np.ndarray) -> np.ndarray:
        """Error to add to true rates (n, 3) sampled at uniform t_s, given the specific force
        (n, 3) in m/s^2 (for g-sensitivity). Returns (n, 3) rad/s."""
        n = len(t_s)
        arw = self.p.arw_deg_rt_h * _DEG / 60.0  # rad/s/sqrt(Hz)
        fs = 1.0 / (t_s[1] - t_s[0]) if n > 1 else self.p.rate_hz
        white = self.rng.standard_normal((n, 3)) * arw * math.sqrt(fs)
        err = self.turn_on_rad_s + self._slow_bias(t_s, 3) + white
        err += rate_rad_s * self.scale
        err += (accel_m_s2 / G_M_S2) @ self.g_sens_rad_s_g.T
        return err

    def interval_error_rad(self, t_edges_s: np.ndarray, dpsi_true_rad: np.ndarray,
                           walking_s: np.ndarray, gait_g: np.ndarray, bias_time_s: float,
                           ) -> np.ndarray:
        """Heading error of the virtual gyro per interval, rad (z axis only).

        t_edges_s: n+1 interval edges (footfall times), s; the static bias is estimated by
        averaging [0, bias_time_s) while standing (as the PDR does) and removed.
        dpsi_true_rad: true heading change per interval (for the scale factor).
        walking_s: time spent walking in each interval, s (g-sensitivity acts only then).
        gait_g: effective rectified foot acceleration while walking, g.
        """
        t_ref = np.concatenate([[bias_time_s / 2], t_edges_s])
        slow = self._slow_bias(t_ref, 1)[:, 0]
        slow_mid = 0.5 * (slow[1:-1] + slow[2:])  # trapezoid over each interval
        dt = np.diff(t_edges_s)
        arw = self.p.arw_deg_rt_h * _DEG / 60.0
        if bias_time_s > 0:  # what the standstill average took for the bias (minus turn-on)
            estimate = slow[0] + self.rng.standard_normal() * arw / math.sqrt(bias_time_s)
        else:
            estimate = -self.turn_on_rad_s[2]
        err = (slow_mid - estimate) * dt
        err += self.rng.standard_normal(len(dt)) * arw * np.sqrt(dt)
        err += dpsi_true_rad * self.scale[2]
        err += self.g_sens_rad_s_g[2, 0] * gait_g * walking_s
        return err

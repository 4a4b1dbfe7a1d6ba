"""HDE settings: one frozen dataclass, one DEFAULTS constant per kind of mover."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

#: "none" passes the input through; "paper" is Borenstein & Ojeda's binary I-controller;
#: "kalman" is our gated Kalman filter on heading error, drift and turn scale (docs/methods.md).
METHODS = ("none", "paper", "kalman")
#: What the drift is proportional to: "s" (gyro: time) or "m" (wheels: distance travelled).
PROGRESS_UNITS = ("s", "m")


@dataclass(frozen=True)
class Settings:
    """Every setting of the core, with its unit. `u` is the progress unit (s or m)."""

    method: str = "kalman"
    """Correction method, one of METHODS."""
    progress_unit: str = "m"
    """Unit drift accrues in: "s" (per second, gyros) or "m" (per metre, wheel odometry)."""
    dominant_directions: int = 0
    """Number of dominant directions: 4, 8, or 0 = find from the data (4, switching to 8)."""
    grid_offset_deg: float = math.nan
    """First dominant direction in the input frame, deg; NaN = find from the first straight run."""
    straight_turn_deg: float = 12.0
    """Straight: the chords of the two halves of the window differ by less than this, deg."""
    straight_ratio: float = 0.97
    """Straight: the window's chord is at least this fraction of the path, 0..1."""
    window_m: float = 4.0
    """Travel over which going straight is judged; its chord is the travel direction, m."""
    acquire_m: float = 4.0
    """Straight travel that fixes the grid when it is not given, m."""
    compliance_deg: float = 8.0
    """A turn within this of a multiple of the grid spacing is compliant, deg (widened by
    what drift could have added during the turn)."""
    compliance_turns: float = 8.0
    """Turns between straight runs over which compliance is judged (exponential window), 1."""
    compliance_min: float = 0.0
    """Below this compliant fraction of judged turns the correction is suspended, 0..1
    (0 = never suspend)."""
    diagonal_turns: float = 2.0
    """Turns by an odd multiple of 45 degrees that switch an auto grid from 4 to 8, 1."""
    # --- paper ---
    ic_deg_per_u: float = 0.05
    """paper: binary I-controller increment i_c, deg/u per interval (eq. 7)."""
    tau_u: float = 2.0
    """paper: time constant of the double low-pass filter (eq. 11) and de-lagging (eq. 13), u."""
    step_threshold_m: float = 0.3
    """paper: travel-size attenuator threshold theta_s (eq. 12), m; 0 disables it."""
    # --- kalman ---
    heading_sigma_deg: float = 5.0
    """kalman: how well a straight mover follows the corridor direction, deg (1 sigma)."""
    turn_sigma_deg: float = 3.0
    """kalman: turn between the halves of a straight window when going straight, deg."""
    measure_every_m: float = 4.0
    """kalman: straight travel between two measurements, m."""
    gate_deg: float = 35.0
    """kalman: largest grid innovation used with 4 directions, deg (half that with 8)."""
    huber_sigmas: float = 2.0
    """kalman: innovations beyond this many predicted sigmas pull as if at this bound."""
    heading_walk_deg_per_sqrt_u: float = 0.3
    """kalman: random walk of the heading error, deg/sqrt(u)."""
    turn_walk_deg_per_sqrt_deg: float = 0.3
    """kalman: random heading error added by turning, deg/sqrt(deg turned)."""
    drift_sigma_deg_per_u: float = 5.0
    """kalman: prior 1-sigma of the drift rate, deg/u."""
    drift_walk_deg_per_u_sqrt_u: float = 0.05
    """kalman: random walk of the drift rate, deg/u/sqrt(u)."""
    scale_sigma: float = 0.1
    """kalman: prior 1-sigma of the turn scale error (track width, gyro scale), 1."""
    scale_walk_per_sqrt_rad: float = 0.002
    """kalman: random walk of the turn scale error, 1/sqrt(rad turned)."""
    grid_sigma_deg: float = 15.0
    """kalman: 1-sigma of the grid read off the first straight window, deg."""

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method: {self.method!r} is not one of {METHODS}")
        if self.progress_unit not in PROGRESS_UNITS:
            raise ValueError(f"progress_unit: {self.progress_unit!r} is not one of {PROGRESS_UNITS}")
        if self.dominant_directions not in (0, 4, 8):
            raise ValueError(f"dominant_directions: {self.dominant_directions} is not 0, 4 or 8")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("method", "progress_unit", "grid_offset_deg", "dominant_directions"):
                continue
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{f.name}: {value!r} must be a finite number >= 0")
        if not 0 <= self.compliance_min < 1:
            raise ValueError(f"compliance_min: {self.compliance_min} must be in [0, 1)")
        if self.window_m <= 0 or self.straight_ratio > 1:
            raise ValueError("window_m must be > 0 and straight_ratio <= 1")


DEFAULTS = Settings()
"""Wheel odometry: drift per metre, robots' corridor following."""

FOOT_DEFAULTS = replace(
    DEFAULTS,
    progress_unit="s",
    acquire_m=8.0,
    ic_deg_per_u=0.002,
    tau_u=10.0,
    step_threshold_m=1.0,
    heading_sigma_deg=3.0,
    heading_walk_deg_per_sqrt_u=0.05,
    drift_sigma_deg_per_u=0.1,
    drift_walk_deg_per_u_sqrt_u=0.0005,
    scale_sigma=0.02,
)
"""Foot-mounted IMU at footfall level: gyro drift per second, the paper's tau of 10 s."""


def settings_for(kind: str, method: str | None = None) -> Settings:
    """Default settings for a kind of mover ("robot" or "foot"), optionally another method.

    Raises:
        ValueError: unknown kind or method.
    """
    base = {"robot": DEFAULTS, "foot": FOOT_DEFAULTS}.get(kind)
    if base is None:
        raise ValueError(f"kind: {kind!r} is not 'robot' or 'foot'")
    return base if method is None else replace(base, method=method)


def pack(s: Settings) -> np.ndarray:
    """Settings as the float vector the kernel reads (indices kernel.P_*), SI units."""
    d = math.radians
    return np.array([
        METHODS.index(s.method), PROGRESS_UNITS.index(s.progress_unit), s.dominant_directions,
        d(s.grid_offset_deg), d(s.straight_turn_deg), s.straight_ratio, s.window_m,
        s.acquire_m, d(s.compliance_deg), s.compliance_turns, s.compliance_min,
        s.diagonal_turns, d(s.ic_deg_per_u), s.tau_u, s.step_threshold_m,
        d(s.heading_sigma_deg), d(s.turn_sigma_deg), s.measure_every_m, d(s.gate_deg),
        s.huber_sigmas, d(s.heading_walk_deg_per_sqrt_u),
        math.sqrt(d(1.0)) * s.turn_walk_deg_per_sqrt_deg, d(s.drift_sigma_deg_per_u),
        d(s.drift_walk_deg_per_u_sqrt_u), s.scale_sigma, s.scale_walk_per_sqrt_rad,
        d(s.grid_sigma_deg),
    ], dtype=np.float64)

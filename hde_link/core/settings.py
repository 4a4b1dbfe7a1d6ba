"""HDE settings: one frozen dataclass, one DEFAULTS constant per kind of mover."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from hde_link.core.layout import N_PARAMS
from hde_link.core.types import real_number, shown

#: "none" passes the input through; "paper" is Borenstein & Ojeda's binary I-controller;
#: "pf" is our particle filter on grid offset, drift and turn scale (docs/methods.md).
METHODS = ("none", "paper", "pf")
#: What the drift is proportional to: "s" (gyro: time) or "m" (wheels: distance travelled).
PROGRESS_UNITS = ("s", "m")


#: Settings that are whole numbers (the others, but method and progress_unit, are floats)
WHOLE = ("dominant_directions", "seed", "other_building_drift")
#: settings that must be more than 0 (a window, a time constant, a spread)
POSITIVE = ("window_m", "run_max_m", "heading_sigma_deg", "turn_sigma_deg", "straight_turn_deg",
            "mixture_windows", "tau_u", "mode_deg", "drift_memory_u", "lock_frame_sigma_deg")
#: Largest value of the settings that have no bound of their own: beyond them the filter's
#: variances overflow (a sigma of 1e200 deg squared is inf) and no sensor is that poor.
#: Angles and their walks deg, lengths m (an interval's bound), scales 1.
MAXIMA = {
    "straight_turn_deg": 180.0, "heading_sigma_deg": 180.0, "turn_sigma_deg": 180.0,
    "mode_deg": 180.0, "fix_max_deg": 180.0, "heading_walk_deg_per_sqrt_u": 180.0,
    "turn_walk_deg_per_sqrt_deg": 180.0, "drift_sigma_deg_per_u": 360.0,
    "drift_walk_deg_per_u_sqrt_u": 360.0, "ic_deg_per_u": 360.0, "scale_sigma": 1.0,
    "scale_walk_per_sqrt_rad": 1.0, "window_m": 1000.0, "run_max_m": 1000.0,
    "acquire_m": 1000.0, "step_threshold_m": 1000.0, "wander_m": 1000.0, "tau_u": 1e6,
    "mixture_windows": 1e6, "noise_scale_max": 1000.0, "seed": 2.0**53,
    "excursion_max_deg": 180.0, "drift_memory_u": 1e6, "lock_window_m": 1000.0,
    "lock_frame_sigma_deg": 180.0,
}


@dataclass(frozen=True)
class Settings:
    """Every setting of the core, with its unit. `u` is the progress unit (s or m)."""

    method: str = "paper"
    """Correction method, one of METHODS (wheel odometry: the paper's, which scores better
    than pf on the robot logs and the simulated robots; walkers: pf)."""
    progress_unit: str = "m"
    """Unit drift accrues in: "s" (per second, gyros) or "m" (per metre, wheel odometry)."""
    dominant_directions: int = 0
    """Number of dominant directions: 4, 8, or 0 = find from the data (pf: 4, or 8 when
    diagonal corridors are frequent; paper: 4)."""
    grid_offset_deg: float = math.nan
    """First dominant direction in the input frame, deg; NaN = find from the data."""
    window_m: float = 4.0
    """Travel over which going straight is judged; its chord is the travel direction, m."""
    straight_turn_deg: float = 12.0
    """Straight: the chords of the two halves of the window differ by less than this (room
    for drift to bend a straight stretch), deg."""
    straight_ratio: float = 0.97
    """Straight: the window's chord is at least this fraction of the path, 0..1."""
    run_max_m: float = 12.0
    """A straight run is used once, when it ends or reaches this length (then again every
    run_max_m), m."""
    # --- paper ---
    acquire_m: float = 8.0
    """paper: the first straight run this long defines the grid when none is given, m."""
    ic_deg_per_u: float = 0.02
    """paper: binary I-controller increment i_c, deg/u per interval (eq. 7)."""
    tau_u: float = 2.0
    """paper: time constant of the double low-pass filter (eq. 11) and de-lagging (eq. 13), u."""
    step_threshold_m: float = 0.3
    """paper: travel-size attenuator threshold theta_s (eq. 12), m; 0 disables it."""
    excursion_max_deg: float = 10.0
    """paper, the core's guard (not the paper's): once the heading has been seen to follow
    the grid (its mean offset from it on straight stretches under a quarter of this, over
    drift_memory_u, with the drift settled), a correction beyond the settled drift that adds
    up to more than this is taken for a curved corridor, not drift: it is undone
    and the controller holds until the heading runs straight within this of a dominant
    direction for window_m (drift_memory_u at most); 0 = no guard (the paper as printed),
    deg."""
    drift_memory_u: float = 50.0
    """paper, the guard: the settled drift is the drift estimate averaged over this much
    progress, and the excess correction and the offset from the grid are remembered as long,
    u."""
    # --- pf ---
    heading_sigma_deg: float = 2.0
    """pf: how well a long straight run follows its corridor, deg (1 sigma)."""
    turn_sigma_deg: float = 6.0
    """pf: turn between the halves of a straight window when truly straight, deg."""
    heading_walk_deg_per_sqrt_u: float = 0.3
    """pf: random walk of the heading error, deg/sqrt(u)."""
    turn_walk_deg_per_sqrt_deg: float = 0.3
    """pf: random heading error added by turning, deg/sqrt(deg turned)."""
    drift_sigma_deg_per_u: float = 3.0
    """pf: prior 1-sigma of the drift rate, deg/u."""
    drift_walk_deg_per_u_sqrt_u: float = 0.05
    """pf: random walk of the drift rate, deg/u/sqrt(u)."""
    scale_sigma: float = 0.05
    """pf: prior 1-sigma of the turn scale error (track width, gyro scale), 1."""
    scale_walk_per_sqrt_rad: float = 0.002
    """pf: random walk of the turn scale error, 1/sqrt(rad turned)."""
    on_grid_prior: float = 0.5
    """pf: prior share of straight windows that run along the grid, 0..1."""
    evidence_min: float = 0.0
    """pf: corrections pause while the evidence for the grid (log Bayes factor of the recent
    straight runs against corridors every way, mixture_windows forgetting) is at most this:
    no fixes, and once the grid has been found, no drift or scale either."""
    mixture_windows: float = 30.0
    """pf: windows over which the shares (on grid, diagonal, straight) are learnt, 1."""
    mode_deg: float = 10.0
    """pf: particles this close to the heaviest one form the leading hypothesis, deg."""
    seed: int = 0
    """pf: seed of the filter's random numbers (runs are reproducible)."""
    fix_max_deg: float = 10.0
    """pf: largest heading correction at one epoch, deg: a grid direction is never jumped
    to, it is approached, so an ambiguous window cannot throw the heading a quarter turn."""
    wander_m: float = 0.6
    """pf: sideways wander of the path within a corridor, m: a straight run of length L
    follows its corridor to within sqrt(heading_sigma^2 + (wander/L)^2), so short runs
    (crossing a room, dodging) count for less than long ones."""

    noise_scale_min: float = 1.0
    """pf: smallest factor on the noises above (heading_sigma, wander, the walks) that a
    particle may carry; particles spread log-evenly from this to noise_scale_max, and the
    data select the scale that predicts them best (1 and 1: the noises as set), 1."""
    noise_scale_max: float = 1.0
    """pf: largest factor on the noises, 1."""
    building_change_per_run: float = 0.02
    """pf: chance per straight run that a mover in the first building has entered another,
    whose grid may be turned by any angle (a campus; 0.02: a change every fifty runs,
    about half a kilometre of corridors; from there each run is back on the first grid
    with 0.25); runs along such a grid never tell where the heading is; 0: one building
    (taking a turned building for drift is the worse mistake), 0..1."""
    other_building_drift: int = 0
    """pf: 1: runs along another building's grid also teach the drift and scale (that grid's
    turn a fourth state of each hypothesis' filter: its first run tells the turn, later ones
    how the heading moved since); 0: they teach the turn alone, and the drift and scale
    stand while the filter takes itself to be in another building. Walkers 1 (the drift
    left unchecked there walked a weaving walker's heading a quarter turn round); wheels 0:
    in csail, a building with no grid, runs that agree by chance then taught the drift
    (`robot-calibrated` 33.5 -> 46.4 deg over filter seeds; docs/methods.md, "Another
    building's turn as a state"), 0 or 1."""
    lock_window_m: float = 0.0
    """pf: the lock, which sets the output frame, waits for a straight window at least this
    long, m: the frame then comes from a chord that follows its corridor (a weaving walker's
    4-stride chords veer 3.8 deg, 6-stride ones 2.7); 0: any window. Walkers 8; wheels 0."""
    lock_frame_sigma_deg: float = 90.0
    """pf: at the lock the frame is the leading hypothesis' estimate of the start's grid
    only when its spread (1 sigma) is under this, deg; else the heading keeps the frame it
    has (its drift before the lock is then kept too). Walkers 6: a challenge walk's first
    minutes of rooms leave that estimate 7 deg off, 12 wide; wheels 90: the estimate
    whenever two sigma are under half the grid spacing (docs/methods.md, "Frame")."""

    frame_refine_ratio: float = 0.5
    """pf: once locked, the output frame (the grid's first direction at the start, in the
    input's frame) is set again from the leading hypothesis' estimate of it whenever that
    estimate's variance has fallen below this share of the variance it had when the frame
    was last set, by a step within two of that sigma; 0: the frame the lock sets is kept.
    Wheels 0.5: their drift per metre hardly changes, so later runs tell the start; a foot
    gyro 0, whose bias walks (docs/methods.md, "The frame refined, for wheels"), 0..1."""

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method: {self.method!r} is not one of {', '.join(METHODS)}")
        if self.progress_unit not in PROGRESS_UNITS:
            raise ValueError(
                f"progress_unit: {self.progress_unit!r} is not one of {', '.join(PROGRESS_UNITS)}")
        for f in fields(self):  # numbers as Python's (numpy's taken), whole ones as ints
            if f.name in ("method", "progress_unit"):
                continue
            value = getattr(self, f.name)
            try:
                number = real_number(f.name, value)
            except ValueError:
                raise ValueError(f"{f.name}: {shown(value)} is not a number") from None
            if f.name in POSITIVE and not (math.isfinite(number) and number > 0):
                raise ValueError(f"{f.name}: {shown(value)} must be a finite number > 0")
            if f.name not in ("grid_offset_deg", "dominant_directions", "evidence_min") and not (
                    math.isfinite(number) and number >= 0):
                raise ValueError(f"{f.name}: {shown(value)} must be a finite number >= 0")
            if f.name in WHOLE:
                if not (math.isfinite(number) and number == int(number)):
                    raise ValueError(f"{f.name}: {shown(value)} must be a whole number")
                object.__setattr__(self, f.name, int(number))
            else:
                object.__setattr__(self, f.name, number)
        if self.dominant_directions not in (0, 4, 8):
            raise ValueError(f"dominant_directions: {self.dominant_directions} is not 0, 4 or 8")
        offset = self.grid_offset_deg
        if not (math.isnan(offset) or abs(offset) <= 360.0):
            raise ValueError(f"grid_offset_deg: {offset!r} must be a direction, -360 to 360 "
                             "deg, or NaN (= find from the data)")
        if not math.isfinite(self.evidence_min):
            raise ValueError(f"evidence_min: {self.evidence_min!r} must be a finite number")
        for name in ("straight_ratio", "on_grid_prior", "building_change_per_run",
                     "frame_refine_ratio", "other_building_drift"):
            if getattr(self, name) > 1:
                raise ValueError(f"{name}: {getattr(self, name)} must be <= 1")
        for name, most in MAXIMA.items():
            if getattr(self, name) > most:
                raise ValueError(f"{name}: {getattr(self, name)!r} must be at most {most:g}")
        if not 0 < self.noise_scale_min <= self.noise_scale_max:
            raise ValueError(f"noise_scale_min: {self.noise_scale_min} must be > 0 and at most "
                             f"noise_scale_max ({self.noise_scale_max})")


DEFAULTS = Settings()
"""Wheel odometry: drift per metre, robots' corridor following."""

FOOT_DEFAULTS = replace(
    DEFAULTS,
    method="pf",  # better than the paper's on the simulated walkers and sets (docs/methods.md)
    progress_unit="s",
    ic_deg_per_u=0.002,  # i_c and tau: the search of docs/methods.md on the Table-3 walks
    tau_u=20.0,
    step_threshold_m=1.0,
    # the guard was measured on wheeled movers only (docs/experiments.md, 2026-12-21 (iii))
    excursion_max_deg=0.0,
    # a walker's straight runs, measured (docs/methods.md, "The chord noise of a walker"):
    # long ones follow the hallway to 0.3-0.5 deg, short ones veer as the path weaves
    # sideways by 0.3-0.4 m (gdinav-31, -33, -36; 0.05-0.08 m on -32 and the simulated walker:
    # the noise scale, 0.25 .. 2, spans both)
    heading_sigma_deg=0.5,
    turn_sigma_deg=4.0,
    wander_m=0.4,
    fix_max_deg=5.0,
    evidence_min=-2.0,
    heading_walk_deg_per_sqrt_u=0.05,
    drift_sigma_deg_per_u=0.1,
    # the paper's part, the nIMU (docs/methods.md, "The drift walk of a foot gyro"): its
    # Gauss-Markov bias of 80 deg/h over 600 s walks at 80 sqrt(2 / 600) = 4.6 deg/h/sqrt(s);
    # a current part's temperature drift over its warm-up (0.005-0.02 deg/s per deg C, 5 deg
    # C in 15 min) at 0.0008-0.003 deg/s/sqrt(s)
    drift_walk_deg_per_u_sqrt_u=0.0013,
    # a gyro's scale factor error: the nIMU's 0.5 % (the sitl preset), a current part's
    # 0.4-0.5 % (datasheets, 1 sigma); three sigma. 2 %, until 2026-12-22, let a walker who
    # keeps turning one way trade drift for scale (both grow with time): a weaving walker's
    # Table-3 walk 6 was walked a quarter turn round (docs/methods.md, "The prior on a gyro's
    # scale")
    scale_sigma=0.015,
    # a gyro's scale factor is a constant of the sensor (the default's walk is for wheels,
    # whose track width changes with slip); room searches turn hundreds of degrees, and a
    # loose walk let the scale estimate wander with every hypothesis change
    scale_walk_per_sqrt_rad=0.0005,
    # measured on the gdinav walks (reference at every stride): across 90-180 deg turns the
    # PDR heading error moves by 0.2-2 deg, 0.09 deg/sqrt(deg) rms over 11 turns; the
    # default's 0.3 is for wheels, whose spins in place slip
    turn_walk_deg_per_sqrt_deg=0.15,
    noise_scale_min=0.25,
    noise_scale_max=2.0,
    # a foot gyro's bias walks: the start's grid, once the lock has set it, is not told
    # better by later runs (the Table-3 set 1.33 -> 1.77 deg with 0.5; docs/methods.md)
    frame_refine_ratio=0.0,
    other_building_drift=1,
    # the lock on a long window, from a start-grid estimate that is known (docs/methods.md,
    # "The lock of a walker")
    lock_window_m=8.0,
    lock_frame_sigma_deg=6.0,
)
"""Foot-mounted IMU at footfall level: gyro drift per second; a
gyro turns the heading in small steps (fixes of 5 deg at most), and walkers search rooms,
so corrections hold only on clear evidence against the grid."""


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
    """Settings as the float vector the kernel reads (indices layout.P_*), SI units."""
    d = math.radians
    vector = np.array([
        METHODS.index(s.method), PROGRESS_UNITS.index(s.progress_unit), s.dominant_directions,
        d(s.grid_offset_deg), d(s.straight_turn_deg), s.straight_ratio, s.window_m,
        s.run_max_m, s.acquire_m, d(s.ic_deg_per_u), s.tau_u, s.step_threshold_m,
        d(s.excursion_max_deg), s.drift_memory_u,
        d(s.heading_sigma_deg), d(s.turn_sigma_deg), d(s.heading_walk_deg_per_sqrt_u),
        math.sqrt(d(1.0)) * s.turn_walk_deg_per_sqrt_deg, d(s.drift_sigma_deg_per_u),
        d(s.drift_walk_deg_per_u_sqrt_u), s.scale_sigma, s.scale_walk_per_sqrt_rad,
        s.on_grid_prior, s.mixture_windows, d(s.mode_deg), s.seed,
        d(s.fix_max_deg), s.wander_m, s.evidence_min, s.noise_scale_min, s.noise_scale_max,
        s.building_change_per_run, s.frame_refine_ratio, s.other_building_drift,
        s.lock_window_m, d(s.lock_frame_sigma_deg),
    ], dtype=np.float64)
    assert len(vector) == N_PARAMS, "pack() and layout.P_* disagree"
    return vector

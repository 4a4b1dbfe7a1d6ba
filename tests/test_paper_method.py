"""Method "paper" against Borenstein & Ojeda's equations, one element at a time.

Signs: headings are counter-clockwise positive, so "left of a corridor" is a positive error
e = wrap(psi - Psi_nearest) (the paper's Table 1 / Fig. 2, its sector L). The I-controller
adds to the *rate* (eq. 9), by i_c per interval times the attenuator (eqs. 7, 12), in the
direction that turns the heading back (the prose of section 2.3.2; ../shared/paper/NOTES.md
item 1): left of a corridor, I steps by -i_c.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from hde_link.core import Correction, Corrector, Interval, Settings, run_arrays, settings_for

DEG = math.pi / 180.0


def _robot(**changes: object) -> Settings:
    return replace(settings_for("robot", "paper"), grid_offset_deg=0.0, **changes)


def _straight(settings: Settings, n: int, psi0_deg: float, dpsi_deg: float = 0.0,
              length_m: float = 0.3, duration_s: float = 1.0) -> np.ndarray:
    """Outputs (n, 8) of n equal intervals from heading psi0_deg."""
    _, out, ok = run_arrays(settings, np.full(n, duration_s), np.full(n, dpsi_deg * DEG),
                            np.full(n, length_m), psi0_rad=psi0_deg * DEG)
    assert ok.all()
    return out


def _i_deg(correction: Correction) -> float:
    return math.degrees(correction.drift_rad_per_unit)


def test_left_of_a_corridor_the_rate_steps_right_by_i_c_each_interval() -> None:
    """Eq. (7) with the prose's sign: 2 deg left (CCW) of the corridor, I goes -i_c, -2 i_c,
    -3 i_c and the heading turns right; 2 deg right, +i_c; on the corridor, SIGN(0) = 0."""
    s = _robot()
    ic = s.ic_deg_per_u
    left = Corrector(s, 2 * DEG)
    steps = [left.push(Interval(k + 1, 1.0, 0.0, 0.3)) for k in range(3)]
    assert [_i_deg(c) for c in steps] == pytest.approx([-ic, -2 * ic, -3 * ic], rel=1e-12)
    assert 0.0 < steps[-1].heading_rad < steps[0].heading_rad < 2 * DEG
    right = Corrector(s, -2 * DEG).push(Interval(1, 1.0, 0.0, 0.3))
    assert _i_deg(right) == pytest.approx(ic, rel=1e-12)
    on = Corrector(s, 0.0).push(Interval(1, 1.0, 0.0, 0.3))
    assert on.drift_rad_per_unit == 0.0 and on.heading_rad == 0.0


@pytest.mark.parametrize("offset_deg", [0.5, 10.0, 40.0, -0.5, -10.0, -40.0])
def test_the_controller_is_binary_the_step_does_not_grow_with_the_error(offset_deg) -> None:
    """Eq. (7): only the sign of the error counts, not its size (section 2.3.2)."""
    s = _robot()
    c = Corrector(s, offset_deg * DEG).push(Interval(1, 1.0, 0.0, 0.3))
    assert _i_deg(c) == pytest.approx(-math.copysign(s.ic_deg_per_u, offset_deg), rel=1e-12)


@pytest.mark.parametrize("ndirs, start_deg, nearest_deg", [
    (4, 43.0, 0.0), (4, 47.0, 90.0), (4, -43.0, 0.0), (4, -47.0, -90.0),
    (8, 21.0, 0.0), (8, 24.0, 45.0), (8, -21.0, 0.0), (8, -24.0, -45.0)])
def test_the_mod_boundary_lies_halfway_between_dominant_directions(ndirs, start_deg,
                                                                   nearest_deg) -> None:
    """Eqs. (5)-(7), Delta = 360/ndirs: a heading just inside Delta/2 of a direction is
    pulled to it, just beyond to the next one; the swing about it keeps its size (NOTES
    item 4) and does not leave that direction's sector."""
    s = _robot(dominant_directions=ndirs)
    out = _straight(s, 4000, start_deg)
    first = math.degrees(out[0, 3])
    toward = math.copysign(1.0, nearest_deg - start_deg)
    assert first == pytest.approx(toward * s.ic_deg_per_u, rel=1e-12)
    late = np.degrees(out[2000:, 0])
    assert abs(late.mean() - nearest_deg) < 2.0
    assert np.abs(late - nearest_deg).max() < abs(start_deg - nearest_deg) + 0.5
    assert np.abs(late - nearest_deg).max() < 180.0 / ndirs


def test_a_steady_drift_is_taken_out_and_swings_in_the_band_i_c_predicts() -> None:
    """A drift d (deg per unit) on a straight corridor, starting on it: I learns -d (the
    accumulator estimates the disturbance, section 2.2), and the double integrator driven by
    sign(e) swings with half period 2 d / i_c intervals and amplitude
    u (d^2 / (2 i_c) + d / 2) (the sum of u (d - k i_c) while the rate is still positive).
    tau small: the filter and de-lagging (tested below) are then transparent."""
    s = _robot(tau_u=0.01)
    d, u, ic = 0.5, 0.3, s.ic_deg_per_u
    out = _straight(s, 1000, 0.0, dpsi_deg=d * u, length_m=u)
    assert math.degrees(out[-1, 1]) == pytest.approx(1000 * d * u)  # raw: 150 deg off
    heading, i_deg = np.degrees(out[200:, 0]), np.degrees(out[200:, 3])
    assert i_deg.mean() == pytest.approx(-d, rel=0.01)
    assert abs(heading.mean()) < 0.1
    assert np.abs(heading).max() == pytest.approx(u * (d * d / (2 * ic) + d / 2), rel=0.03)
    crossings = np.flatnonzero(np.diff(np.sign(heading)) != 0)
    assert np.abs(np.diff(crossings) - 2 * d / ic).max() <= 1


def test_the_gyro_drift_of_the_paper_is_followed_within_d_over_i_c_footfalls() -> None:
    """Foot settings, 1 s footfalls, the nIMU's 80 deg/h = 0.022 deg/s (NOTES items 3, 7):
    I settles at -d (within 2 i_c after 150 footfalls), and the heading stays within 2 deg
    (measured 1.69: each step of I is de-lagged too, eq. (13), a kick of (1 + tau / T)^2
    i_c T = 0.9 deg at tau = 20 s, that the controller then reads back)."""
    s = replace(settings_for("foot", "paper"), grid_offset_deg=0.0)
    d = 0.022
    out = _straight(s, 400, 0.0, dpsi_deg=d, length_m=1.4, duration_s=1.0)
    i_deg = np.degrees(out[:, 3])
    assert np.abs(i_deg[150:] + d).max() <= 2 * s.ic_deg_per_u + 1e-12
    assert np.degrees(np.abs(out[:, 0])).max() < 2.0
    assert math.degrees(out[-1, 1]) == pytest.approx(400 * d)


def test_the_attenuator_scales_the_gain_by_step_length() -> None:
    """Eq. (12): I steps by i_c |L| / theta_s for a step shorter than theta_s, by i_c for a
    longer one, and not at all for none (a robot turning in place, NOTES item 6)."""
    s = _robot()
    ic, thr = s.ic_deg_per_u, s.step_threshold_m
    for length_m, atten in ((0.1, 0.1 / thr), (0.2, 0.2 / thr), (thr, 1.0), (3.0, 1.0)):
        c = Corrector(s, 2 * DEG).push(Interval(1, 1.0, 0.0, length_m))
        assert c.attenuation == pytest.approx(atten, rel=1e-12)
        assert _i_deg(c) == pytest.approx(-ic * atten, rel=1e-12)
    c = Corrector(s, 2 * DEG).push(Interval(1, 1.0, 0.0, 0.0))
    assert c.attenuation == 0.0 and c.drift_rad_per_unit == 0.0


def test_no_correction_while_a_robot_turns_in_place() -> None:
    """A 90 deg turn in place (six 15 deg intervals of no travel) after I has built up: I is
    held and every heading change is the measured one, so the turn comes out exact."""
    s = _robot()
    corrector = Corrector(s, 2 * DEG)
    for k in range(10):
        before = corrector.push(Interval(k + 1, 1.0, 0.0, 0.3))
    assert _i_deg(before) == pytest.approx(-10 * s.ic_deg_per_u)
    turn = [corrector.push(Interval(11 + k, 1.0, 15 * DEG, 0.0)) for k in range(6)]
    assert all(c.drift_rad_per_unit == before.drift_rad_per_unit for c in turn)
    assert all(c.dpsi_rad == 15 * DEG for c in turn)
    assert turn[-1].heading_rad - before.heading_rad == pytest.approx(90 * DEG, abs=1e-12)


def test_a_walking_turn_is_not_suspended_only_short_steps_are() -> None:
    """The paper's controller has no turn detector: its only attenuator is the step size
    (section 2.4.2: all its results use that one alone). A turn in full strides keeps
    stepping I by i_c; the same turn in 0.2 m shuffles steps it by i_c L / theta_s."""
    s = replace(settings_for("foot", "paper"), grid_offset_deg=0.0)
    ic, thr = s.ic_deg_per_u, s.step_threshold_m
    for length_m, per_step in ((1.4, ic), (0.2, ic * 0.2 / thr)):
        corrector = Corrector(s, 0.0)
        steps = [corrector.push(Interval(k + 1, 1.0, 18 * DEG, length_m)) for k in range(5)]
        changes = np.abs(np.diff([0.0] + [_i_deg(c) for c in steps]))
        assert changes[1:] == pytest.approx(per_step, rel=1e-9)  # the first: on the grid


@pytest.mark.parametrize("kind", ["robot", "foot"])
def test_filter_and_de_lagging_cancel_on_the_measured_rate(kind) -> None:
    """Eqs. (11a, b) and (13a, b) are each other's inverse for any T_i: with no correction
    (i_c = 0) the output heading is the measured one, for intervals of any size."""
    s = replace(settings_for(kind, "paper"), grid_offset_deg=0.0, ic_deg_per_u=0.0)
    rng = np.random.default_rng(7)
    n = 500
    dur, length = rng.uniform(0.1, 3.0, n), rng.uniform(0.01, 2.0, n)
    _, out, ok = run_arrays(s, dur, rng.normal(0.0, 0.3, n), length, psi0_rad=0.4)
    assert ok.all()
    assert np.abs(out[:, 0] - out[:, 1]).max() < 1e-11


def test_the_correction_is_de_lagged_too() -> None:
    """Eq. (13) de-lags omega_i of eq. (10), the corrected rate: the first correction, I_1 =
    -i_c on a rate that was 0, comes out as -i_c u (1 + tau / u)^2 (both stages); once I
    is steady, the de-lagging adds nothing."""
    s = _robot()
    u, tau, ic = 0.3, s.tau_u, s.ic_deg_per_u
    first = Corrector(s, 2 * DEG).push(Interval(1, 1.0, 0.0, u))
    assert math.degrees(first.dpsi_rad) == pytest.approx(-ic * u * (1 + tau / u) ** 2,
                                                         rel=1e-12)


def test_without_a_grid_nothing_is_corrected_until_a_straight_run_defines_it() -> None:
    """The paper's start (section 4): a straight run along a corridor defines a dominant
    direction. Until then HDE is suspended, attenuation 0, the output the measured heading;
    then the grid is that run's direction."""
    s = settings_for("robot", "paper")
    out = _straight(s, 60, 30.0)
    locked = int(np.argmax(out[:, 7] == 0.0))
    assert locked > 0 and (locked + 1) * 0.3 <= s.acquire_m + 0.3
    assert (out[:locked, 4] == 0.0).all() and (out[:locked, 7] == 1.0).all()
    assert np.abs(out[:locked, 0] - out[:locked, 1]).max() < 1e-12
    corrector = Corrector(s, 30 * DEG)
    for k in range(60):
        corrector.push(Interval(k + 1, 1.0, 0.0, 0.3))
    grid = corrector.state.grid_rad
    assert grid is not None and math.degrees(grid) == pytest.approx(30.0, abs=1e-9)
    assert (out[locked:, 4] == 1.0).all()


def _transcribed(u: np.ndarray, dpsi: np.ndarray, length: np.ndarray, psi0: float, ndirs: int,
                 ic: float, tau: float, thr: float) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. (5)-(15) written out from the paper, per interval of progress u (T_i): the
    double low-pass (11a, b) of the measured rate; the step-size attenuator (12); the
    binary I-controller (7) on the error to the nearest direction (the prose, NOTES item 1),
    taken from psi_{i-1} of eq. (10), the heading of eq. (14); de-lagging (13a, b) of
    omega_i; psi_i = psi_{i-1} + omega_d T_i (14, NOTES item 2).
    No progress: the measured change passes (nothing to filter or attenuate)."""
    period = 2 * math.pi / ndirs
    w1 = w2 = drift = om_prev = oms_prev = 0.0
    psi = psi0
    heading, rate = [], []
    for t, dp, length_m in zip(u, dpsi, length, strict=True):
        if t <= 1e-9:
            psi += dp
        else:
            w1 = (dp / t * t + tau * w1) / (t + tau)
            w2 = (w1 * t + tau * w2) / (t + tau)
            atten = 1.0 if length_m >= thr else length_m / thr
            e = psi - period * math.floor(psi / period + 0.5)
            drift -= (1.0 if e > 0 else -1.0 if e < 0 else 0.0) * ic * atten
            om = w2 + drift
            oms = om + tau / t * (om - om_prev)
            omd = oms + tau / t * (oms - oms_prev)
            om_prev, oms_prev = om, oms
            psi += omd * t
        heading.append(psi)
        rate.append(drift)
    return np.array(heading), np.array(rate)


@pytest.mark.parametrize("kind", ["robot", "foot"])
@pytest.mark.parametrize("ndirs", [4, 8])
def test_the_kernel_follows_the_papers_equations_written_out(kind, ndirs) -> None:
    """Random intervals (variable T_i, standing still, turns, noise, drift): the core's
    output heading and I are the transcription's (to float rounding)."""
    s = replace(settings_for(kind, "paper"), grid_offset_deg=0.0, dominant_directions=ndirs,
                ic_deg_per_u=0.05, excursion_max_deg=0.0)  # the guard is not the paper's
    rng = np.random.default_rng(ndirs)
    n = 1500
    dur, length = rng.uniform(0.5, 1.5, n), rng.uniform(0.0, 1.6, n)
    length[rng.random(n) < 0.1] = 0.0
    dpsi = rng.normal(0.0, 3 * DEG, n) + 0.03 * DEG
    dpsi[rng.random(n) < 0.02] += 90 * DEG
    _, out, ok = run_arrays(s, dur, dpsi, length, psi0_rad=5 * DEG)
    assert ok.all()
    u = dur if s.progress_unit == "s" else length
    heading, rate = _transcribed(u, dpsi, length, 5 * DEG, ndirs, math.radians(s.ic_deg_per_u),
                                 s.tau_u, s.step_threshold_m)
    assert np.abs(out[:, 0] - heading).max() < 1e-10
    assert np.abs(out[:, 3] - rate).max() < 1e-12


CURVE_N = int(round(0.5 * math.pi * 60.0 / 0.3))  # intervals of 0.3 m round a 60 m radius
LAP_N = 206  # intervals of one side of the square: 60 m straight, 6 turning


def _loop_then_curve(drift_deg_per_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A robot's intervals: twice round a 60 m square on the grid (0.3 m each, corners
    turned in place in 15-degree intervals), then a 90-degree curve of 60 m radius (94 m,
    0.95 deg/m) and 60 m straight on; the odometry drifts by drift_deg_per_m.
    Returns (measured heading change, travel, true heading after each interval)."""
    leg, corner = np.zeros(200), np.full(6, 15 * DEG)
    true_dpsi = np.concatenate([*([leg, corner] * 8), np.full(CURVE_N, 0.5 * math.pi / CURVE_N),
                                leg])
    length_m = np.full(len(true_dpsi), 0.3)
    for k in range(8):
        length_m[k * LAP_N + len(leg):(k + 1) * LAP_N] = 0.0  # turning in place
    measured = true_dpsi + math.radians(drift_deg_per_m) * length_m
    return measured, length_m, np.cumsum(true_dpsi)


@pytest.mark.parametrize("drift_deg_per_m", [0.0, 0.3, -0.3])
def test_a_curved_corridor_is_not_taken_for_drift_once_the_grid_is_followed(
        drift_deg_per_m) -> None:
    """The guard (excursion_max_deg): after two rounds along the grid, the controller takes
    a long curve for drift and starts to hold the heading on the grid line; past the bound
    that is undone, and the heading comes out of the curve on the next corridor's line.
    (The error runs past the bound before the undo: the excess is of the drift's
    integral, and the curve turns the heading on meanwhile.) The paper as printed (no
    guard) slips a quarter turn; before the curve the guard changes nothing."""
    measured, length_m, truth = _loop_then_curve(drift_deg_per_m)
    errors, held = {}, {}
    for bound in (10.0, 0.0):
        s = replace(settings_for("robot", "paper"), excursion_max_deg=bound)
        _, out, ok = run_arrays(s, np.ones(len(measured)), measured, length_m)
        assert ok.all()
        errors[bound] = np.degrees(np.angle(np.exp(1j * (out[:, 0] - truth))))
        held[bound] = out[:, 7] == 1.0  # the suspended flag
        assert not (held[bound] & (out[:, 6] == 1.0)).any()  # never compliant as well
    guarded, printed = errors[10.0], errors[0.0]
    curve_start = 8 * LAP_N
    lock = int(np.argmin(held[10.0]))  # suspended until the first run defines the grid
    assert held[10.0][curve_start:].any() and not held[10.0][lock:curve_start].any()
    assert not held[0.0][lock:].any()
    assert np.abs(guarded[curve_start:]).max() < 20.0
    # the undo is one step, not a kick through the de-lagging (eq. 13) and back
    assert np.abs(np.diff(guarded[curve_start:])).max() < 20.0
    assert abs(guarded[-1]) < 3.0
    assert abs(printed[-1]) > 60.0
    assert np.array_equal(guarded[:curve_start], printed[:curve_start])


def test_the_guard_arms_on_a_base_that_weaves_in_its_lane():
    """`curved_robot` seed 15 (a loop whose fourth quarter is a 60 m radius curve), the base
    wandering in its lane as real ones do: its heading weaves 2-4 deg off the corridor at
    any moment, which kept the guard from ever arming (121 deg of mean error, a quarter turn
    slipped on every pass). Judged on its straight windows' chords, the heading is seen to
    follow the grid, the guard arms and the curve no longer passes for drift."""
    from hde_link.sitl.evaluate import evaluate_robots

    res = evaluate_robots(seeds=(15,), scenario="curved_robot", methods=("none", "paper"))
    robot = res["robots"][0]
    assert robot["none"]["heading_err_deg"] > 50.0  # the odometry drifts
    assert robot["paper"]["heading_err_deg"] < 10.0, robot

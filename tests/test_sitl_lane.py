"""The simulated wheeled bases wander within their lane as the real robots' references do."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
from hde_link.sitl.behaviour import Leg
from hde_link.sitl.robot import WANDER_MARGIN_M, Drive, drive
from hde_link.sitl.scenario import load_scenario
from hde_link.sitl.simulation import simulate

#: 3 laps of a 20 m square of 2.2 m corridors, left about
_SQUARE = [(0.0, 0.0), (20.0, 0.0), (20.0, 20.0), (0.0, 20.0)] * 3 + [(0.0, 0.0)]


def _square(rng: np.random.Generator | None):
    return drive([Leg("walk", _SQUARE, [2.2] * (len(_SQUARE) - 1))], Drive(), 20.0, rng=rng)


def test_a_base_wanders_within_its_lane_and_turns_on_the_plans_corners():
    m = _square(np.random.default_rng(4))
    # sideways of the square's sides: the distance to the nearest side's line
    lateral = np.minimum(np.minimum(np.abs(m.y_m), np.abs(m.y_m - 20.0)),
                         np.minimum(np.abs(m.x_m), np.abs(m.x_m - 20.0)))
    assert lateral.max() <= 1.1 - WANDER_MARGIN_M + 1e-3  # never nearer the wall than that
    assert lateral.max() > 0.1  # it does wander
    spins = np.flatnonzero((m.v_m_s == 0) & (m.w_rad_s != 0))  # turns on the spot
    for k in spins:
        assert min(math.dist((m.x_m[k], m.y_m[k]), c) for c in _SQUARE) < 0.01
    # 11 quarter turns (the first side needs none), each run ending along its line
    assert abs(m.theta_rad[-1] - m.theta_rad[0] - 11 * 0.5 * math.pi) < 1e-9
    line = _square(None)  # no generator: on the plan's line, as before
    assert np.abs(np.minimum(np.abs(line.y_m), np.abs(line.y_m - 20.0))[:10]).max() < 1e-9


def _chord_mad_deg(x_m: np.ndarray, y_m: np.ndarray, window_m: float,
                   grid_rad: float) -> float:
    """Robust spread (1.4826 MAD, deg) of the chords of the track's straight windows of
    `window_m` (chord at least 0.97 of it, halves within 12 deg) off the nearest axis of
    the grid, those within 15 deg of one (the others are no corridor runs)."""
    d = np.hypot(np.diff(x_m), np.diff(y_m))
    keep = np.concatenate([[True], d > 1e-6])
    s = np.concatenate([[0.0], np.cumsum(d)])[keep]
    g = np.arange(0.0, s[-1], 0.1)
    x, y = np.interp(g, s, x_m[keep]), np.interp(g, s, y_m[keep])
    n = round(window_m / 0.1)
    i = np.arange(0, len(g) - n, max(1, n // 4))
    cx, cy = x[i + n] - x[i], y[i + n] - y[i]
    h1 = np.arctan2(y[i + n // 2] - y[i], x[i + n // 2] - x[i])
    h2 = np.arctan2(y[i + n] - y[i + n // 2], x[i + n] - x[i + n // 2])
    ok = (np.hypot(cx, cy) >= 0.97 * window_m) & (
        np.abs(np.remainder(h2 - h1 + math.pi, math.tau) - math.pi) < math.radians(12))
    quarter = 0.5 * math.pi
    r = np.degrees(np.remainder(np.arctan2(cy, cx)[ok] - grid_rad + quarter / 2, quarter)
                   - quarter / 2)
    r = r[np.abs(r) < 15.0]
    return float(1.4826 * np.median(np.abs(r)))


def test_the_simulated_robots_straight_windows_veer_as_the_aces_robots_do(data_dir):
    """The aces reference (gmapping poses of a robot in an orthogonal building): its 4 m
    and 12 m straight windows run 2.3 and 1.4 deg off the corridors (robust spread); the
    simulated office robot's within a factor 1.5 of that, where on the plan's line they
    ran 0.0."""
    ref = np.loadtxt(data_dir / "robot" / "aces.reference.csv", delimiter=",", skiprows=1)
    grid = -math.radians(1.1)  # aces' corridors in its reference's frame (their mean)
    real = [_chord_mad_deg(ref[:, 1], ref[:, 2], L, grid) for L in (4.0, 12.0)]
    assert 1.8 < real[0] < 2.8 and 1.0 < real[1] < 1.8  # as docs/sitl.md gives them
    sim = []
    for seed in (6, 7):
        sc = load_scenario("office_robot")
        m = simulate(replace(sc, seed=seed, duration_s=1200.0)).motion
        assert m is not None
        sim.append([_chord_mad_deg(m.x_m, m.y_m, L, 0.0) for L in (4.0, 12.0)])
    for got, want in zip(np.mean(sim, axis=0), real, strict=True):
        assert want / 1.5 < got < want * 1.5


def test_a_calibrated_bases_frame_set_from_a_veering_first_run_is_refined_by_later_runs(
        tmp_path):
    """Perfect odometry, the base wandering in its lane: on seeds 12 and 18 the first
    straight run (10 m) veers enough that the lock sets the frame 5 deg off the true grid.
    Later runs tell the start better (a calibrated base's drift per metre hardly changes),
    and the frame follows them (`frame_refine_ratio`, 0.5 for wheels): the heading's error
    over 20 minutes falls to a fraction of what keeping the lock's frame leaves."""
    from hde_link.sitl.evaluate import evaluate_robots

    profile = Path(__file__).parents[1] / "profiles" / "robot-calibrated.toml"
    kept = tmp_path / "kept.toml"
    kept.write_text(profile.read_text() + "frame_refine_ratio = 0.0\n")
    errs = {}
    for name, prof in (("refined", str(profile)), ("kept", str(kept))):
        res = evaluate_robots(seeds=(12, 18), scenario="office_robot_ideal", methods=("pf",),
                              duration_s=1200.0, profile=prof)
        errs[name] = [r["pf"]["heading_err_deg"] for r in res["robots"]]
    assert max(errs["refined"]) < 1.2 < 1.8 < min(errs["kept"]), errs

"""On the recorded data, the default method does what a user would check first."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from hde_link.core import settings_for
from hde_link.eval_foot import evaluate_walks, hde_corrector, identity
from hde_link.eval_robot import evaluate_dir, score
from hde_link.io.carmen import OdomLog, read_carmen, read_reference
from hde_link.io.paths import recorded_data_dir
from hde_link.replay import Track, replay_poses


@pytest.fixture(scope="module")
def robot_rows(request: pytest.FixtureRequest) -> dict[str, dict]:
    data = recorded_data_dir() / "robot"
    if not data.is_dir():
        pytest.skip(f"recorded data not found at {data}")
    return {r["log"]: r for r in evaluate_dir(data, settings_for("robot"))}


def test_robot_raw_scores_are_the_issues_measured_figures(robot_rows):
    """The score's rule (reference turned onto each track by the median heading offset over
    the first 50 m, errors after 20 m) gives raw odometry the figures issue 2 lists as
    measured (24.2, 88.3, 90.2, 52.2); the rigid fit of the positions used before gave csail
    43.5 and fhw 90.8, so the test tells the two rules apart."""
    raw = {name: round(r["raw_heading_deg"], 1) for name, r in robot_rows.items()}
    assert raw == {"aces": 24.2, "intel": 88.3, "fhw": 90.2, "csail": 52.2}
    # and raw position error, % of distance, as the README's table gives it
    pos = {name: round(r["raw_position_pct"], 1) for name, r in robot_rows.items()}
    assert pos == {"aces": 4.9, "intel": 8.4, "fhw": 11.8, "csail": 10.9}


def test_robot_heading_improves_where_the_building_is_a_grid(robot_rows):
    aces, fhw = robot_rows["aces"], robot_rows["fhw"]
    assert aces["hde_heading_deg"] < 0.25 * aces["raw_heading_deg"]
    assert fhw["hde_heading_deg"] < 0.3 * fhw["raw_heading_deg"]
    for r in (aces, fhw):  # position error falls with heading error
        assert r["hde_position_pct"] < 0.6 * r["raw_position_pct"]


def test_robot_heading_is_no_worse_by_the_score_where_the_building_is_not_a_grid(robot_rows):
    """Issue 2's target for csail, by its score, with the robot default (the paper's
    method). After the first 50 m alone both methods are worse than raw there (paper 27.2,
    pf 30.0 against 19.1 deg, the README's known limit): not asserted either way."""
    csail = robot_rows["csail"]
    assert csail["hde_heading_deg"] <= csail["raw_heading_deg"]
    assert csail["hde_position_pct"] <= csail["raw_position_pct"]


def test_the_guard_leaves_the_robot_logs_alone(robot_rows):
    """The paper method's guard against curves (excursion_max_deg) arms only once the
    heading has followed the grid closely for drift_memory_u; on these logs it never does,
    so their tracks are the paper's as printed, bit for bit. (Armed on the drift's calm
    alone, the rest as it is, it stopped excursions fhw's unsteady drift needs: 12.5 ->
    44.2 deg.)"""
    data = recorded_data_dir() / "robot"
    for name in robot_rows:
        log = read_carmen(data / f"{name}.odom.log")
        tracks = [replay_poses(log, replace(settings_for("robot", "paper"),
                                            excursion_max_deg=bound),
                               interval_m=0.3, interval_deg=15.0, progress=None,
                               records="ODOM line(s)") for bound in (10.0, 0.0)]
        assert np.array_equal(tracks[0].heading_rad, tracks[1].heading_rad), name


@pytest.fixture(scope="module")
def foot_rows() -> tuple[dict[str, dict], dict[str, dict]]:
    walks = recorded_data_dir() / "foot"
    if not walks.is_dir():
        pytest.skip(f"recorded data not found at {walks}")
    return ({r["walk"]: r for r in evaluate_walks(walks, identity)},
            {r["walk"]: r for r in evaluate_walks(walks, hde_corrector())})


def test_foot_walks_meet_the_xio_makers_figures_and_stay_near_the_pdr(foot_rows):
    pdr, hde = foot_rows
    # the makers of the xio data report 82 mm and 421 mm with their own tracker
    assert hde["xio-short"]["final_error_m"] < 0.082
    assert hde["xio-long"]["final_error_m"] < 0.421
    for name in ("gdinav-20", "gdinav-31", "gdinav-32", "xio-short", "xio-long"):
        assert hde[name]["final_error_pct"] <= pdr[name]["final_error_pct"] + 0.1, name


@pytest.mark.xfail(strict=True, reason=(
    "gdinav-33 and -36: with the start's gyro bias right (2026-12-21) their PDR alone ends "
    "0.44 and 0.06 % off, and pf's fixes, on runs that weave along the hallway and "
    "towards a grid frame set from such runs, end them 0.89 and 0.91 % off (README Results)"))
def test_hde_is_no_worse_than_the_pdr_alone_on_any_recorded_walk(foot_rows):
    pdr, hde = foot_rows
    for name, row in hde.items():
        assert row["final_error_pct"] <= pdr[name]["final_error_pct"] + 0.1, name


def _turned(log: OdomLog, turn_rad: float, mirrored: bool) -> OdomLog:
    """The log as a robot in the same building turned by `turn_rad` (and mirrored: y and
    the heading negated first) would have recorded it."""
    sign = -1.0 if mirrored else 1.0
    c, s = math.cos(turn_rad), math.sin(turn_rad)
    at = log.restart_from.copy()
    x, y = np.array([log.x_m, at[:, 0]]), sign * np.array([log.y_m, at[:, 1]])
    at[:, 0], at[:, 1] = c * x[1] - s * y[1], s * x[1] + c * y[1]
    at[:, 2] = sign * at[:, 2] + turn_rad
    return replace(log, x_m=c * x[0] - s * y[0], y_m=s * x[0] + c * y[0],
                   theta_rad=sign * log.theta_rad + turn_rad, restart_from=at)


@pytest.mark.parametrize("method", ["paper", "pf"])
@pytest.mark.parametrize("name", ["aces", "csail"])
def test_a_building_turned_or_mirrored_in_the_odometry_frame_is_corrected_alike(
        name: str, method: str):
    """Where the building lies in the odometry's frame (the start heading) and which way
    the robot counts turns are not the corrector's to know: a quarter turn gives the same
    track turned, to rounding, and any other angle or a mirror image scores as well (the
    sweep over 0..330 deg and mirrors with pf: aces 3.7-3.9, csail 31.4-39.4 deg against
    raw 52.2; docs/experiments.md, nineteenth session). Both methods: the robot default,
    the paper's, and pf."""
    data = recorded_data_dir() / "robot"
    if not data.is_dir():
        pytest.skip(f"recorded data not found at {data}")
    log, ref = read_carmen(data / f"{name}.odom.log"), read_reference(
        data / f"{name}.reference.csv")
    settings = settings_for("robot", method)

    def replayed(turn_deg: float, mirrored: bool) -> Track:
        return replay_poses(_turned(log, math.radians(turn_deg), mirrored), settings,
                            interval_m=0.3, interval_deg=15.0, progress=None,
                            records="ODOM line(s)")

    base, quarter = replayed(0.0, False), replayed(90.0, False)
    assert np.abs(quarter.heading_rad - base.heading_rad - math.pi / 2).max() < 1e-9
    assert np.abs(quarter.x_m + base.y_m).max() < 1e-6
    raw = score(base, ref)["raw_heading_deg"]
    for turn_deg, mirrored in ((37.0, False), (37.0, True), (0.0, True)):
        scored = score(replayed(turn_deg, mirrored),
                       {**ref, "y_m": -ref["y_m"], "theta_rad": -ref["theta_rad"]}
                       if mirrored else ref)
        assert scored["raw_heading_deg"] == pytest.approx(raw, abs=1e-6)
        limit = 4.5 if name == "aces" else raw  # aces's grid; csail no worse than raw
        assert scored["hde_heading_deg"] < limit, (turn_deg, mirrored, scored)

"""On the recorded data, the default method does what a user would check first."""

from __future__ import annotations

import pytest

from hde_link.core import settings_for
from hde_link.eval_foot import evaluate_walks, hde_corrector, identity
from hde_link.eval_robot import evaluate_dir
from hde_link.io.paths import recorded_data_dir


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


def test_robot_heading_improves_where_the_building_is_a_grid(robot_rows):
    aces, fhw = robot_rows["aces"], robot_rows["fhw"]
    assert aces["hde_heading_deg"] < 0.25 * aces["raw_heading_deg"]
    assert fhw["hde_heading_deg"] < 0.3 * fhw["raw_heading_deg"]
    for r in (aces, fhw):  # position error falls with heading error
        assert r["hde_position_pct"] < 0.6 * r["raw_position_pct"]


def test_robot_heading_is_no_worse_by_the_score_where_the_building_is_not_a_grid(robot_rows):
    """Issue 2's target for csail, by its score. After the first 50 m alone pf is worse
    than raw there (30.0 against 19.1 deg, the README's known limit): not asserted either
    way."""
    csail = robot_rows["csail"]
    assert csail["hde_heading_deg"] <= csail["raw_heading_deg"]
    assert csail["hde_position_pct"] <= csail["raw_position_pct"]


def test_foot_walks_keep_or_gain_accuracy(data_dir):
    walks = data_dir / "foot"
    pdr = {r["walk"]: r for r in evaluate_walks(walks, identity)}
    hde = {r["walk"]: r for r in evaluate_walks(walks, hde_corrector())}
    # the makers of the xio data report 82 mm and 421 mm with their own tracker
    assert hde["xio-short"]["final_error_m"] < 0.082
    assert hde["xio-long"]["final_error_m"] < 0.421
    # gdinav-33's short standstill leaves a gyro bias: HDE removes the heading drift
    assert hde["gdinav-33"]["final_error_pct"] < 0.5 * pdr["gdinav-33"]["final_error_pct"]
    for name, row in hde.items():
        assert row["final_error_pct"] <= pdr[name]["final_error_pct"] + 0.1, name

"""The late-start oracle of `hde-link eval robot --oracle-after-m`: a perfect corrector that
takes over after N metres, on a synthetic log with known drift (no data files needed)."""

from __future__ import annotations

import numpy as np
import pytest

from hde_link.angles import wrap_rad_array
from hde_link.eval_robot import oracle_after, score
from hde_link.replay import Track


def _drifting_square(drift_deg_per_m: float) -> tuple[Track, dict[str, np.ndarray]]:
    """A robot driving 0.1 m steps round a 10 m square six times (240 m), its odometry
    heading drifting by drift_deg_per_m; the reference is the true pose at every row."""
    steps = 2400
    true_turn = np.where(np.arange(steps) % 100 == 99, np.pi / 2, 0.0)
    true_h = np.concatenate([[0.0], np.cumsum(true_turn)])[:-1]
    raw_h = true_h + np.radians(drift_deg_per_m) * 0.1 * np.arange(steps)
    def path(h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # along the mid-step heading
        mid = 0.5 * (h[1:] + h[:-1])
        return (np.concatenate([[0.0], np.cumsum(0.1 * np.cos(mid))]),
                np.concatenate([[0.0], np.cumsum(0.1 * np.sin(mid))]))
    rx, ry = path(raw_h)
    tx, ty = path(true_h)
    idx = np.arange(steps)
    track = Track(idx, idx * 0.2, raw_h.copy(), raw_h, rx.copy(), ry.copy(), rx, ry)
    ref = {"odom_index": idx, "x_m": tx, "y_m": ty, "theta_rad": true_h}
    return track, ref


def test_a_perfect_corrector_from_the_start_scores_zero_and_after_the_end_scores_raw():
    track, ref = _drifting_square(0.5)
    raw = score(track, ref)["raw_heading_deg"]
    assert raw > 20.0
    assert score(oracle_after(track, ref, 0.0), ref)["hde_heading_deg"] < 0.1
    assert score(oracle_after(track, ref, 1e6), ref)["hde_heading_deg"] == raw


def test_reference_poses_at_odom_lines_the_track_does_not_have_are_left_out():
    """A reference pose at an ODOM line missing from the track (skipped, or past its end)
    is not matched to a neighbouring row: the oracle from the start is the true heading at
    every row (matched to the track's last row, the poses past its end, a corner later, put
    that row a quarter turn off)."""
    track, ref = _drifting_square(0.5)
    have = (track.index < 550) | (track.index >= 650)  # a gap across a corner (line 599)
    have[-100:] = False  # and the last 10 m, across the corner at line 2299
    gappy = Track(*(getattr(track, f)[have] for f in ("index", "t_s", "heading_rad",
                                                      "raw_heading_rad", "x_m", "y_m",
                                                      "raw_x_m", "raw_y_m")))
    oracle = oracle_after(gappy, ref, 0.0)
    err = wrap_rad_array(oracle.heading_rad - ref["theta_rad"][gappy.index])
    assert np.degrees(np.abs(err)).max() < 1e-6
    assert score(oracle, ref)["hde_heading_deg"] < 1e-6


def test_the_frame_follows_most_of_the_first_50_m_not_a_slip_in_it():
    """The reference is turned onto a track by the median heading offset over its first
    50 m: a track right on most of that stretch and a quarter turn off on the rest (a slip
    within it, undone) is right from 20 m on, and scores zero."""
    track, ref = _drifting_square(0.0)
    heading = track.raw_heading_rad.copy()
    heading[50:150] += np.pi / 2  # 5 m .. 15 m of the first 50 m
    slipped = Track(track.index, track.t_s, heading, track.raw_heading_rad, track.x_m,
                    track.y_m, track.raw_x_m, track.raw_y_m)
    assert score(slipped, ref)["hde_heading_deg"] < 1e-6
    heading[50:400] += 0.1  # from 5 m to 40 m, most of the first 50 m: it sets the frame
    assert score(slipped, ref)["hde_heading_deg"] > 5.0


def test_the_late_score_judges_the_heading_after_50_m_in_its_own_best_frame():
    """A track right over its first 50 m and a constant 30 deg off after them scores about
    30 deg by the start's frame and 0 after 50 m (`*_heading_deg_late`); raw odometry that
    drifts scores more than 0 there too. A log not longer than 50 m has no late figure."""
    track, ref = _drifting_square(0.5)
    heading = ref["theta_rad"].copy()
    heading[500:] += np.radians(30.0)  # from 50 m on
    off = Track(track.index, track.t_s, heading, track.raw_heading_rad, track.x_m,
                track.y_m, track.raw_x_m, track.raw_y_m)
    scored = score(off, ref)
    assert 25.0 < scored["hde_heading_deg"] < 30.0
    assert scored["hde_heading_deg_late"] < 1e-6
    assert scored["raw_heading_deg_late"] > 5.0
    short = {k: v[:450] for k, v in ref.items()}  # 45 m
    assert np.isnan(score(off, short)["hde_heading_deg_late"])


def test_a_perfect_corrector_in_raw_frame_is_charged_with_raws_drift_over_the_first_50_m():
    track, ref = _drifting_square(0.5)
    perfect = score(oracle_after(track, ref, 0.0), ref)
    # raw's frame is turned by its median drift over the first 50 m (0.5 deg/m * ~25 m)
    assert perfect["hde_heading_deg"] < 0.1
    assert 10.0 < perfect["hde_heading_deg_raw_frame"] < 15.0


def test_taking_over_late_costs_more_the_faster_the_drift():
    slow, ref = _drifting_square(0.5)
    fast, ref_fast = _drifting_square(3.0)
    late = [score(oracle_after(t, r, 30.0), r)["hde_heading_deg"]
            for t, r in ((slow, ref), (fast, ref_fast))]
    assert 0.5 < late[0] < late[1]


def test_the_command_rejects_negative_numbers(tmp_path, capsys):
    """With a log and its reference beside it (which the command scores: exit 0), a negative
    distance or seed count is refused by the option itself, before any log is read."""
    from test_cli import _log_with_reference

    from hde_link.cli import main

    folder = _log_with_reference(tmp_path)
    assert main(["eval", "robot", str(folder), "--oracle-after-m", "10"]) == 0
    assert "run " in capsys.readouterr().out  # the log's row
    for bad, message in ((["--oracle-after-m", "-3"],
                          "argument --oracle-after-m: must be a distance >= 0 m, got '-3'"),
                         (["--oracle-after-m", "10", "-3"],
                          "argument --oracle-after-m: must be a distance >= 0 m, got '-3'"),
                         (["--filter-seeds", "-1"],
                          "argument --filter-seeds: must be a whole number >= 1, got '-1'")):
        assert main(["eval", "robot", str(folder), *bad]) == 2, bad
        captured = capsys.readouterr()
        assert message in captured.err and "usage:" in captured.err, bad
        assert captured.out == "", bad  # nothing scored


def test_the_command_rejects_a_folder_without_logs(tmp_path, capsys):
    from hde_link.cli import main

    assert main(["eval", "robot", str(tmp_path), "--oracle-after-m", "10"]) == 2
    assert f"{tmp_path}: no NAME.odom.log with a NAME.reference.csv" in capsys.readouterr().err


def test_a_reference_that_does_not_fit_the_log_is_refused_not_scored_as_nan():
    """A reference for another log (no pose at the log's ODOM lines) or a log shorter than
    the 20 m that are not scored: an error, not a table of NaN."""
    track, ref = _drifting_square(0.5)
    other = {**ref, "odom_index": ref["odom_index"] + 10_000}
    with pytest.raises(ValueError, match=r"0 of 2400 reference poses are at ODOM lines"):
        score(track, other)
    short = {k: v[:150] for k, v in ref.items()}  # 15 m
    with pytest.raises(ValueError, match=r"0 after 20 m"):
        score(track, short)


@pytest.mark.parametrize("extra", [["--method", "paper"], ["--profile", "segway"],
                                   ["--filter-seeds", "3"]])
def test_the_oracle_refuses_options_it_would_ignore(tmp_path, capsys, extra):
    from hde_link.cli import main

    assert main(["eval", "robot", str(tmp_path), "--oracle-after-m", "10", *extra]) == 2
    err = capsys.readouterr().err
    assert f"error: --oracle-after-m: not with {extra[0]}" in err and "usage:" in err

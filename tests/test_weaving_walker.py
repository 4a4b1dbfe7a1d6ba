"""A walker who weaves within the hallway, as three of the four gdinav walkers do."""

from __future__ import annotations

from hde_link.sitl.evaluate import evaluate_sim_walks, table3_scenarios


def test_a_weaving_walker_keeps_the_heading_on_a_long_walk():
    """Table-3 walk 6 (52 minutes, nIMU-like gyro) with the walker weaving 0.15 m a
    footfall (`gait.wander_m`, three times the default: its two-stride chords then veer as
    the weaving gdinav walkers' do). With a 2 % prior on the gyro's scale the filter traded
    the drift for a scale error (-5 %, the drift +200 deg/h against the gyro's -96) and the
    heading was walked a quarter turn round (54 deg on average); with the scale prior at
    three sigma of the part's own (1.5 %) it holds."""
    walk = dict(table3_scenarios()[5], gait={"wander_m": 0.15})
    res = evaluate_sim_walks([walk], methods=("none", "pf"))
    w = res["walks"][0]
    assert w["none"]["heading_err_deg"] > 15.0  # the gyro drifts
    assert w["pf"]["heading_err_deg"] < 4.0, w


def test_a_weaving_walker_taken_for_another_building_keeps_learning_the_drift():
    """The same walk with the walker weaving 0.2 m a footfall (its two- and four-stride
    chords then veer 5.7 and 4.1 deg, as the weaving gdinav walkers' 5.5 and 3.8). From
    minute 20 on the leading hypothesis explained its runs as another building's, and
    while another building's runs taught that building's turn alone, its drift and scale
    stayed where they were (+150 deg/h, -4.5 %; the raw heading drifted -80 deg/h): the heading
    was walked a quarter turn round (54 deg on average, twice the PDR alone). With that
    building's turn a state of the filter, its runs teach the drift as well."""
    walk = dict(table3_scenarios()[5], gait={"wander_m": 0.2})
    res = evaluate_sim_walks([walk], methods=("none", "pf"))
    w = res["walks"][0]
    assert w["none"]["heading_err_deg"] > 20.0
    assert w["pf"]["heading_err_deg"] < 6.0, w


def test_a_weaving_walkers_frame_comes_from_a_long_window():
    """Table-3 walk 2 (a challenge walk) with the walker weaving 0.2 m a footfall: the lock
    came at its first straight window, half a minute in and 4.4 m long, which the walker
    crossed 11 deg off the hallway, and the frame it set was kept (9.5 deg on average). The
    lock now waits for a window of 8 m (`lock_window_m`), whose chord follows the hallway."""
    walk = dict(table3_scenarios()[1], gait={"wander_m": 0.2})
    res = evaluate_sim_walks([walk], methods=("none", "pf"))
    w = res["walks"][0]
    assert w["none"]["heading_err_deg"] > 20.0
    assert w["pf"]["heading_err_deg"] < 7.0, w

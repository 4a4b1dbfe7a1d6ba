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

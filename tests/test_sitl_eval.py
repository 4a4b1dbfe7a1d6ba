"""The Table-3-like evaluation: shape of the JSON, sizes of the uncorrected errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hde_link.sitl.evaluate import (
    corrected_headings,
    evaluate_robots,
    evaluate_seeds,
    evaluate_sim_walks,
    format_robots,
    format_table,
    main_eval,
    table3_scenarios,
)


def test_table3_set_has_the_paper_shape():
    sc = table3_scenarios()
    assert len(sc) == 8 and sum(s["behaviour"] == "challenge" for s in sc) == 4
    assert abs(sum(s["duration_s"] for s in sc) / 8 / 60 - 36.0) < 0.1


def test_table3_set_pdr_errors_are_of_the_papers_size_and_hde_removes_them(tmp_path):
    """nIMU-like gyro, 8 walks: PDR-only heading error ~33 deg, return error ~140 m (paper);
    with HDE the paper's own walks came to 2.1 deg and 0.34 %."""
    out = tmp_path / "eval.json"
    assert main_eval(["--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert len(res["walks"]) == 8
    for w in res["walks"]:
        assert {"name", "minutes", "distance_m", "none"} <= set(w)
        assert {"heading_err_deg", "rpe_m"} <= set(w["none"])
    avg = res["average"]
    assert 1800 < avg["distance_m"] < 2600 and 34 < avg["minutes"] < 38
    assert 20 < avg["none"]["heading_err_deg"] < 50
    assert 70 < avg["none"]["rpe_m"] < 220
    for m in res["methods"]:
        assert set(avg[m]) >= {"heading_err_deg", "rpe_m"}
        # the average return error in % is of the average distance, as the paper's is
        assert avg[m]["rpe_pct"] == pytest.approx(100 * avg[m]["rpe_m"] / avg["distance_m"],
                                                  abs=1e-3)
    # measured 2026-12-21: paper 9.7 deg (its oscillation, docs/methods.md), pf 1.42 deg and
    # 0.217 %: pf must stay better than the paper's own figures for its walks
    assert avg["paper"]["heading_err_deg"] < 0.5 * avg["none"]["heading_err_deg"]
    assert avg["pf"]["heading_err_deg"] < 2.1 and avg["pf"]["rpe_pct"] < 0.34


def test_ideal_gyro_gives_no_error_without_correction():
    res = evaluate_sim_walks(table3_scenarios("ideal")[4:5], ("none",))
    assert res["average"]["none"]["heading_err_deg"] < 1e-6


def test_pf_costs_a_perfect_pdr_at_most_a_degree_or_so():
    """An exact PDR heading (ideal gyro) on the eight Table-3-like walks: what pf adds is
    its own noise (fixes on the runs' wander, the frame found from the first runs), about
    0.9 deg on average (2.5 on the walk whose first runs are in rooms); it must stay that
    small, and the return error far below the paper's 0.34 %."""
    res = evaluate_sim_walks(table3_scenarios("ideal"), ("pf",))
    assert res["average"]["pf"]["heading_err_deg"] < 1.5
    for w in res["walks"]:
        assert w["pf"]["heading_err_deg"] < 4.0, w["name"]
        assert w["pf"]["rpe_pct"] < 0.5, w["name"]


def test_a_walkers_heading_stays_bounded_for_a_working_day():
    """The paper's claim, walks of unlimited duration: eight hours of corridor walking with
    the nIMU-like gyro at footfall level. Without HDE the heading is lost (its error in the
    last hour averages far above 45 deg: measured 90.5); with pf every hour averages under
    2 deg (measured: 0.7-0.8 deg)."""
    from dataclasses import replace

    import numpy as np
    from hde_link.sitl.scenario import load_scenario
    from hde_link.sitl.simulation import simulate

    from hde_link.angles import wrap_rad_array

    rec = simulate(replace(load_scenario("office_walk"), seed=3, duration_s=8 * 3600.0))
    assert rec.footfalls is not None
    t_s, truth = rec.footfalls.t_s[1:], rec.footfalls.heading_rad
    hour = np.minimum((t_s // 3600).astype(int), 7)

    def per_hour(method: str) -> np.ndarray:
        err = np.abs(np.degrees(wrap_rad_array(corrected_headings(rec, method) - truth)))
        return np.array([err[hour == k].mean() for k in range(8)])

    none, pf = per_hour("none"), per_hour("pf")
    assert none[-1] > 45.0
    assert pf.max() < 2.0, pf


def test_a_robot_in_the_office_holds_its_heading_through_the_replay_path():
    """Twenty minutes of the office robot: HDE keeps the heading near the truth while raw
    odometry wanders off; the figures come through the CARMEN replay with the robot profile."""
    res = evaluate_robots(seeds=(7,), methods=("none", "pf"), duration_s=1200.0)
    robot = res["robots"][0]
    assert robot["distance_m"] > 500
    assert robot["none"]["heading_err_deg"] > 15
    assert robot["pf"]["heading_err_deg"] < 0.25 * robot["none"]["heading_err_deg"]
    assert robot["pf"]["final_m"] < robot["none"]["final_m"]


@pytest.mark.parametrize("seed", [11, 14, 17])
def test_a_robot_that_drifts_past_half_a_quarter_turn_before_the_lock_ends_on_the_right_axis(
        tmp_path, seed):
    """Odometry that drifts 0.8 deg/m: the raw heading is 65-105 deg off within 100 m, before
    the grid is known. The grid alone cannot tell a heading 90 deg off from a right one; the
    filter's own history of the drift since the start can (before 2026-12-17 these runs ended
    a quarter turn off, 75-78 deg mean error)."""
    from dataclasses import replace
    from pathlib import Path

    import numpy as np
    from hde_link.sitl.record_io import write_recording
    from hde_link.sitl.scenario import load_scenario
    from hde_link.sitl.simulation import simulate

    from hde_link.angles import wrap_rad_array
    from hde_link.cli_replay import replay_file
    from hde_link.io.carmen import read_reference
    from hde_link.replay import rows_at

    rec = simulate(replace(load_scenario("office_robot"), seed=seed, duration_s=600.0))
    meta = write_recording(rec, tmp_path)
    truth = read_reference(meta["files"]["truth"])
    track, _, _ = replay_file(Path(meta["files"]["odom"]), "carmen", "robot", "pf",
                              progress=False)
    row, keep = rows_at(track, truth["odom_index"])
    assert keep.all()  # the truth has a pose at every ODOM line

    def err_deg(heading):
        return np.degrees(np.abs(wrap_rad_array(heading[row] - truth["theta_rad"])))

    early = track.distance_m[row] < 100.0
    assert err_deg(track.raw_heading_rad)[early].max() > 60.0
    last = err_deg(track.heading_rad)[2 * len(row) // 3:]
    assert last.mean() < 8.0


def test_a_calibrated_base_keeps_the_turn_of_a_curved_corridor_with_its_profile():
    # the loop's fourth quarter is a 60 m radius curve: 0.95 deg/m of true turning that the
    # `robot` profile, made for odometry that drifts several deg/m, takes for drift (pf 112
    # deg against raw 84 over seeds 6-29); a calibrated base's profile knows its drift is
    # small and constant, and after the first pass it holds the heading through the curve
    res = evaluate_robots(seeds=(6,), scenario="curved_robot", methods=("none", "pf"),
                          profile="robot-calibrated")
    robot = res["robots"][0]
    assert res["profile"] == "robot-calibrated" and robot["distance_m"] > 800
    assert robot["pf"]["heading_err_deg"] < 0.5 * robot["none"]["heading_err_deg"]


def test_a_segway_scenario_is_replayed_with_the_segway_profile_and_a_walker_is_refused():
    res = evaluate_robots(seeds=(7,), scenario="campus_segway", methods=("none",),
                          duration_s=60.0)
    assert res["profile"] == "segway" and res["robots"][0]["distance_m"] > 30
    with pytest.raises(ValueError, match="no wheel odometry"):
        evaluate_robots(seeds=(7,), scenario="campus_walk", methods=("none",), duration_s=60.0)
    with pytest.raises(ValueError, match="unknown profile"):
        evaluate_robots(seeds=(7,), scenario="campus_segway", profile="nosuch", duration_s=60.0)


def test_a_robot_with_its_gyro_heading_is_replayed_with_the_segway_profile():
    res = evaluate_robots(seeds=(7,), scenario="office_robot_gyro", methods=("none",),
                          duration_s=60.0)
    assert res["profile"] == "segway" and res["robots"][0]["distance_m"] > 20


def test_a_simulated_recording_the_replay_refuses_names_the_seed_not_a_temporary(
        tmp_path: Path) -> None:
    # one encoder tick a metre: the heading jumps by more than any base turns between lines
    sc = tmp_path / "coarse.toml"
    sc.write_text('building = "office"\nmover = "robot"\nduration_s = 120\nseed = 1\n'
                  'start = { position_m = [0, 5], heading_deg = 0 }\n'
                  '[odometry_params]\nticks_per_m = 1\n')
    with pytest.raises(ValueError, match=r"coarse.toml, seed 3: the replay refuses the "
                                         r"simulated recording \(.*heading jumps.*seed = 3 "
                                         r"writes it"):
        evaluate_robots(seeds=(3,), scenario=str(sc), methods=("none",))


def test_the_tables_count_the_seeds_a_method_made_worse_than_none():
    """The "never worse" check a user reads: per method, on how many rows it did worse."""
    def row(name, none, pf, paper, key):
        return {"name": name, "minutes": 30.0, "distance_m": 2000.0,
                **{m: {"heading_err_deg": h, key: s, "rpe_pct": 0.0} for m, (h, s) in
                   (("none", none), ("pf", pf), ("paper", paper))}}

    robots = [row("a", (2.0, 10.0), (3.0, 5.0), (1.0, 10.0), "final_m"),  # a tie is not worse
              row("b", (9.0, 40.0), (1.0, 50.0), (2.0, 2.0), "final_m"),
              row("c", (5.0, 20.0), (6.0, 30.0), (1.0, 1.0), "final_m")]
    avg = row("average", (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), "final_m")
    res = {"scenario": "s", "profile": "p", "robots": robots, "average": avg,
           "methods": ["none", "paper", "pf"]}
    text = format_robots(res)
    assert ("worse than none, of 3: paper heading on 0, final position on 0; "
            "pf heading on 2, final position on 2") in text
    walks = [row("w1", (9.0, 10.0), (1.0, 12.0), (9.5, 1.0), "rpe_m"),
             row("w2", (9.0, 10.0), (1.0, 2.0), (1.0, 11.0), "rpe_m")]
    wavg = row("average", (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), "rpe_m")
    text = format_table({"walks": walks, "average": wavg, "methods": ["none", "paper", "pf"]})
    assert ("worse than none, of 2: paper heading on 1, return error on 1; "
            "pf heading on 0, return error on 1") in text
    one = format_robots({**res, "robots": robots[:1]})
    assert "worse than none" not in one  # one run: the table says it already


def test_a_walker_scenario_over_seeds_gives_one_walk_per_seed_and_wheels_are_refused(capsys):
    res = evaluate_seeds("office_walk", [3, 4], ("none",))
    names = [w["name"] for w in res["walks"]]
    assert names == ["office_walk_s3", "office_walk_s4"]
    assert res["walks"][0]["none"] != res["walks"][1]["none"]  # another seed, another walk
    with pytest.raises(ValueError, match="only walkers"):
        evaluate_seeds("campus_segway", [3])
    with pytest.raises(SystemExit):  # --seeds without a scenario: a usage error
        main_eval(["--seeds", "3"])
    assert main_eval(["--scenario", "office_robot", "--seeds", "3"]) == 2
    assert "only walkers" in capsys.readouterr().err


def test_campus_walks_count_the_turned_buildings_entered_and_their_grids_found():
    """An hour on the campus: the walker enters the 17- and 62-degree buildings several
    times and pf reports their grid on some of those entries; a one-grid plan has none."""
    campus = evaluate_seeds("campus_walk", [8], ("none", "pf"))["walks"][0]["pf"]
    assert campus["turned_entries"] >= 5
    assert 1 <= campus["grids_found_30m"] <= campus["in_other_building_30m"]
    assert campus["in_other_building_30m"] <= campus["turned_entries"]
    office = evaluate_seeds("office_walk", [3], ("pf",))["walks"][0]["pf"]
    assert "turned_entries" not in office


def _strict(text: str) -> object:
    def refuse(word: str) -> None:
        raise ValueError(f"not JSON: {word}")

    return json.loads(text, parse_constant=refuse)


def test_one_scenario_writes_its_json_too_and_refuses_the_table3_options(tmp_path, capsys):
    p = tmp_path / "short.toml"
    p.write_text('name = "short"\nbuilding = "office"\nmover = "walker"\nsensor = "nimu"\n'
                 'duration_s = 120\nseed = 1\nstart = { position_m = [0, 5], heading_deg = 0 }\n')
    out = tmp_path / "one.json"
    assert main_eval(["--scenario", str(p), "--json", str(out)]) == 0
    res = _strict(out.read_text())
    assert isinstance(res, dict) and res["name"] == "short" and "heading_err_deg" in res["none"]
    assert {"behaviour", "minutes", "distance_m"} <= set(res)  # as a walk of the set
    assert _strict(capsys.readouterr().out) == res
    for extra in (["--sensor", "ideal"], ["--seed", "3"]):
        with pytest.raises(SystemExit) as done:
            main_eval(["--scenario", str(p), *extra])
        assert done.value.code == 2
        assert f"{extra[0]}: not with --scenario" in capsys.readouterr().err
        with pytest.raises(SystemExit) as done:  # the robots' scenario sets them too
            main_eval(["--robots", *extra])
        assert done.value.code == 2
        assert f"{extra[0]}: not with --scenario or --robots" in capsys.readouterr().err


def test_a_seed_given_twice_is_a_usage_error(capsys):
    """`--seeds 1 2 2` ran seed 2 twice and weighted it double in the average."""
    for argv in (["--scenario", "office_walk", "--seeds", "1", "2", "2"],
                 ["--robots", "--seeds", "6", "6"]):
        with pytest.raises(SystemExit) as done:
            main_eval(argv)
        assert done.value.code == 2
        assert "--seeds: seed " in capsys.readouterr().err


def test_figures_json_writes_nan_as_null_for_every_command(tmp_path):
    import numpy as np
    from hde_link.sitl.evaluate import _write_json as sitl_json

    from hde_link.cli_eval import _write_json as eval_json

    data = {"a": float("nan"), "b": [np.float64("nan"), 1.5], "c": np.int64(3)}
    for write, name in ((eval_json, "eval.json"), (sitl_json, "sitl.json")):
        write(tmp_path / name, data)
        assert _strict((tmp_path / name).read_text()) == {"a": None, "b": [None, 1.5], "c": 3}


def test_simulator_errors_carry_the_command_prefix(tmp_path, capsys):
    from hde_link.cli import main

    assert main_eval(["--scenario", "office_robot"]) == 2
    assert capsys.readouterr().err.startswith(
        "hde-link: error: office_robot: mover 'robot'; only walkers")
    assert main(["sitl", "run", "no_such_scenario", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.startswith("hde-link: error: ")
    assert main(["sitl", "run", "--out", str(tmp_path)]) == 2
    done = capsys.readouterr()
    assert "error: SCENARIO required (--list shows them)" in done.err and not done.out


def test_an_imu_walker_is_scored_through_the_foot_pdr_against_its_truth(tmp_path, capsys):
    """`eval sitl --scenario` with an IMU walker: its recording goes through the replay
    path (the foot PDR); with a perfect sensor the PDR's stride headings are the truth's to
    about a degree and the walk ends where it started to within centimetres per 100 m;
    over seeds, one walk per seed."""
    import json

    path = tmp_path / "imu.toml"
    path.write_text('name = "imu"\nbuilding = "office"\nmover = "imu_walker"\n'
                    'behaviour = "corridor"\nsensor = "ideal"\nduration_s = 120\nseed = 3\n'
                    'bias_time_s = 10\nstart = { position_m = [0, 5], heading_deg = 30 }\n')
    assert main_eval(["--scenario", str(path)]) == 0
    walk = json.loads(capsys.readouterr().out)
    assert walk["name"] == "imu" and walk["distance_m"] > 100
    for m in ("none", "paper", "pf"):
        assert walk[m]["heading_err_deg"] < 1.5 and walk[m]["rpe_pct"] < 0.5, (m, walk[m])
    res = evaluate_seeds(str(path), [3, 4], ("none",))
    assert [w["name"] for w in res["walks"]] == ["imu_s3", "imu_s4"]
    assert res["walks"][0]["none"] != res["walks"][1]["none"]



def test_a_walker_that_only_stands_is_named_not_a_traceback(tmp_path, capsys):
    """An IMU walker standing still has no stride to score; a footfall-level walker
    standing still has nothing to record (it raised IndexError)."""
    assert main_eval(["--scenario", "imu_standing"]) == 2
    assert "the walker only stands: no stride to score" in capsys.readouterr().err
    src = Path(__file__).resolve().parents[1] / "sitl" / "scenarios" / "imu_standing.toml"
    path = tmp_path / "stand.toml"
    path.write_text(src.read_text().replace('"imu_walker"', '"walker"'))
    assert main_eval(["--scenario", str(path)]) == 2
    assert "behaviour: 'standing' gives a footfall-level walker" in capsys.readouterr().err

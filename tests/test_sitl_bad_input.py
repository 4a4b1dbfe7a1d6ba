"""Bad scenario and building files: a clear error naming the file and the key or element,
never a traceback, a hang or a run that is impossible (found by fuzzing the loaders)."""

from __future__ import annotations

from dataclasses import replace

import pytest
from hde_link.sitl.building_load import building_from_dict, load_building
from hde_link.sitl.run import main_run
from hde_link.sitl.scenario import load_scenario, scenario_from_dict, scenario_names
from hde_link.sitl.simulation import simulate

BASE = {"name": "t", "building": "office", "mover": "walker", "duration_s": 60, "seed": 1}
PLAN = {"footprint_m": [[-5, -5], [50, -5], [50, 20], [-5, 20]],
        "corridor": [{"name": "main", "width_m": 2.0, "points_m": [[0, 0], [40, 0]]}]}
HALL = {"name": "h", "polygon_m": [[10, 1], [20, 1], [20, 8], [10, 8]],
        "doors_m": [[12, 1], [18, 1]]}


@pytest.mark.parametrize(("change", "pattern"), [
    # a value where a table or a string belongs
    ({"start": 5}, "start: must be a table, got 5"),
    ({"behaviour_params": 5}, "behaviour_params: must be a table"),
    ({"gait": [1, 2]}, r"gait: must be a table, got \[1, 2\]"),
    ({"temperature": 20}, "temperature: must be a table"),
    ({"sensor_params": 5}, "sensor_params: must be a table"),
    ({"odometry_params": "x"}, "odometry_params: must be a table"),
    ({"behaviour": ["corridor"]}, r"behaviour: must be a string, got \['corridor'\]"),
    # zero (or tiny) speeds, rates, strides: division by zero or no end
    ({"behaviour_params": {"speed_m_s": 0}}, r"behaviour_params\.speed_m_s: must be between 0\.05"),
    ({"mover": "robot", "drive": {"speed_m_s": 0}}, r"drive\.speed_m_s: must be between"),
    ({"mover": "robot", "drive": {"turn_rate_rad_s": 0}}, r"drive\.turn_rate_rad_s: must be"),
    ({"mover": "robot", "drive": {"wander_m": -0.1}}, r"drive\.wander_m: must be between 0 and 5"),
    ({"mover": "robot", "drive": {"wander_length_m": 0}},
     r"drive\.wander_length_m: must be between 0\.5"),
    ({"sensor_params": {"rate_hz": 0}}, r"sensor_params\.rate_hz: must be between 1 and 10000"),
    ({"gait": {"stride_m": 0}}, r"gait\.stride_m: must be between 0\.1 and 3"),
    ({"gait": {"stride_m": 1e-6}}, r"gait\.stride_m: must be between 0\.1 and 3, got 1e-06"),
    ({"gait": {"stride_s": 0}}, r"gait\.stride_s: must be between 0\.3 and 5"),
    ({"gait": {"stride_sd_s": 0.5}}, r"gait\.stride_sd_s: must be at most 0\.2 x gait\.stride_s"),
    ({"gait": {"room_stride_m": [0, 0.5]}}, r"gait\.room_stride_m: must be between"),
    # error sizes and gait beyond any sensor or person (overflowed, or wrote a recording
    # no replay takes)
    ({"gait": {"sway_m": 1e155}}, r"gait\.sway_m: must be between 0 and 0\.5"),
    ({"mover": "imu_walker", "sensor_params": {"arw_deg_rt_h": 1e300}},
     r"sensor_params\.arw_deg_rt_h: must be between 0 and 100"),
    ({"sensor_params": {"stride_heading_noise_deg": -1}},
     r"sensor_params\.stride_heading_noise_deg: must be between 0 and 30"),
    # sizes that exhaust memory
    ({"duration_s": 1e9}, r"duration_s: must be between 1 and 604800, got 1000000000\.0"),
    ({"mover": "imu_walker", "sensor_params": {"rate_hz": 1e9}}, r"sensor_params\.rate_hz"),
    # a foot IMU too slow for the PDR (a swing in a few samples; at 20 Hz every step was a
    # "gap" of 0.05 s to the reader)
    ({"mover": "imu_walker", "sensor_params": {"rate_hz": 50}},
     r"sensor_params\.rate_hz: must be at least 100 Hz for a foot-mounted IMU, got 50"),
    ({"mover": "imu_walker", "duration_s": 604800},
     r"duration_s: 604800 s at 150 Hz would take about 14\.5 GB of memory .*at most 2 GB"),
    ({"mover": "robot", "duration_s": 3600, "odometry_params": {"rate_hz": 10000}},
     "a robot keeps every sample"),
    # a negative size of a key with no range of its own (a spread, a rate): >= 0
    ({"gait": {"stride_sd_m": -0.01}}, r"gait\.stride_sd_m: must be >= 0, got -0\.01"),
    ({"gait": {"stride_sd_s": -0.01}}, r"gait\.stride_sd_s: must be >= 0, got -0\.01"),
    # probabilities, ranges, NaN
    ({"behaviour_params": {"stand_prob": 2.0}}, r"stand_prob: must be between 0 and 1, got 2\.0"),
    ({"behaviour": "challenge", "behaviour_params": {"room_visit_prob": 2.0}},
     r"behaviour_params\.room_visit_prob: must be between 0 and 1"),
    ({"behaviour_params": {"stand_s": [10, 1]}},
     r"behaviour_params\.stand_s: must be \[low, high\] with low <= high, got \[10, 1\]"),
    ({"mover": "robot", "behaviour_params": {"speed_m_s": 10}},
     r"behaviour_params\.speed_m_s: a robot drives at drive\.speed_m_s"),
    ({"swing": {"min_swing_s": 2, "max_swing_s": 0.1}},
     r"swing\.min_swing_s: must be at most swing\.max_swing_s \(0\.1\), got 2"),
    ({"mover": "imu_walker", "sensor_params": {"turn_on_bias_deg_s": 100}},
     r"sensor_params\.turn_on_bias_deg_s: must be between 0 and 30"),
    ({"sensor_params": {"rate_hz": float("nan")}},
     r"sensor_params\.rate_hz: must be a finite number, got nan"),
    # a name that would write outside --out
    ({"name": "../escaped"}, "name: must be a plain file name"),
    ({"name": "a/b"}, "name: must be a plain file name"),
])
def test_bad_scenario_value_names_the_key(change, pattern):
    with pytest.raises(ValueError, match=rf"^s\.toml: .*{pattern}"):
        scenario_from_dict({**BASE, **change}, "s.toml")


def test_limits_leave_the_ordinary_values_alone():
    sc = scenario_from_dict({**BASE, "mover": "imu_walker", "duration_s": 3600,
                             "name": "walk-2.v1",
                             "gait": {"stride_m": 0.1, "stride_sd_m": 0.02, "stride_s": 5}})
    assert (sc.name, sc.gait.stride_m, sc.gait.stride_s) == ("walk-2.v1", 0.1, 5.0)
    b = building_from_dict({**PLAN, "grid_spacing_deg": 0}, "b.toml")
    assert not b.regions[0].has_grid  # 0 = no grid (docs/sitl.md)


@pytest.mark.parametrize(("mover", "position"), [("walker", [1000, 1000]), ("robot", [-500, 3])])
def test_start_outside_the_building_is_refused(mover, position):
    sc = scenario_from_dict({**BASE, "mover": mover, "start": {"position_m": position}}, "s.toml")
    x, y = position
    with pytest.raises(ValueError, match=rf"s\.toml: start\.position_m: \({x}, {y}\) m is outside "
                                         r"building 'office' \(.*office\.toml\): more than 2 m"):
        simulate(sc)


def test_a_start_inside_a_room_is_refused_and_one_by_a_door_runs():
    sc = scenario_from_dict({**BASE, "start": {"position_m": [5, 10]}}, "s.toml")
    with pytest.raises(ValueError, match=r"s\.toml: start\.position_m: \(5, 10\) m is inside "
                                         r"room 'S1' of 'office': movers start on a corridor"):
        simulate(sc)  # an IndexError before
    sc = scenario_from_dict({**BASE, "start": {"position_m": [60, 30]}}, "s.toml")
    assert simulate(sc).legs  # the nearest node is a room's door: the route starts beside it


def test_an_output_folder_that_is_a_file_is_refused_before_the_run(tmp_path, capsys):
    (tmp_path / "afile").write_text("")
    with pytest.raises(SystemExit):
        main_run(["office_walk", "--out", str(tmp_path / "afile" / "sub")])
    assert "--out: " in capsys.readouterr().err and not (tmp_path / "afile").is_dir()


def test_every_packaged_scenario_starts_inside_its_building_and_runs():
    for n in scenario_names():
        sc = load_scenario(n)
        assert simulate(replace(sc, duration_s=min(sc.duration_s, 60.0))).legs


def test_scenario_file_not_utf8_names_file_and_line_bom_is_fine(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b'building = "office"\nname = "\xff"\n')
    with pytest.raises(ValueError, match=r"bad\.toml:2: not UTF-8 text"):
        load_scenario(bad)
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + b'building = "office"\nmover = "walker"\nduration_s = 60\n'
                    b'seed = 1\n')
    assert load_scenario(bom).building == "office"


def test_cli_reports_a_bad_scenario_without_a_traceback(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_text('building = "office"\nmover = "walker"\nduration_s = 60\nseed = 1\nstart = 5\n')
    assert main_run([str(p), "--out", str(tmp_path / "out")]) == 2
    assert "s.toml: start: must be a table, got 5" in capsys.readouterr().err


@pytest.mark.parametrize(("change", "pattern"), [
    ({"corridor": []}, r"top level: no \[\[corridor\]\] or \[\[walkway\]\]"),
    ({"corridor": 5}, r"top level: key 'corridor' must be a list of tables \(\[\[corridor\]\]\)"),
    ({"room": [5]}, "key 'room' must be a list of tables"),
    ({"footprint_m": [[0, 0], [0, 0], [0, 0]]}, "'footprint_m' encloses no area"),
    ({"room_row": [{"name": "N", "x0_m": 2, "y_m": 1, "count": 2.5, "width_m": 7,
                    "depth_m": 7}]}, r"room_row 'N': key 'count' must be an integer from 1"),
    ({"grid_spacing_deg": 0.001}, "grid_spacing_deg must be 0 .no grid. or divide 360"),
    ({"corridor": [{"name": "c", "width_m": 2, "points_m": [[0, 0], [1, float("nan")]]}]},
     r"corridor 'c': key 'points_m' must be a list of at least 2 \[x, y\] pairs"),
    ({"corridor": [{"name": "c", "width_m": 2, "arc": 3}]}, "corridor 'c': key 'arc' must be"),
    ({"room": [{"name": "r", "polygon_m": [[0, 1], [4, 1], [4, 5], [0, 5]], "door_m": 7}]},
     r"room 'r': key 'door_m' must be an \[x, y\] pair within \+-10000 m, got 7"),
    # found by an adversarial run of plans (2026-12-21): accepted before, impossible
    ({"room": [{"name": "r", "polygon_m": [[0, 1], [4, 1], [4, 5], [0, 5]],
                "door_m": [20, 1.5]}]}, r"room 'r': door \(20, 1\.5\) m is 16\.00 m from its"),
    ({"room": [{"name": "r", "polygon_m": [[0, 1], [4, 1], [4, 5], [0, 5]], "door_m": [2, 1]}],
      "wall": [{"name": "w", "points_m": [[1, 3], [3, 3]]}]}, r"wall 'w' goes through room 'r'"),
    # overlapping rooms and halls, a wall along a corridor's centre line (2026-12-21)
    ({"room": [{"name": "r1", "polygon_m": [[0, 1], [4, 1], [4, 5], [0, 5]], "door_m": [2, 1]},
               {"name": "r2", "polygon_m": [[3, 1], [7, 1], [7, 5], [3, 5]], "door_m": [5, 1]}]},
     r"room 'r2' overlaps room 'r1' at \(3\.0, 3\.0\) m \(they may share a wall, not floor\)"),
    ({"room": [{"name": "r", "polygon_m": [[14, 1], [16, 1], [16, 4], [14, 4]],
                "door_m": [15, 1]}], "hall": [HALL]},
     r"hall 'h' overlaps room 'r' at \(16\.0, 4\.0\) m"),
    ({"hall": [HALL, {"name": "h2", "polygon_m": [[19, 1], [30, 1], [30, 8], [19, 8]],
                      "doors_m": [[25, 1], [28, 1]]}]}, r"hall 'h2' overlaps hall 'h' at"),
    ({"wall": [{"name": "w", "points_m": [[10, 0.2], [20, 0.2]]}]},
     r"wall 'w' runs along the centre line of corridor 'main' at \(15\.0, 0\.2\) m: within "
     r"0\.50 m of it for 10\.00 m \(at most 0\.5 m\)"),
    ({"corridor": [*PLAN["corridor"], {"name": "main", "width_m": 2,
                                        "points_m": [[0, 0], [0, 10]]}]},
     r"corridor or walkway name\(s\) 'main' given twice"),
    ({"corridor": [{"name": "c", "width_m": 1e6, "points_m": [[0, 0], [40, 0]]}]},
     r"corridor 'c': key 'width_m' must be at most 1000 in size"),
    ({"corridor": [{"name": "c", "width_m": 2, "points_m": [[0, 0], [0, 0], [40, 0]]}]},
     r"corridor 'c': two consecutive points are the same"),
    ({"corridor": [{"name": "c", "width_m": 2, "points_m": [[0, 0], [40, 0]],
                    "arc": {"center_m": [0, 0], "radius_m": 5, "start_deg": 0,
                            "end_deg": 90}}]}, r"corridor 'c': give 'points_m' or 'arc'"),
    ({"corridor": [{"name": "c", "width_m": 2, "arc": {"center_m": [0, 0], "radius_m": 5,
                                                       "start_deg": 10, "end_deg": 10}}]},
     r"corridor 'c' arc: start_deg and end_deg are the same"),
    ({"grid_spacing_deg": 1e300}, r"key 'grid_spacing_deg' must be at most 360"),
    ({"name": [1, 2]}, r"top level: key 'name' must be a string"),
    ({"corridor": [{"name": 5, "width_m": 2, "points_m": [[0, 0], [40, 0]]}]},
     r"corridor\[0\]: key 'name' must be a non-empty string, got 5"),
])
def test_bad_building_names_the_element(change, pattern):
    with pytest.raises(ValueError, match=rf"^b\.toml: .*{pattern}"):
        building_from_dict({**PLAN, **change}, "b.toml")


def test_rooms_and_halls_may_share_walls_and_walls_may_stand_beside_or_across_corridors():
    rooms = [{"name": f"r{k}", "polygon_m": [[x, 1], [x + 4, 1], [x + 4, 5], [x, 5]],
              "door_m": [x + 2, 1]} for k, x in enumerate((-2, 2, 5.95))]  # 5 cm over: fine
    walls = [{"name": "side", "points_m": [[10, 1], [20, 1]]},  # along the corridor's side
             {"name": "stub", "points_m": [[30, 3], [30, 0.3]]},  # across, short of the line
             {"name": "end", "points_m": [[24, 0.4], [24.4, 0.4]]}]  # 0.4 m beside the line
    b = building_from_dict({**PLAN, "room": rooms, "hall": [HALL], "wall": walls}, "b.toml")
    assert len(b.rooms) == 3 and len(b.walls) == 3


def test_building_part_that_includes_itself_is_refused(tmp_path):
    p = tmp_path / "selfref.toml"
    p.write_text(f'[[part]]\nname = "A"\nbuilding = "{p}"\n')
    with pytest.raises(ValueError, match=r"selfref\.toml: part 'A': building .* includes itself"):
        load_building(str(p))


def test_building_file_not_utf8_names_file_and_line(tmp_path):
    p = tmp_path / "b.toml"
    p.write_bytes(b'name = "\xff"\n')
    with pytest.raises(ValueError, match=r"b\.toml:1: not UTF-8 text"):
        load_building(str(p))


def test_a_simulated_imu_the_pdr_cannot_replay_is_named_by_its_scenario(tmp_path):
    from hde_link.sitl.evaluate import score_scenario

    p = tmp_path / "noisy.toml"
    p.write_text('building = "office"\nmover = "imu_walker"\nduration_s = 60\nseed = 3\n'
                 'bias_time_s = 25\n[sensor_params]\naccel_noise_m_s2_rt_hz = 0.02\n'
                 'rate_hz = 2000\n')
    with pytest.raises(ValueError, match=r"noisy\.toml \(seed 3\): the foot PDR cannot replay "
                                         r"its simulated IMU: no standstill at the start"):
        score_scenario(str(p))  # named the temporary .imu.csv and --gyro-unit before


def test_a_robot_s_route_is_planned_at_the_speed_it_drives():
    """A route planned at the walkers' 1.25 m/s (or a behaviour speed) and driven at the
    drive's took 1806 s for 120 s asked."""
    sc = scenario_from_dict({**BASE, "mover": "robot", "duration_s": 120,
                             "drive": {"speed_m_s": 2.0}}, "s.toml")
    assert sc.behaviour.speed_m_s == 2.0
    motion = simulate(sc).motion
    assert motion is not None and 100 < motion.t_s[-1] - motion.t_s[0] < 240


def test_a_plan_named_by_a_relative_path_is_found_beside_the_scenario(tmp_path, monkeypatch):
    from hde_link.sitl.building_load import BUILDINGS_DIR

    (tmp_path / "plans").mkdir()
    (tmp_path / "plans" / "mine.toml").write_text((BUILDINGS_DIR / "office.toml").read_text())
    sc = tmp_path / "walk.toml"
    sc.write_text('building = "plans/mine.toml"\nmover = "walker"\nduration_s = 60\nseed = 1\n')
    monkeypatch.chdir("/")  # not from the current folder
    assert simulate(str(sc)).building.name == "office"
    sc.write_text('building = "plans/gone.toml"\nmover = "walker"\nduration_s = 60\nseed = 1\n')
    with pytest.raises(ValueError, match=r"building file 'plans/gone\.toml' not found \(looked "
                                         r"for .*plans/gone\.toml and plans/gone\.toml\)"):
        simulate(str(sc))


DESK_PLAN = {"footprint_m": [[-5, -5], [50, -5], [50, 20], [-5, 20]],
        "corridor": [{"name": "main", "width_m": 2.0, "points_m": [[0, 0], [40, 0]]}]}
DESK_ROOM = {"name": "r", "polygon_m": [[0, 1], [4, 1], [4, 5], [0, 5]], "door_m": [2, 1]}


@pytest.mark.parametrize("desk", [
    [[10, 10], [11, 10], [11, 11], [10, 11]],  # wholly outside
    [[3, 3], [4.5, 3], [4.5, 4], [3, 4]],  # through the wall at x = 4
    [[1, 4], [2, 4], [2, 5.5], [1, 5.5]],  # through the back wall at y = 5
])
def test_furniture_outside_its_room_is_refused(desk):
    room = {**DESK_ROOM, "furniture_m": [desk]}
    with pytest.raises(ValueError, match=r"^b\.toml: room 'r': furniture is outside the room"):
        building_from_dict({**DESK_PLAN, "room": [room]}, "b.toml")


def test_furniture_inside_its_room_loads():
    room = {**DESK_ROOM, "furniture_m": [[[1, 3], [3, 3], [3, 4], [1, 4]]]}
    b = building_from_dict({**DESK_PLAN, "room": [room]}, "b.toml")
    assert b.room("r").furniture_m == (((1, 3), (3, 3), (3, 4), (1, 4)),)

"""Floor plans: every packaged plan loads, ground-truth directions, clear errors."""

from __future__ import annotations

import textwrap

import pytest
from hde_link.sitl.building_load import building_from_dict, building_names, load_building
from hde_link.sitl.graph import build_graph

OFFICE = {
    "name": "t", "footprint_m": [[-5, -5], [50, -5], [50, 20], [-5, 20]],
    "corridor": [{"name": "main", "width_m": 2.0, "points_m": [[0, 0], [40, 0]]},
                 {"name": "side", "width_m": 2.0, "points_m": [[20, 0], [20, 15]]}],
}


def test_every_packaged_plan_loads_and_is_connected():
    names = building_names()
    for want in ("office", "wing45", "campus", "rotunda", "curved", "uni"):
        assert want in names
    for n in names:
        b = load_building(n)
        assert build_graph(b).nodes  # build_graph refuses a plan that is not connected


def test_a_plan_whose_corridors_do_not_meet_is_refused_naming_where():
    """Two corridors 20 m apart: the walking graph has two parts, and nothing leads from the
    first node (0, 0) to the first corner of the other corridor (50, 10). The plan loads;
    its walking graph (built by `simulate`) is refused."""
    apart = {**OFFICE, "footprint_m": [[-5, -5], [90, -5], [90, 20], [-5, 20]],
             "corridor": [{"name": "west", "width_m": 2.0, "points_m": [[0, 0], [30, 0]]},
                          {"name": "east", "width_m": 2.0, "points_m": [[50, 10], [80, 10]]}]}
    b = building_from_dict(apart, "apart.toml")
    with pytest.raises(ValueError, match=r"^apart\.toml: the plan is not connected: nothing "
                                         r"leads to \(50\.0, 10\.0\) m$"):
        build_graph(b)
    joined = {**apart, "corridor": [*apart["corridor"], {
        "name": "link", "width_m": 2.0, "points_m": [[30, 0], [50, 0], [50, 10]]}]}
    assert len(build_graph(building_from_dict(joined, "joined.toml")).nodes) >= 4


def test_dominant_directions_are_ground_truth_per_building():
    dirs = load_building("campus").dominant_directions_deg()
    assert sorted(d[0] for d in dirs.values()) == [0.0, 17.0, 45.0, 62.0]
    assert load_building("wing45").dominant_directions_deg()["wing45"][:3] == [0.0, 45.0, 90.0]
    assert load_building("rotunda").dominant_directions_deg() == {"rotunda": []}
    b = load_building("campus")
    assert b.region_at((150.0, 20.0)).name == "B"  # inside the 17-degree building
    assert b.region_at((100.0, 5.0)) is None  # on the walkway between A and B


def test_unknown_key_names_key_and_file(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(textwrap.dedent("""
        footprint_m = [[0, 0], [10, 0], [10, 10]]
        [[corridor]]
        name = "c1"
        width_m = 2
        points_m = [[1, 1], [9, 1]]
        colour = "red"
    """))
    with pytest.raises(ValueError, match=r"bad\.toml.*corridor 'c1'.*unknown key 'colour'"):
        load_building(str(p))


def test_unknown_top_level_key():
    with pytest.raises(ValueError, match="unknown key 'floors'"):
        building_from_dict({**OFFICE, "floors": 3}, "x.toml")


def test_negative_width_names_element_and_key():
    d = {**OFFICE, "corridor": [{"name": "narrow", "width_m": -1, "points_m": [[0, 0], [5, 0]]}]}
    with pytest.raises(ValueError, match=r"corridor 'narrow'.*'width_m' must be > 0"):
        building_from_dict(d, "x.toml")


def test_path_through_a_wall_names_both():
    d = {**OFFICE, "wall": [{"name": "firewall", "points_m": [[30, -3], [30, 3]]}]}
    with pytest.raises(ValueError, match=r"corridor 'main' goes through wall 'firewall' at "
                                         r"\(30\.0, 0\.0\) m"):
        building_from_dict(d, "x.toml")


def test_corridor_through_a_room_is_refused():
    room = {"name": "lab", "polygon_m": [[10, -3], [14, -3], [14, 3], [10, 3]],
            "door_m": [10, 1]}
    with pytest.raises(ValueError, match=r"corridor 'main' goes through the walls of room 'lab'"):
        building_from_dict({**OFFICE, "room": [room]}, "x.toml")


def test_door_far_from_any_corridor_is_refused():
    room = {"name": "shed", "polygon_m": [[30, 10], [34, 10], [34, 14], [30, 14]],
            "door_m": [30, 12]}
    with pytest.raises(ValueError, match=r"shed: door is .* from the edge"):
        building_from_dict({**OFFICE, "room": [room]}, "x.toml")


def test_unknown_building_lists_known():
    with pytest.raises(ValueError, match="unknown building 'nowhere'.*office"):
        load_building("nowhere")


def test_a_missing_building_or_scenario_file_is_named_as_missing(tmp_path):
    from hde_link.sitl.scenario import load_scenario

    with pytest.raises(ValueError, match=r"building file '.*plan\.toml' not found"):
        load_building(str(tmp_path / "plan.toml"))
    with pytest.raises(ValueError, match=r"scenario file '.*walk\.toml' not found"):
        load_scenario(tmp_path / "walk.toml")


def test_a_scenario_naming_an_unknown_building_names_its_file_and_key(tmp_path):
    from hde_link.sitl.simulation import simulate

    sc = tmp_path / "walk.toml"
    sc.write_text('name = "w"\nbuilding = "nowhere"\nmover = "walker"\nduration_s = 60\n'
                  'seed = 1\nstart = { position_m = [0, 5], heading_deg = 0 }\n')
    with pytest.raises(ValueError, match=r"walk\.toml: building: unknown building 'nowhere'"):
        simulate(str(sc))


def test_coordinates_beyond_a_campus_are_refused():
    d = {**OFFICE, "corridor": [{"name": "long", "width_m": 2.0, "points_m": [[0, 0], [1e6, 0]]}]}
    with pytest.raises(ValueError, match=r"corridor 'long'.*within \+-10000 m"):
        building_from_dict(d, "x.toml")


def test_a_door_given_twice_is_refused():
    room = {"name": "lab", "polygon_m": [[10, 1.5], [14, 1.5], [14, 5], [10, 5]],
            "door_m": [12, 1.5]}
    twin = {**room, "name": "lab2"}
    with pytest.raises(ValueError, match=r"lab2: door is where lab's is"):
        building_from_dict({**OFFICE, "room": [room, twin]}, "x.toml")

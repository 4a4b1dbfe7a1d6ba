"""Review of the command line's outputs and of the simulator's loaders, as a hostile user
would try them (2026-12-21): a write that fails leaves no half-written file and the file
that was there; a command's outputs come all or none; simulator inputs that crashed or
passed silently get an error naming the key or element. Each case failed before its fix."""

from __future__ import annotations

import resource
import subprocess
import sys
from pathlib import Path

import pytest
from hde_link.sitl.building_load import building_from_dict
from hde_link.sitl.scenario import scenario_from_dict
from hde_link.sitl.simulation import simulate

from hde_link.cli import main
from hde_link.io.paths import all_or_none, written
from tests.test_cli import odom_lines, write_log

BASE = {"name": "t", "building": "office", "mover": "walker", "duration_s": 60, "seed": 1,
        "start": {"position_m": [0, 5]}}
PLAN = {"footprint_m": [[-5, -5], [50, -5], [50, 20], [-5, 20]],
        "corridor": [{"name": "main", "width_m": 2.0, "points_m": [[0, 5], [40, 5]]}]}


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".part"))


# --- outputs -----------------------------------------------------------------------------

def test_a_write_that_fails_part_way_leaves_the_old_file_and_no_part(tmp_path: Path) -> None:
    # a disk that fills up mid-write (here a file size limit): the CSV was cut mid-row and
    # the file that was there lost
    log = write_log(tmp_path, odom_lines())
    old = tmp_path / "old.csv"
    old.write_text("what was there\n")

    def small_files() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))

    done = subprocess.run([sys.executable, "-m", "hde_link.cli", "replay", str(log), "--out",
                           str(old)], capture_output=True, text=True, timeout=300,
                          preexec_fn=small_files, check=False)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert f"error: {old}: File too large" in done.stderr
    assert old.read_text() == "what was there\n" and _leftovers(tmp_path) == []


def test_a_plot_that_fails_leaves_no_csv_either(tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    # the CSV was written, then the plot failed: the command failed with an output left
    import hde_link.cli_replay as cli_replay

    def full_disk(*args: object, **kw: object) -> None:
        with written(tmp_path / "p.png", "wb") as fh:
            fh.write(b"\x89PNG half")
            raise OSError(28, "No space left on device")

    monkeypatch.setattr(cli_replay, "write_plot", full_disk)
    log = write_log(tmp_path, odom_lines())
    out = tmp_path / "o.csv"
    assert main(["replay", str(log), "--out", str(out), "--plot", str(tmp_path / "p.png")]) == 2
    assert not out.exists() and not (tmp_path / "p.png").exists()
    assert _leftovers(tmp_path) == []


def test_all_or_none_puts_files_in_place_together_and_a_device_stays_one(
        tmp_path: Path) -> None:
    a, b = tmp_path / "a.txt", tmp_path / "sub" / "b.txt"
    with all_or_none():
        for p in (a, b):
            with written(p) as fh:
                fh.write(p.name)
        assert not a.exists() and not b.exists()  # not before the block ends
    assert a.read_text() == "a.txt" and b.read_text() == "b.txt"
    with pytest.raises(RuntimeError), all_or_none():
        with written(a) as fh:
            fh.write("new")
        raise RuntimeError("a later output failed")
    assert a.read_text() == "a.txt" and _leftovers(tmp_path) == []
    with written(Path("/dev/null")) as fh:  # written as it is, never replaced by a file
        fh.write("x")
    assert Path("/dev/null").is_char_device()


def test_a_profile_file_is_an_input_never_written(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    log = write_log(tmp_path, odom_lines())
    prof = tmp_path / "mine.toml"
    prof.write_text('base = "robot"\n')
    assert main(["replay", str(log), "--profile", str(prof), "--out", str(prof)]) == 2
    assert "is --profile too" in capsys.readouterr().err
    assert prof.read_text() == 'base = "robot"\n'


@pytest.mark.parametrize(("argv", "said"), [
    (["eval", "sitl", "--scenario", ""], "--scenario: empty"),  # ran the whole Table-3 set
    (["demo", "--out="], "--out: empty"),  # wrote into the current folder
    (["replay", ""], "argument 2 (after replay): empty"),
])
def test_an_empty_argument_is_a_usage_error(argv: list[str], said: str,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    assert said in capsys.readouterr().err


def test_out_of_memory_is_an_error_not_a_traceback(monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    import hde_link.bench_core as bench

    def too_big(*args: object) -> None:
        raise MemoryError

    monkeypatch.setattr(bench, "synthetic_stream", too_big)
    assert main(["bench", "core", "--intervals", "100000000000"]) == 2
    assert "error: out of memory" in capsys.readouterr().err


def test_a_pdr_threshold_whose_square_is_zero_is_refused() -> None:
    # 1e-200 squared is 0: a division by zero in the stance detector
    from hde_link.adapters.foot_pdr import PdrSettings

    with pytest.raises(ValueError, match="stance_gyro_rad_s: 1e-200 must be a number >= 1e-09"):
        PdrSettings(stance_gyro_rad_s=1e-200)


# --- the simulator's loaders -------------------------------------------------------------

@pytest.mark.parametrize(("change", "pattern"), [
    ({"duration_s": 10**400}, r"duration_s: must be a finite number, got 1000"),
    ({"gait": {"stride_m": 10**400}}, r"gait\.stride_m: must be a finite number"),
    ({"start": {"position_m": [10**400, 5]}}, r"start\.position_m: must be a finite number"),
    ({"mover": "robot", "odometry_params": {"wheel_radius_err": 0.5}},
     r"odometry_params\.wheel_radius_err: must be between 0 and 0\.1"),
    ({"sensor_params": {"stride_length_scale": 0.5}},
     r"sensor_params\.stride_length_scale: must be between 0 and 0\.1"),
])
def test_scenario_values_beyond_a_float_or_any_sensor_name_their_key(change: dict,
                                                                     pattern: str) -> None:
    with pytest.raises(ValueError, match=pattern):
        scenario_from_dict({**BASE, **change}, "s.toml")


def test_a_numpy_number_is_a_number() -> None:
    import numpy as np

    assert scenario_from_dict({**BASE, "duration_s": np.int64(60)}).duration_s == 60.0


@pytest.mark.parametrize(("plan", "pattern"), [
    ({**PLAN, "grid_spacing_deg": 10**400}, "grid_spacing_deg.*must be a finite number"),
    ({**PLAN, "corridor": [{"name": "door:room lobby", "width_m": 2.0,
                            "points_m": [[0, 5], [40, 5]]}]}, "must not start with 'door:'"),
])
def test_plan_values_that_crashed_the_run_name_their_key(plan: dict, pattern: str) -> None:
    with pytest.raises(ValueError, match=pattern):
        building_from_dict(plan, "b.toml")


FOOTPRINT = 'footprint_m = [[-5, -5], [50, -5], [50, 20], [-5, 20]]\n'


def _run(tmp_path: Path, plan: str, behaviour: str = "corridor"):  # type: ignore[no-untyped-def]
    (tmp_path / "b.toml").write_text('name = "b"\n' + FOOTPRINT + plan)
    (tmp_path / "s.toml").write_text(
        f'building = "b.toml"\nmover = "walker"\nbehaviour = "{behaviour}"\n'
        'duration_s = 120\nseed = 1\n[start]\nposition_m = [0, 5]\n')
    return simulate(tmp_path / "s.toml")


def test_a_plan_whose_corridors_are_points_has_nowhere_to_go(tmp_path: Path) -> None:
    # "min() arg is an empty sequence"
    plan = '[[corridor]]\nname = "c"\nwidth_m = 2.0\npoints_m = [[0, 5], [0.05, 5]]\n'
    with pytest.raises(ValueError, match="the plan has nowhere to go"):
        _run(tmp_path, plan)


def test_a_room_searched_stays_inside_its_walls(tmp_path: Path) -> None:
    # a room 0.6 m deep whose door is on its long wall: the point "a metre in" was behind
    # its back wall (every room under 2 m deep), and a door at the centre divided by zero
    from hde_link.sitl.geometry import point_in_polygon

    poly = ((10.0, 6.1), (12.0, 6.1), (12.0, 6.7), (10.0, 6.7))
    plan = ('[[corridor]]\nname = "c"\nwidth_m = 2.0\npoints_m = [[0, 5], [40, 5]]\n'
            '[[room]]\nname = "r"\npolygon_m = [[10, 6.1], [12, 6.1], [12, 6.7], [10, 6.7]]\n'
            'door_m = [11, 6.1]\n')
    rec = _run(tmp_path, plan, "challenge")
    inside = [p for leg in rec.legs if leg.kind == "room" for p in leg.points_m[1:-1]]
    assert inside and all(point_in_polygon(p, poly) for p in inside)


def test_a_run_longer_than_its_duration_is_refused_before_it_fills_memory() -> None:
    # the cap was reckoned on duration_s alone: stands of an hour made a 1 s robot run 3.6M
    # samples at 1 kHz
    sc = scenario_from_dict({**BASE, "mover": "robot", "duration_s": 1,
                             "odometry_params": {"rate_hz": 10000},
                             "behaviour_params": {"stand_prob": 1, "stand_s": [3600, 3600]}})
    with pytest.raises(ValueError, match="the run as planned lasts .* GB of memory"):
        simulate(sc)


@pytest.mark.parametrize("scenario", ["campus_segway", "office_robot"])
def test_a_wheeled_mover_keeps_to_its_plan(scenario: str) -> None:
    # the Segway spread each corner that was not rounded (a U-turn, a leg's first corner)
    # over the whole next segment, driving arcs: 77 % of campus_segway's samples lay more
    # than 0.3 m outside every corridor, room and hall, up to 28 m off its route
    from dataclasses import replace

    from hde_link.sitl.scenario import load_scenario

    rec = simulate(replace(load_scenario(scenario), duration_s=600))
    m, b = rec.motion, rec.building
    assert m is not None
    pts = list(zip(m.x_m[::25].tolist(), m.y_m[::25].tolist(), strict=True))
    assert all(b.element_at(p, margin_m=0.3) is not None for p in pts)


@pytest.mark.parametrize(("change", "said"), [
    ({"duration_s": float("nan")}, "duration_s: must be a finite number"),  # planned for ever
    ({"seed": 1.5}, "seed: must be an integer"),
    ({"mover": "boat"}, "unknown mover 'boat'"),  # ran as a wheeled robot
    ({"bias_time_s": -10.0}, "bias_time_s: must be between 0"),  # NaN headings
])
def test_a_scenario_changed_in_python_is_checked_as_a_file_is(change: dict, said: str) -> None:
    from dataclasses import replace

    from hde_link.sitl.presets import imu_preset
    from hde_link.sitl.scenario import load_scenario

    sc = load_scenario("office_walk")
    with pytest.raises(ValueError, match=said):
        simulate(replace(sc, **change))
    with pytest.raises(ValueError, match="sensor_params.rate_hz: must be between 1"):
        simulate(replace(sc, imu=imu_preset("nimu", rate_hz=0)))  # a division by zero


def test_a_plan_of_thousands_of_rooms_is_refused_at_once() -> None:
    # 3 rows of 1000 rooms took 26 s to check, 10 rows longer than two minutes
    rows = [{"name": f"R{k}", "x0_m": 0, "y_m": 6.1 + 10 * k, "count": 600, "width_m": 1,
             "depth_m": 3} for k in range(2)]
    with pytest.raises(ValueError, match="1200 rooms and halls: at most 1000"):
        building_from_dict({**PLAN, "room_row": rows}, "b.toml")


@pytest.mark.parametrize("argv", [["replay", "x.odom.log", "--out", "newdir/"],
                                  ["replay", "x.odom.log", "--plot", "p.png/"],
                                  ["eval", "sitl", "--json", "x.json/"]])
def test_an_output_file_named_with_a_trailing_slash_is_a_usage_error(
        argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    # Path dropped the slash: a file named after the folder was written
    assert main(argv) == 2
    assert "names a folder: give a file name" in capsys.readouterr().err


def test_a_link_left_in_an_output_folder_is_replaced_not_written_through(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # `sitl run` wrote through it, over a file outside the folder the user named
    precious = tmp_path / "precious.txt"
    precious.write_text("keep me\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / "office_walk.truth.csv").symlink_to(precious)
    assert main(["sitl", "run", "office_walk", "--out", str(out)]) == 0
    assert precious.read_text() == "keep me\n"
    truth = out / "office_walk.truth.csv"
    assert not truth.is_symlink() and truth.read_text().startswith("index,t_s,x_m,y_m")


@pytest.mark.parametrize(("argv", "said"), [
    (["eval", "sitl", "--seeds", "+5"], "must be a whole number >= 0, got '+5'"),
    (["eval", "sitl", "--seeds", "\u0661\u0662"], "must be a whole number >= 0"),  # read as 12
    (["demo", "--duration-s", "1_000"], "must be a number, got '1_000'"),  # read as 1000
])
def test_numbers_on_the_command_line_are_plain_digits(argv: list[str], said: str,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    assert said in capsys.readouterr().err


def test_a_file_name_near_the_longest_allowed_is_written(tmp_path: Path) -> None:
    # the new file written first beside it took the whole name and went past NAME_MAX
    p = tmp_path / ("b" * 250 + ".csv")
    with written(p) as fh:
        fh.write("x")
    assert p.read_text() == "x" and _leftovers(tmp_path) == []


def test_a_folder_that_cannot_be_written_is_named_as_the_output(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import hde_link.io.paths as paths

    def refused(*args: object, **kw: object) -> None:
        raise PermissionError(13, "Permission denied", str(tmp_path / ".o.csv.x1y2.part"))

    monkeypatch.setattr(paths.tempfile, "mkstemp", refused)
    with pytest.raises(PermissionError) as err, written(tmp_path / "o.csv") as fh:
        fh.write("x")
    assert err.value.filename == str(tmp_path / "o.csv")  # not the name of our own new file


def test_an_output_folder_that_is_not_writable_is_refused_before_the_work(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    # (os.access stands in for a folder of mode 555: the tests may run as root, who may)
    import hde_link.io.paths as paths

    log = write_log(tmp_path, odom_lines())
    ro = tmp_path / "ro"
    ro.mkdir()
    monkeypatch.setattr(paths.os, "access", lambda p, mode: Path(p) != ro)
    assert main(["replay", str(log), "--out", str(ro / "sub" / "o.csv")]) == 2
    assert f"--out: the folder {ro} is not writable (in the path {ro / 'sub'})" in \
        capsys.readouterr().err
    assert main(["replay", str(log), "--out", str(tmp_path / "o.csv")]) == 0
    # a device is written as it is: its folder need not be writable (/dev is not, but root's)
    monkeypatch.setattr(paths.os, "access", lambda p, mode: Path(p) != Path("/dev"))
    assert main(["replay", str(log), "--out", "/dev/null"]) == 0

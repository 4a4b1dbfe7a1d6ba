"""Gaps found by planting bugs in the code of the sessions of 2026-12-21 (a mutation
review, round 5): each test fails with one planted bug that the rest of the suite let
through, and says what a user would have seen.

- the ring's last entry at the start (kernel.init_state): a window reaching back to it at
  the 63rd interval counted the start heading as rotation;
- the state check (kernel.is_state): every packed setting, a NaN where the settings have a
  number, not only the fields the damaged-state test changes;
- run_arrays from a kept state: the state given is not written (its particles);
- PdrSettings: between 0 and the least value (1e-9), zupt_fraction included.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np
import pytest

from hde_link.core import Interval, initial_state, layout, run_arrays, settings_for, step


def _headings_from(psi0_rad: float) -> np.ndarray:
    """pf, robot: 62 short straight intervals (3.1 m, under the 4 m window, so the window
    at the 62nd reaches back to the ring's last entry, not yet written), then a turn that
    ends the run (an epoch that reads that window's rotation) and 200 m of corridor.
    Headings less the start heading."""
    s = settings_for("robot", "pf")
    n1, n = 62, 262
    dur, length, dpsi = np.full(n, 0.5), np.full(n, 0.05), np.zeros(n)
    dpsi[n1], length[n1] = math.pi / 2, 1.0
    dpsi[n1 + 1:], length[n1 + 1:] = 0.001, 0.3
    _, out, ok = run_arrays(s, dur, dpsi, length, psi0_rad=psi0_rad)
    assert ok.all()
    return out[:, 0] - psi0_rad


@pytest.mark.parametrize("turns", [1, 1000])
def test_a_start_whole_turns_round_changes_no_heading_at_the_rings_last_entry(turns):
    """Every ring entry starts at the start heading, the last (index RING - 1) too: with it
    left at 0 the 62nd interval's window counted 2 pi x turns as rotation, and the pf's
    heading was 0.01 rad (1 turn) to 0.1 rad (1,000 turns) off from then on."""
    want = _headings_from(0.0)
    got = _headings_from(2.0 * math.pi * turns)
    assert np.max(np.abs(got - want)) < 1e-9


def test_every_ring_entry_starts_at_the_start_heading():
    st = initial_state(settings_for("robot", "pf"), 3.0)
    ring = st.vector[layout.S_RING_PSI:layout.S_RING_PSI + layout.RING]
    assert ring.tolist() == [3.0] * layout.RING


def _stepped_pf():
    s = settings_for("robot", "pf")
    st = initial_state(s)
    for i in range(40):
        st, _ = step(s, st, Interval(i, 0.5, 0.002 if i % 20 else 1.5, 0.4))
    return s, st


def test_a_state_with_any_one_setting_changed_is_refused():
    """The kernel's check compares every packed setting (the last, frame_refine_ratio,
    too), and a NaN where the settings have a number is not equal to it: else `step` ran a
    state with settings it was not made with."""
    s, st = _stepped_pf()
    iv = Interval(99, 0.5, 0.0, 0.3)
    for i in range(layout.N_PARAMS):
        for value in (st.params[i] + 0.5 if math.isfinite(st.params[i]) else 0.5, math.nan):
            if math.isnan(value) and math.isnan(st.params[i]):
                continue
            params = st.params.copy()
            params[i] = value
            bad = type(st)(params, st.vector, st.particles)
            with pytest.raises(ValueError, match="^state"):
                step(s, bad, iv)
            with pytest.raises(ValueError, match="^state"):
                run_arrays(s, np.ones(2), np.zeros(2), np.ones(2), state=bad)
    step(s, st, iv)  # the state itself runs


def test_a_state_made_without_a_grid_is_refused_by_settings_with_one():
    """grid_offset_deg NaN (none given) packs as NaN; settings with a grid have a number."""
    without = settings_for("robot", "paper")
    with_grid = replace(without, grid_offset_deg=10.0)
    st = initial_state(without)
    with pytest.raises(ValueError, match="^state: made with other settings"):
        step(with_grid, st, Interval(1, 0.5, 0.0, 0.3))
    with pytest.raises(ValueError, match="^state: made with other settings"):
        run_arrays(with_grid, np.ones(2), np.zeros(2), np.ones(2), state=st)


def test_run_arrays_from_a_kept_state_leaves_that_state_as_it_was():
    """A state kept (a checkpoint) and run from twice gives the same run twice: run_arrays
    works on copies of its vectors and particles (an epoch writes the particles)."""
    s, st = _stepped_pf()
    before = [a.tobytes() for a in st]
    n = 120
    turns = np.where(np.arange(n) % 30 == 29, 1.5, 0.002)
    first = run_arrays(s, np.full(n, 0.5), turns, np.full(n, 0.4), state=st)
    assert [a.tobytes() for a in st] == before
    second = run_arrays(s, np.full(n, 0.5), turns, np.full(n, 0.4), state=st)
    assert np.array_equal(first[1], second[1], equal_nan=True)
    assert first[0].particles.tobytes() == second[0].particles.tobytes()
    assert first[0].particles.tobytes() != st.particles.tobytes()  # the run had epochs


def test_pdr_settings_between_zero_and_the_least_are_refused():
    """Every PdrSettings field that must be > 0 is at least 1e-9 (docs/foot-pdr.md), as its
    message says: zupt_fraction too (the tests quote 0, which `> 0` refuses as well)."""
    from dataclasses import fields

    from hde_link.adapters.foot_pdr import PdrSettings

    at_zero = ("stance_min_s", "min_stride_m")
    for f in fields(PdrSettings):
        if f.name in at_zero:
            continue
        with pytest.raises(ValueError, match=rf"^{f.name}: 5e-10 must be .*1e-09"):
            PdrSettings(**{f.name: 5e-10})
        PdrSettings(**{f.name: 1e-9})


# --- odometry poses --------------------------------------------------------------------------

def test_a_pose_beyond_the_theta_bound_is_refused_and_one_at_it_taken():
    """|theta| at most MAX_POSE_THETA_RAD (1e7 rad): beyond it a float has lost the
    heading's precision; the bound, not ten times it."""
    from hde_link.adapters.wheel_odometry import PoseOdometry

    from hde_link.core.types import MAX_POSE_THETA_RAD

    odo = PoseOdometry()
    for theta in (1.5 * MAX_POSE_THETA_RAD, -1.5 * MAX_POSE_THETA_RAD):
        with pytest.raises(ValueError, match="beyond any odometry"):
            odo.push(0.0, 0.0, theta)
        with pytest.raises(ValueError, match="beyond any odometry"):
            odo.reset(0.0, 0.0, theta)
    assert odo.push(0.0, 0.0, MAX_POSE_THETA_RAD) is None
    inc = odo.push(0.1, 0.0, MAX_POSE_THETA_RAD, 0.1)
    assert inc is not None


# --- outputs ---------------------------------------------------------------------------------

def _parts(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".part"))


def test_an_output_has_the_permissions_a_new_file_gets_or_the_old_files(tmp_path):
    """A new output is 0666 less the umask (mkstemp makes 0600: a CSV nobody else could
    read); one written over a file keeps that file's permissions."""
    import os
    import stat

    from hde_link.io.paths import written

    mask = os.umask(0o022)
    try:
        new = tmp_path / "new.csv"
        with written(new) as fh:
            fh.write("x\n")
        assert stat.S_IMODE(new.stat().st_mode) == 0o644
        old = tmp_path / "old.csv"
        old.write_text("old\n")
        old.chmod(0o640)
        with written(old) as fh:
            fh.write("new\n")
        assert old.read_text() == "new\n" and stat.S_IMODE(old.stat().st_mode) == 0o640
    finally:
        os.umask(mask)


def test_a_set_of_outputs_one_of_which_cannot_be_put_in_place_leaves_no_part(tmp_path):
    """all_or_none: the first file's place became a folder before the set was put in place;
    the error is raised and neither new file is left behind (the second one too)."""
    from hde_link.io.paths import all_or_none, written

    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    with pytest.raises(OSError), all_or_none():
        for p in (a, b):
            with written(p) as fh:
                fh.write(p.name)
        a.mkdir()
        (a / "inside").write_text("")  # os.replace onto a folder that is not empty fails
    assert _parts(tmp_path) == [] and not b.exists()


# --- command line ----------------------------------------------------------------------------

@pytest.mark.parametrize("text", ["\u0661\u0662", "\uff11\uff12", "1_000", "\u0661.5"])
def test_a_decimal_on_the_command_line_is_in_plain_digits(text):
    """cli_args.finite, as whole_number: float() reads Arabic-Indic and full-width digits
    as 12, and 1_000 as 1000; the file readers do not."""
    import argparse

    from hde_link.cli_args import finite

    with pytest.raises(argparse.ArgumentTypeError, match="must be a number"):
        finite(text)
    assert finite("12") == 12.0 and finite("-1.5e3") == -1500.0


# --- simulator -------------------------------------------------------------------------------

SCENARIO = {"name": "t", "building": "office", "mover": "robot", "duration_s": 60, "seed": 1}


@pytest.mark.parametrize("key", ["sensor_params.stride_length_scale",
                                 "odometry_params.track_width_err",
                                 "odometry_params.wheel_radius_err"])
def test_a_scale_error_over_ten_percent_is_refused(key):
    """The 1-sigma scale errors at most 10 % (0.5 drew strides of 0 m, wheels of no
    radius): 0.1 taken, 0.2 refused naming the key."""
    from hde_link.sitl.scenario import scenario_from_dict

    table, name = key.split(".")
    scenario_from_dict({**SCENARIO, table: {name: 0.1}}, "s.toml")
    with pytest.raises(ValueError, match=rf"^s\.toml: {re.escape(key)}: must be between 0 "
                                         r"and 0\.1, got 0\.2"):
        scenario_from_dict({**SCENARIO, table: {name: 0.2}}, "s.toml")


def test_a_shortest_swing_just_over_the_longest_is_refused():
    from hde_link.sitl.scenario import scenario_from_dict

    walker = {**SCENARIO, "mover": "imu_walker"}
    scenario_from_dict({**walker, "swing": {"min_swing_s": 0.5, "max_swing_s": 0.5}}, "s.toml")
    with pytest.raises(ValueError, match=r"swing\.min_swing_s: must be at most "
                                         r"swing\.max_swing_s \(0\.5\), got 0\.55"):
        scenario_from_dict({**walker, "swing": {"min_swing_s": 0.55, "max_swing_s": 0.5}},
                           "s.toml")


def _segway() -> object:
    from hde_link.sitl.robot import Drive

    return Drive(speed_m_s=1.5, turn_rate_rad_s=1.0, corner_radius_m=1.0)


def test_a_segways_corner_at_the_start_of_a_leg_is_turned_on_the_spot():
    """A leg's first corner (here 30 deg, under the 45 deg a Segway turns while moving) has
    no segment before it in the leg to spread its first half over: it is turned on the
    spot, the whole of it, and the leg is driven along its line to its end."""
    from hde_link.sitl.behaviour import Leg
    from hde_link.sitl.robot import drive

    turn = math.radians(30.0)
    end = (10.0 + 10.0 * math.cos(turn), 10.0 * math.sin(turn))
    legs = [Leg("walk", [(0.0, 0.0), (10.0, 0.0)], [2.0]),
            Leg("walk", [(10.0, 0.0), end], [2.0])]
    m = drive(legs, _segway(), 50.0)
    assert math.hypot(m.x_m[-1] - end[0], m.y_m[-1] - end[1]) < 0.05
    assert m.theta_rad[-1] == pytest.approx(turn, abs=1e-9)
    # every sample on one of the two segments' lines (no arc off the plan)
    on_first = np.abs(m.y_m) < 0.02
    along = (m.x_m - 10.0) * math.sin(turn) - m.y_m * math.cos(turn)
    assert np.all(on_first | (np.abs(along) < 0.02))


def test_the_memory_checks_time_for_a_wheeled_mover_is_no_less_than_its_drive():
    """simulation._driving_s is what the memory check plans with: at least the time the
    drive takes, a turn on the spot at every corner of a leg (a zigzag of 10 corners here)."""
    from hde_link.sitl.behaviour import Leg
    from hde_link.sitl.robot import Drive, drive
    from hde_link.sitl.simulation import _driving_s

    pts = [(2.0 * ((k + 1) // 2), 2.0 * (k // 2)) for k in range(12)]
    legs = [Leg("walk", pts, [2.0] * (len(pts) - 1))]
    for drv in (Drive(), _segway()):
        m = drive(legs, drv, 50.0)
        assert _driving_s(legs, drv) >= m.t_s[-1] - m.t_s[0]


@pytest.mark.parametrize(("table", "field", "value", "said"), [
    ("gait", "room_stride_m", (0.0, 0.5), r"gait\.room_stride_m: must be between 0\.1 and 3"),
    ("behaviour", "start_m", (math.nan, 5.0), r"start\.position_m: must be a finite number"),
    ("behaviour", "stand_s", (5.0, -1.0), r"behaviour_params\.stand_s: must be"),
])
def test_a_pair_of_values_in_a_scenario_changed_in_python_is_checked(table, field, value, said):
    """check_scenario (simulate's first step for a Scenario object) checks each number of a
    pair (a range, a position) as a file's are: a room stride of 0 m never gets anywhere."""
    from dataclasses import replace

    from hde_link.sitl.scenario import check_scenario, load_scenario

    sc = load_scenario("office_walk")
    bad = replace(sc, **{table: replace(getattr(sc, table), **{field: value})})
    with pytest.raises(ValueError, match=said):
        check_scenario(bad)
    assert check_scenario(sc) is sc


@pytest.mark.parametrize("text", ["out/", "out\\", "a/b/"])
def test_an_output_named_with_a_trailing_slash_or_backslash_is_a_folder(text):
    import argparse

    from hde_link.cli_args import file_path

    with pytest.raises(argparse.ArgumentTypeError, match="names a folder"):
        file_path(text)
    assert str(file_path("/")) == "/" and str(file_path("out.csv")) == "out.csv"

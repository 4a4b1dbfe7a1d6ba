"""Review of the pose CSV reader (`--format poses`) and `--counter-bits`, as a hostile user
and a robot engineer would try them: what holds, and the problems the review found (each
failed before its fix)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hde_link.cli import main
from hde_link.io.errors import InputError
from hde_link.io.odometry_csv import OdometryCsvOptions, read_odometry_csv
from hde_link.io.pose_csv import ROS_ODOMETRY_MAP, PoseCsvOptions, read_pose_csv, yaw_rad
from hde_link.io.sniff import guess_format
from hde_link.profiles_load import load_profile
from hde_link.replay import Track, replay_carmen, replay_pose_csv

HEADER = "t_s,x_m,y_m,theta_rad\n"
QMAP = "t=t,x=x,y=y,qx=qx,qy=qy,qz=qz,qw=qw"
KEYS = ("index", "heading_rad", "raw_heading_rad", "x_m", "y_m", "raw_x_m", "raw_y_m")


def _replay(path: Path, fn=replay_pose_csv, **kw) -> Track:
    prof = load_profile("robot")
    return fn(path, prof.core, interval_m=prof.intervals.interval_m,
              interval_deg=prof.intervals.interval_deg, **kw)


def _same(a: Track, b: Track, tol: float = 0.0) -> None:
    for k in KEYS:
        assert np.abs(getattr(a, k) - getattr(b, k)).max() <= tol, k


def _drive(n: int = 1500, dt: float = 0.1) -> list[tuple[float, float, float, float]]:
    """(t, x, y, theta) of a base in corridors: 0.5 m/s, 90 deg turns at 10 deg/s, the
    heading going on past +-pi (unwrapped)."""
    rows, x, y, th = [], 0.0, 0.0, 2.0
    for k in range(n):
        if (k // 150) % 2:
            th += math.radians(1.0)
        else:
            x, y = x + 0.05 * math.cos(th), y + 0.05 * math.sin(th)
        rows.append((100.0 + dt * k, x, y, th))
    return rows


def _csv(path: Path, rows, header: str = HEADER, fmt=repr) -> Path:
    path.write_text(header + "".join(",".join(fmt(v) for v in r) + "\n" for r in rows))
    return path


# ---------------------------------------------------------------- what holds

def test_strict_lenient_and_carmen_agree_on_a_clean_file_in_any_dress(tmp_path: Path) -> None:
    """The same poses as a CARMEN log, a pose CSV read strictly and leniently, and the CSV
    with a BOM, CRLF line ends, quoted cells and empty trailing columns: one track."""
    rows = _drive()
    log = tmp_path / "d.odom.log"
    log.write_text("".join(f"ODOM {x!r} {y!r} {th!r} 0 0 0 {t!r} h {t!r}\n"
                           for t, x, y, th in rows))
    ref = _replay(log, replay_carmen)
    plain = _csv(tmp_path / "d.poses.csv", rows)
    _same(_replay(plain), ref)
    _same(_replay(plain, lenient=True), ref)
    dressed = tmp_path / "dressed.csv"
    dressed.write_bytes(("\ufeff" + '"t_s","x_m","y_m","theta_rad",,\r\n' + "".join(
        f'"{t!r}",{x!r},"{y!r}",{th!r},,\r\n' for t, x, y, th in rows)).encode())
    assert guess_format(dressed) == "poses"
    _same(_replay(dressed), ref)


def test_quaternion_yaw_is_the_body_x_axis_heading() -> None:
    """Any norm, q or -q, any tilt: atan2 of the rotation matrix's R10, R00."""
    rng = np.random.default_rng(7)
    for _ in range(2000):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        x, y, z, w = q
        want = math.atan2(2 * (x * y + z * w), 1 - 2 * (y * y + z * z))
        for s in (1.0, -1.0, 1.08, -0.93):
            assert abs(math.remainder(yaw_rad(*(s * q)) - want, math.tau)) < 1e-12


def test_a_quaternion_file_w_first_sign_flips_and_pi_crossings(tmp_path: Path) -> None:
    """Columns named in w-first order, q and -q alternating, a 2 deg tilt, the yaw crossing
    +-pi: the track of the same poses with theta, to rounding."""
    rows = _drive(900)
    roll = pitch = math.radians(2.0)
    qrows = []
    for k, (t, x, y, yaw) in enumerate(rows):
        cr, sr, cp, sp = (f(a / 2) for a in (roll, pitch) for f in (math.cos, math.sin))
        cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
        s = -1.0 if k % 2 else 1.0
        qrows.append((t, x, y, s * (cr * cp * cy + sr * sp * sy), s * (sr * cp * cy - cr * sp * sy),
                      s * (cr * sp * cy + sr * cp * sy), s * (cr * cp * sy - sr * sp * cy)))
    qpath = _csv(tmp_path / "q.csv", qrows, "t,x,y,qw,qx,qy,qz\n")
    track = _replay(qpath, options=PoseCsvOptions(column_map=QMAP))
    _same(track, _replay(_csv(tmp_path / "p.csv", rows)), 1e-9)
    assert track.raw_heading_rad[-1] == pytest.approx(rows[-1][3], abs=1e-9)  # unwrapped


def test_ns_stamps_near_1_7e18_keep_their_order_at_1_khz(tmp_path: Path) -> None:
    rows = [(1_700_000_000_000_000_000 + 1_000_000 * k, 0.0005 * k, 0.0, 0.0)
            for k in range(3000)]
    path = _csv(tmp_path / "ns.csv", rows, fmt=str)
    log = read_pose_csv(path, options=PoseCsvOptions(time_unit="ns"))
    assert np.diff(log.t_s).min() > 0.0009 and not log.notes


def test_few_rows_and_bad_quaternions(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no pose row"):
        read_pose_csv(_csv(tmp_path / "h.csv", []))
    one = _replay(_csv(tmp_path / "1.csv", [(0.0, 1.0, 2.0, 0.5)]))
    assert one.index.tolist() == [0] and one.heading_rad[0] == 0.5
    same = _replay(_csv(tmp_path / "s.csv", [(0.0, 1.0, 2.0, 0.5)] * 20))
    assert same.index.tolist() == [0] and "19 row(s) repeated" in same.notes[0]
    nan = _csv(tmp_path / "n.csv", [(0, 0, 0, 0, 0, 0, 1), (0.1, 0.1, 0, 0, 0, "nan", 1),
                                    (0.2, 0.2, 0, 0, 0, 0, 1)], "t,x,y,qx,qy,qz,qw\n", str)
    opts = PoseCsvOptions(column_map=QMAP)
    with pytest.raises(InputError, match=r"n\.csv:3: qz is not finite"):
        read_pose_csv(nan, options=opts)
    assert read_pose_csv(nan, options=opts, lenient=True).line_index.tolist() == [0, 2]


@pytest.mark.parametrize(("header", "want"), [
    ("t_s,x_m,y_m,theta_rad,v_m_s,frame", "poses"),
    ("seq,t_s,x_m,y_m,theta_rad,gz_rad_s", "poses"),
    ("t_s,left_m,right_m", "wheels"),
    ("t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2", "imu-csv"),
    ("odom_index,x_m,y_m,theta_rad", "a reference"),
    ("%time,field.header.stamp,field.pose.pose.position.x,field.pose.pose.position.y,"
     "field.pose.pose.orientation.x,field.pose.pose.orientation.y,"
     "field.pose.pose.orientation.z,field.pose.pose.orientation.w", "--time-unit ns"),
])
def test_format_guesses(tmp_path: Path, header: str, want: str) -> None:
    path = tmp_path / "g.csv"
    path.write_text(header + "\n")
    if want.startswith(("a ", "--")):
        with pytest.raises(InputError, match=want):
            guess_format(path)
        if "ns" in want:
            assert guess_format(path, ROS_ODOMETRY_MAP) == "poses"
    else:
        assert guess_format(path) == want


@pytest.mark.parametrize(("counts", "ticks"), [
    ([(65500, 65500), (65530, 65530), (24, 24)], 60),  # unsigned, forward through 0
    ([(40, 40), (10, 10), (65516, 65516)], -60),  # unsigned, backward through 0
    ([(32700, 32700), (32750, 32750), (-32750, -32750)], 86),  # signed, 32767 -> -32768
    ([(32750, 32750), (32800, 32800), (-32686, -32686)], 100),  # unsigned, then signed
])
def test_16_bit_counter_wraps(tmp_path: Path, counts, ticks: int) -> None:
    path = _csv(tmp_path / "w.csv", [(0.1 * k, a, b) for k, (a, b) in enumerate(counts)],
                "t_s,left_m,right_m\n", str)
    odo = read_odometry_csv(path, "wheels", track_width_m=0.4, options=OdometryCsvOptions(
        wheel_totals=True, metres_per_tick=1e-4, counter_bits=16))
    assert odo.values.sum(axis=0) == pytest.approx([ticks * 1e-4] * 2, abs=1e-12)
    assert not odo.notes and not odo.skips.total


# ------------------------------------- problems the review found, fixed since

def test_a_robot_restart_clock_and_odometry_replays_leniently(tmp_path: Path) -> None:
    """A 1 Hz log of a 6 m/s vehicle whose driver restarts (clock and odometry back to 0):
    lenient reading takes it as a reset; the replay then dies, no file or line named."""
    rows = [(100.0 + k, 6.0 * k, 0.0, 0.0) for k in range(50)]
    rows += [(float(j), 6.0 * j, 0.0, 0.0) for j in range(30)]
    path = _csv(tmp_path / "restart.poses.csv", rows)
    assert read_pose_csv(path, lenient=True).restart.sum() == 1  # the reader takes it
    track = _replay(path, lenient=True)
    assert track.distance_m[-1] == pytest.approx(6.0 * (49 + 29))
    assert main(["replay", str(path), "--lenient"]) == 0


def test_the_simulators_truth_file_is_not_taken_for_a_recording(tmp_path: Path) -> None:
    path = tmp_path / "office_robot.truth.csv"
    path.write_text("odom_index,x_m,y_m,theta_rad,t_s,x_world_m,y_world_m,theta_world_rad\n"
                    "0,0,0,0,0,0,0,0\n1,0.1,0,0,0.1,0.1,0,0\n")
    with pytest.raises(InputError, match="reference|truth|not a recording"):
        guess_format(path)


def _asks_for(path: Path, option: str) -> None:
    """Replaying `path` names `option`: in its error, or, if it replays, in a note."""
    try:
        track = _replay(path)
    except InputError as err:
        assert option in str(err)
    else:
        assert any(option in n for n in track.notes), track.notes


def test_times_in_ms_read_as_s_are_said(tmp_path: Path) -> None:
    """Rows 100 ms apart written in ms: a 200 m odometry reset is then silently travel."""
    rows = [(100.0 * k, 0.05 * k, 0.0, 0.0) for k in range(4001)]
    rows += [(100.0 * (4001 + j), 0.05 * j, 0.0, 0.0) for j in range(100)]
    path = _csv(tmp_path / "ms.poses.csv", rows)
    with pytest.raises(InputError, match="pose jumps"):  # as with --time-unit ms
        read_pose_csv(path, options=PoseCsvOptions(time_unit="ms"))
    _asks_for(path, "--time-unit")


def test_a_heading_in_degrees_read_as_radians_is_said(tmp_path: Path) -> None:
    rows = [(t, x, y, (math.degrees(th) + 180.0) % 360.0 - 180.0) for t, x, y, th in _drive()]
    path = _csv(tmp_path / "deg.poses.csv", rows)
    _asks_for(path, "--heading-unit")


def test_a_bad_row_written_twice_costs_those_two_rows_only(tmp_path: Path) -> None:
    rows = [(0.1 * k, 0.05 * k, 0.0, 0.0) for k in range(40)]
    rows[20] = (rows[20][0], rows[20][1] + 40.0, 0.0, 0.0)
    rows.insert(21, rows[20])  # the logger wrote the bad record twice
    log = read_pose_csv(_csv(tmp_path / "twice.csv", rows), lenient=True)
    assert log.line_index.tolist() == [k for k in range(41) if k not in (20, 21)]
    assert not log.restart.any()  # today: row 21 taken as a reset, good row 22 skipped


def test_8_bit_counters_in_lockstep_through_0_are_taken_for_a_reset_and_said(
        tmp_path: Path) -> None:
    """Both counts 0 after others is a counter reset (a power cycle), as documented, also
    where, unwrapped, it could be a step of counters that wrap: on a real base the two
    wheels' counts differ, so both at 0 together is a reset; here, in lockstep, it costs
    the travel of those rows, and a note says so."""
    rows = [(0.1 * k, (32 * k) % 256, (32 * k) % 256) for k in range(65)]
    path = _csv(tmp_path / "u8.csv", rows, "t_s,left_m,right_m\n", str)
    odo = read_odometry_csv(path, "wheels", track_width_m=0.4, options=OdometryCsvOptions(
        wheel_totals=True, metres_per_tick=1e-3, counter_bits=8))
    assert odo.values.sum(axis=0) == pytest.approx([56 * 32e-3] * 2)  # 8 rows of 64 reset
    assert any("both 0 after others at 8 row(s)" in n for n in odo.notes), odo.notes


def test_a_row_cut_short_of_the_header_is_a_truncated_row(tmp_path: Path) -> None:
    path = tmp_path / "cut.csv"
    path.write_text("t_s,x_m,y_m,theta_rad,v_m_s\n0,0,0,0,0.5\n0.1,0.05,0,0.1234,0.5\n"
                    "0.2,0.1,0,0.1\n")  # 0.1234 cut to 0.1
    with pytest.raises(InputError, match=r"cut\.csv:4: .*truncated"):
        read_pose_csv(path)


def test_ns_stamps_without_time_unit_ask_for_it(tmp_path: Path) -> None:
    path = _csv(tmp_path / "ns.csv", [(1_700_000_000_000_000_000, 0, 0, 0)], fmt=str)
    with pytest.raises(InputError, match="--time-unit"):
        read_pose_csv(path)

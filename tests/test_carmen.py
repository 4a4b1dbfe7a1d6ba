"""CARMEN logs: bad lines are named, or skipped and counted; a bad clock is reported."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hde_link.io.carmen import read_carmen, read_reference
from hde_link.io.errors import InputError


def _log(tmp_path: Path, lines: list[str]) -> Path:
    """A log of these lines after a comment; a lone surrogate stands for a byte that is not
    UTF-8 (written as that byte)."""
    path = tmp_path / "x.odom.log"
    path.write_bytes(("# a comment\n" + "\n".join(lines) + "\n").encode("utf-8",
                                                                         "surrogateescape"))
    return path


def _odom(i: int, x: float, t: float) -> str:
    return f"ODOM {x:.3f} 0 0 0 0 0 {t} host {t}"


def test_a_pose_jump_is_an_error_naming_the_line(tmp_path):
    lines = [_odom(i, 0.1 * i, i) for i in range(10)]
    lines[5] = _odom(5, 40.0, 5)
    with pytest.raises(InputError, match=r"x.odom.log:7: pose jumps"):
        read_carmen(_log(tmp_path, lines))
    log = read_carmen(_log(tmp_path, lines), lenient=True)
    assert log.skips.total == 1 and 5 not in log.line_index.tolist()


def test_a_clock_going_backwards_is_reported_or_refused(tmp_path):
    lines = [_odom(i, 0.1 * i, i) for i in range(10)]
    lines[4] = _odom(4, 0.4, 1.5)
    log = read_carmen(_log(tmp_path, lines))
    assert len(log.x_m) == 10
    assert any("goes backwards" in n and "line 6" in n for n in log.notes)
    with pytest.raises(InputError, match=r"x.odom.log:6: timestamp goes backwards"):
        read_carmen(_log(tmp_path, lines), strict_time=True)


def test_strict_time_names_the_first_bad_line_whichever_way_it_is_bad(tmp_path):
    lines = [_odom(i, 0.1 * i, i) for i in range(10)]
    lines[4] = _odom(4, 0.4, 1e7)  # one line a month ahead, the next ones back on time
    with pytest.raises(InputError, match=r"x.odom.log:6: timestamp jumps ahead more than"):
        read_carmen(_log(tmp_path, lines), strict_time=True)
    notes = read_carmen(_log(tmp_path, lines)).notes
    assert any("jumps ahead" in n and "line 6" in n for n in notes)
    assert any("goes backwards" in n and "line 7" in n for n in notes)


def test_a_file_without_odom_lines_is_an_error(tmp_path):
    with pytest.raises(InputError, match="no ODOM line"):
        read_carmen(_log(tmp_path, ["FLASER 1 2 3", "# nothing"]))


def test_other_messages_do_not_shift_the_odom_numbering(tmp_path):
    lines = [_odom(0, 0, 0), "FLASER 180 1 2 3", _odom(1, 0.1, 1), _odom(2, 0.2, 2)]
    log = read_carmen(_log(tmp_path, lines))
    assert log.line_index.tolist() == [0, 1, 2] and log.file_line.tolist() == [2, 4, 5]


def test_a_byte_order_mark_does_not_hide_the_first_odom_line(tmp_path):
    path = tmp_path / "x.odom.log"
    path.write_bytes(("\ufeff" + _odom(0, 0, 0) + "\n" + _odom(1, 0.1, 1) + "\n").encode())
    assert read_carmen(path).line_index.tolist() == [0, 1]


@pytest.mark.parametrize(("bad", "pattern"), [
    ("ODOM\x00 0.2 0 0 0 0 0 2 host 2", r"x.odom.log:4: message name is not ODOM"),
    ("ODMO 0.2 0 0 0 0 0 2 host 2", r"x.odom.log:4: message name is not ODOM \('ODMO'\)"),
    ("0DOM 0.2 0 0 0 0 0 2 host 2", r"x.odom.log:4: message name is not ODOM"),
    ("ODM 0.2 0 0 0 0 0 2 host 2", r"x.odom.log:4: message name is not ODOM"),
    ("odom 0.2 0 0 0 0 0 2 host 2", r"x.odom.log:4: message name is not ODOM"),
    ("ODOM 0.2 0 0 0 0 0 2 h\udce9st 2", r"x.odom.log:4: not UTF-8 text \(byte 0xe9\)"),
    ("ODOM 1e20 0 0 0 0 0 2 host 2", r"x.odom.log:4: ODOM x is out of range"),
    ("ODOM 0.2 0 1e17 0 0 0 2 host 2", r"x.odom.log:4: ODOM theta is out of range"),
    ("ODOM 0.2 0 0 0 0 0 -1e308 host 2", r"x.odom.log:4: ODOM timestamp is out of range"),
    ("ODOM 0_2 0 0 0 0 0 2 host 2", r"x.odom.log:4: ODOM x is not a number"),
    ("ODOM 0.2 0 \uff11 0 0 0 2 host 2", r"x.odom.log:4: ODOM theta is not a number"),
    # cut inside its timestamp: what is left parses, but host and logger time are gone
    ("ODOM 0.2 0 0 0 0 0 2", r"x.odom.log:4: ODOM line has 8 fields, the log's first has 10"),
])
def test_a_damaged_or_impossible_odom_line_is_named_or_skipped_in_its_place(tmp_path, bad,
                                                                           pattern):
    lines = [_odom(0, 0, 0), _odom(1, 0.1, 1), bad, _odom(3, 0.3, 3)]
    with pytest.raises(InputError, match=pattern):
        read_carmen(_log(tmp_path, lines))
    log = read_carmen(_log(tmp_path, lines), lenient=True)
    assert log.skips.total == 1 and log.line_index.tolist() == [0, 1, 3]


@pytest.mark.parametrize("bad", ["%%%% junk", "0.2 0 0 0 0 0 2 host 2", "\x00\x00\x00"])
def test_a_line_that_is_no_carmen_message_is_named_or_counted(tmp_path, bad):
    lines = [_odom(0, 0, 0), _odom(1, 0.1, 1), bad, _odom(3, 0.3, 3)]
    with pytest.raises(InputError, match=r"x.odom.log:4: not a CARMEN message"):
        read_carmen(_log(tmp_path, lines))
    log = read_carmen(_log(tmp_path, lines), lenient=True)
    assert log.skips.total == 1 and "numbering after it is one short" in log.skips.report()
    assert log.line_index.tolist() == [0, 1, 2]  # it may have been one: nothing says so


def test_other_messages_are_skipped_but_a_byte_that_is_not_utf8_is_named(tmp_path):
    lines = [_odom(0, 0, 0), "FLASER 3 1.0 2.0 3.0", "SYNC x", "PARAM robot_name p\udcf6t",
             _odom(1, 0.1, 1)]
    with pytest.raises(InputError, match=r"x.odom.log:5: not UTF-8 text"):
        read_carmen(_log(tmp_path, lines))
    log = read_carmen(_log(tmp_path, lines), lenient=True)
    assert log.line_index.tolist() == [0, 1] and log.skips.total == 1


def test_a_log_whose_every_odom_line_is_bad_says_what_was_skipped(tmp_path):
    with pytest.raises(InputError, match=r"no usable ODOM line .*2 x ODOM x is not a number"):
        read_carmen(_log(tmp_path, ["ODOM a 0 0 0 0 0 1 h 1", "ODOM b 0 0 0 0 0 2 h 2"]),
                    lenient=True)


@pytest.mark.parametrize(("rows", "pattern"), [
    ([], "no reference pose"),
    (["0,0,0,0", "5,1,0,0", "3,2,0,0"], r"ref.csv:4: odom_index 3 is not a record number"),
    (["-5,0,0,0"], r"ref.csv:2: odom_index -5"),
    (["0.5,0,0,0"], r"ref.csv:2: odom_index 0.5"),
    # beyond any odometry, as an ODOM pose: overflowed the plot's and the score's fits, and
    # an odom_index past int64 cast to a negative line number with a RuntimeWarning
    (["0,0,0,0", "5,1e308,0,0"], r"ref.csv:3: x_m is out of range \(1e\+308; \|x_m\| <= 1e\+07\)"),
    (["0,0,-2e7,0"], r"ref.csv:2: y_m is out of range"),
    (["0,0,0,9e300"], r"ref.csv:2: theta_rad is out of range \(9e\+300; \|theta_rad\| <= 1e\+07"),
    (["1e30,0,0,0"], r"ref.csv:2: odom_index is out of range \(1e\+30;"),
    (["0,0,0,0", "1,0.1,x,0"], r"ref.csv:3: y_m is not a number \('x'\)"),
    (["0,0,0,nan"], r"ref.csv:2: theta_rad is not finite \('nan'\)"),
    (["0,0,0,0", "1,0.1"], r"ref.csv:3: a truncated row \(2 cells, 4 needed\)"),
    # a decimal comma: "1,0,5,0,0" for 1,0.5,0,0 would read y 5 and theta 0, silently
    (["0,0,0,0", "1,0,5,0,0"], r"ref.csv:3: more cells than the header has \(5, the header 4"),
])
def test_a_reference_out_of_order_or_empty_is_an_error_naming_the_line(tmp_path, rows,
                                                                        pattern):
    path = tmp_path / "ref.csv"
    path.write_text("\n".join(["odom_index,x_m,y_m,theta_rad", *rows]) + "\n")
    with pytest.raises(InputError, match=pattern):
        read_reference(path)


@pytest.mark.parametrize(("text", "pattern"), [
    ("", r"ref.csv: empty file; a reference starts with the header odom_index,x_m,y_m,theta"),
    ("index,x,y,theta\n0,0,0,0\n", r"ref.csv:1: the header is 'index,x,y,theta', not odom_"),
])
def test_a_reference_without_its_header_says_which_it_needs(tmp_path, text, pattern):
    path = tmp_path / "ref.csv"
    path.write_text(text)
    with pytest.raises(InputError, match=pattern):
        read_reference(path)


def test_a_reference_that_is_not_utf8_is_named_with_its_line(tmp_path):
    path = tmp_path / "ref.csv"
    path.write_bytes(b"odom_index,x_m,y_m,theta_rad\n0,0,0,0\n1,0\xff,0,0\n")
    with pytest.raises(InputError, match=r"ref.csv:3: not UTF-8 text"):
        read_reference(path)


def test_a_lenient_odometry_reset_costs_one_line_and_the_track_does_not_jump(tmp_path):
    from hde_link.core import Settings
    from hde_link.replay import replay_carmen

    lines = [_odom(i, 0.1 * i + (20.0 if i >= 50 else 0.0), i) for i in range(200)]
    path = _log(tmp_path, lines)
    with pytest.raises(InputError, match=r"x.odom.log:52: pose jumps"):
        read_carmen(path)
    log = read_carmen(path, lenient=True)
    assert log.skips.total == 1 and len(log.x_m) == 199
    assert 50 not in log.line_index.tolist()
    assert log.restart.tolist().count(True) == 1 and bool(log.restart[50])
    assert log.restart_from[50].tolist()[:3] == [25.0, 0.0, 0.0]  # the skipped line's pose
    assert np.isnan(log.restart_from[49]).all()
    track = replay_carmen(path, Settings(), lenient=True)
    # 199 steps less the jump: the step on from the skipped line is travel; not 20 m more
    assert float(track.distance_m[-1]) == pytest.approx(0.1 * 198, abs=1e-6)
    assert any("taken up again" in n and "line 53" in n for n in track.notes)


def test_a_reset_of_kilometres_and_a_clock_jump_of_months_replay_in_lenient(tmp_path):
    from hde_link.core import Settings
    from hde_link.replay import replay_carmen

    lines = [_odom(i, 0.1 * i + (2000.0 if i >= 50 else 0.0), i + (1e7 if i >= 150 else 0))
             for i in range(200)]
    path = _log(tmp_path, lines)
    track = replay_carmen(path, Settings(), lenient=True)
    assert float(track.distance_m[-1]) == pytest.approx(0.1 * 198, abs=1e-6)
    assert track.health is not None and track.health.rejected == 0
    assert any("jumps ahead more than 604800 s" in n and "line 152" in n for n in track.notes)
    with pytest.raises(InputError, match=r"x.odom.log:152: timestamp jumps ahead"):
        replay_carmen(path, Settings(), lenient=True, strict_time=True)


def test_a_lenient_single_outlier_line_costs_one_line_and_is_no_restart(tmp_path):
    lines = [_odom(i, 0.1 * i, i) for i in range(20)]
    lines[5] = _odom(5, 40.0, 5)
    log = read_carmen(_log(tmp_path, lines), lenient=True)
    assert log.skips.total == 1 and len(log.x_m) == 19 and not log.restart.any()


def test_skips_of_one_kind_but_different_size_are_reported_as_one_reason(tmp_path):
    lines = [_odom(i, 0.1 * i, i) for i in range(20)]
    for k, at in enumerate((4, 9, 14)):  # single outliers of 20, 30 and 40 m
        lines[at] = _odom(at, 10.0 * (k + 2), at)
    lines[17] = "ODOM 1.7 0 0"
    log = read_carmen(_log(tmp_path, lines), lenient=True)
    report = log.skips.report()
    assert "3 x pose jumps more than 5 m;" in report
    assert "1 x ODOM line has too few fields (" in report
    with pytest.raises(InputError, match=r"x.odom.log:6: pose jumps more than 5 m \(19.70 m "):
        read_carmen(_log(tmp_path, lines))


def test_odom_fields_after_the_tenth_are_unknown_fields_read_around_and_noted(tmp_path):
    lines = [_odom(i, 0.1 * i, i) for i in range(6)]
    lines[3] += " 7.5 extra"
    log = read_carmen(_log(tmp_path, lines))
    assert len(log.x_m) == 6 and log.x_m[3] == pytest.approx(0.3)
    assert [n for n in log.notes if "more than the 10 fields" in n] == [
        "1 ODOM line(s) have more than the 10 fields of an ODOM message, first at line 5 "
        "(12 fields): the fields after the 10th are not read"]
    assert not read_carmen(_log(tmp_path, lines[:3])).notes  # ten fields: nothing to say
    lines[0] += " 7.5"  # on the first line too: the others are not "cut short" for it
    log = read_carmen(_log(tmp_path, lines))
    assert len(log.x_m) == 6 and "2 ODOM line(s) have more than the 10 fields" in log.notes[0]


def test_a_corrupt_line_written_twice_costs_those_two_lines_only(tmp_path: Path) -> None:
    """Lenient: the copy of a line skipped for a jump is no reset to go on from (the pose
    CSV reader drops such copies too): both are skipped, the lines after them are kept."""
    lines = [f"ODOM {0.1 * k:.1f} 0 0 0 0 0 {k} h {k}" for k in range(10)]
    lines[5:5] = ["ODOM 50.0 0 0 0 0 0 4.5 h 4.5"] * 2
    path = tmp_path / "dup.odom.log"
    path.write_text("\n".join(lines) + "\n")
    log = read_carmen(path, lenient=True)
    assert log.line_index.tolist() == [0, 1, 2, 3, 4, 7, 8, 9, 10, 11]
    assert not log.restart.any() and log.x_m[-1] == 0.9 and log.skips.total == 2

"""CARMEN logs: bad lines are named, or skipped and counted; a bad clock is reported."""

from __future__ import annotations

from pathlib import Path

import pytest

from hde_link.io.carmen import read_carmen
from hde_link.io.errors import InputError


def _log(tmp_path: Path, lines: list[str]) -> Path:
    path = tmp_path / "x.odom.log"
    path.write_text("# a comment\n" + "\n".join(lines) + "\n")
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
    assert any("goes backwards" in n and "line 6" in n for n in log.time_notes)
    with pytest.raises(InputError, match=r"x.odom.log:6: timestamp goes backwards"):
        read_carmen(_log(tmp_path, lines), strict_time=True)


def test_a_file_without_odom_lines_is_an_error(tmp_path):
    with pytest.raises(InputError, match="no ODOM line"):
        read_carmen(_log(tmp_path, ["FLASER 1 2 3", "# nothing"]))


def test_other_messages_do_not_shift_the_odom_numbering(tmp_path):
    lines = [_odom(0, 0, 0), "FLASER 180 1 2 3", _odom(1, 0.1, 1), _odom(2, 0.2, 2)]
    log = read_carmen(_log(tmp_path, lines))
    assert log.line_index.tolist() == [0, 1, 2] and log.file_line.tolist() == [2, 4, 5]

"""The intervals format: the SITL's footfall walker replays, and bad rows are named."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from hde_link.sitl.run import main_run

from hde_link.cli import main
from hde_link.io.errors import InputError
from hde_link.io.intervals_csv import read_intervals_csv
from hde_link.io.sniff import guess_format

HEADER = "index,t_s,dpsi_rad,length_m"


def _write(tmp_path: Path, rows: list[str]) -> Path:
    path = tmp_path / "w.intervals.csv"
    path.write_text(HEADER + "\n" + "\n".join(rows) + "\n")
    return path


def test_a_simulated_walk_at_footfall_level_replays_and_hde_holds_its_heading(tmp_path):
    """`sitl run office_walk` (an hour, nIMU-like drift): replayed as it was written, the
    corrected heading stays within a few degrees of the truth while PDR alone drifts off."""
    assert main_run(["office_walk", "--out", str(tmp_path)]) == 0
    rec = tmp_path / "office_walk.intervals.csv"
    assert guess_format(rec) == "intervals"
    truth = np.genfromtxt(tmp_path / "office_walk.truth.csv", delimiter=",", names=True)
    err = {}
    for method in ("none", "pf"):
        out = tmp_path / f"{method}.csv"
        assert main(["replay", str(rec), "--method", method, "--out", str(out),
                     *(["--plot", str(tmp_path / "pf.png")] if method == "pf" else [])]) == 0
        track = np.genfromtxt(out, delimiter=",", names=True)
        assert track["index"].tolist() == truth["index"].tolist()
        e = np.radians(track["heading_deg"]) - (truth["heading_rad"] - truth["heading_rad"][0])
        err[method] = np.degrees(np.abs((e + math.pi) % (2 * math.pi) - math.pi)).mean()
    assert err["none"] > 20.0 and err["pf"] < 2.0
    assert (tmp_path / "pf.png").stat().st_size > 10_000


@pytest.mark.parametrize(("rows", "pattern"), [
    (["0,0,0.1,0", "1,1,0,1"], r"w.intervals.csv:2: the first row is the start"),
    (["0,0,0,0", "1,1,0"], r"w.intervals.csv:3: a truncated row"),
    (["0,0,0,0", "1,1,x,1"], r"w.intervals.csv:3: dpsi_rad is not a number \('x'\)"),
    (["0,0,0,0", "1,1,nan,1"], r"w.intervals.csv:3: dpsi_rad is not finite"),
    (["0,0,0,0", "1,1,0.1,"], r"w.intervals.csv:3: length_m is empty"),
    (["0,0,0,0", "1,1,0,1", "1,2,0,1"], r"w.intervals.csv:4: index does not increase"),
    (["0,0,0,0", "1,1,0,1", "2,0.5,0,1"], r"w.intervals.csv:4: t_s goes backwards"),
    (["0,0,0,0", "1,1,0,-1"], r"w.intervals.csv:3: length_m is negative"),
    (["0,0,0,0", "1,1,100,1"], r"w.intervals.csv:3: dpsi_rad is beyond any mover"),
    (["0,0,0,0", "1.5,1,0,1"], r"w.intervals.csv:3: index is not a whole number"),
    (["0,0,0,0", "1e300,1,0,1"], r"w.intervals.csv:3: index is not a whole number 0 .. 2\^53"),
    (["-1,0,0,0", "1,1,0,1"], r"w.intervals.csv:2: index is not a whole number"),
    (["0,0,0,0"], r"w.intervals.csv: no interval"),
    (["0,0,0,0", "1,1.1,0,999"], r"w.intervals.csv:3: length_m is faster than any mover "
                                 r"\(999 m in 1.1 s; at most 50 m/s\)"),
])
def test_a_bad_row_is_named(tmp_path, rows, pattern):
    with pytest.raises(InputError, match=pattern):
        read_intervals_csv(_write(tmp_path, rows))


def test_lenient_skips_and_counts_a_bad_row_and_says_its_turn_is_lost(tmp_path, capsys):
    path = _write(tmp_path, ["0,0,0,0", "1,1,0.1,1", "2,2,oops,1", "3,3,0.2,1"])
    rec = read_intervals_csv(path, lenient=True)
    assert rec.index.tolist() == [0, 1, 3] and rec.skips.total == 1
    assert main(["replay", str(path)]) == 2
    assert "w.intervals.csv:4: dpsi_rad is not a number" in capsys.readouterr().err
    assert main(["replay", str(path), "--lenient", "--method", "none"]) == 0
    out = capsys.readouterr().out
    assert "1 x dpsi_rad is not a number" in out and "heading changes are lost" in out


@pytest.mark.parametrize("t_jump", ["1e7", "0.5"])  # a month ahead, or back
def test_lenient_takes_a_clock_set_again_and_keeps_the_rest_of_the_file(tmp_path, capsys,
                                                                        t_jump):
    rows = ["0,0,0,0", "1,1,0.1,1", f"2,{t_jump},0.2,1"]
    rows += [f"{k},{float(t_jump) + k - 2},0.01,1" for k in range(3, 50)]
    path = _write(tmp_path, rows)
    with pytest.raises(InputError, match=r"w.intervals.csv:4: t_s goes backwards or jumps"):
        read_intervals_csv(path)
    rec = read_intervals_csv(path, lenient=True)
    assert len(rec.index) == 50 and rec.skips.total == 0 and rec.clock_restarts == [4]
    assert rec.duration_s.tolist() == [0.0, 1.0, 0.0] + [1.0] * 47
    assert main(["replay", str(path), "--lenient", "--method", "none"]) == 0
    out = capsys.readouterr().out
    assert "at 1 row(s), first at line 4: taken for a clock set again" in out
    assert "49 intervals" in out


def test_travel_without_a_clock_or_at_a_mover_s_speed_is_taken(tmp_path):
    rec = read_intervals_csv(_write(tmp_path, ["0,0,0,0", "1,0,0,999", "2,20,0,999"]))
    assert rec.length_m.tolist() == [0.0, 999.0, 999.0]  # no clock; then 50 m/s


def test_a_missing_column_is_named(tmp_path):
    path = tmp_path / "w.csv"
    path.write_text("index,t_s,dpsi_rad\n0,0,0\n")
    with pytest.raises(InputError, match=r"w.csv:1: missing column\(s\) length_m"):
        read_intervals_csv(path)


def test_turns_of_more_than_a_full_turn_get_a_note_asking_for_radians(tmp_path, capsys):
    path = _write(tmp_path, ["0,0,0,0", "1,1,0.1,1", "2,2,45,1", "3,3,-30,1"])
    assert main(["replay", str(path), "--method", "none"]) == 0
    out = capsys.readouterr().out
    assert "more than a full turn in one interval at 2 row(s), first at index 2" in out


def test_columns_it_does_not_read_get_a_note_and_a_trailing_comma_none(tmp_path, capsys):
    path = tmp_path / "w.intervals.csv"
    path.write_text("index,t_s,dpsi_rad,length_m,speed_m_s,\n0,0,0,0,0,\n1,1,0.1,1,1,\n")
    assert read_intervals_csv(path).unused_columns == ("speed_m_s",)
    assert main(["replay", str(path), "--method", "none"]) == 0
    out = capsys.readouterr().out
    assert "column(s) speed_m_s not read (an intervals CSV has index, t_s, dpsi_rad, " \
           "length_m)" in out
    assert read_intervals_csv(_write(tmp_path, ["0,0,0,0", "1,1,0.1,1"])).unused_columns == ()


def _square_rows(length_m: float, corner_rows: int = 1) -> list[str]:
    """A robot driving four laps of a 20 m square in rows of `length_m`, its heading
    drifting 0.5 deg/m, at 0.5 m/s; each corner `corner_rows` rows turning 90 deg in all
    on the spot."""
    rows, k, t = ["0,0,0,0"], 0, 0.0
    per_side = round(20.0 / length_m)
    for _ in range(16):
        for _ in range(per_side):
            k, t = k + 1, t + length_m / 0.5
            rows.append(f"{k},{t:.4f},{math.radians(0.5) * length_m:.9e},{length_m}")
        for _ in range(corner_rows):
            k, t = k + 1, t + 2.0 / corner_rows
            rows.append(f"{k},{t:.4f},{math.pi / 2 / corner_rows:.9e},0")
    return rows


def test_intervals_too_fine_for_the_core_get_a_note_saying_what_it_costs(tmp_path, capsys):
    """The core judges straight travel on its last 63 interval ends: rows of 3 mm (a wheel
    log written record by record) give it no straight window at all, which the summary's
    counters show and a note explains; rows of 0.3 m (the wheel adapter's) are corrected,
    also with corners of 90 rows of 1 deg (turns on the spot move nothing: not counted)."""
    for length_m, corner_rows, compliant in ((0.3, 1, True), (0.3, 90, True), (0.003, 1, False)):
        path = _write(tmp_path, _square_rows(length_m, corner_rows))
        assert main(["replay", str(path), "--profile", "robot"]) == 0
        out = capsys.readouterr().out
        counters = next(ln for ln in out.splitlines() if ln.strip().startswith("core"))
        assert (" 0 compliant" not in counters) == compliant, counters
        said = "no window can be judged straight: no correction at all; intervals of 0.19 m"
        assert (said in out) != compliant, out
        final = float(re.search(r"corrected (-?[0-9.]+) deg", out).group(1))  # true: 1440
        # raw ends 160 deg off; measured: 3.8 deg off with 0.3 m rows, 160 with 3 mm rows
        assert (abs(final - 1440.0) < 10.0) == compliant, final

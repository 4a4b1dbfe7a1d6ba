"""The `hde-link` command: help, replay and its output contract, bad files, demo, eval, bench."""

from __future__ import annotations

import csv
import json
import math
import re
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hde_link.cli import build_parser, main
from hde_link.cli_replay import FORMAT_OPTIONS
from hde_link.io.paths import recorded_data_dir
from hde_link.io.sniff import guess_format

DATA = recorded_data_dir()
ROBOT, FOOT = DATA / "robot", DATA / "foot"
needs_robot = pytest.mark.skipif(not ROBOT.is_dir(), reason=f"no robot logs at {ROBOT}")
needs_foot = pytest.mark.skipif(not FOOT.is_dir(), reason=f"no foot IMU walks at {FOOT}")
CONTRACT = ["index", "t_s", "heading_deg", "raw_heading_deg", "x_m", "y_m"]


def odom_lines(n_side: int = 60, step_m: float = 0.25, drift_deg_m: float = 1.0) -> list[str]:
    """ODOM lines of a robot driving squares whose odometry heading drifts with distance."""
    lines, x, y, th, t = [], 0.0, 0.0, 0.3, 100.0
    for k in range(4 * 3 * n_side):
        if k and k % n_side == 0:
            th += math.pi / 2
        th += math.radians(drift_deg_m) * step_m
        x, y, t = x + step_m * math.cos(th), y + step_m * math.sin(th), t + 0.5
        wrapped = math.remainder(th, math.tau)
        lines.append(f"ODOM {x:.6f} {y:.6f} {wrapped:.6f} 0.5 0 0 {t:.3f} host {t:.3f}")
    return lines


def write_log(tmp_path: Path, lines: list[str], name: str = "run.odom.log") -> Path:
    path = tmp_path / name
    path.write_text("# a CARMEN log\n" + "\n".join(lines) + "\n", encoding="utf-8")
    return path


def read_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(path, encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    with open(path, encoding="utf-8") as fh:
        return fh.readline().strip().split(","), rows


def test_help_of_every_command_exits_zero(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    top = capsys.readouterr().out
    for command in ("replay", "demo", "eval", "bench", "sitl"):
        assert command in top
    for argv in (["replay"], ["demo"], ["eval", "robot"], ["eval", "foot"], ["eval", "sitl"],
                 ["bench", "core"], ["bench", "pdr"], ["bench", "replay"], ["sitl", "run"]):
        assert main([*argv, "--help"]) == 0, argv
        assert "usage: hde-link " + " ".join(argv) in capsys.readouterr().out


def test_module_runs_as_a_program() -> None:
    done = subprocess.run([sys.executable, "-m", "hde_link.cli", "--help"], capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 0 and "replay" in done.stdout


def test_the_program_runs_main_with_one_blas_thread_and_ends_frozen() -> None:
    # `hde-link` sets OPENBLAS_NUM_THREADS before numpy is first imported, which only works
    # while importing the command's module does not import numpy; its exit status is main's
    code = ("import os, sys, gc; import hde_link.cli as c; assert 'numpy' not in sys.modules; "
            "os.environ.pop('OPENBLAS_NUM_THREADS', None); sys.argv[1:] = ['replay']; "
            "status = c.command(); import numpy; "
            "assert os.environ['OPENBLAS_NUM_THREADS'] == '1' and gc.get_freeze_count() > 0; "
            "sys.exit(status)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=False)
    assert done.returncode == 2, done.stderr  # `replay` without a log: a usage error
    assert "usage:" in done.stderr and "Traceback" not in done.stderr


def test_no_command_or_unknown_option_is_a_usage_error() -> None:
    assert main([]) == 2
    assert main(["replay", "x.log", "--no-such-option"]) == 2


@needs_robot
def test_replay_of_a_real_log_keeps_the_output_contract(tmp_path: Path) -> None:
    log = ROBOT / "csail.odom.log"
    odom = [ln.split() for ln in log.read_text().splitlines() if ln.startswith("ODOM ")]
    out = tmp_path / "out" / "csail.csv"
    assert main(["replay", str(log), "--out", str(out)]) == 0
    header, rows = read_csv(out)
    assert header[:6] == CONTRACT
    assert len(rows) == len(odom)
    assert [int(r["index"]) for r in rows] == list(range(len(odom)))
    assert float(rows[0]["heading_deg"]) == pytest.approx(math.degrees(float(odom[0][3])),
                                                          abs=1e-5)
    assert float(rows[0]["raw_heading_deg"]) == float(rows[0]["heading_deg"])
    raw = [float(r["raw_heading_deg"]) for r in rows]
    assert max(abs(b - a) for a, b in zip(raw, raw[1:], strict=False)) < 180  # not wrapped


def test_replay_summary_without_out(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = write_log(tmp_path, odom_lines())
    assert main(["replay", str(log)]) == 0
    out = capsys.readouterr().out
    assert "carmen, profile robot" in out and "720 ODOM lines" in out
    assert "skipped   nothing" in out and "final raw" in out


def test_method_none_passes_the_input_through(tmp_path: Path) -> None:
    log, out = write_log(tmp_path, odom_lines()), tmp_path / "none.csv"
    assert main(["replay", str(log), "--method", "none", "--out", str(out)]) == 0
    _, rows = read_csv(out)
    assert all(r["heading_deg"] == r["raw_heading_deg"] and r["x_m"] == r["raw_x_m"]
               for r in rows)


def test_format_is_guessed_from_the_content(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    log = write_log(tmp_path, odom_lines(), name="no_suffix.txt")
    assert main(["replay", str(log)]) == 0
    assert "no_suffix.txt: carmen" in capsys.readouterr().out
    imu = tmp_path / "walk.log"
    imu.write_text("t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n0,0,0,0,0,0,9.8\n")
    assert main(["replay", str(imu)]) == 2  # read as imu-csv: too short to be a walk
    assert "fewer than 2 usable samples" in capsys.readouterr().err
    params = [f"PARAM robot_param_{k} {k}" for k in range(2000)]  # a CARMEN log's header
    assert guess_format(write_log(tmp_path, params + odom_lines(), "params.log")) == "carmen"
    bom = tmp_path / "excel.csv"  # a spreadsheet's CSV starts with a byte-order mark
    bom.write_bytes(b"\xef\xbb\xbft_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n")
    assert guess_format(bom) == "imu-csv"
    unknown = tmp_path / "notes.txt"
    unknown.write_text("hello,world\n1,2\n")
    assert main(["replay", str(unknown)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hde-link: error: ") and "carmen" in err and "imu-csv" in err
    assert "intervals" in err
    gyro = tmp_path / "x.gyro.csv"  # the simulator's z gyro alone: not a recording
    gyro.write_text("t_s,gz_rad_s\n0,0.01\n0.01,0.01\n")
    assert main(["replay", str(gyro)]) == 2
    assert f"{gyro}:1: a z gyro's samples alone (the simulator's NAME.gyro.csv, for the " \
        "links), not a recording" in capsys.readouterr().err
    own = tmp_path / "own.csv"  # a user's IMU: the --column-map is named, then the fields
    own.write_text("time,GyroX,GyroY,GyroZ,AccX,AccY,AccZ\n0,0,0,0,0,0,9.8\n")
    assert main(["replay", str(own)]) == 2
    assert "with columns of other names --column-map" in capsys.readouterr().err
    assert main(["replay", str(own), "--format", "imu-csv"]) == 2
    assert "--column-map t=...,gx=...,az=... names the file's own columns" in \
        capsys.readouterr().err


@pytest.mark.parametrize(("text", "args", "said"), [
    ("", [], r"empty\.csv: empty file$"),
    ("# a log\n\n# more\n", [], r"only blank or # comment lines \(3 read\): no ODOM line"),
    # a column map says the file is an IMU CSV: the reader then names the missing column
    ("t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n0,0,0,0,0,0,9.8\n",
     ["--column-map", "t=time"], r"line 1: missing column\(s\) time \(header has: t_s,"),
])
def test_a_file_of_no_format_says_what_it_holds(tmp_path: Path, text: str, args: list[str],
                                               said: str,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "empty.csv"
    path.write_text(text)
    assert main(["replay", str(path), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert re.search(said, err) and len(err.splitlines()) == 1, err


def test_bench_help_is_whole_and_an_empty_folder_is_an_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "core", "--help"]) == 0
    assert "and of the functional `step`." in capsys.readouterr().out.replace("\n", " ")
    assert main(["bench", "pdr", str(tmp_path)]) == 2
    assert capsys.readouterr().err == f"hde-link: error: {tmp_path}: no *.imu.csv\n"
    assert main(["bench", "replay", str(tmp_path)]) == 2
    assert capsys.readouterr().err == f"hde-link: error: {tmp_path}: no *.odom.log\n"
    write_log(tmp_path, odom_lines(n_side=5))
    assert main(["bench", "pdr", str(tmp_path)]) == 2
    assert "(it holds *.odom.log: `hde-link bench replay DIR` times those)" in \
        capsys.readouterr().err


def test_bench_replay_times_every_log_and_a_fresh_process(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for name in ("a", "b"):
        write_log(tmp_path, odom_lines(n_side=20), name=f"{name}.odom.log")
    assert main(["bench", "replay", str(tmp_path), "--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^a\.odom\.log +\d+\.\d\d s CPU$", out, re.M)
    assert re.search(r"^all 2 logs +\d+\.\d\d s CPU", out, re.M)
    fresh = re.search(r"^a fresh process +(\d+\.\d\d) s CPU", out, re.M)
    assert fresh and float(fresh[1]) > 0  # its Python start alone costs CPU
    assert out.count("target: under 2 s of CPU") == 2
    from hde_link.bench_replay import TARGET_CPU_S

    loaded = re.search(r"^all 2 logs +(\d+\.\d\d) s CPU", out, re.M)
    assert loaded
    for what, cpu_s in (("once loaded", float(loaded[1])), ("from a fresh process",
                                                            float(fresh[1]))):
        # the verdict follows the figure printed above it
        line = next(ln for ln in out.splitlines() if ln.startswith("target:") and what in ln)
        assert line.endswith(": met" if cpu_s < TARGET_CPU_S else ": NOT met"), (line, cpu_s)


@pytest.mark.parametrize(("bad", "reason"), [
    ("ODOM 1.0 2.0", "fields"),
    ("ODOM nan 0 0 0 0 0 500 host 500", "not finite"),
    ("ODOM 1.0 two 0 0 0 0 500 host 500", "not a number"),
])
def test_a_bad_line_is_an_error_naming_it(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                          bad: str, reason: str) -> None:
    lines = odom_lines()
    lines.insert(50, bad)
    log = write_log(tmp_path, lines)
    assert main(["replay", str(log), "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"hde-link: error: {log}:52: ") and reason in err  # comment = line 1
    assert "Traceback" not in err and not (tmp_path / "o.csv").exists()


def test_missing_file_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["replay", str(tmp_path / "nope.log")]) == 2
    assert "nope.log" in capsys.readouterr().err


def test_lenient_skips_are_counted_and_reported(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    lines = odom_lines()
    lines[100] = "ODOM 1.0 2.0"
    lines[200] = "ODOM nan 0 0 0 0 0 500 host 500"
    log, out = write_log(tmp_path, lines), tmp_path / "o.csv"
    assert main(["replay", str(log), "--lenient"]) == 0
    summary = capsys.readouterr().out
    assert "skipped   2 record(s)" in summary and "(first at lines 102, 202)" in summary
    assert main(["replay", str(log), "--lenient", "--out", str(out)]) == 0
    assert "skipped 2 record(s)" in capsys.readouterr().out
    _, rows = read_csv(out)
    index = [int(r["index"]) for r in rows]
    assert len(rows) == len(lines) - 2 and 100 not in index and 200 not in index
    assert index[-1] == len(lines) - 1  # still the ODOM line number


def test_strict_time_turns_a_frozen_clock_into_an_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    lines = odom_lines()
    lines[10] = " ".join(lines[10].split()[:7] + lines[9].split()[7:])
    log = write_log(tmp_path, lines)
    assert main(["replay", str(log)]) == 0
    assert "timestamp stands still" in capsys.readouterr().out
    assert main(["replay", str(log), "--strict-time"]) == 2
    assert f"{log}:12: timestamp stands still" in capsys.readouterr().err


def test_imu_options_on_a_carmen_log_are_an_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = write_log(tmp_path, odom_lines())
    assert main(["replay", str(log), "--inject-gyro-drift-deg-h", "100"]) == 2
    assert "only for --format imu-csv" in capsys.readouterr().err


def test_strict_time_on_an_imu_csv_is_an_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    imu = tmp_path / "w.imu.csv"
    imu.write_text("t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n0,0,0,0,0,0,9.8\n")
    assert main(["replay", str(imu), "--strict-time"]) == 2
    assert ("hde-link: error: --strict-time: only for --format carmen (this input is imu-csv)"
            in capsys.readouterr().err)


def test_plot_with_and_without_a_reference(tmp_path: Path, plotted: dict[str, object]) -> None:
    from hde_link.plot import Reference

    log = write_log(tmp_path, odom_lines())
    assert main(["replay", str(log), "--plot", str(tmp_path / "a.png")]) == 0
    ref = tmp_path / "run.reference.csv"
    ref.write_text("odom_index,x_m,y_m,theta_rad\n" + "".join(
        f"{i},{i * 0.25:.3f},0,0\n" for i in range(0, 60, 5)))
    assert main(["replay", str(log), "--plot", str(tmp_path / "b.png")]) == 0
    for name in ("a.png", "b.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert plotted["a.png"] is None  # no reference beside the log: none drawn
    beside_ref = plotted["b.png"]  # the reference beside the log, its 12 poses, both errors
    assert isinstance(beside_ref, Reference)
    assert list(beside_ref.rows) == list(range(0, 60, 5))
    for key in ("raw", "corrected"):
        errors, _ = beside_ref.errors[key]
        assert len(errors) == 12 and np.isfinite(errors).all(), key


@pytest.mark.parametrize("kind", ["folder", "broken link"])
def test_a_reference_beside_that_is_no_file_is_an_error_not_passed_over(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str) -> None:
    log = write_log(tmp_path, odom_lines())
    ref = tmp_path / "run.reference.csv"
    if kind == "folder":
        ref.mkdir()
    else:
        ref.symlink_to(tmp_path / "gone.csv")
    assert main(["replay", str(log), "--plot", str(tmp_path / "a.png")]) == 2
    assert f"{ref}: not a file (a folder, a pipe or a broken link)" in capsys.readouterr().err
    assert not (tmp_path / "a.png").exists()
    assert main(["replay", str(log), "--out", str(tmp_path / "o.csv")]) == 0  # no plot: unread


def test_a_reference_that_does_not_fit_is_an_error_naming_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = write_log(tmp_path, odom_lines())
    ref = tmp_path / "run.reference.csv"
    ref.write_text("odom_index,x_m,y_m,theta_rad\n100000,0,0,0\n")
    assert main(["replay", str(log), "--plot", str(tmp_path / "b.png")]) == 2
    assert f"{ref}: none of its 1 poses is at a record of the log" in capsys.readouterr().err


@pytest.mark.parametrize("rows", [range(0, 1), range(300, 700, 20)])
def test_a_reference_that_cannot_be_aligned_is_an_error_naming_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], rows: range) -> None:
    """One pose, or none in the log's first 50 m: it was drawn unaligned, labelled truth."""
    log = write_log(tmp_path, odom_lines())
    ref = tmp_path / "run.reference.csv"
    ref.write_text("odom_index,x_m,y_m,theta_rad\n" + "".join(
        f"{i},{i * 0.25:.3f},0,0\n" for i in rows))
    assert main(["replay", str(log), "--plot", str(tmp_path / "b.png")]) == 2
    assert (f"{ref}: cannot align it on the log: {1 if len(rows) == 1 else 0} of its poses "
            "in the log's first 50 m (2 needed;") in capsys.readouterr().err
    assert not (tmp_path / "b.png").exists()


@needs_foot
def test_a_bad_foot_reference_beside_a_walk_is_an_error_naming_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    walk = tmp_path / "w.imu.csv"
    shutil.copy(FOOT / "xio-short.imu.csv", walk)
    ref = tmp_path / "w.reference.csv"
    ref.write_text("stride,x_m,y_m\n0,0,0\n999,1,0\n")
    assert main(["replay", str(walk), "--plot", str(tmp_path / "w.png")]) == 2
    assert f"{ref}: line 3: stride 999 is beyond the walk" in capsys.readouterr().err


@pytest.mark.parametrize(("name", "content", "said"), [
    ("run.reference.csv", "odom_index,x_m,y_m,theta_rad\n0,0,0,0\n1,x,0,0\n",
     "run.reference.csv:3: x_m is not a number ('x')"),
    ("run.truth.csv", "odom_index,x_m,y_m\n", "run.truth.csv:1: the header is"),
    ("run.reference.csv", "odom_index,x_m,y_m,theta_rad\n99999,0,0,0\n",  # needs the track
     "run.reference.csv: none of its 1 poses is at a record of the log"),
])
def test_a_bad_reference_beside_the_input_is_refused_before_the_replay_writes_anything(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, content: str,
        said: str) -> None:
    log = write_log(tmp_path, odom_lines())
    (tmp_path / name).write_text(content)
    out = tmp_path / "run.hde.csv"
    assert main(["replay", str(log), "--out", str(out), "--plot", str(tmp_path / "r.png")]) == 2
    err = capsys.readouterr()
    assert said in err.err and "wrote" not in err.out
    assert not out.exists()


@needs_robot
@needs_foot
def test_the_plots_error_legend_gives_the_eval_figures(tmp_path: Path) -> None:
    """The plot's error panel says what `eval robot` / `eval foot` say of the same input."""
    from hde_link.cli_replay import replay_file
    from hde_link.eval_foot import evaluate_walk, hde_corrector
    from hde_link.eval_robot import evaluate_dir
    from hde_link.plot import reference_beside
    from hde_link.profiles_load import load_profile

    log = ROBOT / "aces.odom.log"
    track, fmt, _ = replay_file(log, progress=False)
    ref = reference_beside(log, track, fmt)
    assert ref is not None and ref.heading_rad is not None
    copy = tmp_path / "logs"
    copy.mkdir()
    for name in ("aces.odom.log", "aces.reference.csv"):
        shutil.copy(ROBOT / name, copy / name)
    [scored] = evaluate_dir(copy, load_profile("robot").core)  # replay's: the profile's
    assert f"mean {scored['raw_heading_deg']:.1f} deg after 20 m" in ref.errors["raw"][1]
    assert f"{scored['hde_heading_deg']:.1f} in its own frame" in ref.errors["corrected"][1]

    walk = FOOT / "gdinav-33.imu.csv"
    track, fmt, _ = replay_file(walk, progress=False)
    ref = reference_beside(walk, track, fmt)
    assert ref is not None and ref.heading_rad is None
    for name, correct in (("raw", None), ("corrected", hde_corrector())):
        row = evaluate_walk(walk) if correct is None else evaluate_walk(walk, correct)
        assert f"{row['final_error_pct']:.2f} % of distance" in ref.errors[name][1]
        assert ref.errors[name][0][-1] == pytest.approx(row["final_error_m"], abs=1e-6)
    assert main(["replay", str(walk), "--plot", str(tmp_path / "walk.png")]) == 0
    assert (tmp_path / "walk.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@needs_foot
def _square_wheels(tmp_path: Path, left_m: float, right_m: float) -> Path:
    """A wheels CSV: a 20 m square three times round, 0.4 m track, one wheel long."""
    rows, t = ["t_s,left_m,right_m", "0.0,0,0"], 0.0
    for _ in range(12):
        for _ in range(400):
            t += 0.1
            rows.append(f"{t:.1f},{left_m},{right_m}")
        for _ in range(20):  # a quarter turn on the spot, left
            t += 0.1
            rows.append(f"{t:.1f},-0.0157,0.0157")
    path = tmp_path / f"square_{left_m}_{right_m}.wheels.csv"
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize(("left_m", "right_m"), [(0.05, 0.05005), (0.05005, 0.05)])
def test_the_output_csv_says_what_the_core_did_and_the_drift_it_removes(
        tmp_path: Path, left_m: float, right_m: float) -> None:
    """One wheel 0.1 % long turns the odometry by 0.143 deg/m, to the side of the shorter
    wheel. A user reads the drift the corrector removes, with its sign, row by row, when it
    knew the grid (unknown at the start, known once it locked), and where it judged the
    travel straight."""
    true_deg_m = math.degrees((right_m - left_m) / 0.4 / (0.5 * (left_m + right_m)))
    path, out = _square_wheels(tmp_path, left_m, right_m), tmp_path / "out.csv"
    assert main(["replay", str(path), "--track-width-m", "0.4", "--profile",
                 "robot-calibrated", "--out", str(out)]) == 0
    header, rows = read_csv(out)
    assert header[8:] == ["drift_deg_per_m", "attenuation", "straight", "compliant",
                          "suspended"]
    drift = [float(r["drift_deg_per_m"]) for r in rows]
    assert drift[0] == 0.0 and 0.5 < drift[-1] / true_deg_m < 1.2, (drift[-1], true_deg_m)
    suspended = [r["suspended"] for r in rows]
    assert suspended[0] == "1" and set(suspended[-2000:]) == {"0"}
    # a side's first metres after the corner are not straight travel, its middle is
    assert {r["straight"] for k, r in enumerate(rows[1:]) if k % 420 in range(20, 60)
            and k > 420} == {"0"}
    assert {r["straight"] for k, r in enumerate(rows[1:]) if k % 420 in range(200, 400)} == {
        "1"}
    assert "1" in {r["compliant"] for r in rows}  # some runs along the grid fixed the heading
    assert main(["replay", str(path), "--track-width-m", "0.4", "--method", "none", "--out",
                 str(out)]) == 0
    _, rows = read_csv(out)
    assert {(r["drift_deg_per_m"], r["suspended"], r["compliant"]) for r in rows} == {
        ("0.000000", "0", "0")}


def test_a_segways_gyro_bias_is_the_drift_it_removes_per_hour(tmp_path: Path) -> None:
    """Speed and yaw rate, a gyro biased by 0.05 deg/s (180 deg/h), a Segway driving 20 m
    sides of a square, one lap left about, the next right about: the drift is per second of
    the gyro (`segway` profile), and a user reads it in deg/h, near the bias. (Laps all one
    way about would turn 360 deg every 88 s: drift and turn scale then explain the same
    error, and the drift read is not the bias.)"""
    bias = math.radians(0.05)
    rows, t = ["t_s,speed_m_s,yaw_rate_rad_s", "0,0,0"], 0.0
    for lap in range(8):
        for _ in range(4):
            for _ in range(200):
                t += 0.1
                rows.append(f"{t:.1f},1.0,{bias:.9f}")
            for _ in range(20):  # a quarter turn in 2 s
                t += 0.1
                rows.append(f"{t:.1f},0.3,{(-1) ** lap * math.pi / 4 + bias:.9f}")
    path, out = tmp_path / "square.speed-yaw.csv", tmp_path / "out.csv"
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    assert main(["replay", str(path), "--out", str(out)]) == 0
    header, rows_out = read_csv(out)
    assert "drift_deg_per_h" in header
    assert 0.8 < float(rows_out[-1]["drift_deg_per_h"]) / 180.0 < 1.2, rows_out[-1]


@needs_foot
def test_replay_of_a_foot_walk_keeps_the_output_contract(tmp_path: Path) -> None:
    walk = FOOT / "xio-short.imu.csv"
    out, again = tmp_path / "a.csv", tmp_path / "b.csv"
    assert main(["replay", str(walk), "--out", str(out), "--inject-gyro-drift-deg-h", "300",
                 "--seed", "3"]) == 0
    assert main(["replay", str(walk), "--format", "imu-csv", "--out", str(again),
                 "--inject-gyro-drift-deg-h", "300", "--seed", "3"]) == 0
    header, rows = read_csv(out)
    assert header[:6] == CONTRACT and "sample" in header
    assert "drift_deg_per_h" in header and "drift_deg_per_m" not in header  # a gyro's drift
    assert [int(r["index"]) for r in rows] == list(range(len(rows))) and len(rows) > 5
    samples = [int(r["sample"]) for r in rows]
    assert samples == sorted(samples)
    assert rows[0]["heading_deg"] == rows[1]["raw_heading_deg"]  # standstill: stride 1's
    assert out.read_text() == again.read_text()  # same seed, same drift


def test_demo_writes_its_files_and_corrects_the_drift(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # the README's main command, as a new user runs it (ten minutes of drive, 3-5 s here)
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    figures = {}
    for label, unit in (("mean |heading error|", "deg"), ("final position error", "m")):
        line = next(ln for ln in out.splitlines() if ln.startswith(label))
        figures[label] = [float(v) for v in re.findall(rf"([0-9.]+) {unit}", line)]
    # raw odometry's heading drifts to 84 deg off over the 300 m: a mean of 40.6 deg, and
    # 38.4 m off at the end; corrected 1.9 deg and 2.0 m (measured 2026-12-22, the base
    # wandering in its lane): a corrector that did not find the corridors would keep most
    # of the drift
    raw_deg, hde_deg = figures["mean |heading error|"]
    raw_m, hde_m = figures["final position error"]
    assert raw_deg > 20 and hde_deg < 0.2 * raw_deg, out
    assert raw_m > 20 and hde_m < 0.2 * raw_m, out
    for name in ("demo_robot.odom.log", "demo_robot.hde.csv", "demo_robot.png"):
        assert (tmp_path / name).is_file(), name
    header, rows = read_csv(tmp_path / "demo_robot.hde.csv")
    assert header[:6] == CONTRACT and len(rows) > 1000


@pytest.mark.parametrize(("argv", "named"), [
    (["demo", "--seed", "-1"], "argument --seed: must be a whole number >= 0"),
    (["demo", "--duration-s", "-5"], "argument --duration-s: must be between 60 and 86400 s"),
    (["demo", "--duration-s", "1e9"], "argument --duration-s: must be between 60 and 86400 s"),
    (["bench", "pdr", "--repeat", "0"], "--repeat: must be a whole number >= 1"),
    (["bench", "core", "--intervals", "0"], "--intervals: must be a whole number >= 1"),
    (["bench", "replay", "--repeat", "-1"], "--repeat: must be a whole number >= 1, got '-1'"),
    (["eval", "sitl", "--robots", "--seeds", "-1"], "argument --seeds: must be a whole number"),
])
def test_a_bad_option_is_a_usage_error_naming_it(argv: list[str], named: str,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    assert named in capsys.readouterr().err


@needs_robot
def test_eval_robot_shows_the_baselines(tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    for name in ("csail.odom.log", "csail.reference.csv"):
        shutil.copy(ROBOT / name, tmp_path / name)
    assert main(["eval", "robot", str(tmp_path), "--json", str(tmp_path / "r.json")]) == 0
    out = capsys.readouterr().out
    assert "method none" in out and "method paper" in out and "(default)" in out
    res = json.loads((tmp_path / "r.json").read_text())["results"]
    assert {"none", "paper"} < set(res) and res["none"][0]["log"] == "csail"
    assert res["none"][0]["hde_heading_deg"] == res["none"][0]["raw_heading_deg"]


def test_eval_of_an_empty_folder_is_an_error(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval", "robot", str(tmp_path)]) == 2
    assert main(["eval", "foot", str(tmp_path)]) == 2
    assert "no *.imu.csv" in capsys.readouterr().err


@needs_foot
def test_eval_foot_one_method_to_json(tmp_path: Path) -> None:
    shutil.copy(FOOT / "xio-short.imu.csv", tmp_path)
    assert main(["eval", "foot", str(tmp_path), "--method", "none", "--json",
                 str(tmp_path / "f.json")]) == 0
    res = json.loads((tmp_path / "f.json").read_text())["results"]
    assert list(res) == ["none"] and res["none"][0]["walk"] == "xio-short"
    assert res["none"][0]["kind"] == "loop" and res["none"][0]["mean_error_m"] is None


def test_bench_core_prints_ratios_for_every_method(capsys: pytest.CaptureFixture[str]) -> None:
    from hde_link.core import METHODS

    argv = ["bench", "core", "--intervals", "2000", "--step-intervals", "200", "--repeat", "1"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "x none" in out and "JIT" in out
    from hde_link.bench_core import TARGET_PER_S

    def number(text: str) -> float:
        return float(text.replace(",", ""))

    table = {}
    for m in METHODS:
        cells = next(ln for ln in out.splitlines() if ln.startswith(m + " ")).split()[1:]
        table[m] = [(number(cells[2 * k]), float(cells[2 * k + 1])) for k in range(3)]
    for k, api in enumerate(("run_arrays", "push()", "step()")):
        for m in METHODS:  # "x none": this method's rate over none's, in the same run
            rate, ratio = table[m][k]
            assert ratio == pytest.approx(rate / table["none"][k][0], rel=0.01, abs=0.006)
        slowest = min(table[m][k][0] for m in METHODS)
        line = next(ln for ln in out.splitlines() if ln.strip().startswith(api + " "))
        said = re.search(r"slowest method ([\d,]+)/s", line)
        assert said and number(said[1]) == pytest.approx(slowest, abs=1.0), (line, slowest)
        assert ("NOT met" not in line) == (slowest >= TARGET_PER_S), line


def test_sitl_run_is_reachable(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sitl", "run", "--list"]) == 0
    assert "office_robot" in capsys.readouterr().out


def _log_with_reference(tmp_path: Path) -> Path:
    """The drifting squares of `odom_lines` and their truth as NAME.reference.csv."""
    lines, ref = odom_lines(), ["odom_index,x_m,y_m,theta_rad"]
    x = y = 0.0
    th = 0.3
    for k in range(len(lines)):
        if k and k % 60 == 0:
            th += math.pi / 2
        x, y = x + 0.25 * math.cos(th), y + 0.25 * math.sin(th)
        ref.append(f"{k},{x:.6f},{y:.6f},{math.remainder(th, math.tau):.6f}")
    write_log(tmp_path, lines)
    (tmp_path / "run.reference.csv").write_text("\n".join(ref) + "\n", encoding="utf-8")
    return tmp_path


def test_eval_robot_filter_seeds_table_gives_the_mean_and_the_worst_seed(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The help: per log the mean and the worst heading error, both from the per-seed
    figures printed beside them (by the score's rule, and after 50 m in its own frame)."""
    folder = _log_with_reference(tmp_path)
    assert main(["eval", "robot", str(folder), "--method", "pf", "--filter-seeds", "3"]) == 0
    out = capsys.readouterr().out
    rows = re.findall(r"^run +(\d+\.\d) +(\d+\.\d)  ((?:\d+\.\d ?)+)$", out, re.M)
    assert len(rows) == 2, out
    for mean, worst, per_seed in rows:
        errs = [float(e) for e in per_seed.split()]
        assert len(errs) == 3
        assert float(worst) == pytest.approx(max(errs), abs=0.051), (worst, errs)
        # the mean is of the unrounded figures: each printed one is up to 0.05 off its own,
        # and the mean itself up to 0.05 (1.6 printed for seeds of 1.0, 2.9 and 1.1 shown)
        assert float(mean) == pytest.approx(sum(errs) / 3, abs=0.101), (mean, errs)


def test_eval_robot_names_the_profile_whose_method_it_scores(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = _log_with_reference(tmp_path)
    assert main(["eval", "robot", str(folder), "--profile", "robot-calibrated"]) == 0
    out = capsys.readouterr().out
    # the profile's method is not the command's default (that is the `robot` profile's)
    assert "(profile robot-calibrated's)" in out and "(default)" not in out, out


@needs_foot
def test_eval_foot_seed_chooses_the_injected_drift(tmp_path: Path) -> None:
    shutil.copy(FOOT / "xio-short.imu.csv", tmp_path)
    figures = []
    for seed in ("1", "2"):
        out = tmp_path / f"s{seed}.json"
        assert main(["eval", "foot", str(tmp_path), "--method", "none",
                     "--inject-gyro-drift-deg-h", "200", "--seed", seed,
                     "--json", str(out)]) == 0
        data = json.loads(out.read_text())
        assert data["seed"] == int(seed)
        figures.append(data["results"]["none"])
    assert figures[0] != figures[1], figures  # another seed, another wandering bias


def test_demo_duration_takes_the_ends_of_its_documented_range() -> None:
    for text in ("60", "86400"):  # --help: "60 to 86400"
        assert build_parser().parse_args(["demo", "--duration-s", text]).duration_s == float(
            text)


def test_demo_seed_changes_the_route_and_the_plot_shows_the_truth(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        plotted: dict[str, object]) -> None:
    logs = []
    for seed in ("0", "1"):
        out = tmp_path / seed
        assert main(["demo", "--out", str(out), "--seed", seed, "--duration-s", "60"]) == 0
        assert f"(seed {seed})" in capsys.readouterr().out
        logs.append((out / "demo_robot.odom.log").read_text())
    assert logs[0].splitlines()[2:] != logs[1].splitlines()[2:]  # "seed of route and errors"
    # the plot is drawn against the simulator's truth, as `replay` of the log would draw it
    ref = plotted["demo_robot.png"]
    assert ref is not None and "demo_robot.truth.csv" in ref.label  # type: ignore[attr-defined]


def test_eval_robot_scores_filter_seeds_and_a_late_start(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]):
    folder = _log_with_reference(tmp_path)
    out = tmp_path / "seeds.json"
    assert main(["eval", "robot", str(folder), "--method", "pf", "--filter-seeds", "2",
                 "--json", str(out)]) == 0
    results = json.loads(out.read_text())["results"]
    row = results["pf"][0]
    for key, default, raw in (("pf_seeds", "hde_heading_deg", "raw_heading_deg"),
                              ("pf_seeds_late", "hde_heading_deg_late", "raw_heading_deg_late")):
        seeds = results[key]["run"]
        # seed 0 is the default's own run; each seed corrects the squares' 1 deg/m drift
        # (measured: 9.5 and 12.5 deg against raw 75.2)
        assert len(seeds) == 2 and seeds[0] == round(row[default], 2), key
        assert all(e < 0.25 * row[raw] for e in seeds), (key, seeds, row[raw])
    assert "seeds 0..1" in capsys.readouterr().out
    oracle = tmp_path / "oracle.json"
    assert main(["eval", "robot", str(folder), "--oracle-after-m", "0", "1e6",
                 "--json", str(oracle)]) == 0
    row = json.loads(oracle.read_text())["results"][0]
    assert row["raw_heading_deg"] > 20.0
    assert row["after_0_m"] < 0.05 * row["raw_heading_deg"]
    assert row["after_1e+06_m"] == row["raw_heading_deg"]
    assert row["perfect_raw_frame_deg"] >= row["after_0_m"]
    assert "in raw frame" in capsys.readouterr().out


def test_the_readme_synopsis_of_demo_lists_its_options() -> None:
    from hde_link.cli import build_parser

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    line = next(r for r in readme.splitlines() if r.startswith("hde-link demo "))
    demo = build_parser()._subparsers._group_actions[0].choices["demo"]  # type: ignore[union-attr]
    options = {o for a in demo._actions for o in a.option_strings if o.startswith("--")}
    assert {o for o in options - {"--help"} if o not in line} == set()


@pytest.mark.parametrize(("name", "expected"), [
    ("aces.odom.log", "aces"), ("walk.imu.csv", "walk"), ("office_walk.intervals.csv",
     "office_walk"), ("walk.csv", "walk"), ("aces.log", "aces"), ("run.2.imu.csv", "run.2")])
def test_the_files_beside_a_recording_take_its_name(name: str, expected: str) -> None:
    from hde_link.io.paths import beside, recording_name

    assert recording_name(Path("/d") / name) == expected
    assert beside(Path("/d") / name, ".truth.csv") == Path("/d") / f"{expected}.truth.csv"


@needs_foot
def test_a_walk_not_named_imu_csv_finds_its_reference_and_keeps_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`walk.csv` (a user's IMU file): the plot reads `walk.reference.csv`, the name the
    outputs are checked against, so `--out walk.reference.csv` is refused."""
    from hde_link.cli_replay import replay_file
    from hde_link.plot import reference_beside

    walk, ref = tmp_path / "walk.csv", tmp_path / "walk.reference.csv"
    shutil.copy(FOOT / "gdinav-33.imu.csv", walk)
    shutil.copy(FOOT / "gdinav-33.reference.csv", ref)
    track, fmt, _ = replay_file(walk, progress=False)
    assert fmt == "imu-csv"
    found = reference_beside(walk, track, fmt)
    assert found is not None and found.errors["raw"][1].endswith("% of distance")
    before = ref.read_bytes()
    assert main(["replay", str(walk), "--out", str(ref)]) == 2
    assert f"--out: {ref} is the reference beside INPUT too" in capsys.readouterr().err
    assert ref.read_bytes() == before


@pytest.mark.parametrize(("options", "message"), [
    (["--out", "{tmp}/afile/x.csv"], "--out: {tmp}/afile is a file, not a folder"),
    (["--out", "{tmp}"], "--out: {tmp} is a folder"),
    (["--out", "{tmp}/run.odom.log"], "--out: {tmp}/run.odom.log is INPUT too"),
    (["--plot", "{tmp}/noext"], "--plot: {tmp}/noext must end in .png"),
    (["--out", "{tmp}/x.png", "--plot", "{tmp}/x.png"], "--plot: {tmp}/x.png is --out too"),
    (["--out", "{tmp}/run.reference.csv"],
     "--out: {tmp}/run.reference.csv is the reference beside INPUT too"),
    (["--out", "{tmp}/run.truth.csv"],
     "--out: {tmp}/run.truth.csv is the reference beside INPUT too"),
])
def test_an_output_that_cannot_be_written_is_refused_before_the_replay(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], options: list[str],
        message: str) -> None:
    log = write_log(tmp_path, odom_lines())
    (tmp_path / "afile").write_text("")
    before = log.read_bytes()
    argv = [o.format(tmp=tmp_path) for o in options]
    assert main(["replay", str(log), *argv]) == 2
    out, err = capsys.readouterr()
    assert err.startswith("hde-link: error: " + message.format(tmp=tmp_path)) and not out
    assert log.read_bytes() == before and not (tmp_path / "noext.png").exists()


def test_an_eval_json_that_cannot_be_written_is_refused_before_the_evaluation(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "afile").write_text("")
    for argv in (["eval", "robot", str(tmp_path)], ["eval", "foot", str(tmp_path)],
                 ["eval", "sitl"]):
        assert main([*argv, "--json", str(tmp_path / "afile" / "x.json")]) == 2, argv
        assert "--json: " in capsys.readouterr().err


def test_an_eval_json_never_overwrites_an_input(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`--json` must end in .json, which no recording, reference or truth does: `eval
    robot DIR --json DIR/x.odom.log` replaced the log with the figures."""
    log = write_log(tmp_path, odom_lines(), "x.odom.log")
    before = log.read_bytes()
    for argv in (["eval", "robot", str(tmp_path)], ["eval", "foot", str(tmp_path)],
                 ["eval", "sitl"]):
        assert main([*argv, "--json", str(log)]) == 2, argv
        assert capsys.readouterr().err == f"hde-link: error: --json: {log} must end in .json\n"
    assert log.read_bytes() == before
    link = tmp_path / "link.json"  # a name ending in .json that links to the log
    link.symlink_to(log.name)
    assert main(["eval", "robot", str(tmp_path), "--json", str(link)]) == 2
    assert f"--json: {link} is a link to {log}, which does not end in .json" in \
        capsys.readouterr().err
    assert log.read_bytes() == before


def test_a_binary_file_is_named_as_not_text_and_a_missing_folder_as_missing(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    junk = tmp_path / "junk.bin"
    junk.write_bytes(bytes(range(128, 256)) * 8)
    assert main(["replay", str(junk)]) == 2
    assert capsys.readouterr().err == f"hde-link: error: {junk}:1: not UTF-8 text (byte 0x80)\n"
    for argv in (["eval", "robot"], ["eval", "foot"], ["bench", "pdr"]):
        assert main([*argv, str(tmp_path / "nowhere")]) == 2
        assert capsys.readouterr().err.endswith("nowhere: no such folder\n"), argv
    for argv in (["eval", "robot"], ["eval", "foot"], ["bench", "pdr"]):  # a file for DIR
        assert main([*argv, str(junk)]) == 2
        assert f"{junk}: a file, not a folder: give the folder that holds " in \
            capsys.readouterr().err, argv
    monkeypatch.setenv("HDE_LINK_DATA", str(tmp_path / "nowhere"))
    assert main(["eval", "robot", str(tmp_path / "nowhere" / "robot")]) == 2
    assert capsys.readouterr().err.endswith(f"no such folder (HDE_LINK_DATA is {tmp_path}/"
                                            "nowhere)\n")
    monkeypatch.delenv("HDE_LINK_DATA")  # the README's ../shared/data from a clone elsewhere
    assert main(["eval", "robot", str(tmp_path / "shared" / "data" / "robot")]) == 2
    assert capsys.readouterr().err.endswith(
        "robot: no such folder (the recorded data: from a clone elsewhere, give their "
        "folder, or set HDE_LINK_DATA to it for the tests and benches)\n")


def test_a_folder_that_cannot_be_read_is_said_so_not_taken_for_empty(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    # (os.access stands in for a folder of mode 000: the tests may run as root, who reads it)
    import hde_link.io.paths as paths

    locked = tmp_path / "locked"
    locked.mkdir()
    monkeypatch.setattr(paths.os, "access", lambda p, mode: Path(p) != locked)
    for argv in (["eval", "robot"], ["eval", "foot"], ["bench", "pdr"]):
        assert main([*argv, str(locked)]) == 2
        assert f"{locked}: the folder cannot be read (permission denied)" in \
            capsys.readouterr().err, argv


@pytest.mark.parametrize("command", [["demo"], ["sitl", "run", "office_walk"]])
def test_an_output_folder_that_is_a_file_is_refused_before_the_simulation(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], command: list[str]) -> None:
    afile = tmp_path / "afile"
    afile.write_text("")

    def exit_code(argv: list[str]) -> int | str | None:
        try:
            return main(argv)
        except SystemExit as stop:  # sitl run's argparse error exits
            return stop.code

    assert exit_code([*command, "--out", str(afile)]) == 2
    assert capsys.readouterr().err.endswith(f"--out: {afile} is a file, not a folder\n")
    assert exit_code([*command, "--out", str(afile / "sub")]) == 2
    assert capsys.readouterr().err.endswith(
        f"--out: {afile} is a file, not a folder (in the path {afile}/sub)\n")
    assert afile.read_text() == ""


def test_out_dash_writes_the_csv_alone_on_standard_output(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = write_log(tmp_path, odom_lines())
    assert main(["replay", str(log), "--out", "-"]) == 0
    out, err = capsys.readouterr()
    rows = list(csv.reader(out.splitlines()))
    assert rows[0][:3] == ["index", "t_s", "heading_deg"] and len(rows) == len(odom_lines()) + 1
    assert err.startswith("wrote standard output")


def test_an_error_quoting_a_huge_value_stays_one_readable_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sc = tmp_path / "w.toml"
    sc.write_text(f'name = "w"\nbuilding = "{"b" * 5000}"\nmover = "walker"\nduration_s = 60\n'
                  'seed = 1\nstart = { position_m = [0, 5], heading_deg = 0 }\n')
    assert main(["sitl", "run", str(sc), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"hde-link: error: {sc}: building: unknown building 'bbb")
    assert len(err) < 700 and "characters ...]" in err and err.count("\n") == 1


def test_eval_robot_on_simulated_logs_says_what_scores_them(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A folder of `sitl run` robot logs has truths, not SLAM references: the error says
    which commands use them."""
    log = write_log(tmp_path, odom_lines())
    log.with_name(log.name.removesuffix(".odom.log") + ".truth.csv").write_text(
        "odom_index,x_m,y_m,theta_rad\n0,0,0,0\n")
    assert main(["eval", "robot", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no NAME.odom.log with a NAME.reference.csv (a simulated log" in err
    assert "hde-link replay LOG --plot OUT.png" in err and "eval sitl --robots" in err


def test_a_terminal_is_told_before_a_new_version_compiles_the_core(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The first run after an install compiles for up to a minute: on a terminal a line on
    stderr says so, once the folder of this version's compiled core holds nothing; never
    when stderr is not a terminal (a pipe, a log) or the compiled core is there."""
    import io

    from hde_link.cli import note_first_compile
    from hde_link.core._cache import cache_folder

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    for stream, compiled, said in ((Terminal(), False, True), (io.StringIO(), False, False),
                                   (Terminal(), True, False)):
        if compiled:
            cache_folder().mkdir(parents=True)
            (cache_folder() / "kernel.run_arrays-1.py311.nbi").write_bytes(b"")
        monkeypatch.setattr(sys, "stderr", stream)
        note_first_compile()
        assert ("compiling the core for this version" in stream.getvalue()) is said


def test_eval_names_the_other_eval_and_the_logs_it_does_not_score(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """eval foot on a folder of CARMEN logs (and eval robot on foot walks) names the
    command that scores them; eval robot notes a log without a reference beside it."""
    log = write_log(tmp_path, odom_lines(), "x.odom.log")
    assert main(["eval", "foot", str(tmp_path)]) == 2
    assert f"`hde-link eval robot {tmp_path}` scores them" in capsys.readouterr().err
    foot = tmp_path / "walks"
    foot.mkdir()
    (foot / "w.imu.csv").write_text("t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2\n")
    assert main(["eval", "robot", str(foot)]) == 2
    assert f"`hde-link eval foot {foot}` scores them" in capsys.readouterr().err
    ref = tmp_path / "ref"
    ref.mkdir()
    scored = write_log(ref, odom_lines(), "y.odom.log")
    lines = [r.split() for r in odom_lines()]
    scored.with_name("y.reference.csv").write_text("odom_index,x_m,y_m,theta_rad\n" + "".join(
        f"{i},{r[1]},{r[2]},{r[3]}\n" for i, r in enumerate(lines) if i % 20 == 0))
    (ref / "x.odom.log").write_bytes(log.read_bytes())
    assert main(["eval", "robot", str(ref), "--method", "none"]) == 0
    out = capsys.readouterr().out
    assert "note: x.odom.log: no x.reference.csv beside it: not scored" in out
    assert "note: y.odom.log" not in out


@needs_robot
@pytest.mark.parametrize(("profile", "note"), [
    ("foot", "profile foot takes drift per second: right for a log whose heading comes from "
             "a gyro (a Segway's); wheel odometry's heading drifts per metre (profile robot)"),
    ("robot", None),
])
def test_a_profile_whose_drift_unit_is_not_the_inputs_gets_a_note(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], profile: str,
        note: str | None) -> None:
    assert main(["replay", str(write_log(tmp_path, odom_lines())), "--profile", profile]) == 0
    out = capsys.readouterr().out
    assert (note in out) if note else ("takes drift per" not in out)
    assert main(["eval", "robot", str(ROBOT), "--method", "none", "--profile", profile]) == 0
    out = capsys.readouterr().out
    assert (f"note: {note}" in out) if note else ("takes drift per" not in out)


@needs_foot
def test_eval_foot_with_a_wheel_profile_gets_the_note(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval", "foot", str(FOOT), "--method", "none", "--profile", "robot"]) == 0
    assert ("note: profile robot takes drift per metre: a foot IMU's gyro drifts per second "
            "(profile foot)") in capsys.readouterr().out


def test_an_output_that_is_a_hard_link_of_the_input_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = write_log(tmp_path, odom_lines(), "x.odom.log")
    before = log.read_bytes()
    for option, name in (("--out", "hard.csv"), ("--plot", "hard.png")):
        (tmp_path / name).hardlink_to(log)
        assert main(["replay", str(log), option, str(tmp_path / name)]) == 2
        assert "(hard links), perhaps an input" in capsys.readouterr().err
    (tmp_path / "hard.json").hardlink_to(log)
    assert main(["eval", "robot", str(tmp_path), "--json", str(tmp_path / "hard.json")]) == 2
    assert "(hard links), perhaps an input" in capsys.readouterr().err
    assert log.read_bytes() == before


def test_eval_robot_notes_reference_poses_the_log_does_not_have(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = _log_with_reference(tmp_path)
    ref = folder / "run.reference.csv"
    ref.write_text(ref.read_text() + "99999,1,2,0\n100000,1,2,0\n")  # past the log's end
    out_json = tmp_path / "scores.json"
    assert main(["eval", "robot", str(folder), "--method", "none", "--json", str(out_json)]) == 0
    out = capsys.readouterr().out
    assert "note: run.reference.csv: 2 of 722 poses are at ODOM lines the log does not have" \
        in out
    row = json.loads(out_json.read_text())["results"]["none"][0]
    assert (row["reference_poses"], row["reference_poses_at_log"]) == (722, 720)  # counts


def test_eval_robot_says_what_reading_a_log_found(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    folder = _log_with_reference(tmp_path)
    log = folder / "run.odom.log"
    lines = log.read_text().splitlines()
    lines[5] = lines[4]  # a timestamp that stands still (and no move: no jump)
    log.write_text("\n".join(lines) + "\n")
    out_json = tmp_path / "scores.json"
    assert main(["eval", "robot", str(folder), "--method", "none", "--json", str(out_json)]) == 0
    out = capsys.readouterr().out
    assert "note: run: timestamp stands still at 1 ODOM line(s), first at line 6" in out
    assert "timestamp stands still" in json.loads(out_json.read_text())["results"]["none"][0][
        "note"]


@pytest.mark.parametrize(("content", "said"), [
    (b"\x1f\x8b\x08\x00rest", r"x\.log: gzip-compressed: uncompress it first \(gunzip\)"),
    (b"odom_index,x_m,y_m,theta_rad\n0,0,0,0\n", r"x\.log:1: a reference \(its header "
                                                  r"odom_index,x_m,y_m,theta_rad\), not a"),
    (b"stride,x_m,y_m\n0,0,0\n", r"x\.log:1: a reference \(its header stride,x_m,y_m\)"),
    (b"t_s;gx_rad_s;gy_rad_s;gz_rad_s\n", r"x\.log:1: columns separated by ';': hde-link "
                                         r"reads comma-separated files"),
])
def test_a_compressed_file_a_reference_or_another_separator_is_named(
        tmp_path: Path, content: bytes, said: str,
        capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "x.log"
    path.write_bytes(content)
    assert main(["replay", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert re.search(said, err) and len(err.splitlines()) == 1, err


def test_a_plot_without_matplotlib_is_refused_before_anything_runs(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "matplotlib" else real(name, *a))
    log = write_log(tmp_path, odom_lines())
    out = tmp_path / "out.csv"
    assert main(["replay", str(log), "--out", str(out), "--plot", str(tmp_path / "x.png")]) == 2
    assert "--plot: plots need matplotlib, which is not installed here" in \
        capsys.readouterr().err
    assert main(["demo", "--out", str(tmp_path / "demo")]) == 2
    assert "demo: plots need matplotlib" in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "demo").exists()


#: an example of each option that only some formats take (`cli_replay.FORMAT_OPTIONS`)
FORMAT_ONLY_ARGS = {
    "column_map": ["--column-map", "t=time"], "time_unit": ["--time-unit", "ms"],
    "gyro_unit": ["--gyro-unit", "deg/s"], "heading_unit": ["--heading-unit", "deg"],
    "accel_unit": ["--accel-unit", "g"], "max_gap_s": ["--max-gap-s", "0.1"],
    "inject_gyro_drift_deg_h": ["--inject-gyro-drift-deg-h", "100"],
    "seed": ["--seed", "1"], "track_width_m": ["--track-width-m", "0.5"],
    "wheel_totals": ["--wheel-totals"], "metres_per_tick": ["--metres-per-tick", "0.001"],
    "counter_bits": ["--counter-bits", "16"],
}


def test_every_option_of_some_formats_only_is_tried_below() -> None:
    assert set(FORMAT_ONLY_ARGS) == set(FORMAT_OPTIONS)


@pytest.mark.parametrize("option", sorted(FORMAT_ONLY_ARGS))
def test_an_option_of_other_formats_on_a_carmen_log_is_an_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], option: str) -> None:
    """Not silently ignored: `--heading-unit deg` on a log whose theta is in rad would
    replay as if it had been said."""
    log = write_log(tmp_path, odom_lines())
    assert main(["replay", str(log), *FORMAT_ONLY_ARGS[option]]) == 2
    err = capsys.readouterr().err
    assert f"{FORMAT_ONLY_ARGS[option][0]}: only for --format" in err
    assert "(this input is carmen)" in err


@needs_foot
@pytest.mark.parametrize("numpy_differs", [False, True])
def test_bench_pdr_compares_the_footfalls_of_kernel_and_numpy(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
        numpy_differs: bool) -> None:
    import hde_link.bench_pdr as bench

    shutil.copy(FOOT / "xio-short.imu.csv", tmp_path)
    if numpy_differs:  # a NumPy filter that finds its footfalls one sample late
        real = bench.run_pdr

        def late(rec, settings=None, filter_fn=None, **kw):  # type: ignore[no-untyped-def]
            res = real(rec, filter_fn=filter_fn)
            if filter_fn is bench.zupt_filter_numpy:
                ff = res.footfalls
                res = replace(res, footfalls=replace(ff, sample=np.asarray(ff.sample) + 1))
            return res

        monkeypatch.setattr(bench, "run_pdr", late)
    assert main(["bench", "pdr", str(tmp_path), "--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert f"same footfalls: {not numpy_differs};" in out, out


@needs_foot
def test_a_walks_reference_strides_are_drawn_turned_onto_the_raw_track() -> None:
    """The legend's raw error is the distance from each raw footfall to the reference stride as
    drawn: the reference is turned about the start onto the raw track (eval foot's fit)."""
    from hde_link.cli_replay import replay_file
    from hde_link.plot import reference_beside

    walk = FOOT / "gdinav-33.imu.csv"
    track, fmt, _ = replay_file(walk, progress=False)
    ref = reference_beside(walk, track, fmt)
    assert ref is not None and ref.heading_rad is None
    drawn_off = np.hypot(track.raw_x_m[ref.rows] - ref.x_m, track.raw_y_m[ref.rows] - ref.y_m)
    np.testing.assert_allclose(drawn_off, ref.errors["raw"][0], atol=1e-6)
    assert ref.x_m[0] == pytest.approx(track.raw_x_m[0], abs=0.5)  # about the start


@needs_robot
def test_the_corrected_legend_gives_the_error_in_raws_frame_as_drawn(tmp_path: Path) -> None:
    """A SLAM reference is drawn turned onto raw odometry: the corrected curve's legend gives
    the mean error in that frame first, then eval robot's own-frame figure."""
    from hde_link.cli_replay import replay_file
    from hde_link.eval_robot import score
    from hde_link.io.carmen import read_reference
    from hde_link.plot import reference_beside

    log = ROBOT / "aces.odom.log"  # with pf the two frames differ there by 1.3 deg
    track, fmt, _ = replay_file(log, method="pf", progress=False)
    ref = reference_beside(log, track, fmt)
    assert ref is not None
    s = score(track, read_reference(ROBOT / "aces.reference.csv"))
    assert s["hde_heading_deg_raw_frame"] != pytest.approx(s["hde_heading_deg"], abs=0.1)
    legend = ref.errors["corrected"][1]
    assert legend.startswith(f"corrected: mean {s['hde_heading_deg_raw_frame']:.1f} deg after "
                             "20 m in raw's frame, as drawn;"), legend

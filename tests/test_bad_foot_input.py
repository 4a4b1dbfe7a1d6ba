"""Bad foot input (fuzzed cases): IMU CSV cells and records, options, PDR settings, eval foot."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from hde_link.adapters.foot_pdr import PdrSettings
from hde_link.adapters.gyro_drift import inject_gyro_drift

from hde_link.cli import main
from hde_link.eval_foot import format_notes, read_stride_reference, score_recording
from hde_link.io.errors import InputError
from hde_link.io.imu_csv import ImuRecording, read_imu_csv, reading_notes
from hde_link.io.paths import recorded_data_dir
from hde_link.profiles_load import load_profile

FOOT = recorded_data_dir() / "foot"
HEADER = "t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2"
RATE_HZ = 200.0


def _rows(n: int = 10, dt: float = 0.005) -> list[list[object]]:
    return [[k * dt, 0.01 * k, 0.0, -0.01, 0.1, 0.0, 9.8] for k in range(n)]


def _write(path: Path, rows: list[list[object]], header: str = HEADER) -> Path:
    path.write_text(header + "\n" + "".join(",".join(str(c) for c in r) + "\n" for r in rows))
    return path


def _walk(steps: int = 4, still_s: float = 2.0) -> list[list[object]]:
    """A still start, then one 0.4 s swing a second (pitch there and back, pushed forward)."""
    t = np.arange(int((still_s + steps + 1.0) * RATE_HZ)) / RATE_HZ
    gyro = np.zeros((len(t), 3))
    accel = np.tile([0.0, 0.0, 9.80665], (len(t), 1))
    for k in range(steps):
        swing = (t >= still_s + k) & (t < still_s + k + 0.4)
        wave = np.sin(2 * np.pi * (t[swing] - still_s - k) / 0.4)
        gyro[swing, 1], accel[swing, 0] = 4.0 * wave, 10.0 * wave
    return np.column_stack([t, gyro, accel]).tolist()


# --- IMU CSV cells ---------------------------------------------------------------------------

@pytest.mark.parametrize(("column", "cell"), [
    (3, "inf"), (5, "-inf"), (1, "1e400"), (3, "1e30"), (6, "1e308"), (2, "-2000"),
])
def test_isolated_non_finite_or_absurd_cell_is_interpolated_and_counted(
        tmp_path: Path, column: int, cell: str) -> None:
    rows = _rows()
    rows[4][column] = cell
    rec = read_imu_csv(_write(tmp_path / "w.csv", rows))
    assert rec.repairs["invalid_values"] == 1 and rec.repairs["nan_interpolated"] == 1
    assert len(rec) == 10 and np.all(np.abs(rec.gyro_rad_s) < 1)
    assert np.abs(rec.accel_m_s2).max() < 10


@pytest.mark.parametrize(("cell", "reason"), [
    ("inf", r"inf \(not finite\)"),
    ("1e30", r"1e\+30 rad/s \(beyond any sensor: more than 1000 rad/s\)"),
])
def test_invalid_run_names_line_column_and_reason_or_is_dropped(tmp_path: Path, cell: str,
                                                                reason: str) -> None:
    rows = _rows()
    rows[4][3] = rows[5][3] = cell
    p = _write(tmp_path / "w.csv", rows)
    with pytest.raises(ValueError, match=f"line 6, column gz_rad_s: {reason} that cannot be"):
        read_imu_csv(p)
    rec = read_imu_csv(p, lenient=True)
    assert len(rec) == 8 and rec.repairs["nan_rows_dropped"] == 2


def test_absurd_magnitude_is_judged_after_unit_conversion(tmp_path: Path) -> None:
    rows = _rows()
    for k in (3, 4, 5):  # deg/s: 873 rad/s, within the bound (three samples: no lone spike)
        rows[k][1] = 50000.0
    rows[6][1] = 60000.0  # 1047 rad/s: beyond it
    rec = read_imu_csv(_write(tmp_path / "w.csv", rows), gyro_unit="deg/s")
    assert rec.repairs["invalid_values"] == 1
    assert rec.gyro_rad_s[4, 0] == pytest.approx(np.radians(50000.0))


def test_inf_time_is_a_missing_time(tmp_path: Path) -> None:
    rows = _rows()
    rows[9][0] = "inf"
    p = _write(tmp_path / "w.csv", rows)
    with pytest.raises(ValueError, match=r"line 11, column t_s: missing time \(inf"):
        read_imu_csv(p)
    rec = read_imu_csv(p, lenient=True)
    assert len(rec) == 9 and rec.repairs["nan_rows_dropped"] == 1


@pytest.mark.parametrize("cell", ["1_0", "\uff11", "\u0663"])  # 1_0, fullwidth 1, Arabic-Indic 3
def test_underscored_number_or_digits_of_another_script_are_not_a_number(
        tmp_path: Path, cell: str) -> None:
    rows = _rows()
    rows[3][3] = cell
    with pytest.raises(ValueError, match=f"line 5, column gz_rad_s: not a number: '{cell}'"):
        read_imu_csv(_write(tmp_path / "w.csv", rows))


def test_repeated_timestamp_message_shows_plain_numbers(tmp_path: Path) -> None:
    rows = _rows()
    rows[5][0] = rows[4][0]
    with pytest.raises(ValueError, match=r"repeated timestamp 0\.02 after 0\.02 at line 6"):
        read_imu_csv(_write(tmp_path / "w.csv", rows))


# --- IMU CSV records and text ----------------------------------------------------------------

@pytest.mark.parametrize(("cell", "reason"), [
    ("9" * 200_000, "field larger than field limit"),
    ('"' + "1" * 200_000 + '"', "field larger than field limit"),
    ('"0.1', "unexpected end of data"),
    ('"0.1"2', "',' expected after '\"'"),
], ids=["long cell", "long quoted cell", "open quote", "text after a quote"])
def test_record_the_csv_reader_refuses_names_its_line(tmp_path: Path, cell: str,
                                                      reason: str) -> None:
    rows = _rows()
    rows[3][3] = cell
    with pytest.raises(ValueError, match=rf"w\.csv: line 5: not a CSV record \({reason}"):
        read_imu_csv(_write(tmp_path / "w.csv", rows))


def test_byte_order_mark_is_read(tmp_path: Path) -> None:
    p = _write(tmp_path / "w.csv", _rows())
    p.write_bytes(b"\xef\xbb\xbf" + p.read_bytes())
    assert len(read_imu_csv(p)) == 10


def test_bytes_that_are_not_utf8_name_the_line(tmp_path: Path) -> None:
    p = _write(tmp_path / "w.csv", _rows())
    lines = p.read_bytes().splitlines(keepends=True)
    lines[3] = lines[3].replace(b"9.8", b"9.8\xff")
    p.write_bytes(b"".join(lines))
    with pytest.raises(InputError, match=r"w\.csv:4: not UTF-8 text"):
        read_imu_csv(p)


def test_column_map_reading_one_column_twice_is_an_error(tmp_path: Path) -> None:
    p = _write(tmp_path / "w.csv", _rows())
    with pytest.raises(ValueError, match="gx and gz both read column 'gz_rad_s'"):
        read_imu_csv(p, "gx=gz_rad_s")
    with pytest.raises(ValueError, match="field gx given twice"):
        read_imu_csv(p, "gx=a,gx=b")


@pytest.mark.parametrize("gap_s", [float("nan"), -1.0, 0.0, float("inf")])
def test_max_gap_must_be_finite_and_positive(tmp_path: Path, gap_s: float) -> None:
    with pytest.raises(ValueError, match="max_gap_s: .* must be a finite number > 0"):
        read_imu_csv(_write(tmp_path / "w.csv", _rows()), max_gap_s=gap_s)


# --- drift injection and command line options ------------------------------------------------

@pytest.mark.parametrize(("drift_deg_h", "seed", "named"), [
    (float("nan"), 0, "drift_deg_h"), (float("inf"), 0, "drift_deg_h"),
    (1e308, 0, "drift_deg_h"), (10.0, -1, "seed"),
])
def test_inject_gyro_drift_refuses_bad_arguments(drift_deg_h: float, seed: int,
                                                 named: str) -> None:
    rec = ImuRecording(np.arange(10) * 0.005, np.zeros((10, 3)), np.tile([0, 0, 9.8], (10, 1)))
    with pytest.raises(ValueError, match=named):
        inject_gyro_drift(rec, drift_deg_h, seed)


DRIFT_AND_SEED = [
    (["--inject-gyro-drift-deg-h", "nan"], "argument --inject-gyro-drift-deg-h: must be a "
                                           "finite number"),
    (["--inject-gyro-drift-deg-h", "1e308"], "must be between 0 and 36000 deg/h"),
    (["--seed", "-1"], "argument --seed: must be a whole number >= 0, got '-1'"),
    (["--seed", "x"], "argument --seed: must be a whole number >= 0, got 'x'"),
    (["--seed", "1_000"], "argument --seed: must be a whole number >= 0, got '1_000'"),
    (["--seed", "5"], "--seed: the seed of the injected drift, only with "
                      "--inject-gyro-drift-deg-h R (R > 0)"),
]
MAX_GAP = [
    (["--max-gap-s", "nan"], "argument --max-gap-s: must be a finite number, got 'nan'"),
    (["--max-gap-s", "-1"], "argument --max-gap-s: must be > 0 s, got '-1'"),
]


@pytest.mark.parametrize(("command", "argv", "message"),
                         [("replay", *c) for c in MAX_GAP + DRIFT_AND_SEED]
                         + [("eval foot", *c) for c in DRIFT_AND_SEED])
def test_bad_foot_option_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                  command: str, argv: list[str], message: str) -> None:
    target = _write(tmp_path / "w.imu.csv", _rows())
    where = [str(target), "--format", "imu-csv"] if command == "replay" else [str(tmp_path)]
    assert main([*command.split(), *where, *argv]) == 2
    assert message in capsys.readouterr().err


# --- PDR settings ----------------------------------------------------------------------------

@pytest.mark.parametrize(("key", "value", "rule"), [
    ("gyro_noise_rad_s_sqrt_hz", 0, ">= 1e-09"), ("zupt_velocity_std_m_s", 0, ">= 1e-09"),
    ("stance_gyro_rad_s", 0, ">= 1e-09"), ("bias_max_s", 0, ">= 1e-09"),
    ("zupt_fraction", 2, "in [1e-09, 1]"), ("zupt_fraction", 0, "in [1e-09, 1]"),
])
def test_pdr_setting_out_of_range_names_the_key(tmp_path: Path, key: str, value: float,
                                                rule: str) -> None:
    path = tmp_path / "p.toml"
    path.write_text(f'base = "foot"\n[pdr]\n{key} = {value}\n')
    said = rf"p\.toml: \[pdr\] {key}: .* must be .*{re.escape(rule)}"
    with pytest.raises(ValueError, match=said):
        load_profile(path)
    with pytest.raises(ValueError, match=key):
        PdrSettings(**{key: value})


# --- eval foot -------------------------------------------------------------------------------

def _reference(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "g.reference.csv"
    p.write_text(text)
    return p


@pytest.mark.parametrize(("text", "message"), [
    ("", "line 1: expected the header stride,x_m,y_m, got ''"),
    ("a,b,c\n0,0,0\n1,1,0\n", "line 1: expected the header stride,x_m,y_m, got 'a,b,c'"),
    ("stride;x_m;y_m\n0;0;0\n", "line 1: expected the header"),
    ("stride,x_m\n0,0\n5,3\n", "line 1: expected the header"),
    ("stride,x_m,y_m\n", "line 2: no reference stride after the start"),
    ("stride,x_m,y_m\n0,0,0\n", "line 2: no reference stride after the start"),
    ("stride,x_m,y_m\n0,0,0\n1,nan,0\n", "line 3, column x_m: 'nan' is not a finite number"),
    ("stride,x_m,y_m\n0,0,0\n1,0,inf\n", "line 3, column y_m: 'inf' is not a finite number"),
    ("stride,x_m,y_m\n0,0,0\n1,abc,0\n", "line 3, column x_m: 'abc' is not a finite number"),
    ("stride,x_m,y_m\n0,0,0\n-1,5,5\n", "line 3: stride '-1' is not a whole number >= 0"),
    ("stride,x_m,y_m\n0,0,0\n5.5,5,5\n", "line 3: stride '5.5' is not a whole number >= 0"),
    ("stride,x_m,y_m\n0,0,0\n2,1,0\n1,2,0\n", "line 4: stride 1 after stride 2: strides must"),
    ("stride,x_m,y_m\n0,0,0\n\n5,1\n", "line 4: 2 cell(s), expected 3"),
    # beyond any building: the rotation fit overflows into NaN errors (a silent nan table)
    ("stride,x_m,y_m\n0,0,0\n1,1e308,0\n", "line 3, column x_m: 1e+308 m is out of range"),
    ("stride,x_m,y_m\n0,0,0\n1,0,-2e7\n", "line 3, column y_m: -2e+07 m is out of range"),
])
def test_bad_reference_names_file_and_line(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(ValueError, match=re.escape("g.reference.csv: " + message)):
        read_stride_reference(_reference(tmp_path, text))


def test_reference_that_is_not_utf8_names_the_line(tmp_path: Path) -> None:
    p = tmp_path / "g.reference.csv"
    p.write_bytes(b"stride,x_m,y_m\n0,0,0\n1,1\xff,0\n")
    with pytest.raises(InputError, match=r"g\.reference\.csv:3: not UTF-8"):
        read_stride_reference(p)


def test_eval_notes_the_repairs_of_each_walk(tmp_path: Path) -> None:
    rows = _walk()
    rows[300][3] = "inf"
    p = _write(tmp_path / "g.imu.csv", rows)
    row = score_recording(p, read_imu_csv(p, lenient=True))
    assert row["footfalls"] == 5 and row["kind"] == "loop"
    assert format_notes([row]) == ("note: g: IMU samples repaired or found: 1 x invalid "
                                   "values; 1 x nan interpolated")
    _reference(tmp_path, "stride,x_m,y_m\n0,0,0\n5,1,0\n")
    with pytest.raises(ValueError, match=r"g\.reference\.csv: line 3: stride 5 is beyond the "
                                         r"walk \(the PDR found 4 strides\)"):
        score_recording(p, read_imu_csv(p, lenient=True))


def test_eval_refuses_a_walk_without_a_stride_and_names_each_walk(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _write(tmp_path / "a.imu.csv", _walk(steps=0))
    swinging = _walk(steps=0)
    for r in swinging:
        r[2] = 3.0 * np.sin(2 * np.pi * r[0])  # moving from the first sample
    _write(tmp_path / "b.imu.csv", swinging)
    assert main(["eval", "foot", str(tmp_path), "--method", "none"]) == 2
    assert "a.imu.csv: no stride found" in capsys.readouterr().err
    (tmp_path / "a.imu.csv").unlink()
    assert main(["eval", "foot", str(tmp_path), "--method", "none"]) == 2
    assert "b.imu.csv: no standstill at the start" in capsys.readouterr().err


def test_replay_and_bench_pdr_name_the_walk_without_a_standstill(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    swinging = _walk(steps=0)
    for r in swinging:
        r[2] = 3.0 * np.sin(2 * np.pi * r[0])  # moving from the first sample
    p = _write(tmp_path / "tiny.imu.csv", swinging)
    assert main(["replay", str(p)]) == 2
    assert f"hde-link: error: {p}: no standstill at the start" in capsys.readouterr().err
    assert main(["bench", "pdr", str(tmp_path)]) == 2
    assert f"hde-link: error: {p}: no standstill at the start" in capsys.readouterr().err


def test_the_sample_of_a_footfall_is_its_row_in_the_file_after_rows_were_dropped(
        tmp_path: Path) -> None:
    rows = _walk(steps=4)
    rows.insert(100, list(rows[99]))                   # an exact copy: always dropped
    rows.insert(1200, [rows[1199][0] - 0.5] + rows[1199][1:])  # backward: --lenient drops
    p = _write(tmp_path / "w.imu.csv", rows)
    out = tmp_path / "w.csv"
    assert main(["replay", str(p), "--lenient", "--out", str(out)]) == 0
    track = np.genfromtxt(out, delimiter=",", names=True)
    assert len(track) >= 4
    file_t = np.array([r[0] for r in rows])
    assert np.allclose(file_t[track["sample"].astype(int)], track["t_s"], atol=1e-6)


def test_a_truncated_row_is_named_or_dropped_and_counted(tmp_path: Path) -> None:
    p = _write(tmp_path / "w.csv", _rows())
    lines = p.read_text().splitlines()
    lines[5] = lines[5][:12]  # cut inside the third cell: row 5 of data, line 6 of the file
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"w.csv: line 6: a truncated row \(3 cells"):
        read_imu_csv(p)
    rec = read_imu_csv(p, lenient=True)
    assert len(rec) == 9 and rec.repairs["short_rows"] == 1
    assert rec.file_row.tolist() == [0, 1, 2, 3, 5, 6, 7, 8, 9]


def test_a_row_longer_than_the_header_a_decimal_comma_is_named_or_dropped_and_counted(
        tmp_path: Path) -> None:
    # "-8,69" for -8.69 in the last column splits it in two: read as -8 and 69, it would
    # shift nothing and silently turn az into a whole number
    for name, at in (("one.csv", 5), ("all.csv", None)):
        p = _write(tmp_path / name, _rows())
        lines = p.read_text().splitlines()
        for k in range(1, len(lines)) if at is None else (at,):
            head, _, tail = lines[k].rpartition(".")  # az's 9.8 as 9,8
            lines[k] = f"{head},{tail}"
        p.write_text("\n".join(lines) + "\n")
        line = 6 if at else 2
        with pytest.raises(ValueError, match=rf"{name}: line {line}: more cells than the header "
                                             r"has \(8, the header 7: a decimal comma\?"):
            read_imu_csv(p)
        if at:
            rec = read_imu_csv(p, lenient=True)
            assert len(rec) == 9 and rec.repairs["long_rows"] == 1
            assert "1 x long rows" in reading_notes(rec)[0]
        else:
            with pytest.raises(ValueError, match=r"0 data rows after the header \(10 long rows "
                                                 r"dropped\)"):
                read_imu_csv(p, lenient=True)


@pytest.mark.parametrize(("lenient", "rows", "what"), [
    (False, "", r"0 data rows after the header$"),
    (True, "0.0,0.1,0.2\n", r"0 data rows after the header \(1 short rows dropped\)"),
])
def test_header_without_data_rows_is_a_clear_error(tmp_path: Path, lenient: bool, rows: str,
                                                   what: str) -> None:
    p = tmp_path / "w.imu.csv"
    p.write_text(HEADER + "\n" + rows)
    with pytest.raises(ValueError, match=f"fewer than 2 usable samples: {what}"):
        read_imu_csv(p, lenient=lenient)


def test_a_recording_without_a_stride_says_so(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    still = _walk(steps=0, still_s=15.0)
    assert main(["replay", str(_write(tmp_path / "still.imu.csv", still))]) == 0
    out = capsys.readouterr().out
    assert "0 strides" in out and "no stride found in 16.0 s" in out


@pytest.mark.skipif(not FOOT.is_dir(), reason=f"no foot IMU walks at {FOOT}")
def test_the_saturation_note_counts_strides_not_samples(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    lines = (FOOT / "xio-short.imu.csv").read_text(encoding="utf-8").splitlines()
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    k = int(np.argmax(np.abs(data[:, 2])))  # the hardest swing of the walk, gy
    clipped = data.copy()
    clipped[k - 2:k + 3, 2] = np.sign(data[k, 2]) * 2 * abs(data[k, 2])  # five clipped samples
    walk = tmp_path / "clipped.imu.csv"
    walk.write_text("\n".join([lines[0], *(",".join(f"{v:.9g}" for v in row)
                                            for row in clipped)]) + "\n", encoding="utf-8")
    assert main(["replay", str(walk), "--out", str(tmp_path / "o.csv")]) == 0
    said = capsys.readouterr()
    text = said.out + said.err
    assert "1 stride(s) hold saturated IMU samples" in text, text

"""Reading IMU CSV files: layouts, units, and what happens to bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hde_link.io.imu_csv import (
    ImuRecording,
    _all_at_once,
    parse_column_map,
    read_imu_csv,
    reading_notes,
)
from hde_link.io.paths import recorded_data_dir

HEADER = "t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2"
DATA = recorded_data_dir() / "foot"


def _rows(n: int = 10, dt: float = 0.005) -> list[list[float]]:
    return [[k * dt, 0.01 * k, 0.0, -0.01, 0.1, 0.0, 9.8] for k in range(n)]


def _write(tmp_path: Path, rows: list[list[object]], header: str = HEADER) -> Path:
    p = tmp_path / "imu.csv"
    p.write_text(header + "\n" + "".join(",".join(str(c) for c in r) + "\n" for r in rows))
    return p


def test_default_layout_reads_si_arrays(tmp_path: Path) -> None:
    rec = read_imu_csv(_write(tmp_path, _rows()))
    assert rec.t_s.shape == (10,) and rec.gyro_rad_s.shape == (10, 3)
    assert rec.accel_m_s2[0, 2] == pytest.approx(9.8)
    assert not any(rec.repairs.values())


def test_column_map_and_units(tmp_path: Path) -> None:
    rows = [[k * 5, 57.29577951, 0, 0, 0, 0, 1.0] for k in range(5)]
    p = _write(tmp_path, rows, "time,GyroX,GyroY,GyroZ,AccX,AccY,AccZ")
    cmap = "t=time,gx=GyroX,gy=GyroY,gz=GyroZ,ax=AccX,ay=AccY,az=AccZ"
    rec = read_imu_csv(p, cmap, time_unit="ms", gyro_unit="deg/s", accel_unit="g")
    assert rec.t_s[1] == pytest.approx(0.005)
    assert rec.gyro_rad_s[0, 0] == pytest.approx(1.0)
    assert rec.accel_m_s2[0, 2] == pytest.approx(9.80665)


def test_times_in_ns_as_ros_stamps_them(tmp_path: Path) -> None:
    """A ROS stamp: ns since 1970, 19 digits (a double holds them to 256 ns)."""
    rows = _rows(200)
    want = read_imu_csv(_write(tmp_path, rows))
    t0_ns = 1_700_000_000_123_456_768  # a multiple of 256: a double holds it exactly
    stamped = [[t0_ns + 5_000_000 * k, *r[1:]] for k, r in enumerate(rows)]
    got = read_imu_csv(_write(tmp_path, stamped), time_unit="ns")
    assert got.t_s[0] == pytest.approx(1_700_000_000.123456768, abs=1e-6)
    assert np.abs(np.diff(got.t_s) - np.diff(want.t_s)).max() < 1e-6
    assert np.array_equal(got.gyro_rad_s, want.gyro_rad_s) and not any(got.repairs.values())


def test_bad_column_map_and_unit_are_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="FIELD=COLUMN"):
        parse_column_map("q=time")
    with pytest.raises(ValueError, match="unknown gyro unit"):
        read_imu_csv(_write(tmp_path, _rows()), gyro_unit="rpm")
    with pytest.raises(ValueError, match=r"unknown time unit 'min': use one of s, ms, us, ns"):
        read_imu_csv(_write(tmp_path, _rows()), time_unit="min")


def test_missing_column_names_line_and_column(tmp_path: Path) -> None:
    p = _write(tmp_path, [r[:6] for r in _rows()], HEADER.rsplit(",", 1)[0])
    with pytest.raises(ValueError, match=r"line 1: missing column\(s\) az_m_s2"):
        read_imu_csv(p)


def test_comment_lines_before_the_header_are_skipped(tmp_path: Path) -> None:
    """A logger's `#` preamble: the format guess skips it, so the reader does too; line
    numbers stay those of the file."""
    from hde_link.io.sniff import guess_format

    rows: list[list[object]] = list(_rows())
    p = _write(tmp_path, rows, "# logger v2\n# rate 200 Hz\n\n" + HEADER)
    assert guess_format(p) == "imu-csv"
    assert read_imu_csv(p).t_s.shape == (10,)
    rows[3][4] = "oops"
    p = _write(tmp_path, rows, "# logger v2\n" + HEADER)
    with pytest.raises(ValueError, match="line 6, column ax_m_s2: not a number"):
        read_imu_csv(p)
    p = _write(tmp_path, [], "# only a comment")
    with pytest.raises(ValueError, match=r"imu.csv: no header: the file is empty or holds "
                                         r"only blank and # comment lines"):
        read_imu_csv(p)


def test_a_comment_before_the_header_is_a_line_even_with_a_quote_in_it(tmp_path: Path) -> None:
    """`# note,"...` opened a CSV quote that swallowed the header and the samples (an error
    at line 1, or the header taken from a later line); the format guess reads it as a line."""
    rows: list[list[object]] = list(_rows())
    p = _write(tmp_path, rows, '# site,"lab 3\n# by,"me"\n' + HEADER)
    assert read_imu_csv(p).t_s.shape == (10,)
    p.write_text(p.read_text().replace("\n", "\r"))  # old Mac line ends: still lines
    assert read_imu_csv(p).t_s.shape == (10,)
    rows[3][4] = "oops"
    p = _write(tmp_path, rows, '# site,"lab 3\n' + HEADER)
    with pytest.raises(ValueError, match="line 6, column ax_m_s2: not a number"):
        read_imu_csv(p)


def test_non_numeric_cell_names_line_and_column(tmp_path: Path) -> None:
    rows: list[list[object]] = list(_rows())
    rows[3][4] = "oops"
    with pytest.raises(ValueError, match="line 5, column ax_m_s2: not a number"):
        read_imu_csv(_write(tmp_path, rows))


def test_single_nan_is_interpolated_and_counted(tmp_path: Path) -> None:
    rows: list[list[object]] = list(_rows())
    rows[4][1] = "nan"
    rows[6][6] = ""
    rec = read_imu_csv(_write(tmp_path, rows))
    assert rec.repairs["nan_interpolated"] == 2
    assert rec.gyro_rad_s[4, 0] == pytest.approx(0.04)
    assert rec.accel_m_s2[6, 2] == pytest.approx(9.8)


def test_a_nan_between_uneven_steps_is_interpolated_in_time(tmp_path: Path) -> None:
    """A lost sample 1 ms after the one before and 9 ms before the one after (a logger with
    uneven stamps) takes the value a straight line through its neighbours has at its
    time, not their midpoint."""
    rows: list[list[object]] = [list(r) for r in _rows()]
    rows[5][0] = rows[4][0] + 0.001
    rows[5][1] = "nan"  # gx runs 0.04 at row 4 and 0.06 at row 6, 10 ms later
    rec = read_imu_csv(_write(tmp_path, rows))
    assert rec.repairs["nan_interpolated"] == 1
    assert rec.gyro_rad_s[5, 0] == pytest.approx(0.04 + 0.02 * 0.001 / 0.010)


def test_a_dropout_is_a_step_of_more_than_two_and_a_half_ordinary_ones(tmp_path: Path) -> None:
    """Stamps that jitter (a step twice the usual now and then) lose no sample; a step of
    three is a dropout, counted and kept."""
    rows = _rows(40)
    t = 0.0
    for k, row in enumerate(rows):
        t += 0.005 * (2 if k in (10, 20) else 3 if k == 30 else 1) if k else 0.0
        row[0] = t
    rec = read_imu_csv(_write(tmp_path, rows))
    assert rec.repairs["dropouts"] == 1


def test_saturation_is_within_half_a_percent_of_a_given_full_scale(tmp_path: Path) -> None:
    rows = _rows(20)
    full = np.radians(500.0)
    rows[8][2], rows[12][2] = 0.97 * full, 0.996 * full  # a fast turn, and the clip
    rec = read_imu_csv(_write(tmp_path, rows), gyro_range_rad_s=full)
    assert np.flatnonzero(rec.saturated).tolist() == [12]


def test_nan_run_is_error_or_dropped_rows(tmp_path: Path) -> None:
    rows: list[list[object]] = list(_rows())
    rows[4][2] = rows[5][2] = "nan"
    p = _write(tmp_path, rows)
    with pytest.raises(ValueError, match="line 6, column gy_rad_s: NaN"):
        read_imu_csv(p)
    rec = read_imu_csv(p, lenient=True)
    assert len(rec) == 8 and rec.repairs["nan_rows_dropped"] == 2


def test_exact_duplicate_rows_are_dropped_and_counted(tmp_path: Path) -> None:
    rows = _rows()
    rows.insert(1, list(rows[0]))  # as in xio-long: the first sample twice
    rec = read_imu_csv(_write(tmp_path, rows))
    assert len(rec) == 10 and rec.repairs["duplicate_rows"] == 1


def test_repeated_and_backward_timestamps(tmp_path: Path) -> None:
    rows = _rows()
    rows[5][0] = rows[4][0]
    rows[5][1] = 5.0  # same time, other values
    rows[7][0] = rows[2][0]  # back in time
    p = _write(tmp_path, rows)
    with pytest.raises(ValueError, match="line 7, column t_s: repeated timestamp"):
        read_imu_csv(p)
    rec = read_imu_csv(p, lenient=True)
    assert rec.repairs["repeated_timestamps"] == 1
    assert rec.repairs["backward_timestamps"] == 1
    assert np.all(np.diff(rec.t_s) > 0) and len(rec) == 8


def test_gap_is_error_or_counted(tmp_path: Path) -> None:
    rows = _rows()
    for r in rows[5:]:
        r[0] += 0.5
    p = _write(tmp_path, rows)
    with pytest.raises(ValueError, match="line 7: gap of 0.505 s"):
        read_imu_csv(p)
    assert read_imu_csv(p, lenient=True).repairs["gaps"] == 1


def test_clipped_samples_are_counted(tmp_path: Path) -> None:
    rows = _rows(20)
    for k in (8, 9, 10):
        rows[k][2] = 8.7266  # a +-500 deg/s gyro stuck at full scale
    rec = read_imu_csv(_write(tmp_path, rows))
    assert rec.repairs["saturated_samples"] == 3
    assert np.flatnonzero(rec.saturated).tolist() == [8, 9, 10]
    ranged = read_imu_csv(_write(tmp_path, rows), gyro_range_rad_s=np.radians(500))
    assert ranged.repairs["saturated_samples"] == 3


def test_constant_still_signal_is_not_clipping(tmp_path: Path) -> None:
    rows = [[k * 0.005, 0.0, 0.0, 0.0, 0.0, 0.0, 9.81] for k in range(50)]
    assert read_imu_csv(_write(tmp_path, rows)).repairs["saturated_samples"] == 0


@pytest.mark.skipif(not DATA.is_dir(), reason=f"recorded walks not found at {DATA}")
def test_xio_long_repairs_are_reported() -> None:
    rec = read_imu_csv(DATA / "xio-long.imu.csv")
    assert rec.repairs["duplicate_rows"] > 0 and np.all(np.diff(rec.t_s) > 0)
    assert rec.repairs["saturated_samples"] == 0


def test_refusals_name_the_command_line_option_lenient(tmp_path: Path) -> None:
    def error(rows: list[list[object]]) -> str:
        with pytest.raises(ValueError) as err:
            read_imu_csv(_write(tmp_path, rows))
        return str(err.value)

    cases: list[list[list[object]]] = [list(_rows()) for _ in range(4)]
    cases[0][4][0] = "nan"  # a missing time
    cases[1][4][2] = cases[1][5][2] = "nan"  # a NaN run
    cases[2][5][0] = cases[2][4][0]  # a repeated timestamp
    cases[2][5][1] = 5.0
    for r in cases[3][5:]:  # a gap
        r[0] += 0.5
    for rows, says in zip(cases, ("--lenient drops the row", "--lenient drops the row",
                                  "--lenient drops such samples", "--lenient accepts and counts"),
                          strict=True):
        message = error(rows)
        assert says in message and "lenient=True" not in message


def test_columns_it_does_not_read_are_noted(tmp_path: Path) -> None:
    rows = [[*r, 21.5, 0.3] for r in _rows()]
    rec = read_imu_csv(_write(tmp_path, rows, HEADER + ",temp_c,mag_x"))
    assert rec.unused_columns == ("temp_c", "mag_x")
    assert reading_notes(rec) == ["column(s) temp_c, mag_x not read (only the time, gyro and "
                                  "accelerometer columns are; --column-map picks them)"]
    # a column the map reads under another name is read; the default one it replaces is not
    mapped = read_imu_csv(_write(tmp_path, rows, HEADER + ",temp_c,mag_x"), "az=mag_x")
    assert mapped.unused_columns == ("az_m_s2", "temp_c")
    assert reading_notes(read_imu_csv(_write(tmp_path, _rows()))) == []



def _both_readers(path: Path, monkeypatch: pytest.MonkeyPatch, **kw: object
                  ) -> tuple[ImuRecording, ImuRecording, bool]:
    """(the recording read as usual, read row by row, whether all rows were read at once)."""
    import hde_link.io.imu_csv as reader

    taken: list[bool] = []

    def spy(*args: object) -> np.ndarray | None:
        table = _all_at_once(*args)  # type: ignore[arg-type]
        taken.append(table is not None)
        return table

    with monkeypatch.context() as patch:
        patch.setattr(reader, "_all_at_once", spy)
        usual = read_imu_csv(path, **kw)  # type: ignore[arg-type]
        patch.setattr(reader, "_all_at_once", lambda *args: None)
        by_row = read_imu_csv(path, **kw)  # type: ignore[arg-type]
    return usual, by_row, taken[0]


def _same(a: ImuRecording, b: ImuRecording) -> bool:
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in (
        "t_s", "gyro_rad_s", "accel_m_s2", "saturated", "file_row")) and (
        a.repairs, a.unused_columns) == (b.repairs, b.unused_columns)


def test_rows_read_at_once_are_the_rows_read_one_by_one(tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    """Plain rows go through numpy's reader in one call (an hour at 200 Hz: 6.5 s -> 1.3 s,
    and the replay 636 -> 281 MB); every double and line number is the row reader's."""
    rng = np.random.default_rng(1)
    rows = [[f"{0.005 * k:.6f}", *(f"{v:.9e}" for v in rng.normal(0, 3, 6)), "21.5"]
            for k in range(400)]
    p = tmp_path / "imu.csv"
    p.write_bytes(("\ufeff# logger v2\r\n\r\n" + HEADER + ",temp_c\r\n" + "".join(
        ",".join(r) + "\r\n" for r in rows)).encode())
    usual, by_row, at_once = _both_readers(p, monkeypatch)
    assert at_once and _same(usual, by_row) and usual.unused_columns == ("temp_c",)
    # a blank line, a NaN or an empty cell, a quoted cell, an underscore: row by row
    for row, cell in ((None, None), (200, "nan"), (200, ""), (200, '"0.1"'), (200, "0.1_0")):
        edited = [list(r) for r in rows]
        if row is not None:
            edited[row][3] = cell
        lines = [HEADER + ",temp_c", *(",".join(r) for r in edited)]
        if row is None:
            lines.insert(10, "")
        p.write_text("\n".join(lines) + "\n")
        try:
            usual, by_row, at_once = _both_readers(p, monkeypatch, lenient=True)
        except ValueError as exc:  # refused by the row reader, naming the line
            assert cell == "0.1_0" and "line 202" in str(exc)
            continue
        assert not at_once and _same(usual, by_row)
    assert usual.repairs["invalid_values"] == 0 and len(usual) == 400  # "0.1" quoted: 0.1


@pytest.mark.skipif(not DATA.is_dir(), reason="recorded data not present")
def test_the_recorded_walks_read_at_once_as_one_by_one(monkeypatch: pytest.MonkeyPatch) -> None:
    for path in sorted(DATA.glob("*.imu.csv")):
        usual, by_row, at_once = _both_readers(path, monkeypatch, lenient=True)
        assert at_once and _same(usual, by_row), path.name


def test_a_header_of_only_commas_is_named_at_its_line(tmp_path: Path) -> None:
    p = tmp_path / "imu.csv"
    p.write_text("# logger\n,,,\n0,0,0,0,0,0,9.8\n")
    with pytest.raises(ValueError, match=r"imu.csv: line 2: the header names no column"):
        read_imu_csv(p)


def test_a_byte_that_is_not_utf8_is_an_error_or_leniently_an_invalid_cell(
        tmp_path: Path) -> None:
    """A bit flipped on the card: strict reading names the line; lenient reading takes the
    cell for an invalid one (an isolated gyro cell interpolated, as a NaN would be)."""
    path = _write(tmp_path, _rows(50))
    data = path.read_bytes()
    at = data.index(b"\n0.1,") + 6  # inside the gyro x cell of the sample at 0.1 s
    path.write_bytes(data[:at] + b"\xff" + data[at + 1:])
    with pytest.raises(Exception, match=r"imu\.csv:22: not UTF-8 text \(byte 0xff"):
        read_imu_csv(path)
    rec = read_imu_csv(path, lenient=True)
    assert len(rec.t_s) == 50 and rec.gyro_rad_s[20, 0] == pytest.approx(0.2)
    assert sum(rec.repairs.values()) == 1, rec.repairs
    path.write_bytes(data[:at] + "\ufffd".encode() + data[at + 1:])  # valid UTF-8 text
    with pytest.raises(ValueError, match=r"line 22, column gx_rad_s: not a number"):
        read_imu_csv(path)  # strict: a cell someone else decoded leniently is no number

"""A simulated IMU walk is scored and plotted against its truth; a bad truth file is named."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from hde_link.sitl.run import run_scenario

from hde_link.cli import main
from hde_link.io.errors import InputError
from hde_link.io.walker_truth import read_walker_truth, rows_at_samples

HEADER = "index,t_s,x_m,y_m,heading_rad,region,sample"


@pytest.fixture(scope="module")
def sim_walk(tmp_path_factory) -> Path:
    """Two minutes of an IMU walker with a perfect sensor, starting at 30 deg: the PDR's
    frame is then turned 30 deg against the building's."""
    out = tmp_path_factory.mktemp("imu_walk")
    (out / "walk.toml").write_text(
        'name = "walk"\nbuilding = "office"\nmover = "imu_walker"\nbehaviour = "corridor"\n'
        'sensor = "ideal"\nduration_s = 120\nseed = 3\nbias_time_s = 10\n'
        'start = { position_m = [0, 5], heading_deg = 30 }\n')
    run_scenario(out / "walk.toml", out)
    (out / "walk.toml").unlink()
    return out


def test_eval_foot_scores_a_simulated_imu_walk_at_every_footfall_against_its_truth(sim_walk):
    """Each footfall is matched to the true one by its IMU sample: with a perfect sensor the
    PDR's footfalls lie within centimetres of where the foot stood (a match one stride off
    would be 1.4 m away), and every true footfall is found."""
    out = sim_walk / "eval.json"
    assert main(["eval", "foot", str(sim_walk), "--method", "none", "--json", str(out)]) == 0
    row = json.loads(out.read_text())["results"]["none"][0]
    assert row["kind"] == "truth"
    truth = read_walker_truth(sim_walk / "walk.truth.csv")
    assert row["footfalls"] == row["reference_poses"] == len(truth.index)
    assert row["reference_last_stride"] == truth.index[-1]
    assert row["mean_error_m"] < 0.1 and row["final_error_pct"] < 0.5
    assert row["distance_m"] > 50.0


def test_replay_plots_a_simulated_imu_walk_against_its_truth(sim_walk, plotted):
    """The truth is turned onto the start (the PDR's frame, the sensor's, starts 30 deg off
    the building's): the raw heading then agrees with it to a degree or two."""
    from hde_link.core import settings_for
    from hde_link.plot import reference_beside
    from hde_link.replay_foot import replay_imu_csv

    imu = sim_walk / "walk.imu.csv"
    track = replay_imu_csv(imu, settings_for("foot", "none"))
    ref = reference_beside(imu, track, "imu-csv")
    assert ref is not None and ref.heading_rad is not None and "truth" in ref.label
    assert ref.errors["raw"][0].mean() < 2.0
    gap_m = np.hypot(ref.x_m - track.raw_x_m[ref.rows], ref.y_m - track.raw_y_m[ref.rows])
    assert gap_m.mean() < 0.1
    png = sim_walk / "walk.png"
    assert main(["replay", str(imu), "--plot", str(png)]) == 0
    assert png.stat().st_size > 10_000
    drawn = plotted["walk.png"]  # the command drew the same truth
    assert drawn is not None and drawn.label == ref.label  # type: ignore[attr-defined]
    assert list(drawn.rows) == list(ref.rows)  # type: ignore[attr-defined]


def test_rows_at_samples_take_the_last_landing_at_or_before_each_footfall(tmp_path):
    path = tmp_path / "t.truth.csv"
    path.write_text(HEADER + "\n0,10,0,0,0,a,100\n1,11,1,0,0,a,300\n2,12,2,0,0,a,500\n")
    truth = read_walker_truth(path)
    samples = np.array([50, 299, 300, 450, 900])
    times = np.array([9.8, 10.9, 11.3, 11.5, 14.0])
    assert rows_at_samples(truth, samples, times).tolist() == [0, 0, 1, 1, 2]
    # a footfall whose time is not between its landing and the next: not this recording's
    with pytest.raises(ValueError, match=r"the footfall at 12.500 s \(IMU data row 450\) "
                                         r"falls on the truth's footfall 1, which landed at "
                                         r"11.000 s: the truth is not this recording's"):
        rows_at_samples(truth, samples, times + np.array([0, 0, 0, 1.0, 0]))
    with pytest.raises(ValueError, match=r"3 footfalls of the walk fall on the truth's "
                                         r"footfall 2 .*: footfalls are missing from the truth"):
        rows_at_samples(truth, np.array([100, 300, 500, 700, 900]),
                        np.array([10.1, 11.1, 12.1, 13.1, 14.1]))
    # on the last landing one footfall only: one more is the truth cut at its end
    with pytest.raises(ValueError, match=r"2 footfalls of the walk fall on the truth's "
                                         r"footfall 2 .*: footfalls are missing"):
        rows_at_samples(truth, np.array([100, 300, 500, 700]), np.array([10.1, 11.1, 12.1, 13.1]))
    footfall_level = tmp_path / "f.truth.csv"
    footfall_level.write_text("index,t_s,x_m,y_m,heading_rad,region\n0,0,0,0,0,a\n")
    with pytest.raises(ValueError, match="no sample column"):
        rows_at_samples(read_walker_truth(footfall_level), np.array([1]), np.array([0.0]))


@pytest.mark.parametrize(("edit", "pattern"), [
    ("shift", r"landed at .* by the truth, but IMU data row .* is at"),
    ("cut_last", r"2 footfalls of the walk fall on the truth's footfall .*cut from its end"),
    ("beyond", r"beyond the recording \(its last row is"),
    ("drop_imu_rows", r"not this recording's truth, or rows were dropped"),
])
def test_eval_foot_refuses_a_truth_that_is_not_the_recordings(sim_walk, tmp_path, capsys,
                                                              edit, pattern):
    """The truth's landing times must be the recording's at its samples: a truth whose
    samples moved by a stride, one with a landing beyond the file, or an IMU file with rows
    cut out of it would otherwise be scored against the wrong footfalls (the audit found
    each scored with a wrong number)."""
    imu = (sim_walk / "walk.imu.csv").read_text().splitlines()
    truth = (sim_walk / "walk.truth.csv").read_text().splitlines()
    if edit == "drop_imu_rows":
        imu = imu[:4001] + imu[4201:]
    elif edit == "cut_last":
        truth = truth[:-1]
    else:
        rows = [line.split(",") for line in truth[1:]]
        for r in rows[1:] if edit == "shift" else rows[-1:]:
            r[6] = str(int(r[6]) + (220 if edit == "shift" else 10**7))
        truth = truth[:1] + [",".join(r) for r in rows]
    (tmp_path / "walk.imu.csv").write_text("\n".join(imu) + "\n")
    (tmp_path / "walk.truth.csv").write_text("\n".join(truth) + "\n")
    assert main(["eval", "foot", str(tmp_path), "--method", "none"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"hde-link: error: {tmp_path / 'walk.truth.csv'}: ")
    assert re.search(pattern, err), err


@pytest.mark.parametrize(("rows", "pattern"), [
    (["0,0,0,0,0,a,1", "1,1,1,0,0,a"], r"t.truth.csv:3: a truncated row"),
    (["0,0,0,0,0,a,1", "1,1,x,0,0,a,2"], r"t.truth.csv:3: x_m is not a number \('x'\)"),
    (["0,0,0,0,0,a,1", "1,1,1,nan,0,a,2"], r"t.truth.csv:3: y_m is not finite"),
    (["0,0,0,0,0,a,1", "1,1,1e9,0,0,a,2"], r"t.truth.csv:3: x_m is beyond any building"),
    (["0,0,0,0,0,a,1", "1,1,1,0,0,a,1"], r"t.truth.csv:3: sample does not increase"),
    (["0,1,0,0,0,a,1", "1,1,1,0,0,a,2"], r"t.truth.csv:3: t_s does not increase"),
    (["0,0,0,0,0,a,1", "0,1,1,0,0,a,2"], r"t.truth.csv:3: index 0 where footfall 1 belongs"),
    (["0,0,0,0,0,a,1", "2,1,1,0,0,a,2"], r"t.truth.csv:3: index 2 where footfall 1 belongs "
                                         r"\(a row missing"),
    (["1,0,0,0,0,a,1"], r"t.truth.csv:2: index 1 where footfall 0 belongs"),
    (["0.5,0,0,0,0,a,1"], r"t.truth.csv:2: index is not a whole number"),
    (["0,0,0,0,0,a,-3"], r"t.truth.csv:2: sample is not a whole number"),
    ([], r"t.truth.csv: no row"),
])
def test_a_bad_truth_row_is_named(tmp_path, rows, pattern):
    path = tmp_path / "t.truth.csv"
    path.write_text("\n".join([HEADER, *rows]) + "\n")
    with pytest.raises(InputError, match=pattern):
        read_walker_truth(path)


def test_a_truth_without_its_columns_is_named(tmp_path):
    path = tmp_path / "t.truth.csv"
    path.write_text("stride,x_m,y_m\n0,0,0\n")
    with pytest.raises(InputError, match=r"t.truth.csv:1: missing column\(s\) index, t_s, "
                                         r"heading_rad: not a walker's truth"):
        read_walker_truth(path)


def test_eval_foot_names_a_truth_without_samples_beside_an_imu_walk(sim_walk, tmp_path, capsys):
    for name in ("walk.imu.csv", "walk.truth.csv"):
        (tmp_path / name).write_bytes((sim_walk / name).read_bytes())
    truth = tmp_path / "walk.truth.csv"
    lines = truth.read_text().splitlines()
    truth.write_text("\n".join(",".join(line.split(",")[:6]) for line in lines) + "\n")
    assert main(["eval", "foot", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "walk.truth.csv: the truth has no sample column" in err


def test_the_time_tolerance_is_a_sample_period_of_a_slow_imu(tmp_path):
    """A landing's sample is the IMU sample nearest to it: at 10 Hz up to 0.05 s off."""
    from hde_link.io.walker_truth import TIME_TOLERANCE_S, tolerance_s

    path = tmp_path / "t.truth.csv"
    path.write_text(HEADER + "\n0,10,0,0,0,a,100\n1,11.04,1,0,0,a,110\n2,12,2,0,0,a,120\n")
    assert tolerance_s(read_walker_truth(path)) == pytest.approx(0.1)
    path.write_text(HEADER + "\n0,10,0,0,0,a,2000\n1,11,1,0,0,a,2200\n")
    assert tolerance_s(read_walker_truth(path)) == TIME_TOLERANCE_S


"""Scenarios: clear errors, reproducible recordings, ground truth inside the plan."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hde_link.sitl.run import main_run, run_scenario
from hde_link.sitl.scenario import load_scenario, scenario_from_dict, scenario_names
from hde_link.sitl.simulation import simulate
from hde_link.sitl.streaming import (
    FootfallSample,
    ImuSample,
    WheelSample,
    YawRateSample,
    samples,
    stream,
)

BASE = {"name": "t", "building": "office", "mover": "walker", "duration_s": 300, "seed": 1,
        "start": {"position_m": [0, 5], "heading_deg": 0}}


def test_every_packaged_scenario_parses():
    for n in scenario_names():
        assert load_scenario(n).duration_s > 0


@pytest.mark.parametrize(("change", "pattern"), [
    ({"speed": 3}, "unknown key 'speed'"),
    ({"mover": "drone"}, "unknown mover 'drone'"),
    ({"duration_s": -10}, "duration_s: must be between 1 and 604800"),
    ({"sensor_params": {"arw_deg_rt_h": -1.0}},
     r"sensor_params\.arw_deg_rt_h: must be between 0 and 100"),
    ({"sensor_params": {"arw": 1.0}}, "sensor_params: unknown key 'arw'"),
    ({"behaviour_params": {"stand_prob": -0.5}},
     r"behaviour_params\.stand_prob: must be between 0 and 1"),
    ({"gait": {"stride_m": "long"}}, r"gait\.stride_m: must be a finite number"),
    ({"sensor": "mystery"}, "unknown sensor preset 'mystery'"),
    ({"start": {"position_m": [0, "x"], "heading_deg": 0}},
     r"start\.position_m: must be a finite number"),
    ({"start": {"position_m": [0], "heading_deg": 0}},
     r"start\.position_m: must be a list of 2 numbers"),
    ({"start": {"position_m": [0, 5], "heading_deg": math.inf}},
     r"start\.heading_deg: must be a finite number"),
    ({"heading": "gyro"}, "heading: must be 'wheels' or 'gyro' for a wheeled mover .* got "
                          "'gyro' for a walker"),
    ({"mover": "robot", "heading": "compass"}, "heading: .* got 'compass' for a robot"),
    ({"mover": "robot", "heading": 1}, "heading: must be a string"),
])
def test_bad_scenario_names_the_key(change, pattern):
    with pytest.raises(ValueError, match=pattern):
        scenario_from_dict({**BASE, **change}, "s.toml")


def test_same_seed_same_files_other_seed_other_walk(tmp_path):
    a = run_scenario("office_challenge", tmp_path / "a")
    b = run_scenario("office_challenge", tmp_path / "b")
    for key in ("intervals", "truth"):
        assert Path(a["files"][key]).read_text() == Path(b["files"][key]).read_text()
    r1 = simulate(scenario_from_dict(BASE))
    r2 = simulate(scenario_from_dict({**BASE, "seed": 2}))
    assert not np.array_equal(r1.virtual.dpsi_rad[:50], r2.virtual.dpsi_rad[:50])


def test_hour_at_footfall_level_returns_home(tmp_path):
    # how fast it runs is `sitl run`'s printed elapsed_s, not a test's business
    meta = run_scenario("office_walk", tmp_path)
    assert meta["duration_s"] > 3300 and 3000 < meta["distance_m"] < 5500
    rec = simulate("office_walk")
    ff = rec.footfalls
    assert math.hypot(ff.x_m[-1] - ff.x_m[0], ff.y_m[-1] - ff.y_m[0]) < 0.8


@pytest.mark.parametrize("name", ["office_challenge", "campus_walk", "rotunda_walk",
                                  "wing45_walk", "curved_walk"])
def test_true_trajectory_stays_inside_corridors_rooms_and_halls(name):
    rec = simulate(name)
    ff = rec.footfalls
    step = max(1, len(ff.x_m) // 600)
    outside = [(ff.x_m[i], ff.y_m[i]) for i in range(0, len(ff.x_m), step)
               if rec.building.element_at((ff.x_m[i], ff.y_m[i])) is None]
    assert outside == []


def test_campus_walk_visits_buildings_of_different_orientation():
    rec = simulate("campus_walk")
    ff = rec.footfalls
    regions = {r.name for i in range(0, len(ff.x_m), 10)
               if (r := rec.building.region_at((ff.x_m[i], ff.y_m[i]))) is not None}
    assert len(regions) >= 3


def test_ideal_sensor_measures_the_truth():
    rec = simulate(scenario_from_dict({**BASE, "sensor": "ideal", "behaviour": "challenge"}))
    ff, vg = rec.footfalls, rec.virtual
    psi = vg.psi0_rad + np.cumsum(vg.dpsi_rad)
    assert np.allclose(psi, ff.heading_rad, atol=1e-9)
    assert np.allclose(vg.length_m, ff.length_m, atol=1e-12)


def test_ideal_odometry_measures_the_truth():
    d = {**BASE, "mover": "robot", "behaviour": "robot", "sensor": "ideal",
         "odometry": "odom-ideal", "duration_s": 200}
    rec = simulate(scenario_from_dict(d))
    from hde_link.sitl.record_io import robot_truth_odom_frame
    x, y, th = robot_truth_odom_frame(rec)
    od = rec.odometry
    assert np.allclose(od.theta_rad, th, atol=1e-9)
    assert np.allclose(od.x_m, x, atol=1e-6) and np.allclose(od.y_m, y, atol=1e-6)
    assert np.allclose(od.gyro_z_rad_s, rec.motion.w_rad_s, atol=1e-12)


def test_a_robot_takes_its_heading_from_its_gyro_or_its_wheels():
    # wheels 2 % apart in radius (1 sigma), a perfect gyro: the wheels' heading drifts, the
    # gyro's is the truth, and the gyro's is what its yaw-rate stream integrates to
    d = {**BASE, "mover": "robot", "behaviour": "robot", "sensor": "ideal",
         "odometry_params": {"wheel_radius_err": 0.02}, "duration_s": 300}
    from hde_link.sitl.record_io import robot_truth_odom_frame
    wheels = simulate(scenario_from_dict(d))
    gyro = simulate(scenario_from_dict({**d, "heading": "gyro"}))
    assert wheels.scenario.heading == "wheels" and gyro.scenario.heading == "gyro"
    _, _, th = robot_truth_odom_frame(gyro)
    err_wheels = np.abs(wheels.odometry.theta_rad - th).max()
    err_gyro = np.abs(gyro.odometry.theta_rad - th).max()
    assert err_gyro < 1e-6 and err_wheels > math.radians(5)
    out = list(stream(scenario_from_dict({**d, "heading": "gyro"})))
    assert all(isinstance(s, YawRateSample) for s in out)
    assert all(isinstance(s, WheelSample) for s in stream(scenario_from_dict(d)))


def test_robot_writes_a_carmen_log_the_reader_accepts(tmp_path):
    from hde_link.io.carmen import read_carmen, read_reference
    d = {**BASE, "name": "bot", "mover": "robot", "behaviour": "robot", "sensor": "bmi270",
         "duration_s": 300}
    from hde_link.sitl.record_io import write_recording
    meta = write_recording(simulate(scenario_from_dict(d)), tmp_path)
    log = read_carmen(meta["files"]["odom"])
    assert (log.x_m[0], log.y_m[0], log.theta_rad[0]) == (0.0, 0.0, 0.0)
    ref = read_reference(meta["files"]["truth"])
    assert len(next(iter(ref.values()))) == len(log.x_m) == meta["odom_lines"]


def test_segway_is_faster_and_streams_yaw_rate():
    d = {**BASE, "mover": "segway", "building": "campus", "sensor": "icm42688",
         "duration_s": 120}
    rec = simulate(scenario_from_dict(d))
    assert np.max(rec.motion.v_m_s) > 1.2
    out = list(stream(scenario_from_dict(d)))
    assert all(isinstance(s, YawRateSample) for s in out)
    # the rates the base's own heading comes from: they integrate to its ODOM log's theta
    # (the raw gyro's bias, seen while standing, removed; held since the sample before)
    t = np.array([s.t_s for s in out])
    rates = np.array([s.yaw_rate_rad_s for s in out])
    turned = np.cumsum(np.r_[0.0, rates[1:] * np.diff(t)])
    assert np.abs(turned - rec.odometry.theta_rad).max() < 1e-9


def test_stream_is_time_ordered_and_typed():
    for d, kind in ((BASE, FootfallSample),
                    ({**BASE, "mover": "robot", "behaviour": "robot", "duration_s": 60},
                     WheelSample),
                    ({**BASE, "mover": "imu_walker", "duration_s": 20}, ImuSample)):
        out = list(stream(scenario_from_dict(d)))
        t = [s.t_s for s in out]
        assert out and all(isinstance(s, kind) for s in out)
        assert all(b >= a for a, b in zip(t, t[1:], strict=False))


def test_main_run_writes_files_and_reports_errors(tmp_path, capsys):
    assert main_run(["office_challenge", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "office_challenge.intervals.csv").exists()
    assert main_run(["no_such_scenario", "--out", str(tmp_path)]) == 2
    assert "unknown scenario" in capsys.readouterr().err
    assert main_run([str(tmp_path), "--out", str(tmp_path)]) == 2
    assert "is a folder: give a scenario's name or its .toml file" in capsys.readouterr().err


def test_the_package_entry_points_are_the_functions_also_after_their_modules_load():
    import hde_link.sitl as sitl
    from hde_link.sitl import run_scenario as run_fn
    from hde_link.sitl import simulate as simulate_fn
    from hde_link.sitl import stream as stream_fn

    assert simulate_fn is simulate and stream_fn is stream and run_fn is run_scenario
    assert callable(sitl.stream) and callable(sitl.simulate)


@pytest.mark.parametrize("bad", [None, 42, b"office_walk"])
def test_stream_and_simulate_refuse_what_is_not_a_scenario(bad):
    with pytest.raises(ValueError, match="is not a Scenario, a name or a path"):
        simulate(bad)
    with pytest.raises(ValueError, match="is not a Scenario, a name or a path"):
        next(stream(bad))


@pytest.mark.parametrize("mover", ["robot", "segway"])
def test_a_live_stream_with_bad_samples_goes_on_as_if_they_never_came(mover):
    """A service's loop: each sample into the wheel source and the Tracker, a refused one
    counted and dropped. With every 37th sample broken (NaN, inf, 1e12, None, a string),
    the track is the one of the stream without those samples, to the last bit."""
    from hde_link.adapters.wheel_odometry import SpeedYawRate, TravelIntervals, WheelDistances

    from hde_link.profiles_load import load_profile
    from hde_link.tracker import Tracker

    sc = scenario_from_dict({**BASE, "mover": mover, "behaviour": mover, "duration_s": 240,
                             "sensor": "icm42688"})
    good = list(enumerate(stream(sc)))
    broken = {k: [math.nan, math.inf, -math.inf, 1e12, None, "x"][k // 37 % 6]
              for k in range(36, len(good), 37)}
    prof = load_profile(mover)

    def run(samples, bad):
        src = WheelDistances(0.4) if mover == "robot" else SpeedYawRate()
        tracker = Tracker(prof.core, TravelIntervals(prof.intervals.interval_m,
                                                     prof.intervals.interval_deg))
        refused, last_t = 0, good[0][1].t_s
        for k, smp in samples:
            try:
                if mover == "robot":
                    inc = src.push(bad.get(k, smp.left_m), smp.right_m)
                else:
                    inc = src.push(smp.speed_m_s, bad.get(k, smp.yaw_rate_rad_s),
                                   smp.t_s - last_t)
            except ValueError:
                refused += 1
                continue
            last_t = smp.t_s
            tracker.push(inc, k)
        return tracker.pose, refused

    pose, refused = run(good, broken)
    assert refused == len(broken) > 5
    assert run([(k, s) for k, s in good if k not in broken], {}) == (pose, 0)


def test_a_stride_is_stamped_with_the_footfall_that_ends_it():
    """The footfall walker's live stream says what its NAME.intervals.csv says: each stride
    stamped with the time of the footfall that ends it, its duration the step from the
    footfall before."""
    rec = simulate(scenario_from_dict({**BASE, "duration_s": 120}))
    out = list(samples(rec))
    assert out and all(isinstance(s, FootfallSample) for s in out)
    ff_t = rec.footfalls.t_s
    assert [s.index for s in out] == list(range(1, len(ff_t)))
    t = np.array([s.t_s for s in out])
    assert np.array_equal(t, ff_t[1:])  # the intervals CSV's t_s after its start row
    dur = np.array([s.duration_s for s in out])
    assert np.allclose(t - dur, ff_t[:-1], atol=1e-9)  # each from the footfall before
    assert t[-1] == ff_t[-1]  # the stream ends with the walk's last footfall


def test_a_segways_next_command_replays_its_carmen_log_with_the_segway_profile(
        tmp_path: Path) -> None:
    from hde_link.sitl.record_io import write_recording
    from hde_link.sitl.run import next_replay

    sc = replace(load_scenario("campus_segway"), duration_s=120.0)
    meta = write_recording(simulate(sc), tmp_path)
    said = next_replay(meta)
    assert "speed-yaw" in meta["files"]
    assert f"hde-link replay {meta['files']['odom']} --profile segway" in said, said

"""Write a `Recording` in the replay formats, plus ground truth and a meta file.

- footfall walker: `NAME.intervals.csv` (`index,t_s,dpsi_rad,length_m`: the start, then one
  row per stride; `hde-link replay` reads it)
- IMU walker: `NAME.imu.csv` (`t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2`)
- walkers: `NAME.truth.csv` (`index,t_s,x_m,y_m,heading_rad,region[,sample]`; row 0 is the
  standstill, its heading the first stride's; `sample` = IMU sample of that footfall)
- robot, Segway: `NAME.odom.log` (CARMEN ODOM lines), `NAME.gyro.csv` (`t_s,gz_rad_s`),
  the same records as the base reports them, `NAME.wheels.csv` (`t_s,left_m,right_m`; replay
  it with `--track-width-m`, the meta's `odometry_params.track_width_m`) or, Segway,
  `NAME.speed-yaw.csv` (`t_s,speed_m_s,yaw_rate_rad_s`),
  `NAME.truth.csv` (`odom_index,x_m,y_m,theta_rad,t_s,x_world_m,y_world_m,theta_world_rad`:
  the true pose in the odometry frame, i.e. the true start pose is 0 0 0)
- all: `NAME.meta.json` (scenario, building, dominant directions per region, summary)
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
from hde_link.sitl.simulation import Recording

from hde_link.io.paths import all_or_none, written


def _regions(rec: Recording, x: np.ndarray, y: np.ndarray) -> list[str]:
    out = []
    for p in zip(x, y, strict=True):
        r = rec.building.region_at((float(p[0]), float(p[1])))
        out.append(r.name if r else "outdoors")
    return out


def write_walker_truth(path: Path, rec: Recording) -> None:
    ff = rec.footfalls
    assert ff is not None
    psi = ff.heading_rad
    heading = np.concatenate([[psi[0] if len(psi) else 0.0], psi])
    sample = rec.imu.footfall_sample if rec.imu is not None else None
    regions = _regions(rec, ff.x_m, ff.y_m)
    with written(path, encoding="utf-8") as fh:
        fh.write("index,t_s,x_m,y_m,heading_rad,region" + (",sample" if sample is not None
                                                            else "") + "\n")
        for i in range(len(ff.t_s)):
            row = (f"{i},{ff.t_s[i]:.4f},{ff.x_m[i]:.4f},{ff.y_m[i]:.4f},{heading[i]:.6f},"
                   f"{regions[i]}")
            fh.write(row + (f",{sample[i]}" if sample is not None else "") + "\n")


def write_intervals(path: Path, rec: Recording) -> None:
    ff, vg = rec.footfalls, rec.virtual
    assert ff is not None and vg is not None
    with written(path, encoding="utf-8") as fh:
        fh.write("index,t_s,dpsi_rad,length_m\n")
        fh.write(f"0,{ff.t_s[0]:.4f},0,0\n")  # the start (hde_link.io.intervals_csv)
        for i in range(len(vg.dpsi_rad)):
            fh.write(f"{i + 1},{ff.t_s[i + 1]:.4f},{vg.dpsi_rad[i]:.8f},{vg.length_m[i]:.5f}\n")


def write_imu_csv(path: Path, rec: Recording) -> None:
    imu = rec.imu
    assert imu is not None
    data = np.column_stack([imu.t_s, imu.gyro_rad_s, imu.accel_m_s2])
    with written(path, encoding="utf-8") as fh:
        np.savetxt(fh, data, delimiter=",", fmt=["%.5f"] + ["%.7f"] * 6, comments="",
                   header="t_s,gx_rad_s,gy_rad_s,gz_rad_s,ax_m_s2,ay_m_s2,az_m_s2")


def write_carmen(path: Path, rec: Recording) -> None:
    od = rec.odometry
    assert od is not None
    th = np.remainder(od.theta_rad + math.pi, 2 * math.pi) - math.pi
    with written(path, encoding="utf-8") as fh:
        fh.write(f"# hde-link sitl: scenario {rec.scenario.name}, seed {rec.scenario.seed}\n")
        fh.write("# ODOM x y theta tv rv accel timestamp host logger_timestamp\n")
        for i in range(len(od.t_s)):
            fh.write(f"ODOM {od.x_m[i]:.6f} {od.y_m[i]:.6f} {th[i]:.6f} {od.tv_m_s[i]:.6f} "
                     f"{od.rv_rad_s[i]:.6f} 0.000000 {od.t_s[i]:.6f} sitl {od.t_s[i]:.6f}\n")


def write_wheel_csv(out: Path, rec: Recording) -> tuple[str, Path]:
    """`NAME.wheels.csv` or `NAME.speed-yaw.csv` (`streaming.wheel_columns`); returns
    (layout, path)."""
    from hde_link.sitl.streaming import wheel_columns

    from hde_link.io.odometry_csv import LAYOUTS

    od = rec.odometry
    assert od is not None
    layout, first, second = wheel_columns(rec)
    path = out / f"{rec.scenario.name}.{layout}.csv"
    with written(path, encoding="utf-8") as fh:
        np.savetxt(fh, np.column_stack([od.t_s, first, second]), delimiter=",", comments="",
                   fmt=["%.5f", "%.9f", "%.9f"], header=",".join(LAYOUTS[layout]))
    return layout, path


def robot_truth_odom_frame(rec: Recording) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The true poses expressed in the odometry frame (true start pose = 0 0 0)."""
    m = rec.motion
    assert m is not None
    c, s = math.cos(-m.theta_rad[0]), math.sin(-m.theta_rad[0])
    dx, dy = m.x_m - m.x_m[0], m.y_m - m.y_m[0]
    return c * dx - s * dy, s * dx + c * dy, m.theta_rad - m.theta_rad[0]


def write_robot_truth(path: Path, rec: Recording) -> None:
    m, od = rec.motion, rec.odometry
    assert m is not None and od is not None
    x, y, th = robot_truth_odom_frame(rec)
    data = np.column_stack([np.arange(len(x)), x, y, th, m.t_s, m.x_m, m.y_m, m.theta_rad])
    with written(path, encoding="utf-8") as fh:
        np.savetxt(fh, data, delimiter=",", comments="",
                   fmt=["%d", "%.5f", "%.5f", "%.7f", "%.4f", "%.5f", "%.5f", "%.7f"],
                   header="odom_index,x_m,y_m,theta_rad,t_s,x_world_m,y_world_m,theta_world_rad")
    gyro_path = path.with_name(path.name.replace(".truth.csv", ".gyro.csv"))
    with written(gyro_path, encoding="utf-8") as fh:
        np.savetxt(fh, np.column_stack([od.t_s, od.gyro_z_rad_s]), delimiter=",", comments="",
                   fmt=["%.5f", "%.8f"], header="t_s,gz_rad_s")


def summary(rec: Recording) -> dict[str, Any]:
    sc = rec.scenario
    out: dict[str, Any] = {
        "name": sc.name, "scenario": sc.source, "building": sc.building, "mover": sc.mover,
        "behaviour": sc.behaviour_name, "sensor": sc.imu.name, "seed": sc.seed,
        "distance_m": round(rec.distance_m, 3),
        "dominant_directions_deg": rec.building.dominant_directions_deg(),
    }
    if rec.footfalls is not None:
        out["duration_s"] = round(float(rec.footfalls.t_s[-1]), 3)
        out["strides"] = len(rec.footfalls.t_s) - 1
    if rec.motion is not None:
        out["duration_s"] = round(float(rec.motion.t_s[-1]), 3)
        out["odom_lines"] = len(rec.motion.t_s)
        out["heading"] = sc.heading
        out["start_pose_world"] = [float(rec.motion.x_m[0]), float(rec.motion.y_m[0]),
                                   float(rec.motion.theta_rad[0])]
    if rec.imu is not None:
        out["imu_samples"] = len(rec.imu.t_s)
        out["rate_hz"] = sc.imu.rate_hz
    return out


def write_recording(rec: Recording, out_dir: str | Path) -> dict[str, Any]:
    """Write every file of the recording, all or none (`all_or_none`); returns the summary
    with a `files` map."""
    with all_or_none():
        return _write_recording(rec, Path(out_dir))


def _write_recording(rec: Recording, out: Path) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    name = rec.scenario.name
    files: dict[str, str] = {"truth": str(out / f"{name}.truth.csv")}
    if rec.footfalls is not None:
        write_walker_truth(out / f"{name}.truth.csv", rec)
        if rec.virtual is not None:
            files["intervals"] = str(out / f"{name}.intervals.csv")
            write_intervals(out / f"{name}.intervals.csv", rec)
        if rec.imu is not None:
            files["imu"] = str(out / f"{name}.imu.csv")
            write_imu_csv(out / f"{name}.imu.csv", rec)
    else:
        files["odom"] = str(out / f"{name}.odom.log")
        files["gyro"] = str(out / f"{name}.gyro.csv")
        write_carmen(out / f"{name}.odom.log", rec)
        write_robot_truth(out / f"{name}.truth.csv", rec)
        layout, path = write_wheel_csv(out, rec)
        files[layout] = str(path)
    meta = summary(rec)
    meta["files"] = files
    meta["sensor_params"] = asdict(rec.scenario.imu)
    meta["odometry_params"] = asdict(rec.scenario.odometry)
    files["meta"] = str(out / f"{name}.meta.json")
    with written(out / f"{name}.meta.json", encoding="utf-8") as fh:
        fh.write(json.dumps(meta, indent=2) + "\n")
    return meta

"""Score replays of robot odometry logs against their SLAM references (data README rules)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hde_link.core import Settings
from hde_link.io.carmen import read_reference
from hde_link.replay import Track, replay_carmen

ALIGN_M = 50.0  # the reference is turned onto raw odometry over this first stretch
IGNORE_M = 20.0  # errors are not scored over this first stretch


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def score(track: Track, ref: dict[str, np.ndarray]) -> dict[str, float]:
    """Heading and position errors of a track (raw and corrected) against a reference.

    The reference is rotated by the heading offset that matches raw odometry over the first
    ALIGN_M metres and shifted by the mean position offset there; errors count after IGNORE_M.
    Position error is reported as mean |error| / distance travelled at that point, %.
    """
    row = np.searchsorted(track.index, ref["odom_index"])
    row = np.clip(row, 0, len(track.index) - 1)
    keep = track.index[row] == ref["odom_index"]
    row = row[keep]
    dist = track.distance_m[row]
    first = dist <= ALIGN_M
    offset = np.angle(np.mean(np.exp(1j * (track.raw_heading_rad[row][first]
                                            - ref["theta_rad"][keep][first]))))
    c, s = np.cos(offset), np.sin(offset)
    rx = c * ref["x_m"][keep] - s * ref["y_m"][keep]
    ry = s * ref["x_m"][keep] + c * ref["y_m"][keep]
    shift_x = np.mean(track.raw_x_m[row][first] - rx[first])
    shift_y = np.mean(track.raw_y_m[row][first] - ry[first])
    rx, ry = rx + shift_x, ry + shift_y
    ref_heading = ref["theta_rad"][keep] + offset
    scored = dist > IGNORE_M
    out = {"km": float(track.distance_m[-1] / 1000.0)}
    for name, heading, x, y in (("raw", track.raw_heading_rad, track.raw_x_m, track.raw_y_m),
                                ("hde", track.heading_rad, track.x_m, track.y_m)):
        err = np.abs(_wrap(heading[row] - ref_heading))[scored]
        pos = np.hypot(x[row] - rx, y[row] - ry)[scored]
        out[f"{name}_heading_deg"] = float(np.degrees(err.mean()))
        out[f"{name}_position_pct"] = float(100.0 * np.mean(pos / dist[scored]))
    out["heading_ratio"] = out["hde_heading_deg"] / max(out["raw_heading_deg"], 1e-9)
    return out


def evaluate_dir(data_dir: str | Path, settings: Settings, **replay_opts: object) -> list[dict]:
    """Replay and score every NAME.odom.log that has a NAME.reference.csv beside it."""
    rows = []
    for log in sorted(Path(data_dir).glob("*.odom.log")):
        name = log.name.removesuffix(".odom.log")
        ref_path = log.with_name(f"{name}.reference.csv")
        if not ref_path.exists():
            continue
        track = replay_carmen(log, settings, **replay_opts)  # type: ignore[arg-type]
        rows.append({"log": name, **score(track, read_reference(ref_path))})
    return rows


def format_table(rows: list[dict]) -> str:
    head = (f"{'log':<8} {'km':>6} {'heading raw':>12} {'heading hde':>12} {'ratio':>6} "
            f"{'pos raw %':>10} {'pos hde %':>10}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['log']:<8} {r['km']:6.3f} {r['raw_heading_deg']:10.1f} d "
                     f"{r['hde_heading_deg']:10.1f} d {r['heading_ratio']:6.2f} "
                     f"{r['raw_position_pct']:10.1f} {r['hde_position_pct']:10.1f}")
    return "\n".join(lines)

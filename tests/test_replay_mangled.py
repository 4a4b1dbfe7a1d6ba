"""`hde-link replay` on files mangled at random (seeded): a byte lost or added, a line cut,
repeated, dropped or swapped, a cell made NaN, inf, empty or scaled by up to 1e9, CRLF line
ends, a stray line; with and without --lenient, now and then with another --method,
--profile or --format. Whatever the damage, replay either writes a well-formed output (the
contract's header, rows of finite numbers, indexes increasing) and exits 0, or says what is
wrong and exits 2 leaving no output behind; never a traceback. (Longer runs, 2026-12-21:
40 seeds of this test, 2,800 files; 4,000 files with --plot and --inject-gyro-drift-deg-h
too; 6,000 more checked for tracebacks only: no other outcome.)"""

from __future__ import annotations

import itertools
import math
import os
import random
from pathlib import Path

import pytest

from hde_link.cli import main
from hde_link.io.paths import recorded_data_dir
from hde_link.io.sniff import FORMATS

CONTRACT = ["index", "t_s", "heading_deg", "raw_heading_deg", "x_m", "y_m"]
TRACK_WIDTH_M = 0.4
DT_S = 0.1  # the written files' rows
#: a longer run: HDE_LINK_MANGLED_SEEDS=40 python3 -m pytest tests/test_replay_mangled.py
SEEDS = range(int(os.environ.get("HDE_LINK_MANGLED_SEEDS", "3")))


def _drive(legs: int = 6) -> list[tuple[float, float, float]]:
    """(t_s, speed_m_s, yaw_rate_rad_s) of a base driving 8 m legs at 0.5 m/s with quarter
    turns on the spot at 0.5 rad/s between them."""
    rows: list[tuple[float, float, float]] = []
    t = 0.0
    for _ in range(legs):
        for speed, rate, n in ((0.5, 0.0, 160), (0.0, 0.5, round(math.pi / 2 / 0.5 / DT_S))):
            for _ in range(n):
                t += DT_S
                rows.append((round(t, 6), speed, rate))
    return rows


def _sources(folder: Path, data: Path | None) -> dict[str, tuple[Path, list[str]]]:
    """name -> (a clean file of that format, the options replay needs for it)."""
    x = y = th = 0.0
    poses, wheels, speed_yaw, intervals, odom = [], [], [], ["0,0.0,0,0"], []
    for k, (t, v, w) in enumerate(_drive(), start=1):
        ds, dpsi = v * DT_S, w * DT_S
        x += ds * math.cos(th + 0.5 * dpsi)
        y += ds * math.sin(th + 0.5 * dpsi)
        th += dpsi
        poses.append(f"{t},{x:.6f},{y:.6f},{th:.6f}")
        half = 0.5 * TRACK_WIDTH_M * dpsi
        wheels.append(f"{t},{ds - half:.6f},{ds + half:.6f}")
        speed_yaw.append(f"{t},{v},{w}")
        intervals.append(f"{k},{t},{dpsi:.6f},{ds:.6f}")
        odom.append(f"ODOM {x:.6f} {y:.6f} {th:.6f} {v} {w} 0.0 {t:.6f} host {t:.6f}")
    texts = {
        "poses.csv": "t_s,x_m,y_m,theta_rad\n" + "\n".join(poses),
        "wheels.csv": "t_s,left_m,right_m\n" + "\n".join(wheels),
        "speed-yaw.csv": "t_s,speed_m_s,yaw_rate_rad_s\n" + "\n".join(speed_yaw),
        "intervals.csv": "index,t_s,dpsi_rad,length_m\n" + "\n".join(intervals),
        "odom.log": "# a CARMEN log\n" + "\n".join(odom),
    }
    out: dict[str, tuple[Path, list[str]]] = {}
    for name, text in texts.items():
        path = folder / f"drive.{name}"
        path.write_text(text + "\n")
        out[name] = (path, ["--track-width-m", str(TRACK_WIDTH_M)] if name == "wheels.csv"
                     else [])
    if data is not None:  # real recordings' first minute or so: a robot's, a foot's
        for name, src, lines in (("aces.odom.log", data / "robot/aces.odom.log", 600),
                                 ("gdinav.imu.csv", data / "foot/gdinav-32.imu.csv", 3000)):
            path = folder / name
            with open(src, encoding="utf-8") as fh:
                path.write_text("".join(itertools.islice(fh, lines)))
            out[name] = (path, [])
    return out


OPS = ("byte lost", "byte added", "line twice", "line dropped", "lines swapped",
       "cell bad", "file cut", "cell scaled", "stray line", "CRLF")


def _mangled(text: bytes, op: str, rng: random.Random) -> bytes:
    """`text` with one kind of damage (OPS) at a random line, then up to two more of any."""
    lines = text.splitlines(keepends=True)
    for kind in (op, *rng.choices(OPS, k=rng.randint(0, 2))):
        k = rng.randrange(len(lines))
        line = lines[k]
        sep = b"," if b"," in line else b" "
        cells = line.rstrip(b"\r\n").split(sep)
        c = rng.randrange(len(cells))
        if kind == "byte lost" and len(line) > 2:
            j = rng.randrange(len(line))
            lines[k] = line[:j] + line[j + 1:]
        elif kind == "byte added":  # any byte
            j = rng.randrange(len(line) + 1)
            lines[k] = line[:j] + bytes([rng.randrange(256)]) + line[j:]
        elif kind == "line twice":
            lines.insert(k, line)
        elif kind == "line dropped" and len(lines) > 1:
            del lines[k]
        elif kind == "lines swapped":
            j = rng.randrange(len(lines))
            lines[k], lines[j] = lines[j], lines[k]
        elif kind == "cell bad":
            cells[c] = rng.choice([b"nan", b"inf", b"-inf", b"", b"1e308", b"0x10", b"1,5"])
            lines[k] = sep.join(cells) + b"\n"
        elif kind == "file cut":  # within a line
            lines = lines[:k] + [line[:rng.randrange(len(line) + 1)]]
        elif kind == "cell scaled":
            try:
                cells[c] = repr(float(cells[c]) * rng.choice([1e3, -1.0, 1e-3, 1e9])).encode()
            except ValueError:
                continue
            lines[k] = sep.join(cells) + b"\n"
        elif kind == "stray line":
            lines.insert(k, rng.choice([b"# comment\n", b"\n", b"\x00\x00\n", b"ODOM\n",
                                        b"garbage\n", b"1,2\n"]))
        elif kind == "CRLF":
            lines = [x.replace(b"\n", b"\r\n") for x in lines]
    return b"".join(lines)


@pytest.fixture(scope="module")
def sources(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, list[str]]]:
    data = recorded_data_dir()
    return _sources(tmp_path_factory.mktemp("clean"), data if data.is_dir() else None)


def test_every_clean_source_replays(sources: dict[str, tuple[Path, list[str]]],
                                    tmp_path: Path) -> None:
    """The mangling below starts from files that replay as they are."""
    for name, (path, opts) in sources.items():
        out = tmp_path / f"{name}.out.csv"
        assert main(["replay", str(path), "--out", str(out), *opts]) == 0, name
        assert len(out.read_text().splitlines()) > 10, name


@pytest.mark.parametrize("op", OPS)
@pytest.mark.parametrize("seed", SEEDS)
def test_a_mangled_file_is_replayed_whole_or_refused_cleanly(
        sources: dict[str, tuple[Path, list[str]]], tmp_path: Path,
        capsys: pytest.CaptureFixture[str], op: str, seed: int) -> None:
    rng = random.Random(f"{op} {seed}")
    for name, (path, opts) in sorted(sources.items()):
        bad = tmp_path / f"in.{name}"
        bad.write_bytes(_mangled(path.read_bytes(), op, rng))
        out = tmp_path / f"{name}.out.csv"
        more = ["--lenient"] if rng.random() < 0.5 else []
        if rng.random() < 0.2:
            more += ["--method", rng.choice(["none", "paper", "pf"])]
        if rng.random() < 0.2:
            more += ["--profile", rng.choice(["robot", "robot-calibrated", "segway", "foot"])]
        if rng.random() < 0.1:  # mostly the wrong one: an error naming it
            more += ["--format", rng.choice(FORMATS)]
        rc = main(["replay", str(bad), "--out", str(out), *opts, *more])
        err = capsys.readouterr().err
        what = f"{name}, {op}, seed {seed} {more}: {err[-300:]}"
        assert "Traceback" not in err, what
        assert rc in (0, 2), what
        if rc == 2:
            assert "error:" in err, what
            assert not out.exists(), what
            continue
        rows = out.read_text().splitlines()
        assert rows[0].split(",")[:6] == CONTRACT, what
        assert len(rows) > 1, what
        index = -1.0
        for row in rows[1:]:
            cells = [float(c) for c in row.split(",")]
            assert len(cells) == len(rows[0].split(",")), what
            assert all(math.isfinite(v) for v in cells), (row, what)
            assert cells[0] > index, (row, what)
            index = cells[0]

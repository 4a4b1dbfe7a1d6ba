"""`hde-link eval sitl`: a Table-3-like set of eight long walks at footfall level.

As in the paper (Table 3): eight walks in interconnected buildings with one grid, 36 minutes
on average, the first four are challenge walks (searching rooms); each starts with 25 s of
standing still and the first stride's heading defines the frame. For every method of the
core: heading error = mean |corrected - true stride heading| over strides; return position
error = distance between the rebuilt end point (x_i = x_{i-1} + L_i cos psi_i, ...) and the
true one (the walks end where they start).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from hde_link.sitl.scenario import HEADINGS, Scenario, load_scenario, scenario_from_dict
from hde_link.sitl.simulation import Recording, simulate

from hde_link.angles import wrap_rad_array
from hde_link.cli import print_error
from hde_link.io.json_out import dumps, write_json
from hde_link.io.paths import check_output, profile_read
from hde_link.progress import ProgressBar

#: The paper's walk durations (Table 3), minutes; walks 1-4 are challenge walks.
TABLE3_MINUTES = (31.9, 29.7, 31.7, 32.7, 45.0, 53.4, 31.0, 32.2)
#: progress(done, total) of an evaluation's walks or runs (a ProgressBar)
Progress = Callable[[int, int], None]
TABLE3_STARTS = ((0, 5, 0), (240, 35, 180), (0, 135, -90), (160, 105, 0),
                 (40, 5, 90), (240, 5, 90), (80, 135, 180), (0, 35, 0))


def table3_scenarios(sensor: str = "nimu", seed0: int = 100,
                     **sensor_params: float) -> list[dict[str, Any]]:
    """The eight walks as scenario dicts (building `uni`, nIMU-like gyro by default)."""
    out = []
    for k, (minutes, start) in enumerate(zip(TABLE3_MINUTES, TABLE3_STARTS, strict=True)):
        out.append({
            "name": f"table3_walk{k + 1}", "building": "uni", "mover": "walker",
            "behaviour": "challenge" if k < 4 else "corridor", "sensor": sensor,
            "sensor_params": dict(sensor_params), "duration_s": minutes * 60.0,
            "seed": seed0 + k,
            "start": {"position_m": [start[0], start[1]], "heading_deg": start[2]},
        })
    return out


def _methods() -> tuple[str, ...]:
    from hde_link.core import METHODS

    return tuple(METHODS)


def corrected_headings(rec: Recording, method: str, kind: str = "foot") -> np.ndarray:
    """Headings after each interval from the core (method "none" without the core)."""
    vg, ff = rec.virtual, rec.footfalls
    assert vg is not None and ff is not None
    from hde_link.core import run, settings_for

    corr = run(settings_for(kind, method=method), walk_intervals(rec), vg.psi0_rad)
    return np.array([c.heading_rad for c in corr])


def walk_intervals(rec: Recording) -> list[Any]:
    """The core's intervals of a footfall-level walk, one per stride (index from 1)."""
    from hde_link.core.types import Interval

    vg, ff = rec.virtual, rec.footfalls
    assert vg is not None and ff is not None
    dur = np.diff(ff.t_s)
    return [Interval(i + 1, float(dur[i]), float(vg.dpsi_rad[i]), float(vg.length_m[i]))
            for i in range(len(dur))]


def score(rec: Recording, heading_rad: np.ndarray) -> dict[str, float]:
    """Heading error (deg) over strides and return position error (m, % of distance)."""
    ff, vg = rec.footfalls, rec.virtual
    assert ff is not None and vg is not None
    err = wrap_rad_array(heading_rad - ff.heading_rad)
    x = np.sum(vg.length_m * np.cos(heading_rad))
    y = np.sum(vg.length_m * np.sin(heading_rad))
    rpe = math.hypot(x - (ff.x_m[-1] - ff.x_m[0]), y - (ff.y_m[-1] - ff.y_m[0]))
    return _figures(float(np.degrees(np.mean(np.abs(err)))), rpe, rec.distance_m)


def _figures(heading_err_deg: float, rpe_m: float, distance_m: float) -> dict[str, float]:
    """A walk's figures for one method, as the tables and the JSON give them."""
    return {"heading_err_deg": round(heading_err_deg, 3), "rpe_m": round(rpe_m, 3),
            "rpe_pct": round(100 * rpe_m / distance_m, 4)}


def evaluate_sim_walks(scenarios: list[dict[str, Any]], methods: tuple[str, ...] | None = None,
                       progress: Progress | None = None) -> dict[str, Any]:
    """Run and score walks given as scenario dicts; returns {"walks": [...], "average": {...}}."""
    return _evaluate([scenario_from_dict(d, d["name"]) for d in scenarios], methods, progress)


def evaluate_seeds(scenario: str, seeds: list[int], methods: tuple[str, ...] | None = None,
                   progress: Progress | None = None) -> dict[str, Any]:
    """One walker's scenario (name or path; footfall or IMU level) once per seed, scored
    like `evaluate_sim_walks`.

    Raises:
        ValueError: unknown scenario, or its mover is not a walker.
    """
    from dataclasses import replace

    base = _walker(scenario)
    return _evaluate([replace(base, name=f"{base.name}_s{s}", seed=s) for s in seeds], methods,
                     progress)


def _walker(scenario: str) -> Scenario:
    """The scenario (name or path), if its mover is a walker (footfall or IMU level); else
    a ValueError that says what scores that mover."""
    sc = load_scenario(scenario)
    if sc.mover in ("walker", "imu_walker"):
        return sc
    raise ValueError(f"{scenario}: mover {sc.mover!r}; only walkers (mover = 'walker' or "
                     "'imu_walker') are scored here, wheeled movers with --robots")


def turned_entries(rec: Recording, after_m: float = 30.0, tol_deg: float = 3.0,
                   ) -> dict[str, int]:
    """Entries into a building turned against the one the walk starts in (its grid differs
    by more than `tol_deg` modulo 45 deg) that go on for `after_m`, and of those, how many
    have that building's grid reported by the core (`State.grid_rad`, default foot settings)
    `after_m` in, as another building's: within `tol_deg` of the true grid as seen through
    the heading at that moment (its error taken out: the grid is found, the heading is
    another matter; a first grid seen through a heading dragged by the turn does not count).
    Returns {"turned_entries", "in_other_building_30m" (the core there takes itself to be in
    another building than the first), "grids_found_30m"}; all 0 on a plan with one grid."""
    from hde_link.core import Corrector, settings_for
    from hde_link.core.layout import S_GRID_TURN

    ff, vg = rec.footfalls, rec.virtual
    assert ff is not None and vg is not None
    regions = [rec.building.region_at((x, y)) for x, y in zip(ff.x_m, ff.y_m, strict=True)]
    start = regions[0]
    eighth = math.pi / 4

    def off45(a_rad: float) -> float:
        return abs((a_rad + eighth / 2) % eighth - eighth / 2)

    def turned(r: Any) -> bool:
        return (r is not None and r.grid_spacing_deg > 0 and start is not None and off45(
            math.radians(r.grid_offset_deg - start.grid_offset_deg)) > math.radians(tol_deg))

    counts = {"turned_entries": 0, "in_other_building_30m": 0, "grids_found_30m": 0}
    if not any(turned(r) for r in rec.building.regions):
        return counts
    core = Corrector(settings_for("foot"), vg.psi0_rad)
    path = np.concatenate([[0.0], np.cumsum(vg.length_m)])
    entered: list[tuple[int, Any]] = []  # (footfall, region) of entries still to be judged
    for i, interval in enumerate(walk_intervals(rec)):
        c = core.push(interval)
        k = i + 1  # footfall after this interval
        if turned(regions[k]) and regions[k] is not regions[k - 1]:
            entered.append((k, regions[k]))
        for j, r in list(entered):
            if regions[k] is not r:
                entered.remove((j, r))  # left before after_m: not judged
            elif path[k] - path[j] >= after_m:
                entered.remove((j, r))
                counts["turned_entries"] += 1
                state = core.state
                if not math.isfinite(state.vector[S_GRID_TURN]):
                    continue
                counts["in_other_building_30m"] += 1
                grid, err = state.grid_rad, c.heading_rad - ff.heading_rad[i]
                if grid is not None and off45(grid - err - math.radians(r.grid_offset_deg)) \
                        <= math.radians(tol_deg):
                    counts["grids_found_30m"] += 1
    return counts


def _evaluate(scenarios: list[Scenario], methods: tuple[str, ...] | None,
              progress: Progress | None = None) -> dict[str, Any]:
    methods = methods or _methods()
    walks = []
    for k, sc in enumerate(scenarios):
        walks.append(_walk_figures(simulate(sc), methods))
        if progress is not None:
            progress(k + 1, len(scenarios))
    avg: dict[str, Any] = {k: round(float(np.mean([w[k] for w in walks])), 2)
                           for k in ("minutes", "distance_m")}
    for m in methods:
        avg[m] = {k: round(float(np.mean([w[m][k] for w in walks])), 3)
                  for k in ("heading_err_deg", "rpe_m")}
        avg[m]["rpe_pct"] = round(100 * avg[m]["rpe_m"] / avg["distance_m"], 4)
    return {"walks": walks, "average": avg, "methods": list(methods)}


def _walk_figures(rec: Recording, methods: tuple[str, ...]) -> dict[str, Any]:
    """One walk of a table: name, behaviour, minutes, distance and each method's figures
    (pf's with the turned buildings' grids, on a campus)."""
    assert rec.footfalls is not None
    sc = rec.scenario
    w: dict[str, Any] = {"name": sc.name, "behaviour": sc.behaviour_name,
                         "minutes": round(float(rec.footfalls.t_s[-1]) / 60, 2),
                         "distance_m": round(rec.distance_m, 1)}
    if not rec.distance_m > 0.0:
        raise ValueError(f"{sc.source or sc.name}: the walker only stands: no stride to score")
    if rec.virtual is None:  # an IMU walker: through the foot PDR
        w.update(_imu_walk_figures(rec, methods))
        return w
    for m in methods:
        w[m] = score(rec, corrected_headings(rec, m))
    counts = turned_entries(rec) if "pf" in methods else {}
    if counts.get("turned_entries"):
        w["pf"].update(counts)
    return w


def _imu_walk_figures(rec: Recording, methods: tuple[str, ...]) -> dict[str, Any]:
    """An IMU walker's figures per method, through the replay path (its `NAME.imu.csv`
    written, read once and dead-reckoned by the foot PDR as `hde-link replay` does with the
    `foot` profile): the mean heading error at the footfalls the PDR finds, against the
    truth's footfall at each (turned onto the start, as `replay --plot` draws it), and the
    return position error."""
    import tempfile

    from hde_link.sitl.record_io import write_recording

    from hde_link.plot import reference_beside
    from hde_link.profiles_load import load_profile
    from hde_link.replay_foot import read_for_replay, replay_recording

    out: dict[str, Any] = {}
    prof = load_profile("foot")
    with tempfile.TemporaryDirectory(prefix="hde-link-imu-walk-") as tmp:
        imu = Path(write_recording(rec, Path(tmp))["files"]["imu"])
        try:
            imu_rec, notes = read_for_replay(imu)
            tracks = [replay_recording(imu_rec, imu, prof.with_method(m).core, prof.pdr, notes)
                      for m in methods]
        except ValueError as exc:  # named by the scenario, not the temporary file
            raise ValueError(f"{rec.scenario.source} (seed {rec.scenario.seed}): the foot PDR "
                             "cannot replay its simulated IMU: "
                             f"{str(exc).removeprefix(str(imu) + ': ')}") from None
        for m, track in zip(methods, tracks, strict=True):
            ref = reference_beside(imu, track, "imu-csv")
            assert ref is not None  # the truth was written beside it
            rpe = math.hypot(track.x_m[-1] - ref.x_m[-1], track.y_m[-1] - ref.y_m[-1])
            out[m] = _figures(float(ref.errors["corrected"][0].mean()), rpe, rec.distance_m)
    return out


def score_scenario(scenario: str, methods: tuple[str, ...] | None = None) -> dict[str, Any]:
    """Score one walker's scenario (name or path; footfall or IMU level) for each method:
    the figures of one walk of a table.

    Raises:
        ValueError: unknown scenario, or its mover is not a walker.
    """
    return _walk_figures(simulate(_walker(scenario)), methods or _methods())


#: Robots for an hour in the office floor: the shipped scenario with these seeds (24: the
#: first four alone were kinder than the rest, 3.4 deg against 5.2 over all)
ROBOT_SCENARIO, ROBOT_SEEDS = "office_robot", tuple(range(6, 30))
#: The profile a wheeled base is replayed with unless one is given, by where its heading
#: comes from (`Scenario.heading`).
HEADING_PROFILES = {"wheels": "robot", "gyro": "segway"}


def evaluate_robots(seeds: tuple[int, ...] = ROBOT_SEEDS, scenario: str = ROBOT_SCENARIO,
                    methods: tuple[str, ...] | None = None,
                    duration_s: float | None = None,
                    profile: str | None = None,
                    progress: Progress | None = None) -> dict[str, Any]:
    """Wheeled movers through the replay path (CARMEN log), one per seed, replayed with
    `profile` (default: by where the base's heading comes from, HEADING_PROFILES).

    Heading error = mean |corrected - true heading| over ODOM lines, the truth in the
    odometry frame (the run starts at the true pose, so nothing is aligned).

    Raises:
        ValueError: the scenario's mover has no wheels (a walker), or the profile is unknown.
    """
    import tempfile
    from dataclasses import replace

    from hde_link.sitl.record_io import write_recording

    from hde_link.cli_replay import replay_file
    from hde_link.demo import errors
    from hde_link.io.carmen import read_reference
    from hde_link.profiles_load import load_profile

    methods = methods or _methods()
    base = load_scenario(scenario)
    if base.heading not in HEADING_PROFILES:
        raise ValueError(f"{scenario}: mover {base.mover!r} has no wheel odometry (robots: "
                         f"{', '.join(HEADINGS)}); score walkers with --scenario alone")
    profile = profile or HEADING_PROFILES[base.heading]
    load_profile(profile)  # a bad name fails here, before any simulation
    robots = []
    with tempfile.TemporaryDirectory(prefix="hde-link-robots-") as tmp:
        for k, seed in enumerate(seeds):
            sc = replace(base, name=f"{base.name}_s{seed}", seed=seed,
                         duration_s=base.duration_s if duration_s is None else duration_s)
            rec = simulate(sc)
            meta = write_recording(rec, Path(tmp))
            truth = read_reference(meta["files"]["truth"])
            r: dict[str, Any] = {"name": sc.name, "minutes": round(meta["duration_s"] / 60, 1),
                                 "distance_m": round(rec.distance_m, 1)}
            for m in methods:
                try:
                    track, _, _ = replay_file(Path(meta["files"]["odom"]), "carmen", profile,
                                              m, progress=False)
                except ValueError as exc:  # its files are gone with the run: say how to keep them
                    raise ValueError(f"{scenario}, seed {seed}: the replay refuses the simulated "
                                     f"recording ({exc}); `hde-link sitl run` of the scenario with "
                                     f"seed = {seed} writes it to look at") from None
                e = errors(track, truth)
                r[m] = {"heading_err_deg": round(e["hde_heading_deg"], 3),
                        "final_m": round(e["hde_final_m"], 3)}
            robots.append(r)
            if progress is not None:
                progress(k + 1, len(seeds))
    avg: dict[str, Any] = {k: round(float(np.mean([r[k] for r in robots])), 1)
                           for k in ("minutes", "distance_m")}
    avg.update({m: {k: round(float(np.mean([r[m][k] for r in robots])), 3)
                    for k in ("heading_err_deg", "final_m")} for m in methods})
    return {"scenario": base.name, "profile": profile, "robots": robots, "average": avg,
            "methods": list(methods)}


def _method_table(label: str, width: int, rows: list[dict[str, Any]], methods: list[str],
                  second: str) -> list[str]:
    """Lines of a table: name, minutes, distance, then per method heading error and `second`."""
    head = f"{label:<{width}}{'min':>6}{'dist m':>8}" + "".join(
        f"{m + ' deg':>12}{m + ' m':>10}" for m in methods)
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['name']:<{width}}{r['minutes']:>6.1f}{r['distance_m']:>8.0f}" + "".join(
            f"{r[m]['heading_err_deg']:>12.2f}{r[m][second]:>10.2f}" for m in methods))
    return lines


def _worse_than_none(rows: list[dict[str, Any]], methods: list[str], second: str,
                     label: str) -> list[str]:
    """A line that counts, per correcting method, the rows where it did worse than `none`
    (heading error, and `second`, named `label`): the "never worse" check over seeds."""
    if "none" not in methods or len(rows) < 2:
        return []
    parts = []
    for m in methods:
        if m != "none":
            worse = [sum(r[m][k] > r["none"][k] for r in rows) for k in ("heading_err_deg", second)]
            parts.append(f"{m} heading on {worse[0]}, {label} on {worse[1]}")
    return [f"worse than none, of {len(rows)}: " + "; ".join(parts)]


def format_robots(res: dict[str, Any]) -> str:
    """The robots' result as a text table."""
    lines = [f"scenario {res['scenario']}, replayed with profile {res['profile']}"]
    lines += _method_table("robot", 18, [*res["robots"], {"name": "average", **res["average"]}],
                          res["methods"], "final_m")
    lines.append("heading error: mean over ODOM lines against the truth; m: final position error")
    lines += _worse_than_none(res["robots"], res["methods"], "final_m", "final position")
    return "\n".join(lines)


def format_table(res: dict[str, Any]) -> str:
    """The result as a text table like the paper's Table 3."""
    methods = res["methods"]
    rows = [{**w, "name": w["name"] + ("*" if w.get("behaviour") == "challenge" else "")}
            for w in res["walks"]]
    width = max(14, *(len(r["name"]) + 2 for r in rows))
    lines = _method_table("walk", width, [*rows, {"name": "average", **res["average"]}], methods,
                          "rpe_m")
    avg = res["average"]
    lines.append("return error, % of distance: " + ", ".join(
        f"{m} {avg[m]['rpe_pct']:.3f} %" for m in methods))
    lines += _worse_than_none(res["walks"], methods, "rpe_m", "return error")
    entries = sum(w["pf"].get("turned_entries", 0) for w in res["walks"] if "pf" in w)
    if entries:
        other, found = (sum(w["pf"].get(k, 0) for w in res["walks"])
                        for k in ("in_other_building_30m", "grids_found_30m"))
        lines.append(f"turned buildings, {entries} entries: 30 m in, pf takes itself to be in "
                     f"another building on {other}, with that building's grid (within 3 deg, "
                     f"seen through the heading) on {found}")
    if any(w.get("behaviour") == "challenge" for w in res["walks"]):
        lines.append("* challenge walk (rooms searched around furniture)")
    return "\n".join(lines)


def main_eval(argv: list[str] | None = None) -> int:
    """`hde-link eval sitl [--json OUT] [--sensor PRESET] [--seed N] [--scenario S [--seeds ..]]
    [--robots [--profile P]]`: returns the exit code."""
    from hde_link.sitl.presets import IMU_PRESETS

    from hde_link.cli_args import file_path, whole_number

    ap = argparse.ArgumentParser(
        prog="hde-link eval sitl",
        description="Table-3-like evaluation on simulated walks (with --scenario: one "
                    "walker's scenario; with --robots: robots on the office floor).")
    ap.add_argument("--json", dest="json_out", type=file_path, metavar="OUT.json",
                    help="write the figures to this JSON file (its name ends in .json)")
    ap.add_argument("--sensor", choices=list(IMU_PRESETS),
                    help="IMU preset of the Table-3 set (default: nimu; not with --scenario "
                         "or --robots, whose scenario names its sensor)")
    ap.add_argument("--seed", type=whole_number,
                    help="seed of the Table-3 set's first walk (default: 100; --scenario and "
                         "--robots take --seeds)")
    ap.add_argument("--scenario", help="score this walker's scenario instead (footfall or "
                    "IMU level; with --robots: this wheeled scenario instead of the office "
                    "robots)")
    ap.add_argument("--robots", action="store_true",
                    help="score robots driving the office floor for an hour instead "
                         f"({ROBOT_SCENARIO}, seeds {ROBOT_SEEDS[0]}-{ROBOT_SEEDS[-1]}: "
                         "24 simulated hours: minutes of CPU)")
    ap.add_argument("--profile", help="with --robots: replay with this profile (default: by "
                    "the base's heading source: " + ", ".join(
                        f"{k} -> {v}" for k, v in HEADING_PROFILES.items()) + ")")
    ap.add_argument("--seeds", type=whole_number, nargs="+", metavar="N",
                    help="with --scenario or --robots: run at each of these seeds and print a "
                         "table (a walker's scenario: one row per seed and the average)")
    args = ap.parse_args(argv)
    if args.profile and not args.robots:
        ap.error("--profile goes with --robots (walkers are scored with the foot settings)")
    if args.seeds and not (args.scenario or args.robots):
        ap.error("--seeds goes with --scenario or --robots (the Table-3 set has --seed)")
    twice = sorted({s for s in args.seeds or () if args.seeds.count(s) > 1})
    if twice:
        ap.error(f"--seeds: seed {', '.join(map(str, twice))} given twice (each seed is one "
                 "walk or run of the table and its average)")
    given = [f"--{k}" for k in ("sensor", "seed") if getattr(args, k) is not None]
    if (args.scenario or args.robots) and given:
        ap.error(f"{' and '.join(given)}: not with --scenario or --robots (the scenario file "
                 "sets its sensor and seed; --seeds runs it at other seeds)")
    try:
        if args.json_out:
            check_output("--json", args.json_out, profile_read(args.profile),
                         suffix=".json")
        if args.robots:
            with ProgressBar("eval sitl --robots") as bar:
                res = evaluate_robots(seeds=tuple(args.seeds or ROBOT_SEEDS),
                                      scenario=args.scenario or ROBOT_SCENARIO,
                                      profile=args.profile, progress=bar)
            text = format_robots(res)
        elif args.seeds:
            with ProgressBar(f"eval sitl --scenario {args.scenario}") as bar:
                res = evaluate_seeds(args.scenario, args.seeds, progress=bar)
            text = format_table(res)
        elif args.scenario:  # one walk: its figures as JSON on stdout
            res = score_scenario(args.scenario)
            text = dumps(res)
        else:
            given_kw = {k: v for k, v in (("sensor", args.sensor), ("seed0", args.seed))
                        if v is not None}  # else table3_scenarios' own defaults
            with ProgressBar("eval sitl") as bar:
                res = evaluate_sim_walks(table3_scenarios(**given_kw), progress=bar)
            text = format_table(res)
    except ValueError as exc:
        print_error(exc)
        return 2
    print(text)
    _write_json(args.json_out, res)
    return 0


def _write_json(path: Path | None, res: dict[str, Any]) -> None:
    """The figures as JSON at `path` (nothing when None; NaN as null)."""
    if path is not None:
        write_json(path, res)


if __name__ == "__main__":
    raise SystemExit(main_eval())

"""Run a scenario in memory: `simulate(scenario) -> Recording` (ground truth + measurements).

Independent random streams (seeded from the scenario's seed) drive the route, the gait, the
sensor errors and the measurement noise, so changing the sensor keeps the same walk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from hde_link.sitl.behaviour import Leg, plan
from hde_link.sitl.building import Building
from hde_link.sitl.building_load import load_building
from hde_link.sitl.errors import GyroErrors
from hde_link.sitl.geometry import distance_to_polygon_edge, point_in_polygon
from hde_link.sitl.graph import build_graph
from hde_link.sitl.robot import Drive, Motion, OdometryLog, drive, wheel_odometry
from hde_link.sitl.scenario import Scenario, check_scenario, load_scenario, memory_problem
from hde_link.sitl.walker_footfall import Footfalls, VirtualGyro, footfalls_from_legs, virtual_gyro
from hde_link.sitl.walker_imu import ImuRecording, imu_walker

#: A start farther than this from every corridor, room and hall of the plan is refused, m.
START_REACH_M = 2.0


@dataclass
class Recording:
    """Everything one run produced; the fields that do not apply to the mover are None."""

    scenario: Scenario
    building: Building
    legs: list[Leg]
    footfalls: Footfalls | None = None
    virtual: VirtualGyro | None = None
    imu: ImuRecording | None = None
    motion: Motion | None = None
    odometry: OdometryLog | None = None

    @property
    def distance_m(self) -> float:
        if self.footfalls is not None:
            return float(self.footfalls.length_m.sum())
        assert self.motion is not None
        return float(np.sum(np.abs(self.motion.v_m_s)) * (self.motion.t_s[1] - self.motion.t_s[0]))


def _standstill(sc: Scenario, start: tuple[float, float]) -> Footfalls:
    e = np.zeros(0)
    return Footfalls(np.array([sc.bias_time_s]), np.array([start[0]]), np.array([start[1]]),
                     e, e, [])


def _affordable(sc: Scenario, seconds: float, rate_hz: float) -> None:
    """ValueError when the run as planned (its stands, room searches, gait and swing tail
    can make it last far longer than duration_s) would not fit in memory."""
    too_much = memory_problem(sc.mover, rate_hz, seconds)
    if too_much:
        raise ValueError(f"{sc.source}: duration_s: the run as planned lasts {seconds:.0f} s "
                         f"(duration_s {sc.duration_s:g} s, with the stands, room searches, "
                         f"gait and swing tail its settings give) and {too_much}")


def _driving_s(legs: list[Leg], drv: Drive) -> float:
    """The time a wheeled mover takes along the legs, s: at its speed, its stands, and a
    turn on the spot at every corner (rounded corners, slower, take more)."""
    seconds = 0.0
    for leg in legs:
        if leg.kind == "stand":
            seconds += leg.duration_s
            continue
        pts = leg.points_m
        seconds += sum(math.dist(p, q) for p, q in zip(pts[:-1], pts[1:], strict=True)) \
            / drv.speed_m_s + len(pts) * math.pi / drv.turn_rate_rad_s
    return seconds


def simulate(scenario: Scenario | str | Path) -> Recording:
    """Simulate a scenario (object, name or path). Raises ValueError for a bad scenario."""
    if not isinstance(scenario, Scenario | str | Path):
        raise ValueError(f"scenario: {scenario!r} is not a Scenario, a name or a path")
    sc = check_scenario(scenario) if isinstance(scenario, Scenario) else load_scenario(scenario)
    b = load_building(sc.building, f"{sc.source}: building", Path(sc.source).parent)
    x, y = sc.behaviour.start_m
    if b.element_at((x, y), margin_m=START_REACH_M) is None:
        raise ValueError(f"{sc.source}: start.position_m: ({x:g}, {y:g}) m is outside building "
                         f"{b.name!r} ({b.source}): more than {START_REACH_M:g} m from every "
                         "corridor, room and hall")
    room = next((r.name for r in b.rooms if point_in_polygon((x, y), r.polygon_m)
                 and distance_to_polygon_edge((x, y), r.polygon_m) > START_REACH_M), None)
    if room is not None:
        raise ValueError(f"{sc.source}: start.position_m: ({x:g}, {y:g}) m is inside room "
                         f"{room!r} of {b.name!r}: movers start on a corridor or in a hall "
                         "(rooms are visited from there)")
    # the lane's stream last: spawn(5) gives the first four the streams spawn(4) did
    rng_plan, rng_gait, rng_err, rng_meas, rng_lane = (
        np.random.default_rng(s) for s in np.random.SeedSequence(sc.seed).spawn(5))
    g = build_graph(b)
    if sc.behaviour_name == "standing":
        start = g.nodes[g.node_near(sc.behaviour.start_m)]
        legs = [Leg("stand", [start], duration_s=sc.duration_s)]
    else:
        legs = plan(b, g, sc.behaviour, sc.duration_s, rng_plan)
    rec = Recording(sc, b, legs)
    errors = GyroErrors(sc.imu, rng_err, sc.temperature)
    if sc.mover in ("walker", "imu_walker"):
        if sc.behaviour_name == "standing" and sc.mover == "walker":
            raise ValueError(f"{sc.source}: behaviour: 'standing' gives a footfall-level "
                             "walker (mover = 'walker') no stride to record; a foot IMU "
                             "standing still is mover = 'imu_walker'")
        if sc.behaviour_name == "standing":
            ff = _standstill(sc, legs[0].points_m[0])
        else:
            ff = footfalls_from_legs(legs, sc.gait, rng_gait, sc.bias_time_s)
        rec.footfalls = ff
        if sc.mover == "walker":
            rec.virtual = virtual_gyro(ff, sc.imu, errors, rng_meas, sc.bias_time_s)
        else:
            tail = sc.duration_s if sc.behaviour_name == "standing" else sc.swing.tail_s
            _affordable(sc, float(ff.t_s[-1]) + tail, sc.imu.rate_hz)
            rec.imu = imu_walker(ff, sc.imu, errors, rng_meas, replace(sc.swing, tail_s=tail))
        return rec
    heading_from_gyro = sc.heading == "gyro"
    if sc.behaviour_name == "standing":
        n = int(round((sc.bias_time_s + sc.duration_s) * sc.odometry.rate_hz)) + 1
        t = np.arange(n) / sc.odometry.rate_hz
        p = legs[0].points_m[0]
        z = np.zeros(n)
        rec.motion = Motion(t, z + p[0], z + p[1], z + np.radians(sc.behaviour.start_heading_deg),
                            z, z)
    else:
        _affordable(sc, sc.bias_time_s + _driving_s(legs, sc.drive), sc.odometry.rate_hz)
        rec.motion = drive(legs, sc.drive, sc.odometry.rate_hz, hold_s=sc.bias_time_s,
                           rng=rng_lane)
    rec.odometry = wheel_odometry(rec.motion, sc.odometry, errors, rng_meas, heading_from_gyro)
    return rec

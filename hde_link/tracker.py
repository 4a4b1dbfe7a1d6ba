"""The live path shared by the service and replay: increments in, corrected poses out."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from hde_link.adapters.wheel_odometry import Increment, TravelIntervals
from hde_link.core import Correction, Corrector, Interval, Settings, State
from hde_link.core.types import MAX_POSE_M, is_record_number, within


@dataclass(frozen=True, slots=True)
class Pose:
    """Corrected and raw pose after one source record (headings rad, unwrapped; x, y m)."""

    heading_rad: float
    raw_heading_rad: float
    x_m: float
    y_m: float
    raw_x_m: float
    raw_y_m: float


@dataclass
class Health:
    """Counters a user can read at any time.

    records: source records taken; rejected: records refused (an increment no mover makes),
    which changed nothing; intervals: intervals the core corrected, of which
    suspended_intervals and compliant_intervals (`Correction`); last: the last correction.
    """

    records: int = 0
    intervals: int = 0
    rejected: int = 0
    suspended_intervals: int = 0
    compliant_intervals: int = 0
    last: Correction | None = field(default=None, repr=False)

    def add(self, corr: Correction) -> None:
        """Counts one interval the core corrected."""
        self.intervals += 1
        self.suspended_intervals += corr.suspended
        self.compliant_intervals += corr.compliant
        self.last = corr

    @classmethod
    def of_run(cls, records: int, corrections: list[Correction]) -> Health:
        """The counters of a batch run: `records` read, one correction per interval."""
        return cls(records=records, intervals=len(corrections),
                   suspended_intervals=sum(c.suspended for c in corrections),
                   compliant_intervals=sum(c.compliant for c in corrections),
                   last=corrections[-1] if corrections else None)


class Tracker:
    """Applies HDE to a stream of increments, one corrected pose per record.

    Between interval ends the heading moves with the raw increments and keeps the
    correction of the last interval; at an interval end the core's heading takes over.
    Positions are the raw displacements turned by the current correction (eq. 15).

    One Tracker (and one source of increments) per stream, fed in the stream's order from
    one thread at a time: a link whose callbacks may run on several threads hands each
    stream's records over under a lock of its own (nothing here locks, so that a stream
    costs no lock per record).
    """

    def __init__(self, settings: Settings, intervals: TravelIntervals, psi0_rad: float = 0.0,
                 x0_m: float = 0.0, y0_m: float = 0.0) -> None:
        if not isinstance(intervals, TravelIntervals):
            raise ValueError(f"intervals: not a TravelIntervals ({type(intervals).__name__})")
        x0, y0 = (within(n, v, MAX_POSE_M, "m", "any odometry") for n, v in (("x0_m", x0_m),
                                                                          ("y0_m", y0_m)))
        self._core = Corrector(settings, psi0_rad)  # checks the settings and psi0_rad
        psi0 = float(psi0_rad)
        self.settings = settings
        self._intervals = intervals
        self._raw_rad = psi0
        self._offset_rad = 0.0
        self._pose = Pose(psi0, psi0, x0, y0, x0, y0)
        self.health = Health()

    @property
    def pose(self) -> Pose:
        return self._pose

    @property
    def state(self) -> State:
        """A copy of the core's state."""
        return self._core.state

    def push(self, inc: Increment | None, index: int) -> Pose:
        """One source record's increment; returns the pose after it.

        None is a record without an increment (the first pose of `PoseOdometry`): counted
        in `health.records`, nothing moves. An increment no mover makes
        (`Increment.problem`: not finite real numbers, beyond an interval's bounds), what
        is not an Increment, or an index that is not a whole number, is counted in
        `health.rejected` and changes nothing.
        """
        h = self.health
        if inc is None:
            if is_record_number(index):
                h.records += 1
            else:
                h.rejected += 1
            return self._pose
        try:
            closed = self._intervals.push(inc, index)  # checks inc and index first
        except ValueError:
            h.rejected += 1
            return self._pose
        h.records += 1
        inc = inc.as_floats()
        self._raw_rad += inc.dpsi_rad
        for interval in closed:
            self._apply(interval)
        return self._advance(inc)

    def finish(self, index: int) -> Pose:
        """Closes the interval in progress at the end of a stream.

        Raises:
            ValueError: `index` is not a whole number >= 0; the interval stays open.
        """
        if not is_record_number(index):
            raise ValueError(f"index {index!r}: not a whole number >= 0 (the source's record "
                             "number); the interval in progress stays open")
        interval = self._intervals.flush(index)
        if interval is not None:
            self._apply(interval)
            self._pose = Pose(self._raw_rad + self._offset_rad, self._raw_rad, self._pose.x_m,
                              self._pose.y_m, self._pose.raw_x_m, self._pose.raw_y_m)
        return self._pose

    def _apply(self, interval: Interval) -> None:
        # within the core's bounds: its increments were, and TravelIntervals closes an
        # interval before it would leave them
        corr = self._core.push(interval)
        self.health.add(corr)
        self._offset_rad = corr.heading_rad - corr.raw_heading_rad

    def _advance(self, inc: Increment) -> Pose:
        p = self._pose
        heading = self._raw_rad + self._offset_rad
        # displacement turned by the correction at mid-record
        turn = 0.5 * ((p.heading_rad - p.raw_heading_rad) + self._offset_rad)
        c, s = math.cos(turn), math.sin(turn)
        self._pose = Pose(heading, self._raw_rad,
                          p.x_m + c * inc.dx_m - s * inc.dy_m, p.y_m + s * inc.dx_m + c * inc.dy_m,
                          p.raw_x_m + inc.dx_m, p.raw_y_m + inc.dy_m)
        return self._pose

"""The live path of a foot-mounted IMU: samples in, corrected footfalls out.

`StrideIntervals` is the paper's virtual gyro (section 2.4.1) for a stream: footfalls in, one
`Interval` per stride out, as `footfalls_to_intervals` makes them for a whole walk.
`FootTracker` chains `FootPdrStream`, `StrideIntervals` and the core's `Corrector`, and
rebuilds each footfall's position from the corrected stride headings (eq. 15), as `hde-link
replay` does for a recording (`hde_link.replay_foot.replay_recording`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from hde_link.adapters.foot_pdr import DEFAULTS, PdrSettings
from hde_link.adapters.foot_stream import Footfall, FootPdrStream, StreamHealth
from hde_link.angles import wrap_rad
from hde_link.core import Corrector, Interval, Settings
from hde_link.tracker import Health, Pose


@dataclass(frozen=True, slots=True)
class Stride:
    """One stride of the virtual gyro: its footfall, its interval, its raw heading (rad)."""

    footfall: Footfall
    interval: Interval
    raw_heading_rad: float


class StrideIntervals:
    """The virtual gyro, live: `push` footfalls in order, get the strides they complete.

    Stride i goes from footfall i-1 to i: length L_i (horizontal), duration T_i, heading
    psi_i = atan2 of the displacement; a stride shorter than `min_stride_m` (turning on the
    spot) keeps the heading before it. Interval i has dpsi = wrap(psi_i - psi_{i-1}), 0 for
    stride 1, so the first stride's heading is the start's (`psi0_rad`). Strides shorter than
    `min_stride_m` before the first longer one take its heading, as `stride_geometry` does, so
    they wait for it (a stream that ends before one gives them heading 0, at `finish`).
    """

    def __init__(self, min_stride_m: float = DEFAULTS.min_stride_m) -> None:
        self.min_stride_m = float(min_stride_m)
        self.psi0_rad: float | None = None
        """Heading of stride 1, rad: None until the first stride of min_stride_m or more."""
        self._last: Footfall | None = None
        self._waiting: list[tuple[Footfall, float, float]] = []  # (footfall, L_i, T_i)
        self._psi_rad = 0.0  # heading of the last stride, as atan2 gives it
        self._raw_rad = 0.0  # psi0 + the sum of the dpsi so far (the raw heading)

    def push(self, ff: Footfall) -> list[Stride]:
        """The strides `ff` completes: none for footfall 0 and for short strides before the
        first long one; those and the long one when it comes; else one."""
        last, self._last = self._last, ff
        if last is None:
            return []
        dx, dy = ff.x_m - last.x_m, ff.y_m - last.y_m
        length, duration = math.hypot(dx, dy), ff.tc_s - last.tc_s  # gaps closed up
        if self.psi0_rad is None:
            self._waiting.append((ff, length, duration))
            if length < self.min_stride_m:
                return []
            return self._release(math.atan2(dy, dx))
        psi = math.atan2(dy, dx) if length >= self.min_stride_m else self._psi_rad
        dpsi = wrap_rad(psi - self._psi_rad)
        self._psi_rad = psi
        self._raw_rad += dpsi
        return [Stride(ff, Interval(ff.stride, duration, dpsi, length), self._raw_rad)]

    def finish(self) -> list[Stride]:
        """The strides still waiting for a long one (heading 0, as `stride_geometry`)."""
        return self._release(0.0) if self._waiting else []

    def _release(self, psi0_rad: float) -> list[Stride]:
        self.psi0_rad = self._psi_rad = self._raw_rad = psi0_rad
        out = [Stride(ff, Interval(ff.stride, duration, 0.0, length), psi0_rad)
               for ff, length, duration in self._waiting]
        self._waiting = []
        return out


@dataclass(frozen=True, slots=True)
class CorrectedFootfall:
    """A footfall (stride, sample, t_s as `Footfall`'s) and the pose there: the corrected and
    raw heading of the stride that ends there (footfall 0: the first stride's) and the
    foot's position rebuilt from each."""

    stride: int
    sample: int
    t_s: float
    pose: Pose


@dataclass(frozen=True)
class FootHealth:
    """What the live foot path did: the PDR stream's counters, and the core's of the strides
    (`Health`: records = strides the core took; rejected = strides it refused, an interval
    beyond its bounds: the core's state is kept, and the stride is dead-reckoned with the
    correction before it)."""

    pdr: StreamHealth
    core: Health


class FootTracker:
    """HDE on a live foot-mounted IMU: `push`/`push_many` samples as `FootPdrStream` takes
    them, get corrected footfalls as their stances end.

    The same footfalls, headings and positions as `hde-link replay` of the same samples (a
    recording whose window the stream counts as the batch does; docs/foot-pdr.md, "Live
    stream"). Footfall 0 and any short strides before the first long one come with that
    long one. One tracker per walker, fed from one thread at a time.
    """

    def __init__(self, settings: Settings, pdr: PdrSettings = DEFAULTS,
                 max_gap_s: float = 0.05) -> None:
        Corrector(settings)  # the settings are checked now, not at the first long stride
        self.settings = settings
        self._stream = FootPdrStream(pdr, max_gap_s)  # checks pdr
        self._strides = StrideIntervals(pdr.min_stride_m)
        self._core: Corrector | None = None
        self._first: Footfall | None = None
        self._offset_rad = 0.0  # corrected minus raw heading after the last interval
        self._xy = self._raw_xy = (0.0, 0.0)
        self._health = Health()

    def push(self, t_s: float, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray,
             saturated: bool = False) -> list[CorrectedFootfall]:
        """One sample (`FootPdrStream.push`); the corrected footfalls it completed."""
        return self._corrected(self._stream.push(t_s, gyro_rad_s, accel_m_s2, saturated))

    def push_many(self, t_s: np.ndarray, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray,
                  saturated: np.ndarray | None = None) -> list[CorrectedFootfall]:
        """N samples in order (`FootPdrStream.push_many`; ValueError on wrong shapes)."""
        return self._corrected(self._stream.push_many(t_s, gyro_rad_s, accel_m_s2, saturated))

    def finish(self) -> list[CorrectedFootfall]:
        """End of the stream: the last footfalls, and strides still waiting; footfall 0
        alone (heading 0, as replay gives it) for a stream that had no stride."""
        out = self._corrected(self._stream.finish()) + self._apply(self._strides.finish())
        f = self._first
        if self._core is None and f is not None:
            self._first = None  # given once: a second finish gives nothing
            out.append(CorrectedFootfall(f.stride, f.sample, f.t_s,
                                         Pose(0.0, 0.0, f.x_m, f.y_m, f.x_m, f.y_m)))
        return out

    def health(self) -> FootHealth:
        """A copy of the counters."""
        return FootHealth(self._stream.health(), replace(self._health))

    def _corrected(self, footfalls: list[Footfall]) -> list[CorrectedFootfall]:
        out: list[CorrectedFootfall] = []
        for ff in footfalls:
            if self._first is None:
                self._first = ff
                self._xy = self._raw_xy = (ff.x_m, ff.y_m)
            out += self._apply(self._strides.push(ff))
        return out

    def _apply(self, strides: list[Stride]) -> list[CorrectedFootfall]:
        out: list[CorrectedFootfall] = []
        for s in strides:
            if self._core is None:  # the first stride: its heading is the start's
                psi0 = s.raw_heading_rad
                self._core = Corrector(self.settings, psi0)
                assert self._first is not None
                f = self._first
                out.append(CorrectedFootfall(f.stride, f.sample, f.t_s,
                                             Pose(psi0, psi0, f.x_m, f.y_m, f.x_m, f.y_m)))
            try:
                corr = self._core.push(s.interval)
            except ValueError:
                self._health.rejected += 1
                heading = s.raw_heading_rad + self._offset_rad
            else:
                self._health.records += 1
                self._health.add(corr)
                heading = corr.heading_rad
                self._offset_rad = heading - corr.raw_heading_rad
            length = s.interval.length_m
            self._xy = (self._xy[0] + length * math.cos(heading),
                        self._xy[1] + length * math.sin(heading))
            self._raw_xy = (self._raw_xy[0] + length * math.cos(s.raw_heading_rad),
                            self._raw_xy[1] + length * math.sin(s.raw_heading_rad))
            ff = s.footfall
            out.append(CorrectedFootfall(ff.stride, ff.sample, ff.t_s,
                                         Pose(heading, s.raw_heading_rad, *self._xy,
                                              *self._raw_xy)))
        return out

"""The HDE core: pure, per interval. `step` for one interval, `run` for many (same kernel);
`Corrector` holds its own state for a live stream (the same update, without copies).

No I/O, no clock, no logging: time comes from the intervals.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import NamedTuple

import numpy as np

from hde_link.core._cache import compiled_cache

with compiled_cache():  # before any kernel is decorated (numba picks the folder then)
    from hde_link.core import kernel as _k
from hde_link.core import layout as _l
from hde_link.core import types as _t
from hde_link.core.settings import (
    DEFAULTS,
    FOOT_DEFAULTS,
    METHODS,
    PROGRESS_UNITS,
    Settings,
    pack,
    settings_for,
)
from hde_link.core.track import wrap_rad
from hde_link.core.types import Correction, Interval

__all__ = [
    "DEFAULTS", "FOOT_DEFAULTS", "METHODS", "PROGRESS_UNITS", "Correction", "Corrector",
    "Interval", "Settings", "State", "initial_state", "run", "run_arrays", "settings_for", "step",
]


class State(NamedTuple):
    """Private state of the core between intervals, never written once made: `step` copies
    the vector at every interval and the particles (method pf) only when it changes them;
    an unchanged particle vector is shared between states."""

    params: np.ndarray
    vector: np.ndarray
    particles: np.ndarray

    @property
    def heading_rad(self) -> float:
        return float(self.vector[_l.S_PSI])

    @property
    def grid_rad(self) -> float | None:
        """First dominant direction in the input frame, rad; None until it is known. In
        another building than the first (method pf), that building's."""
        if not self.vector[_l.S_LOCKED]:
            return None
        grid, turn = float(self.vector[_l.S_GRID]), float(self.vector[_l.S_GRID_TURN])
        return grid if math.isnan(turn) else wrap_rad(grid + turn, 0.5 * math.pi)

    @property
    def dominant_directions(self) -> int:
        """4 or 8: as given, or (method pf, found from the data) 8 once diagonal corridors
        hold a quarter of the on-grid runs."""
        if self.params[_l.P_METHOD] == _l.M_PF and self.params[_l.P_NDIRS] == 0:
            return 8 if self.vector[_l.S_P_DIAG] > 0.25 else 4
        return int(self.vector[_l.S_NDIRS])


def initial_state(settings: Settings, psi0_rad: float = 0.0) -> State:
    """The state before the first interval, heading `psi0_rad` (rad).

    Raises:
        ValueError: `psi0_rad` is not finite.
    """
    if not math.isfinite(psi0_rad):
        raise ValueError(f"psi0_rad: {psi0_rad!r} is not finite")
    params = pack(settings)
    return State(params, *_k.init_state(params, float(psi0_rad)))


def _correction(index: int, row: np.ndarray) -> Correction:
    heading, raw, dpsi, drift, atten, straight, compliant, suspended = row.tolist()
    return Correction(index, heading, raw, dpsi, drift, atten, straight > 0, compliant > 0,
                      suspended > 0)


def _as_floats(interval: Interval) -> tuple[float, float, float]:
    """The interval's (duration_s, dpsi_rad, length_m) as floats (one compiled kernel: an
    int or float32 would compile another, a stall of seconds on the live path).

    Raises:
        ValueError: a field that is not a real number (a string, None, a bool, ...).
    """
    values = (interval.duration_s, interval.dpsi_rad, interval.length_m)
    if type(values[0]) is float and type(values[1]) is float and type(values[2]) is float:
        return values  # the live path: no call, no names
    where = f"interval {interval.index!r}: "
    d, a, L = _t.real_numbers(tuple(where + n for n in _INTERVAL_FIELDS), values)
    return d, a, L


_INTERVAL_FIELDS = ("duration_s", "dpsi_rad", "length_m")


def step(settings: Settings, state: State, interval: Interval) -> tuple[State, Correction]:
    """Advance the core by one interval; `state` is not modified.

    `settings` must be the settings `state` was made with.

    Raises:
        ValueError: the interval is not a real number, not finite, has negative duration or
            length, or is beyond the bounds of `Interval`; the state is then left as it was
            (the caller keeps using `state`).
    """
    duration_s, dpsi_rad, length_m = _as_floats(interval)
    vector = state.vector.copy()
    # `out` is only read when the update succeeds, and then every field is written
    out = np.empty(_l.OUT_SIZE)
    particles = _k.update_copying(state.params, vector, state.particles, duration_s, dpsi_rad,
                                  length_m, out)
    if particles is None:
        raise _refused(interval)
    return State(state.params, vector, particles), _correction(interval.index, out)


def _refused(interval: Interval) -> ValueError:
    return ValueError(f"interval {interval.index}: not finite, negative or too large (at most "
                      f"{_t.MAX_DPSI_RAD:.1f} rad, {_t.MAX_LENGTH_M:g} m, "
                      f"{_t.MAX_DURATION_S:g} s): {interval}")


class Corrector:
    """The core for one live stream: owns its state and updates it in place.

    `push` gives what `step` gives for the same intervals, without copying the state at
    every interval (the service path; `step` keeps every state for whoever needs them).
    """

    __slots__ = ("_out", "_params", "_particles", "_vector", "settings")

    def __init__(self, settings: Settings, psi0_rad: float = 0.0) -> None:
        st = initial_state(settings, psi0_rad)
        self.settings = settings
        self._params, self._vector, self._particles = st.params, st.vector, st.particles
        self._out = np.full(_l.OUT_SIZE, np.nan)

    @property
    def state(self) -> State:
        """A copy of the current state (for `step`, or to keep)."""
        return State(self._params, self._vector.copy(), self._particles.copy())

    def push(self, interval: Interval) -> Correction:
        """Advance by one interval.

        Raises:
            ValueError: the interval is not a real number, not finite, has negative
                duration or length, or is beyond the bounds of `Interval`; the state is then
                left as it was.
        """
        if not _k.update(self._params, self._vector, self._particles, *_as_floats(interval),
                         self._out):
            raise _refused(interval)
        return _correction(interval.index, self._out)


def run_arrays(settings: Settings, duration_s: np.ndarray, dpsi_rad: np.ndarray,
               length_m: np.ndarray, psi0_rad: float = 0.0,
               state: State | None = None) -> tuple[State, np.ndarray, np.ndarray]:
    """Run many intervals given as arrays; the fast path of replay.

    Returns (final state, outputs of shape (n, 8) in the order of `OUTPUT_COLUMNS`,
    accepted flags (n,)). Rejected intervals (not finite, negative, too large) leave the
    state as it was and have NaN outputs.

    Raises:
        ValueError: the arrays are not numbers, not one-dimensional or not equally long.
    """
    arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in (duration_s, dpsi_rad, length_m)]
    if any(a.ndim != 1 for a in arrays) or len({a.shape for a in arrays}) != 1:
        raise ValueError("run_arrays: duration_s, dpsi_rad and length_m must be 1-D arrays of "
                         f"one length (shapes {', '.join(str(a.shape) for a in arrays)})")
    st = state or initial_state(settings, psi0_rad)
    vector, particles = st.vector.copy(), st.particles.copy()
    out, ok = _k.run_arrays(st.params, vector, particles, *arrays)
    return State(st.params, vector, particles), out, ok


OUTPUT_COLUMNS = ("heading_rad", "raw_heading_rad", "dpsi_rad", "drift_rad_per_unit",
                  "attenuation", "straight", "compliant", "suspended")


def run(settings: Settings, intervals: Iterable[Interval],
        psi0_rad: float = 0.0) -> list[Correction]:
    """Run a sequence of intervals from the start; one Correction per accepted interval.

    Raises:
        ValueError: an interval is not a real number, not finite, negative or too large
            (naming its index).
    """
    items: Sequence[Interval] = list(intervals)
    dur, dpsi, length = np.array([_as_floats(i) for i in items], dtype=np.float64).reshape(-1, 3).T
    _, out, ok = run_arrays(settings, dur, dpsi, length, psi0_rad)
    if not ok.all():
        raise _refused(items[int(np.argmin(ok))])
    return [_correction(it.index, row) for it, row in zip(items, out, strict=True)]

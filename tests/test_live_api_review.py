"""Review of the live Python API as a hostile caller would use it (2026-12-21): the foot
stream, the core's functional step and the wheel adapters. Each case failed before its fix
(a crash of the process, an exception other than ValueError, a sample silently taken, a
state changed by what was refused)."""

from __future__ import annotations

import numbers
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hde_link.adapters.foot_stream import MAX_TIME_S, FootPdrStream
from hde_link.adapters.foot_stream_kernel import push_chunk
from hde_link.adapters.stance import MIN_STEP_S, window_length
from hde_link.adapters.wheel_odometry import Increment, SpeedYawRate, TravelIntervals

from hde_link.core import Corrector, Interval, State, initial_state, settings_for, step
from hde_link.foot_tracker import FootTracker
from hde_link.io.errors import InputError
from hde_link.io.odometry_csv import read_odometry_csv
from hde_link.tracker import Tracker
from tests.test_bad_foot_input import _walk as walk_rows

STILL = ([0.0, 0.0, 0.0], [0.0, 0.0, 9.80665])


def _walk(steps: int = 6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, gyro, accel) of test_bad_foot_input's walk: a still start, then a swing a second."""
    rows = np.array(walk_rows(steps))
    return rows[:, 0].copy(), rows[:, 1:4].copy(), rows[:, 4:7].copy()


def _footfalls(st: FootPdrStream, t: np.ndarray, gyro: np.ndarray, accel: np.ndarray,
               **kw: np.ndarray) -> list[tuple[float, ...]]:
    out = st.push_many(t, gyro, accel, **kw) + st.finish()
    return [(f.stride, f.t_s, f.x_m, f.y_m, f.yaw_rad) for f in out]


# --- the foot stream ---------------------------------------------------------------------

def test_samples_closer_than_any_imu_fail_their_attempt_and_the_stream_goes_on() -> None:
    # stamped 1e-25 s apart, then a walk: the window would be 1e24 samples (an int64
    # overflow, then writes past the buffers and a crash); now that attempt fails
    st = FootPdrStream()
    for k in range(50):
        st.push(k * 1e-25, *STILL)
    t, gyro, accel = _walk()
    out = []
    for k in range(len(t)):
        out += st.push(1.0 + t[k], gyro[k], accel[k])
    out += st.finish()
    h = st.health()
    assert h.standstill_failures == 1 and "1e-25 s apart (median)" in h.error
    assert h.start_sample == 51 and len(out) == 7  # stride 0 and the six steps
    with pytest.raises(ValueError, match="closer than any foot IMU"):
        window_length(0.1, 0.5 * MIN_STEP_S)
    # a 10 kHz stream (the simulator's fastest) whose times' decimals round its steps a bit
    # short is still one: it was refused as times in other units
    assert window_length(0.1, MIN_STEP_S * (1 - 1e-9)) == 1000


def test_a_host_stamping_bursts_gets_an_error_and_the_stream_holds_little() -> None:
    # packets of 16 samples 1 us apart, 150 a second, standing still for a minute: the
    # window was 100,000 samples and the stream held every sample, waiting for ever
    n = 16 * 150 * 60
    k = np.arange(n)
    t = (k // 16) * (16 / 150) + (k % 16) * 1e-6
    st = FootPdrStream()
    for i in range(0, n, 1000):
        st.push_many(t[i:i + 1000], np.zeros((len(t[i:i + 1000]), 3)),
                     np.tile(STILL[1], (len(t[i:i + 1000]), 1)))
    h = st.health()
    assert "stamped by a host that took the samples in bursts" in h.error
    assert h.standstill_failures > 100 and h.held_samples < 1000


def test_an_exception_inside_the_stream_leaves_room_for_the_next_sample() -> None:
    # the compiled push writes the next sample where the Python side made room: a raise
    # that skipped it made the pushes after it write past the buffers (a segfault), so
    # this runs in a process of its own
    code = textwrap.dedent("""
        from hde_link.adapters.foot_stream import FootPdrStream
        st, calls = FootPdrStream(), []
        real = FootPdrStream._new_track
        def once(self, at_end):
            if not calls:
                calls.append(1)
                raise RuntimeError("planted")
            return real(self, at_end)
        FootPdrStream._new_track = once
        for k in range(20000):
            try:
                st.push(k * 0.005, [0.0, 0.0, 0.0], [0.0, 0.0, 9.8])
            except RuntimeError:
                pass
        st.finish()
        print(st.health().samples)
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["20000"]


@pytest.mark.parametrize("first_s", [1e17, 1e308, -1e11])
def test_a_time_no_float_resolves_costs_its_sample_alone(first_s: float) -> None:
    # a first stamp of 1e17 s: the clock set back onto it lost every step after (float64
    # steps of 16 s there), the walk gave no footfall and finish() divided by zero
    t, gyro, accel = _walk()
    want = _footfalls(FootPdrStream(), t, gyro, accel)
    st = FootPdrStream()
    assert st.push(first_s, *STILL) == []
    assert _footfalls(st, t, gyro, accel) == want
    h = st.health()
    assert h.invalid == 1 and h.samples == len(t) and h.clock_resets == 0
    assert abs(first_s) > MAX_TIME_S


def test_masked_arrays_are_refused_not_unmasked() -> None:
    st = FootPdrStream()
    masked = np.ma.array([5.0, 5.0, 5.0], mask=True)
    with pytest.raises(ValueError, match="masked"):
        st.push(0.0, masked, STILL[1])
    with pytest.raises(ValueError, match="masked"):
        st.push_many(np.zeros(1), np.ma.zeros((1, 3)), np.zeros((1, 3)))
    assert st.health().samples == 0 and st.health().invalid == 0


def test_saturated_is_a_flag_read_as_bool_reads_it_and_nan_is_refused() -> None:
    t, gyro, accel = _walk()
    sat = np.zeros(len(t))
    sat[100] = -1.0  # bool(-1) is True: saturated, as 1 and True are
    flags = [f.saturated for f in FootPdrStream().push_many(t, gyro, accel, sat)]
    sat[100] = 1.0
    assert flags == [f.saturated for f in FootPdrStream().push_many(t, gyro, accel, sat)]
    assert sum(flags) == 1
    st = FootPdrStream()
    with pytest.raises(ValueError, match="NaN"):
        st.push(0.0, *STILL, saturated=float("nan"))
    with pytest.raises(ValueError, match="NaN"):
        st.push_many(np.zeros(1), np.zeros((1, 3)), np.zeros((1, 3)), np.full(1, np.nan))
    assert st.health().samples == 0


def test_arrays_of_any_order_or_flags_give_the_same_footfalls_with_no_new_compile() -> None:
    t, gyro, accel = _walk()
    want = _footfalls(FootPdrStream(), t, gyro, accel)
    compiled = len(push_chunk.signatures)
    ro_t, f_gyro = t.copy(), np.asfortranarray(gyro)
    ro_t.flags.writeable = False
    strided = np.repeat(accel, 2, axis=0)[::2]
    assert _footfalls(FootPdrStream(), ro_t, f_gyro, strided) == want
    assert len(push_chunk.signatures) == compiled


def test_pdr_settings_that_are_none_are_a_value_error() -> None:
    with pytest.raises(ValueError, match="not a PdrSettings"):
        FootPdrStream(None)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="not a PdrSettings"):
        FootTracker(settings_for("foot"), None)  # type: ignore[arg-type]


# --- the core's state --------------------------------------------------------------------

@pytest.mark.parametrize("method", ["pf", "paper", "none"])
def test_a_read_only_state_steps_as_a_writable_one(method: str) -> None:
    # restored from bytes (np.frombuffer) or a memory map: numba refused to type it
    s = settings_for("robot", method)
    st = initial_state(s)
    frozen = State(*(np.frombuffer(a.tobytes()) for a in st))
    iv = Interval(0, 1.0, 0.01, 0.5)
    (a, ca), (b, cb) = step(s, frozen, iv), step(s, st, iv)
    assert ca == cb and [x.tobytes() for x in a] == [x.tobytes() for x in b]


@pytest.mark.parametrize("method", ["pf", "paper", "none"])
def test_a_state_of_views_or_an_odd_layout_steps_as_a_plain_one_and_compiles_nothing(
        method: str) -> None:
    """`step` hands the compiled kernel one set of types: strided views are copied; 2-D,
    float32 or masked arrays (numba would run one as if it had no mask), lists and other
    subclasses are refused as not a state, as before; none is compiled for (seconds on a
    live path)."""
    from hde_link.core import kernel

    s = settings_for("robot", method)
    st = initial_state(s)
    views = State(*(np.repeat(a, 2)[::2] for a in st))
    iv = Interval(0, 1.0, 0.01, 0.5)
    (a, ca), (b, cb) = step(s, views, iv), step(s, st, iv)
    assert ca == cb and [x.tobytes() for x in a] == [x.tobytes() for x in b]
    for bad in (State(st.params.reshape(1, -1), st.vector, st.particles),
                State(st.params, st.vector.astype(np.float32), st.particles),
                State(st.params, list(st.vector), st.particles),
                State(st.params, np.ma.masked_array(st.vector), st.particles),
                State(st.params, st.vector, st.particles.view(np.recarray))):
        with pytest.raises(ValueError, match="^state"):
            step(s, bad, iv)
    assert len(kernel.step_into.signatures) == 1


def test_a_correctors_state_is_a_copy_of_its_settings_too() -> None:
    core, twin = Corrector(settings_for("robot")), Corrector(settings_for("robot"))
    core.state.params[:] = 0.0  # would have made the pf Corrector run method "none"
    ivs = [Interval(k, 0.6, 0.004, 0.3) for k in range(300)]
    assert [core.push(iv) for iv in ivs] == [twin.push(iv) for iv in ivs]


# --- the wheel adapters ------------------------------------------------------------------

@pytest.mark.parametrize("rate", [float("nan"), float("inf"), 1e308])
def test_a_yaw_rate_no_mover_turns_is_refused_over_a_dropout_too(rate: float) -> None:
    src = SpeedYawRate()
    with pytest.raises(ValueError, match="yaw_rate_rad_s"):
        src.push(0.5, rate, 2.0)  # 2 s: a dropout, no motion taken
    assert src.gaps == 0 and src.push(0.5, 0.1, 0.1).dpsi_rad == pytest.approx(0.01)


def test_a_speed_yaw_csv_row_turning_beyond_any_mover_over_a_gap_names_its_column(
        tmp_path) -> None:
    path = tmp_path / "r.speed-yaw.csv"
    path.write_text("t_s,speed_m_s,yaw_rate_rad_s\n0,0.5,0\n0.1,0.5,0\n5.0,0.5,1e300\n")
    with pytest.raises(InputError, match=r"csv:4: yaw_rate_rad_s turns faster than any mover"):
        read_odometry_csv(path, "speed-yaw")
    rec = read_odometry_csv(path, "speed-yaw", lenient=True)
    assert rec.skips.total == 1


class _BadInt(numbers.Integral):
    """An Integral whose int() raises (a caller's own type)."""

    def __int__(self) -> int:
        raise RuntimeError("no")

    __index__ = __int__

    def __repr__(self) -> str:
        return "_BadInt()"


_BadInt.__abstractmethods__ = frozenset()


@pytest.mark.parametrize(("inc", "index"), [
    (Increment(float("nan"), 0.0, 0.1, 0.0), 3), (Increment(-5.0, 0.0, 0.1, 0.0), 3),
    (Increment(0.1, 0.0, 1e308, 0.0), 3), ((0.1, 0.0, 0.1, 0.0), 3),
    (Increment(0.1, 0.0, 0.1, 0.0), True), (Increment(0.1, 0.0, 0.1, 0.0), 2.5),
    (Increment(0.1, 0.0, 0.1, 0.0), -3), (Increment(0.1, 0.0, 0.1, 0.0), None),
    (Increment(0.1, 0.0, 0.1, 0.0), _BadInt()),
])
def test_travel_intervals_refuse_what_no_mover_makes_and_lose_nothing(inc: object,
                                                                      index: object) -> None:
    # a bad increment was summed into the open interval, which the core then refused with
    # the good increments in it
    good = [Increment(0.1, 0.001, 0.1, 0.0) for _ in range(12)]
    ivs, twin = TravelIntervals(), TravelIntervals()
    out = []
    for k, g in enumerate(good):
        if k == 3:
            with pytest.raises(ValueError):
                ivs.push(inc, index)  # type: ignore[arg-type]
        out += ivs.push(g, k)
    assert out == [iv for k, g in enumerate(good) for iv in twin.push(g, k)]
    tracker = Tracker(settings_for("robot"), TravelIntervals())
    tracker.push(inc, index)  # type: ignore[arg-type]
    assert tracker.health.rejected == 1 and tracker.health.records == 0

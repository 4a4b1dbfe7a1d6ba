"""The HDE core as a user sees it: headings converge to corridors, bad intervals are refused."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hde_link.angles import wrap_rad_array
from hde_link.core import (
    Corrector,
    Interval,
    Settings,
    initial_state,
    run,
    run_arrays,
    settings_for,
    step,
)
from hde_link.core.layout import RING, S_RING_HEAD

DEG = math.pi / 180.0


def _walk(drift_rad_per_s: float, n: int, start_rad: float, turn_every: int = 0) -> list[Interval]:
    """Footfall intervals along a grid: 1 s, 1.4 m each, a steady gyro drift, and a 90-degree
    left turn every `turn_every` footfalls."""
    out = []
    for i in range(n):
        turn = 90 * DEG if turn_every and i % turn_every == turn_every - 1 else 0.0
        out.append(Interval(i + 1, 1.0, turn + drift_rad_per_s, 1.4))
    return out


def _true_heading(intervals: list[Interval], start_rad: float, drift: float) -> np.ndarray:
    return start_rad + np.cumsum([iv.dpsi_rad - drift * iv.duration_s for iv in intervals])


def _err_deg(heading: np.ndarray, truth: np.ndarray) -> np.ndarray:
    return np.degrees(np.abs(wrap_rad_array(heading - truth)))


def _loop(sides: int, side_intervals: int, turn_deg: float, turn_scale: float,
          drift_deg_per_m: float) -> tuple[list[Interval], list[float]]:
    """A robot driving straight 0.3 m intervals with drift, turning left in place in 15-deg
    steps by turn_deg (reported turn_scale times too large) after every side; the intervals
    and the true heading after each."""
    ivs: list[Interval] = []
    truth: list[float] = []
    psi = 0.0
    for i in range(sides * side_intervals):
        if i % side_intervals == side_intervals - 1:
            for _ in range(round(turn_deg / 15)):
                psi += 15 * DEG
                ivs.append(Interval(len(ivs) + 1, 0.0, 15 * DEG * turn_scale, 0.0))
                truth.append(psi)
        ivs.append(Interval(len(ivs) + 1, 0.0, drift_deg_per_m * DEG * 0.3, 0.3))
        truth.append(psi)
    return ivs, truth


@pytest.mark.parametrize("start_deg, nearest_deg", [(12.0, 0.0), (-30.0, 0.0), (60.0, 90.0)])
def test_paper_method_pulls_towards_the_nearest_dominant_direction(start_deg, nearest_deg):
    # ../shared/paper/NOTES.md item 1: the nearest dominant direction attracts (the prose,
    # not eq. 6 as printed)
    s = replace(settings_for("foot", "paper"), grid_offset_deg=0.0, ic_deg_per_u=0.01)
    ivs = _walk(0.0, 3000, 0.0)
    heading = np.degrees([c.heading_rad for c in run(s, ivs, start_deg * DEG)])
    late = heading[-1000:]
    assert abs(np.mean(late) - nearest_deg) < 2.0
    # ../shared/paper/NOTES.md item 4: the binary integrator keeps its energy; the swing
    # does not grow beyond the start
    assert np.max(np.abs(late - nearest_deg)) < abs(start_deg - nearest_deg) + 2.0


def test_paper_method_bounds_a_steady_drift_that_would_otherwise_grow():
    drift = 0.022 * DEG  # the paper's MEMS gyro, 80 deg/h
    s = replace(settings_for("foot", "paper"), grid_offset_deg=0.0)
    ivs = _walk(drift, 4000, 0.0)
    heading = np.array([c.heading_rad for c in run(s, ivs, 0.0)])
    raw = np.array([c.raw_heading_rad for c in run(settings_for("foot", "none"), ivs, 0.0)])
    truth = _true_heading(ivs, 0.0, drift)
    assert _err_deg(raw, truth)[-1] > 80.0
    # bounded, but it oscillates (../shared/paper/NOTES.md item 4): the binary
    # I-controller keeps its energy
    assert _err_deg(heading, truth)[-2000:].max() < 8.0


def test_pf_removes_drift_and_scale_error_on_a_square_loop():
    # a robot driving 20 m corridors around a square, drift 1 deg/m, turns 3 % too large
    ivs, truth = _loop(sides=4 * 8, side_intervals=70, turn_deg=90, turn_scale=1.03,
                       drift_deg_per_m=1.0)
    out = run(settings_for("robot", "pf"), ivs, 0.0)
    heading = np.array([c.heading_rad for c in out])
    raw = np.array([c.raw_heading_rad for c in out])
    t = np.array(truth)
    assert abs(np.degrees(raw[-1] - t[-1])) > 300.0
    # the drift before the grid was known is taken out too: the frame is the input's
    assert _err_deg(heading, t)[len(t) // 2:].mean() < 3.0
    assert out[-1].drift_rad_per_unit == pytest.approx(1.0 * DEG, abs=0.3 * DEG)


@pytest.mark.parametrize("method", ["none", "paper", "pf"])
def test_the_corrected_rate_adds_up_to_the_corrected_heading(method: str):
    """`dpsi_rad` is the corrected heading change of each interval (the corrected rate),
    not the measured one: summed from the start it is the corrected heading, fixes
    included."""
    ivs, _ = _loop(sides=8, side_intervals=70, turn_deg=90, turn_scale=1.03,
                   drift_deg_per_m=1.0)
    out = run(settings_for("robot", method), ivs, 0.2)
    heading = np.array([c.heading_rad for c in out])
    rate = np.array([c.dpsi_rad for c in out])
    assert np.abs(0.2 + np.cumsum(rate) - heading).max() < 1e-9
    if method != "none":  # the fixes and the drift taken out are in it
        assert np.abs(rate - np.array([iv.dpsi_rad for iv in ivs])).max() > 0.5 * DEG


def test_pf_moves_the_heading_at_most_fix_max_deg_at_an_epoch():
    """A heading 6 deg off a given grid is walked back in steps of at most `fix_max_deg`
    (1 deg here), not put back at once."""
    settings = replace(settings_for("robot", "pf"), grid_offset_deg=0.0, fix_max_deg=1.0)
    ivs, truth = _loop(sides=16, side_intervals=70, turn_deg=90, turn_scale=1.0,
                       drift_deg_per_m=0.0)
    out = run(settings, ivs, 6 * DEG)
    fixes = np.array([c.dpsi_rad - iv.dpsi_rad for c, iv in zip(out, ivs, strict=True)])
    assert 0.9 * DEG < np.abs(fixes).max() < 1.1 * DEG
    heading = np.array([c.heading_rad for c in out])
    assert _err_deg(heading, np.array(truth) + 6 * DEG)[-1] > 5.0  # it was walked back
    assert _err_deg(heading, np.array(truth))[-1] < 1.0


def test_paper_attenuator_makes_the_pull_per_metre_not_per_interval():
    """The paper's travel-size attenuator (eq. 12, a step-size attenuator for footfalls):
    an interval shorter than `step_threshold_m` pulls in proportion to its length, so the
    same 60 m straight cut into 10 cm or 30 cm steps ends at the same heading. (Not at 3 cm
    steps, 0.02 s apart: there eq. (13)'s de-lagging multiplies each step of I by
    (1 + tau / T)^2, 900,000 at tau = 20 s, in the heading the controller reads.)"""
    settings = replace(settings_for("foot", "paper"), grid_offset_deg=0.0)
    short = Corrector(settings, 5 * DEG).push(Interval(1, 0.1, 0.0, 0.03))
    assert short.attenuation == pytest.approx(0.03 / settings.step_threshold_m)
    ends = [run(settings, [Interval(i + 1, length_m / 1.4, 0.0, length_m)
                           for i in range(round(60 / length_m))], 5 * DEG)[-1].heading_rad
            for length_m in (0.3, 0.1)]
    assert abs(ends[0] - 5 * DEG) > 0.5 * DEG  # it pulled
    assert abs(ends[0] - ends[1]) < 0.1 * DEG


def test_pf_takes_out_a_fast_drift_along_the_first_corridor_before_it_knows_the_grid():
    # 60 m straight on, odometry drifting 3 deg/m (intel's): no turn yet, so no grid, but
    # the straight windows show the drift, and it is taken out before the lock
    ivs, truth = _loop(sides=1, side_intervals=200, turn_deg=0, turn_scale=1.0,
                       drift_deg_per_m=3.0)
    out = run(settings_for("robot", "pf"), ivs, 0.0)
    heading = np.array([c.heading_rad for c in out])
    raw = np.array([c.raw_heading_rad for c in out])
    assert all(c.suspended for c in out)  # the grid is not known yet
    assert np.degrees(raw[-1] - truth[-1]) > 170.0
    # measured: 76.7 deg off at the end against raw's 180 (53.8 at 20 m, 73.5 at 40 m: the
    # drift is learnt over the first 20-30 m and then held); 80 leaves 3 deg of margin
    assert _err_deg(heading, np.array(truth))[-1] < 80.0
    last_20_m = len(out) - round(20.0 / 0.3)
    # raw turns 60 deg (3 deg/m) over the last 20 m; measured: the output 3.1 deg (0.16
    # deg/m), so the drift estimate takes out 95 % of it; 6 deg allows 0.3 deg/m
    assert abs(np.degrees(heading[-1] - heading[last_20_m])) < 6.0


def test_pf_with_eight_directions_locks_and_removes_drift_on_an_octagon_loop():
    # corridors every 45 deg (a profile with dominant_directions = 8): the offsets a and
    # a + 45 deg are one grid, so the filter must not split its weight between them
    ivs, truth = _loop(sides=8 * 6, side_intervals=50, turn_deg=45, turn_scale=1.02,
                       drift_deg_per_m=0.3)
    s = replace(settings_for("robot"), dominant_directions=8)
    out = run(s, ivs, 0.0)
    heading = np.array([c.heading_rad for c in out])
    raw = np.array([c.raw_heading_rad for c in out])
    t = np.array(truth)
    assert _err_deg(raw, t)[len(t) // 2:].mean() > 60.0
    travelled_m = np.cumsum([iv.length_m for iv in ivs])
    first_fix = next(i for i, c in enumerate(out) if not c.suspended)
    assert travelled_m[first_fix] < 40.0  # within the first three corridors
    assert _err_deg(heading, t)[len(t) // 2:].mean() < 3.0


def test_pf_does_no_harm_where_corridors_run_every_way():
    rng = np.random.default_rng(3)
    ivs, truth, psi = [], [], 0.0
    for _ in range(60):  # straight runs in random directions, like a building with no grid
        turn = rng.uniform(-math.pi, math.pi)
        for _ in range(6):
            psi += turn / 6
            ivs.append(Interval(len(ivs) + 1, 0.0, turn / 6, 0.0))
            truth.append(psi)
        for _ in range(int(rng.uniform(15, 50))):
            ivs.append(Interval(len(ivs) + 1, 0.0, 0.2 * DEG * 0.3, 0.3))
            truth.append(psi)
    s = settings_for("robot", "pf")
    out = run(s, ivs, 0.0)
    t = np.array(truth)
    raw = np.array([c.raw_heading_rad for c in out])
    hde = np.array([c.heading_rad for c in out])
    # the grid explains nothing here: the core holds its corrections (suspended) and the
    # heading follows the raw increments; a run that fits the grid by chance can let a
    # small fix through. Measured: suspended 96 % of the time; the output at most 2.86 deg
    # from the input (one early fix, kept as an offset: its mean 2.62 deg); its mean error
    # 59.5 deg against raw's 56.9, +2.6 deg. "No harm" here means no more than that fix:
    # within 4 deg of the input everywhere and at most 3 deg worse on average (an offset
    # of more than 7 deg either way on top of that fix fails: 9.2 deg after interval 30 did)
    assert np.mean([c.suspended for c in out]) > 0.8
    assert np.degrees(np.abs(hde - raw)).max() < 4.0
    assert _err_deg(hde, t).mean() <= _err_deg(raw, t).mean() + 3.0


def _campus_walk(turn_b_deg: float, drift_rad_per_s: float) -> tuple[list[Interval], np.ndarray,
                                                                     np.ndarray]:
    """A walker (1 s, 1.4 m footfalls, a steady gyro drift) doing six 20-m legs around a
    block of building A, then walking into building B turned by `turn_b_deg` and doing
    six legs around one of its blocks there. Returns the intervals, the true heading after
    each and whether each is in B."""
    legs = [0.0, 90.0, 90.0, 90.0, 90.0, 90.0, turn_b_deg - 90.0 * 5 % 360]
    legs += [90.0] * 5
    ivs: list[Interval] = []
    truth: list[float] = []
    in_b: list[bool] = []
    psi = 0.0
    for k, turn in enumerate(legs):
        for j in range(14):
            step_turn = turn * DEG if j == 0 else 0.0
            psi += step_turn
            ivs.append(Interval(len(ivs) + 1, 1.0, step_turn + drift_rad_per_s, 1.4))
            truth.append(psi)
            in_b.append(k >= 6)
    return ivs, np.array(truth), np.array(in_b)


@pytest.mark.parametrize("turn_deg", [17.0, 35.0])
def test_pf_finds_a_building_turned_by_any_angle_and_is_not_dragged_by_it(turn_deg):
    """Entering a building turned by 17 or 35 deg, the heading keeps its error small (the
    runs there are not taken for a drift on the first grid: with one grid, 10-19 deg) and
    the state reports that building's grid from 35 m into it."""
    s = settings_for("foot")
    drift = 0.01 * DEG  # 36 deg/h
    ivs, truth, in_b = _campus_walk(turn_deg, drift)
    core = Corrector(s, 0.0)
    heading, grids = [], []
    for iv in ivs:
        heading.append(core.push(iv).heading_rad)
        grids.append(core.state.grid_rad)
    err = _err_deg(np.array(heading), truth)
    assert err[in_b].max() < 4.0
    first_b = int(np.argmax(in_b))
    later = [g for g in grids[first_b + 25:] if g is not None]  # 35 m into B and on
    assert later and all(abs(math.degrees(g) - turn_deg) < 4.0 for g in later)


def test_none_passes_the_input_through():
    ivs = _walk(0.01, 200, 0.0, turn_every=20)
    out = run(settings_for("robot", "none"), ivs, 0.3)
    expect = 0.3 + np.cumsum([iv.dpsi_rad for iv in ivs])
    assert np.allclose([c.heading_rad for c in out], expect)


@pytest.mark.parametrize("bad", [Interval(9, math.nan, 0.0, 1.0), Interval(9, 1.0, math.inf, 1.0),
                                 Interval(9, 1.0, 0.0, -0.5), Interval(9, -1.0, 0.0, 1.0),
                                 # finite but beyond any mover: a heading of 1e308 rad, or a
                                 # drift times 1e308 s, would be kept for ever
                                 Interval(9, 1.0, 1e308, 1.0), Interval(9, 1e308, 0.0, 1.0),
                                 Interval(9, 1.0, 0.0, 2000.0)])
def test_a_bad_interval_is_refused_and_leaves_the_state_as_it_was(bad):
    s = settings_for("foot")
    state = initial_state(s, 0.0)
    for iv in _walk(0.001, 30, 0.0):
        state, _ = step(s, state, iv)
    before = state.vector.copy(), state.particles.copy()
    with pytest.raises(ValueError, match="interval 9"):
        step(s, state, bad)
    assert np.array_equal(state.vector, before[0], equal_nan=True)
    assert np.array_equal(state.particles, before[1], equal_nan=True)
    core = Corrector(s, 0.0)
    for iv in _walk(0.001, 30, 0.0):
        core.push(iv)
    with pytest.raises(ValueError, match="interval 9"):
        core.push(bad)
    assert np.array_equal(core.state.vector, before[0], equal_nan=True)
    assert np.array_equal(core.state.particles, before[1], equal_nan=True)
    _, out, ok = run_arrays(s, np.array([1.0, bad.duration_s]), np.array([0.0, bad.dpsi_rad]),
                            np.array([1.4, bad.length_m]))
    assert ok.tolist() == [True, False] and np.isnan(out[1]).all()


def _walked(s):
    """A corrector with 30 strides of a walk behind it, and a copy of its state."""
    core = Corrector(s, 0.0)
    for iv in _walk(0.001, 30, 0.0):
        core.push(iv)
    return core, core.state


@pytest.mark.parametrize("value", ["1.0", None, True, 1 + 0j, 2**2000, [1.0]])
def test_an_interval_that_is_not_real_numbers_is_refused_and_leaves_the_state(value):
    s = settings_for("foot")
    core, before = _walked(s)
    for bad in (Interval(9, value, 0.0, 1.0), Interval(9, 1.0, value, 1.0),
                Interval(9, 1.0, 0.0, value)):
        with pytest.raises(ValueError, match="interval 9: .* is not a real number"):
            core.push(bad)
        with pytest.raises(ValueError, match="interval 9: .* is not a real number"):
            step(s, before, bad)
        with pytest.raises(ValueError, match="interval 9: .* is not a real number"):
            run(s, [bad])
    assert np.array_equal(core.state.vector, before.vector, equal_nan=True)
    assert np.array_equal(core.state.particles, before.particles, equal_nan=True)


@pytest.mark.parametrize("index", ["a", math.nan, 3.0, None, True, -1, np.int64(-5)])
def test_an_interval_whose_index_is_not_a_whole_number_is_refused(index):
    s = settings_for("foot")
    core, before = _walked(s)
    bad = Interval(index, 1.0, 0.0, 1.0)
    for call in (lambda: core.push(bad), lambda: step(s, before, bad), lambda: run(s, [bad])):
        with pytest.raises(ValueError, match=r"interval index .*: not a whole number"):
            call()
    assert np.array_equal(core.state.vector, before.vector, equal_nan=True)
    assert core.push(Interval(np.int64(7), 1.0, 0.0, 1.0)).index == 7  # numpy's ints are


def test_ints_and_numpy_scalars_give_what_floats_give():
    """Every field as np.float64, np.float32 or int (the slow path of `_as_floats`) gives,
    interval after interval, the Corrections that Python floats of the same values give."""
    s = settings_for("robot")

    def pushed(ivs: list[Interval], kind=lambda v: v) -> list:
        core = Corrector(s, 0.0)
        return [core.push(Interval(iv.index, kind(iv.duration_s), kind(iv.dpsi_rad),
                                   kind(iv.length_m))) for iv in ivs]

    ivs = _walk(0.002, 60, 0.0, turn_every=25)  # two turns: the filter locks and corrects
    plain = pushed(ivs)
    assert not plain[-1].suspended and plain[-1].heading_rad != plain[-1].raw_heading_rad
    assert pushed(ivs, np.float64) == plain  # the same numbers: the same Corrections
    # float32: the same as the floats its values are, exactly ...
    f32 = pushed(ivs, np.float32)
    assert f32 == pushed(ivs, lambda v: float(np.float32(v)))
    # ... and near the float64 run: the inputs' rounding (< 6e-8 of each, 4e-8 rad on the
    # raw heading after 60 intervals, measured) moves the filter's weights and so its
    # fixes; measured at most 1.1e-3 rad (0.06 deg) apart, same flags. A field lost or
    # changed on this path moves the heading by degrees.
    assert [c.raw_heading_rad for c in f32] == pytest.approx(
        [c.raw_heading_rad for c in plain], abs=1e-7)
    assert [c.heading_rad for c in f32] == pytest.approx([c.heading_rad for c in plain],
                                                         abs=3e-3)
    assert [c[6:] for c in f32] == [c[6:] for c in plain]  # straight, compliant, suspended
    # ints: a walk of whole seconds and metres, dpsi a whole number where it is 0
    whole = [Interval(iv.index, 1, iv.dpsi_rad if iv.dpsi_rad % 1 else 0, 1)
             for iv in _walk(0.0, 60, 0.0, turn_every=25)]
    whole += [Interval(61 + k, 1, 0.002, 2) for k in range(40)]  # then a drift, 2 m steps
    as_int = pushed(whole)
    assert as_int == pushed(whole, float)
    assert any(not c.suspended for c in as_int)
    assert Corrector(s, 0.0).push(Interval(1, 1, 0, 1)) == Corrector(s, 0.0).push(
        Interval(1, 1.0, 0.0, 1.0))


def test_run_arrays_refuses_arrays_of_different_lengths():
    with pytest.raises(ValueError, match="one length"):
        run_arrays(settings_for("robot"), np.ones(6), np.zeros(2), np.ones(6))
    with pytest.raises(ValueError, match="1-D"):
        run_arrays(settings_for("robot"), np.ones((2, 3)), np.zeros((2, 3)), np.ones((2, 3)))


def _damaged_states(s, st):
    """States a caller could hand back damaged: cut vectors (the kernel would write past
    their ends), other dtypes, params of other settings or changed, not a State."""
    from hde_link.core import State

    other = initial_state(settings_for("robot", "none"))
    changed = st.params.copy()
    changed[0] = 7.0
    return [State(st.params, st.vector[:10].copy(), st.particles),
            State(st.params, st.vector, st.particles[:100].copy()),
            State(st.params[:5].copy(), st.vector, st.particles),
            State(st.params, np.zeros(len(st.vector), dtype=np.int64), st.particles),
            State(st.params, st.vector.astype(np.float32), st.particles),
            State(other.params, st.vector, st.particles), State(changed, st.vector, st.particles),
            (st.params, st.vector, st.particles), None,
            *(State(st.params, _with(st.vector, S_RING_HEAD, head), st.particles)
              for head in (1e9, -1.0, 2.5, math.nan, float(RING)))]


def _with(vector: np.ndarray, at: int, value: float) -> np.ndarray:
    out = vector.copy()
    out[at] = value
    return out


def test_a_damaged_state_is_refused_before_the_kernel_sees_it():
    """A state the core did not make with these settings is a ValueError: the kernel would
    run the other settings, or read and write past the arrays' ends (and kill the process;
    a ring head of 1e9, as a state restored wrongly may hold, did)."""
    s = settings_for("robot", "pf")
    st = initial_state(s)
    for iv in _walk(0.002, 50, 0.0, turn_every=25):
        st, _ = step(s, st, iv)
    iv = Interval(99, 1.0, 0.0, 0.3)
    for bad in _damaged_states(s, st):
        with pytest.raises(ValueError, match="^state"):
            step(s, bad, iv)
        if bad is not None:  # run_arrays without a state runs from the start
            with pytest.raises(ValueError, match="^state"):
                run_arrays(s, np.ones(3), np.zeros(3), np.ones(3), state=bad)
    step(s, st, iv)  # the state itself is fine


@pytest.mark.parametrize("psi0", ["0", None, True, math.nan, math.inf, 1e17, 1 + 0j])
def test_a_start_heading_that_is_no_heading_is_refused(psi0):
    s = settings_for("robot")
    with pytest.raises(ValueError, match="^psi0_rad"):
        initial_state(s, psi0)
    with pytest.raises(ValueError, match="^psi0_rad"):
        Corrector(s, psi0)
    with pytest.raises(ValueError, match="^psi0_rad"):
        run_arrays(s, np.ones(3), np.zeros(3), np.ones(3), psi0_rad=psi0)


def test_run_arrays_takes_real_numbers_only_and_one_start():
    s = settings_for("robot")
    good = np.ones(3)
    for bad in (np.ma.masked_array([1.0, 2.0, 3.0], mask=[0, 1, 0]), good + 0j,
                np.ones(3, dtype=bool), np.array(["1", "2", "3"]), np.array(1.0), None,
                np.array([1.0, "x", 2.0], dtype=object)):
        with pytest.raises(ValueError, match="^run_arrays: length_m"):
            run_arrays(s, good, good * 0, bad)
    st = initial_state(s)
    with pytest.raises(ValueError, match="psi0_rad"):
        run_arrays(s, good, good * 0, good, psi0_rad=1.0, state=st)
    ints = run_arrays(s, np.ones(3, dtype=int), np.zeros(3, dtype=np.int32), good)[1]
    assert np.array_equal(ints, run_arrays(s, good, good * 0, good)[1])


def test_a_refused_interval_is_named_by_its_field_and_a_non_interval_is_refused():
    core = Corrector(settings_for("robot"))
    with pytest.raises(ValueError, match=r"^interval 3: length_m 2000\.0 is outside 0 \.\. 1000"):
        core.push(Interval(3, 1.0, 0.0, 2000.0))
    with pytest.raises(ValueError, match=r"^interval 4: duration_s nan is not finite; dpsi_rad"):
        core.push(Interval(4, math.nan, 100.0, 1.0))
    for bad in (None, (1.0, 0.0, 1.0)):
        with pytest.raises(ValueError, match="^not an Interval"):
            core.push(bad)  # type: ignore[arg-type]
        with pytest.raises(ValueError, match="^not an Interval"):
            run(settings_for("robot"), [bad])  # type: ignore[list-item]
    with pytest.raises(ValueError, match="^settings: not a Settings"):
        Corrector(None)  # type: ignore[arg-type]


def test_step_run_and_corrector_agree_and_runs_repeat():
    s = settings_for("robot")
    ivs = _walk(0.002, 300, 0.0, turn_every=25)
    state = initial_state(s, 0.1)
    stepped = []
    for iv in ivs:
        state, c = step(s, state, iv)
        stepped.append(c.heading_rad)
    assert stepped == [c.heading_rad for c in run(s, ivs, 0.1)]
    assert stepped == [c.heading_rad for c in run(s, ivs, 0.1)]
    core = Corrector(s, 0.1)
    assert stepped == [core.push(iv).heading_rad for iv in ivs]


def test_a_kept_state_goes_on_the_same_way_however_far_the_stream_went_since():
    """`step` never writes a state it was given, though states share unchanged particles."""
    s = settings_for("robot", "pf")
    ivs = _walk(0.002, 300, 0.0, turn_every=25)
    states = [initial_state(s, 0.1)]
    headings = []
    for iv in ivs:
        state, c = step(s, states[-1], iv)
        states.append(state)
        headings.append(c.heading_rad)
    assert len({id(st.particles) for st in states}) > 10  # the epochs made new particles
    for k in (0, 40, 150):  # rerun from a kept state: the same headings as the first time
        state, again = states[k], []
        for iv in ivs[k:]:
            state, c = step(s, state, iv)
            again.append(c.heading_rad)
        assert again == headings[k:]


def test_settings_take_numpy_numbers_and_refuse_bools_and_fractional_whole_numbers():
    s = Settings(window_m=np.float32(4.0), dominant_directions=np.int64(4), seed=np.uint8(3))
    assert (type(s.window_m), s.window_m, type(s.dominant_directions), s.seed) == (
        float, 4.0, int, 3)
    assert initial_state(s).params.tobytes() == initial_state(Settings(
        window_m=4.0, dominant_directions=4, seed=3)).params.tobytes()
    for kw, said in (({"seed": 1.5}, "seed: 1.5 must be a whole number"),
                     ({"seed": True}, "seed: True is not a number"),
                     ({"dominant_directions": False}, "dominant_directions: False is not"),
                     ({"straight_ratio": True}, "straight_ratio: True is not a number"),
                     ({"window_m": 10**400}, r"window_m: 1000.*\.\.\. \(401 characters\) is")):
        with pytest.raises(ValueError, match=said):
            Settings(**kw)


def test_a_huge_int_or_an_array_is_named_shortly():
    with pytest.raises(ValueError, match=r"duration_s is not a real number \(1000.{30,50}"
                                         r"\(401 characters\)\)"):
        Corrector(settings_for("robot")).push(Interval(0, 10**400, 0.0, 0.0))
    st = initial_state(settings_for("robot"))
    with pytest.raises(ValueError, match="psi0_rad is not a real number"):
        run_arrays(settings_for("robot"), np.ones(2), np.zeros(2), np.ones(2),
                   psi0_rad=np.zeros(2), state=st)


def test_settings_name_the_bad_key():
    with pytest.raises(ValueError, match="method"):
        Settings(method="magic")
    with pytest.raises(ValueError, match="window_m"):
        Settings(window_m=-1.0)
    with pytest.raises(ValueError, match="dominant_directions"):
        Settings(dominant_directions=6)
    with pytest.raises(ValueError, match="building_change_per_run"):
        Settings(building_change_per_run=1.5)
    with pytest.raises(ValueError, match="frame_refine_ratio: 2.0 must be <= 1"):
        Settings(frame_refine_ratio=2.0)
    with pytest.raises(ValueError, match="frame_refine_ratio: -0.1 must be a finite number >= 0"):
        Settings(frame_refine_ratio=-0.1)
    with pytest.raises(ValueError, match="other_building_drift: 2 must be <= 1"):
        Settings(other_building_drift=2)
    with pytest.raises(ValueError, match="other_building_drift: 0.5 must be a whole number"):
        Settings(other_building_drift=0.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="lock_window_m: -1.0 must be a finite number >= 0"):
        Settings(lock_window_m=-1.0)
    with pytest.raises(ValueError, match="lock_frame_sigma_deg: 0.0 must be a finite number > 0"):
        Settings(lock_frame_sigma_deg=0.0)


@pytest.mark.parametrize("kw", [{"grid_offset_deg": math.inf}, {"grid_offset_deg": -math.inf},
                                {"grid_offset_deg": "0"}, {"grid_offset_deg": 1e300},
                                {"evidence_min": math.nan},
                                {"evidence_min": -math.inf}])
def test_an_infinite_grid_offset_or_evidence_min_is_refused_naming_it(kw):
    # grid_offset_deg=inf reached the compiled kernel and raised ZeroDivisionError there
    with pytest.raises(ValueError, match=f"^{next(iter(kw))}: "):
        Settings(**kw)
    assert math.isnan(Settings(grid_offset_deg=math.nan).grid_offset_deg)
    assert Settings(grid_offset_deg=-45.0, evidence_min=-2.0).evidence_min == -2.0


@pytest.mark.parametrize("key", ["scale_sigma", "heading_walk_deg_per_sqrt_u",
                                 "turn_walk_deg_per_sqrt_deg", "scale_walk_per_sqrt_rad"])
def test_a_noise_beyond_any_sensor_is_refused_naming_it(key):
    # 1e200 squared is inf: the filter divided by zero on the first straight run
    with pytest.raises(ValueError, match=f"^{key}: 1e\\+200 must be at most"):
        Settings(**{key: 1e200})


def test_the_settings_vector_has_one_number_per_layout_slot():
    from hde_link.core import layout
    from hde_link.core.settings import pack

    slots = sorted(v for k, v in vars(layout).items() if k.startswith("P_"))
    assert slots == list(range(layout.N_PARAMS))
    for s in (Settings(), settings_for("foot")):
        assert pack(s).shape == (layout.N_PARAMS,)


def test_the_core_compiles_into_a_folder_named_by_all_its_sources(monkeypatch, tmp_path):
    """A kernel reads the layout from another file, which numba's own cache check misses:
    the folder's name changes with the bytes of any source file of the core (layout.py
    here), and only with them."""
    import shutil

    import numba

    from hde_link.core import _cache

    def folder() -> str:
        return numba.config.CACHE_DIR

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    real = _cache.cache_folder()
    assert real.parent == tmp_path / "cache" / "hde-link" and real.name.startswith("core-")
    before = folder()
    with _cache.compiled_cache():
        assert folder() == str(real)
    assert folder() == before  # other numba code keeps its own setting
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    with _cache.compiled_cache():
        assert folder() == before
    monkeypatch.delenv("NUMBA_CACHE_DIR")

    # a copy of the core's sources: `cache_folder` hashes the folder its own file is in
    core = tmp_path / "core"
    shutil.copytree(Path(_cache.__file__).parent, core, ignore=shutil.ignore_patterns(
        "__pycache__"))
    monkeypatch.setattr(_cache, "__file__", str(core / "_cache.py"))
    assert _cache.cache_folder() == real  # the same sources, the same folder
    layout = core / "layout.py"
    source = layout.read_bytes()
    layout.write_bytes(source.replace(b"= 0", b"= 1", 1))  # one constant changed
    assert source != layout.read_bytes()
    moved = _cache.cache_folder()
    assert moved.parent == real.parent and moved != real
    layout.write_bytes(source)
    assert _cache.cache_folder() == real  # back as it was: the same folder again
    (core / "notes.txt").write_text("not a source")
    assert _cache.cache_folder() == real
    (core / "extra.py").write_text("X = 1\n")  # a new source file
    assert _cache.cache_folder() not in (real, moved)


def test_a_number_whose_conversion_fails_is_refused_as_no_real_number():
    class Gone(float):
        def __float__(self) -> float:
            raise RuntimeError("sensor gone")

    core, before = _walked(settings_for("foot"))
    with pytest.raises(ValueError, match=r"duration_s is not a real number \(0\.1\)"):
        core.push(Interval(99, Gone(0.1), 0.0, 0.1))
    assert np.array_equal(core.state.vector, before.vector, equal_nan=True)


def test_a_state_whose_numbers_the_kernel_cannot_run_is_a_value_error():
    from hde_link.core.layout import S_GAP_U

    s = settings_for("robot", "pf")
    st = initial_state(s)
    st = type(st)(st.params, _with(st.vector, S_GAP_U, math.nan), st.particles)
    with pytest.raises(ValueError, match="state: the core cannot run it"):
        for k in range(200):
            st, _ = step(s, st, Interval(k, 0.6, 0.0, 0.3))
    with pytest.raises(ValueError, match="state: the core cannot run it"):
        run_arrays(s, np.full(200, 0.6), np.zeros(200), np.full(200, 0.3),
                   state=type(st)(st.params, _with(initial_state(s).vector, S_GAP_U, math.nan),
                                  st.particles))

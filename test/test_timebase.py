"""The IMU time base: bursts of wrong stamps cost only themselves; real clock steps are followed."""

import numpy as np
import pytest

from roll_monitor.core.inputs import InputGate, rejection_summary
from roll_monitor.core.timebase import Stamp, TimeBase, TimeBaseConfig

RATE_HZ = 50.0
VOYAGE_S = 1_765_000_000.0  # a stamp in 2025
EPOCH_1970_S = 3.2  # a driver that restarted before its clock synced
YEAR_2038_S = 2_147_483_000.0


def stamps_with_burst(burst_at_s, burst_s, burst_value_s):
    """120 s at 50 Hz, with `burst_s` of samples stamped from `burst_value_s` on, mid-voyage."""
    t = VOYAGE_S + np.arange(int(120 * RATE_HZ)) / RATE_HZ
    burst = (t >= VOYAGE_S + burst_at_s) & (t < VOYAGE_S + burst_at_s + burst_s)
    t[burst] = burst_value_s + np.arange(burst.sum()) / RATE_HZ
    return t, burst


@pytest.mark.parametrize("burst_value_s", [EPOCH_1970_S, YEAR_2038_S, VOYAGE_S + 60 + 86400.0, VOYAGE_S + 60 - 3600.0])
def test_a_one_second_burst_costs_only_its_own_samples(burst_value_s):
    t, burst = stamps_with_burst(60.0, 1.0, burst_value_s)
    base = TimeBase()
    verdicts = [base.accept(float(x)) for x in t]
    accepted = np.array([v is Stamp.ACCEPTED for v in verdicts])
    assert Stamp.REANCHORED not in verdicts
    assert np.array_equal(accepted, ~burst)  # every good sample on both sides kept
    ahead = burst_value_s > VOYAGE_S + 60
    assert {verdicts[i] for i in np.flatnonzero(burst)} == {Stamp.AHEAD if ahead else Stamp.BEHIND}
    last_before_burst_s = t[~burst][np.flatnonzero(~burst) < np.flatnonzero(burst)[0]][-1]
    assert base.offset_s == pytest.approx(t[burst][-1] - last_before_burst_s)


@pytest.mark.parametrize("step_s", [-3600.0, -1.7e9, 7200.0, 86400.0 * 365])
def test_a_real_clock_step_is_followed_after_the_confirmation(step_s):
    config = TimeBaseConfig()
    t = VOYAGE_S + np.arange(6000) / RATE_HZ
    t[3000:] += step_s
    base = TimeBase(config)
    verdicts = [base.accept(float(x)) for x in t]
    first = verdicts.index(Stamp.REANCHORED)
    # confirmed by the first sample that makes both the count and the span
    needed = max(config.confirm_samples, int(np.ceil(config.confirm_s * RATE_HZ)) + 1)
    assert first == 3000 + needed - 1
    assert all(v is Stamp.ACCEPTED for v in verdicts[first + 1 :])
    assert all(v is Stamp.ACCEPTED for v in verdicts[1:3000])


def test_a_sample_on_the_timeline_for_each_on_the_candidate_discards_it():
    base = TimeBase(TimeBaseConfig(confirm_samples=5, confirm_s=0.0))
    t = VOYAGE_S
    assert base.accept(t) is Stamp.ACCEPTED
    for k in range(1, 200):  # garbage interleaved with good stamps never moves the timeline
        assert base.accept(EPOCH_1970_S + k / RATE_HZ) is Stamp.BEHIND
        assert base.accept(t + k / RATE_HZ) is Stamp.ACCEPTED


def test_duplicates_and_nonfinite_stamps_are_named():
    base = TimeBase()
    assert base.accept(VOYAGE_S) is Stamp.ACCEPTED
    assert base.accept(VOYAGE_S) is Stamp.DUPLICATE
    assert base.accept(float("nan")) is Stamp.NONFINITE
    assert base.accept(float("inf")) is Stamp.NONFINITE


def test_a_small_step_back_loses_only_the_overlap():
    t = VOYAGE_S + np.arange(1000) / RATE_HZ
    t[500:] -= 0.3  # 15 samples re-stamped into the past
    base = TimeBase()
    verdicts = [base.accept(float(x)) for x in t]
    rejected = [i for i, v in enumerate(verdicts) if v is not Stamp.ACCEPTED]
    assert Stamp.REANCHORED not in verdicts
    # the 15 re-stamped samples at most (the last equals the last accepted stamp to rounding)
    assert rejected == list(range(500, 500 + len(rejected))) and 14 <= len(rejected) <= 15


def test_invalid_settings_are_refused():
    with pytest.raises(ValueError):
        TimeBaseConfig(confirm_samples=1)


def test_the_majority_of_recent_stamps_wins_over_a_sparse_timeline():
    """The node started while a broken clock (1 Hz, 1970) was alone; then the good IMU (50 Hz)
    comes up while the broken one goes on: the good one outnumbers it and becomes the timeline
    after confirm_s; the sparse one is rejected from then on."""
    config = TimeBaseConfig()
    base = TimeBase(config)
    assert base.accept(EPOCH_1970_S) is Stamp.ACCEPTED
    verdicts = []
    for k in range(1, 500):  # 10 s of good stamps, one 1970 stamp a second
        verdicts.append(base.accept(VOYAGE_S + k / RATE_HZ))
        if k % 50 == 0:
            base.accept(EPOCH_1970_S + k / RATE_HZ)
    first = verdicts.index(Stamp.REANCHORED)
    assert first + 1 <= config.confirm_s * RATE_HZ + 2
    assert all(v is Stamp.ACCEPTED for v in verdicts[first + 1 :])
    assert base.accept(EPOCH_1970_S + 11.0) is Stamp.BEHIND


def test_the_rejection_summary_gives_the_offset_of_its_own_cause():
    """Stamps from 1970 and 2038 interleaved, two ahead for each one behind, the last one behind:
    the main cause is "ahead of the timeline", so the offset said is the 2038 stamps' 3.8e8 s,
    not the 1970 stamp's 1.8e9 s that happened to come last."""
    gate = InputGate(lambda *a, **k: None, lambda *a: None)
    for k in range(int(10 * RATE_HZ)):
        assert gate.accept_time(VOYAGE_S + k / RATE_HZ)
    for k in range(30):
        gate.accept_time((EPOCH_1970_S if k % 3 == 2 else YEAR_2038_S) + k / RATE_HZ)
    health = gate.frozen_health()
    assert health.rejected_time_jump == 20 and health.rejected_time_backwards == 10
    assert health.time_offset_s < 0  # the last stamp rejected was behind
    assert rejection_summary(health) == "30 samples rejected: stamps 3.8e8 s ahead of the timeline"

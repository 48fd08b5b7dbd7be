"""`CycleDetector.update` over many samples in one call (offline replay): the same steps, in the
same order and with the same floating-point expressions, on local variables instead of the
detector's attributes, so that a batch costs one Python call instead of five per sample (the
noise's chord deviations, which need only the samples, computed for the whole batch by numpy).

`cycles.CycleDetector.update` stays the reference the node uses; `test/test_batch_equivalence.py`
feeds both the same samples (every bundled bag, gaps, clock steps, duplicates, noise) and
requires the same half cycles, levels and final state bit for bit. A change to one is a change
to both.
"""

from __future__ import annotations

import math

import numpy as np

from roll_monitor.core.estimation.cycles import (
    HYSTERESIS_PER_NOISE,
    LEVEL_EMA,
    MIN_HYSTERESIS,
    NOISE_EMA,
    CycleDetector,
    HalfCycle,
    level_from_extremes,
    parabolic_vertex,
)


def update_many(detector: CycleDetector, ts: list[float], xs: list[float], with_levels: bool = True):
    """Feed samples (t, x) in order, as `detector.update` one by one would.

    Returns (half_cycles, restarts, levels): the (index, HalfCycle) of every half cycle that
    completed, the indices of the samples at which the cycle sequence restarted (a gap), and
    the detector's level after each sample (None before it has one; an empty list without
    `with_levels`).
    """
    max_gap = detector.max_gap_s
    sequence = detector.sequence
    noise = detector.noise_abs
    ema = detector.dt_ema
    level = detector.level
    half_period = detector.last_half_period
    prev = detector._prev
    prev2 = detector._prev2
    turns = detector._turns
    zig = detector._zig
    has_zig = zig is not None
    z_dir, z_t, z_x, z_min, z_max = zig if zig is not None else (0, 0.0, 0.0, 0.0, 0.0)
    state = detector.state
    t_open = detector._t_open
    cross_first = detector._cross_first
    cross_last = detector._cross_last
    ext = detector._ext
    has_ext = ext is not None
    e_abs, e_t, e_x, e_tp, e_xp, e_wait, e_tn, e_xn = ext if ext is not None else (0.0, 0.0, 0.0, 0.0, 0.0, 0, 0.0, 0.0)

    half_cycles: list[tuple[int, HalfCycle]] = []
    restarts: list[int] = []
    levels: list[float | None] = []
    # prev, prev2 as scalars: (pt, px) and (p2t, p2x), valid while has_prev, has_prev2
    has_prev, (pt, px) = (True, prev) if prev is not None else (False, (0.0, 0.0))
    has_prev2, (p2t, p2x) = (True, prev2) if prev2 is not None else (False, (0.0, 0.0))
    fast_limit = not max_gap > 0  # gap_limit() written out, as in update()
    noise_ema, min_hysteresis, hysteresis_per_noise, level_ema = (
        NOISE_EMA,
        MIN_HYSTERESIS,
        HYSTERESIS_PER_NOISE,
        LEVEL_EMA,
    )
    # |deviation of sample i - 1 from the chord of samples i - 2 and i| for every i >= 2 at once, the
    # expression update() evaluates (elementwise IEEE operations: the same floats); used where
    # those three are the detector's last samples, the run's first two take theirs from its state
    chord = [0.0, 0.0]
    if len(ts) > 2:
        t_arr, x_arr = np.asarray(ts, float), np.asarray(xs, float)
        t0, x0, t1, x1, t2, x2 = t_arr[:-2], x_arr[:-2], t_arr[1:-1], x_arr[1:-1], t_arr[2:], x_arr[2:]
        with np.errstate(all="ignore"):  # where t2 == t0 (a restart) the value is never read
            chord += np.abs(x1 - (x0 + (x2 - x0) * (t1 - t0) / (t2 - t0))).tolist()
    i = -1
    for t, x in zip(ts, xs, strict=True):
        i += 1
        # --- update: gap check, dt average, noise -------------------------------------
        if has_prev:
            dt = t - pt
            if fast_limit and ema is not None and half_period is not None:
                # dt > max(10 dt_ema, a tenth of the half period), the usual case of gap_limit()
                gap = dt <= 0 or (dt > 10.0 * ema and dt > 0.1 * half_period)
            else:
                if max_gap > 0:
                    limit = max_gap
                else:
                    limit = 10.0 * (ema or 0.0)
                    if half_period:
                        limit = max(limit, 0.1 * half_period)
                    limit = limit if limit > 0 else math.inf
                gap = dt > limit or dt <= 0
            if gap:  # restart(): keep level and noise
                sequence += 1
                restarts.append(i)
                state, t_open, cross_first, cross_last, has_ext = 0, None, None, None, False
                has_zig = False
                turns.clear()
                has_prev = has_prev2 = False
            else:
                if ema is None:
                    ema = dt
                else:
                    clipped = 3 * ema
                    ema = ema + 0.05 * ((clipped if clipped < dt else dt) - ema)
                if has_prev2:
                    if i > 1:
                        r = chord[i]
                    else:
                        r = px - (p2x + (x - p2x) * (pt - p2t) / (t - p2t))
                        r = r if r > 0 else 0.0 - r  # abs(r), -0.0 included, without a call
                    if noise is None:
                        noise = r
                    else:
                        clipped = 10 * noise + 1e-12
                        noise = noise + noise_ema * ((clipped if clipped < r else r) - noise)
        if noise is None:
            h = min_hysteresis
        else:
            h = hysteresis_per_noise * noise
            if min_hysteresis > h:
                h = min_hysteresis
        # --- zig-zag: turning points move the level -------------------------------------
        turned = None
        if z_dir != 0 and has_zig:
            along = (x - z_x) * z_dir  # (z_x - x) * z_dir is exactly -along
            if along >= 0:
                z_t, z_x = t, x
            elif along < -h:  # abs(x - z_x) > h: x is on the other side of z_x
                turned = z_x
                z_dir, z_t, z_x = -z_dir, t, x
        elif not has_zig:
            has_zig, z_dir, z_t, z_x, z_min, z_max = True, 0, t, x, x, x
        else:
            z_min, z_max = min(z_min, x), max(z_max, x)
            if x - z_min > h:
                z_dir, z_t, z_x = 1, t, x
                turned = z_min
            elif z_max - x > h:
                z_dir, z_t, z_x = -1, t, x
                turned = z_max
        if turned is not None:
            turns.append(turned)
            if len(turns) > 4:
                turns.pop(0)
            estimate = level_from_extremes(turns)
            if estimate is not None:
                if level is None:
                    level = estimate
                elif len(turns) == 4:
                    level += level_ema * (estimate - level)
        # --- Schmitt trigger about the level, the extreme between crossings ----------------
        if level is not None:
            dev = x - level
            beyond = dev * state  # abs(dev) where it is > 0; computed once, as often as update() writes it
            if state != 0 and has_prev:
                prev_dev = px - level
                if (prev_dev * state > 0) and (beyond <= 0):
                    tc = pt + (t - pt) * prev_dev / (prev_dev - dev) if prev_dev != dev else t
                    if cross_first is None:
                        cross_first = tc
                    cross_last = tc
                elif beyond > h:
                    cross_first = cross_last = None
            if beyond < -h or (state == 0 and abs(dev) > h):
                if state != 0 and cross_first is not None and cross_last is not None:
                    t_cross = 0.5 * (cross_first + cross_last)
                    if t_open is not None and has_ext:  # _close
                        half_period = t_cross - t_open
                        if e_wait or e_tp == e_t:
                            te, xe = e_t, e_x
                        else:
                            te, xe = parabolic_vertex(e_tp, e_xp, e_t, e_x, e_tn, e_xn)
                        hc = HalfCycle(t_open, t_cross, te, xe - level, level, sequence)
                        half_cycles.append((i, hc))
                    t_open = t_cross
                state = 1 if dev > 0 else -1
                cross_first = cross_last = None
                has_ext = False
                beyond = dev * state
            if has_ext and e_wait:
                e_wait = False
                e_tn, e_xn = t, x
            if state != 0 and beyond > 0 and (not has_ext or beyond > e_abs):
                tp, xp = (pt, px) if has_prev else (t, x)
                has_ext, e_abs, e_t, e_x, e_tp, e_xp, e_wait, e_tn, e_xn = True, beyond, t, x, tp, xp, True, t, x
        if with_levels:
            levels.append(level)
        has_prev2, p2t, p2x = has_prev, pt, px
        has_prev, pt, px = True, t, x

    prev = (pt, px) if has_prev else None
    prev2 = (p2t, p2x) if has_prev2 else None
    detector.sequence = sequence
    detector.noise_abs = noise
    detector.dt_ema = ema
    detector.level = level
    detector.last_half_period = half_period
    detector._prev, detector._prev2 = prev, prev2
    detector._zig = [z_dir, z_t, z_x, z_min, z_max] if has_zig else None
    detector.state = state
    detector._t_open = t_open
    detector._cross_first, detector._cross_last = cross_first, cross_last
    detector._ext = [e_abs, e_t, e_x, e_tp, e_xp, e_wait, e_tn, e_xn] if has_ext else None
    return half_cycles, restarts, levels

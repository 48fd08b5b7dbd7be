"""`CycleDetector.update` over many samples in one call: the same steps, in the same order and
with the same floating-point expressions, on local variables instead of the detector's
attributes, so that a batch costs one Python call instead of five per sample. A replay feeds it
runs of samples (`core/batch.py`); the live engine one sample at a time (`update_one`, from
`RollMonitor._add`): the same code for both.

The same file is compiled where the package was installed with Cython and a C compiler
(setup.py; the C types of its locals in `cycles_batch.pxd`; docs/performance.md says how much
faster); without them it runs as it is. Hence the (has_, value) pairs instead of None: each is a
C flag and a C double when compiled.

`cycles.CycleDetector.update` stays the reference, written to be read;
`test/test_batch_equivalence.py` feeds both the same samples (every bundled bag, gaps, clock
steps, duplicates, noise), interpreted and compiled, and requires the same half cycles, levels
and final state bit for bit. A change to one is a change to both.
"""

from __future__ import annotations

import math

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
    # the detector's optional floats as (has_, value) pairs: one C double each where compiled
    has_noise, noise = (False, 0.0) if detector.noise_abs is None else (True, detector.noise_abs)
    has_ema, ema = (False, 0.0) if detector.dt_ema is None else (True, detector.dt_ema)
    has_level, level = (False, 0.0) if detector.level is None else (True, detector.level)
    has_half, half_period = (False, 0.0) if detector.last_half_period is None else (True, detector.last_half_period)
    has_open, t_open = (False, 0.0) if detector._t_open is None else (True, detector._t_open)
    has_cross, cross_first, cross_last = False, 0.0, 0.0
    if detector._cross_first is not None and detector._cross_last is not None:
        has_cross, cross_first, cross_last = True, detector._cross_first, detector._cross_last
    prev, prev2, zig, ext = detector._prev, detector._prev2, detector._zig, detector._ext
    turns = detector._turns
    has_zig = zig is not None
    z_dir, z_t, z_x, z_min, z_max = zig if zig is not None else (0, 0.0, 0.0, 0.0, 0.0)
    state = detector.state
    has_ext = ext is not None
    e_abs, e_t, e_x, e_tp, e_xp, e_wait, e_tn, e_xn = ext if ext is not None else (0.0, 0.0, 0.0, 0.0, 0.0, 0, 0.0, 0.0)

    half_cycles: list[tuple[int, HalfCycle]] = []
    restarts: list[int] = []
    levels: list[float | None] = []
    # prev, prev2 as scalars: (pt, px) and (p2t, p2x), valid while has_prev, has_prev2
    has_prev, (pt, px) = (True, prev) if prev is not None else (False, (0.0, 0.0))
    has_prev2, (p2t, p2x) = (True, prev2) if prev2 is not None else (False, (0.0, 0.0))
    # the constants as locals: C doubles where compiled, not a module lookup per sample
    noise_ema, level_ema, min_hysteresis, hysteresis_per_noise = (
        NOISE_EMA,
        LEVEL_EMA,
        MIN_HYSTERESIS,
        HYSTERESIS_PER_NOISE,
    )
    fast_limit = not max_gap > 0  # gap_limit() written out, as in update()
    n = len(ts)
    if n != len(xs):
        raise ValueError(f"{n} times but {len(xs)} values")
    for i in range(n):
        t = ts[i]
        x = xs[i]
        # --- update: gap check, dt average, noise -------------------------------------
        if has_prev:
            dt = t - pt
            if fast_limit and has_ema and has_half:
                # dt > max(10 dt_ema, a tenth of the half period), the usual case of gap_limit()
                gap = dt <= 0 or (dt > 10.0 * ema and dt > 0.1 * half_period)
            else:
                if max_gap > 0:
                    limit = max_gap
                else:
                    limit = 10.0 * ema if has_ema else 0.0
                    if has_half and half_period != 0.0:
                        limit = max(limit, 0.1 * half_period)
                    limit = limit if limit > 0 else math.inf
                gap = dt > limit or dt <= 0
            if gap:  # restart(): keep level and noise
                sequence += 1
                restarts.append(i)
                state, has_open, has_cross, has_ext = 0, False, False, False
                has_zig = False
                turns.clear()
                has_prev = has_prev2 = False
            else:
                if not has_ema:
                    has_ema, ema = True, dt
                else:
                    clipped = 3 * ema
                    ema = ema + 0.05 * ((clipped if clipped < dt else dt) - ema)
                if has_prev2:  # noise: deviation of prev from the chord prev2 -> (t, x)
                    r = px - (p2x + (x - p2x) * (pt - p2t) / (t - p2t))
                    r = r if r > 0 else 0.0 - r  # abs(r), -0.0 included, without a call
                    if not has_noise:
                        has_noise, noise = True, r
                    else:
                        clipped = 10 * noise + 1e-12
                        noise = noise + noise_ema * ((clipped if clipped < r else r) - noise)
        if not has_noise:
            h = min_hysteresis
        else:
            h = hysteresis_per_noise * noise
            if min_hysteresis > h:
                h = min_hysteresis
        # --- zig-zag: turning points move the level -------------------------------------
        turned = False
        if z_dir != 0 and has_zig:
            along = (x - z_x) * z_dir  # (z_x - x) * z_dir is exactly -along
            if along >= 0:
                z_t, z_x = t, x
            elif along < -h:  # abs(x - z_x) > h: x is on the other side of z_x
                turned, turn = True, z_x
                z_dir, z_t, z_x = -z_dir, t, x
        elif not has_zig:
            has_zig, z_dir, z_t, z_x, z_min, z_max = True, 0, t, x, x, x
        else:
            z_min, z_max = min(z_min, x), max(z_max, x)
            if x - z_min > h:
                z_dir, z_t, z_x = 1, t, x
                turned, turn = True, z_min
            elif z_max - x > h:
                z_dir, z_t, z_x = -1, t, x
                turned, turn = True, z_max
        if turned:
            turns.append(turn)
            if len(turns) > 4:
                turns.pop(0)
            estimate = level_from_extremes(turns)
            if estimate is not None:
                if not has_level:
                    has_level, level = True, estimate
                elif len(turns) == 4:
                    level += level_ema * (estimate - level)
        # --- Schmitt trigger about the level, the extreme between crossings ----------------
        if has_level:
            dev = x - level
            beyond = dev * state  # abs(dev) where it is > 0; computed once, as often as update() writes it
            if state != 0 and has_prev:
                prev_dev = px - level
                if (prev_dev * state > 0) and (beyond <= 0):
                    tc = pt + (t - pt) * prev_dev / (prev_dev - dev) if prev_dev != dev else t
                    if not has_cross:
                        has_cross, cross_first = True, tc
                    cross_last = tc
                elif beyond > h:
                    has_cross = False
            if beyond < -h or (state == 0 and abs(dev) > h):
                if state != 0 and has_cross:
                    t_cross = 0.5 * (cross_first + cross_last)
                    if has_open and has_ext:  # _close
                        has_half, half_period = True, t_cross - t_open
                        if e_wait or e_tp == e_t:
                            te, xe = e_t, e_x
                        else:
                            te, xe = parabolic_vertex(e_tp, e_xp, e_t, e_x, e_tn, e_xn)
                        hc = HalfCycle(t_open, t_cross, te, xe - level, level, sequence)
                        half_cycles.append((i, hc))
                    has_open, t_open = True, t_cross
                state = 1 if dev > 0 else -1
                has_cross = False
                has_ext = False
                beyond = dev * state
            if has_ext and e_wait:
                e_wait = False
                e_tn, e_xn = t, x
            if state != 0 and beyond > 0 and (not has_ext or beyond > e_abs):
                tp, xp = (pt, px) if has_prev else (t, x)
                has_ext, e_abs, e_t, e_x, e_tp, e_xp, e_wait, e_tn, e_xn = True, beyond, t, x, tp, xp, True, t, x
        if with_levels:
            levels.append(level if has_level else None)
        has_prev2, p2t, p2x = has_prev, pt, px
        has_prev, pt, px = True, t, x

    detector.sequence = sequence
    detector.noise_abs = noise if has_noise else None
    detector.dt_ema = ema if has_ema else None
    detector.level = level if has_level else None
    detector.last_half_period = half_period if has_half else None
    detector._prev = (pt, px) if has_prev else None
    detector._prev2 = (p2t, p2x) if has_prev2 else None
    detector._zig = [z_dir, z_t, z_x, z_min, z_max] if has_zig else None
    detector.state = state
    detector._t_open = t_open if has_open else None
    detector._cross_first, detector._cross_last = (cross_first, cross_last) if has_cross else (None, None)
    detector._ext = [e_abs, e_t, e_x, e_tp, e_xp, e_wait, e_tn, e_xn] if has_ext else None
    return half_cycles, restarts, levels


def update_one(detector: CycleDetector, t: float, x: float) -> HalfCycle | None:
    """`detector.update(t, x)` by this module's loop: the HalfCycle that sample completed, or None.
    The live engine's samples take the code a replay's take, compiled where it was built."""
    half_cycles, _, _ = update_many(detector, [t], [x], with_levels=False)
    return half_cycles[0][1] if half_cycles else None

# The C types of cycles_batch.py's loop, read by Cython when setup.py compiles that module
# (its "augmenting .pxd"). The .py stays the one source: interpreted where nothing was compiled.
import cython

@cython.locals(
    i=cython.Py_ssize_t, n=cython.Py_ssize_t, sequence=cython.Py_ssize_t, state=cython.int, z_dir=cython.int,
    has_noise=cython.bint, has_ema=cython.bint, has_level=cython.bint, has_half=cython.bint,
    has_open=cython.bint, has_cross=cython.bint, has_zig=cython.bint, has_ext=cython.bint,
    has_prev=cython.bint, has_prev2=cython.bint, fast_limit=cython.bint, gap=cython.bint,
    turned=cython.bint, e_wait=cython.bint,
    max_gap=cython.double, noise=cython.double, ema=cython.double, level=cython.double,
    half_period=cython.double, t_open=cython.double, cross_first=cython.double, cross_last=cython.double,
    z_t=cython.double, z_x=cython.double, z_min=cython.double, z_max=cython.double,
    e_abs=cython.double, e_t=cython.double, e_x=cython.double, e_tp=cython.double, e_xp=cython.double,
    e_tn=cython.double, e_xn=cython.double, pt=cython.double, px=cython.double, p2t=cython.double,
    p2x=cython.double, t=cython.double, x=cython.double, dt=cython.double, limit=cython.double,
    clipped=cython.double, r=cython.double, h=cython.double, along=cython.double, turn=cython.double,
    dev=cython.double, beyond=cython.double, prev_dev=cython.double, tc=cython.double,
    t_cross=cython.double, te=cython.double, xe=cython.double, tp=cython.double, xp=cython.double,
    noise_ema=cython.double, level_ema=cython.double, min_hysteresis=cython.double,
    hysteresis_per_noise=cython.double,
)
cpdef tuple update_many(detector, list ts, list xs, bint with_levels=*)

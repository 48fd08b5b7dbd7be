"""One structural comparison for the tests that run the same data down two paths."""

import math
from dataclasses import fields, is_dataclass


def assert_same(got, want, where="result", rel_tol=1e-9):
    """Equal structure (dataclasses, dicts, sequences); floats within rel_tol relative (1e-12
    absolute near zero), everything else exactly."""
    if isinstance(want, float):
        assert isinstance(got, float) and math.isclose(got, want, rel_tol=rel_tol, abs_tol=1e-12), (
            f"{where}: {got!r} != {want!r}"
        )
    elif is_dataclass(want):
        for f in fields(want):
            assert_same(getattr(got, f.name), getattr(want, f.name), f"{where}.{f.name}", rel_tol)
    elif isinstance(want, dict):
        assert got.keys() == want.keys(), where
        for key in want:
            assert_same(got[key], want[key], f"{where}[{key!r}]", rel_tol)
    elif isinstance(want, (list, tuple)):
        assert len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            assert_same(g, w, f"{where}[{i}]", rel_tol)
    else:
        assert got == want, where

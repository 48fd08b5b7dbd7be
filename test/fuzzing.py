"""What the property-based tests share: the example budget, the floats that break code, and a
search for NaN and infinity inside a snapshot or event.

The example counts are moderate (the suite stays fast) and derandomized (CI is reproducible);
ROLL_MONITOR_FUZZ_SCALE=20 runs 20 times as many, randomized.
"""

import math
import os
from dataclasses import fields, is_dataclass

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

SCALE = float(os.environ.get("ROLL_MONITOR_FUZZ_SCALE", "1"))
WEIRD = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1e200, 1e-200, 0.0, -0.0, 5e-324]
any_float = st.one_of(st.sampled_from(WEIRD), st.floats(allow_nan=True, allow_infinity=True))


def examples(n):
    return settings(
        max_examples=max(1, int(n * SCALE)),
        deadline=None,
        derandomize=SCALE == 1,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture],
    )


def non_finite(value, where="snapshot"):
    """Paths to every NaN/inf float inside a snapshot or event (dataclasses, dicts, sequences)."""
    if isinstance(value, float):
        return [] if math.isfinite(value) else [where]
    if is_dataclass(value):
        return [p for f in fields(value) for p in non_finite(getattr(value, f.name), f"{where}.{f.name}")]
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in non_finite(v, f"{where}[{k!r}]")]
    if isinstance(value, (list, tuple)):
        return [p for i, v in enumerate(value) for p in non_finite(v, f"{where}[{i}]")]
    return []

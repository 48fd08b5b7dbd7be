"""Property-based tests (hypothesis) of the parameters: random values and params files are
rejected with a message naming the parameter, or applied exactly (all or none), by
`config.validate`, `RollMonitor.set_parameters` and `config.load_yaml`.
"""

import math

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from fuzzing import any_float, examples, non_finite
from roll_monitor.core import config as params
from roll_monitor.core.monitor import RollMonitor  # registers the risk/onset/advisory parameters

T_EPOCH = 1_700_000_000.0

NAMES = sorted(params.SPECS)
any_value = st.one_of(
    any_float,
    st.integers(),
    st.booleans(),
    st.text(max_size=12),
    st.none(),
    st.lists(st.integers(), max_size=3),
    st.sampled_from([0, 1, -1, 0.0, 1.0, 2.0, 5.0, 30.0, 100.0, 200.0, 1e6, "", "/imu/data"]),
)


def acceptable(spec, value) -> bool:
    """The parameter contract: the default's type (an int is fine for a float), finite, in range."""
    kind = type(spec.default)
    if isinstance(value, bool) != (kind is bool):
        return False
    if kind is float and isinstance(value, int):
        if abs(value) > 1e300:
            return False
        value = float(value)
    if not isinstance(value, kind):
        return False
    if kind in (int, float):
        return (
            math.isfinite(value)
            and (spec.minimum is None or value >= spec.minimum)
            and (spec.maximum is None or value <= spec.maximum)
        )
    return True


changes = st.dictionaries(
    st.one_of(st.sampled_from(NAMES), st.sampled_from(NAMES).map(lambda n: n + "x"), st.text(max_size=10)),
    any_value,
    min_size=1,
    max_size=4,
)


def expected_outcome(base, values):
    """(True, result) or (False, names that may be blamed)."""
    bad = [
        name for name, value in values.items() if name not in params.SPECS or not acceptable(params.SPECS[name], value)
    ]
    if bad:
        return False, bad
    result = {**base, **{k: float(v) if type(params.SPECS[k].default) is float else v for k, v in values.items()}}
    if result["limits.roll_alarm_deg"] < result["limits.roll_warn_deg"]:
        return False, ["limits.roll_alarm_deg"]
    return True, result


@examples(300)
@given(changes)
def test_validate_rejects_with_the_name_or_applies_exactly(values):
    ok, expected = expected_outcome(params.defaults(), values)
    if ok:
        result = params.validate(values)
        assert result == expected
        assert all(type(result[k]) is type(params.SPECS[k].default) for k in values)
    else:
        with pytest.raises(params.ParameterError) as error:
            params.validate(values)
        assert any(str(error.value).startswith(f"{name}:") for name in expected), (str(error.value), expected)


@pytest.fixture(scope="module")
def warmed_engine_calls():
    t = np.arange(2000) / 20.0
    roll = 0.08 * np.exp(-0.02 * t) * np.cos(2 * np.pi * t / 7.0)
    return [
        (T_EPOCH + ti, (math.sin(r / 2), 0.0, 0.0, math.cos(r / 2)))
        for ti, r in zip(t.tolist(), roll.tolist(), strict=True)
    ]


@examples(60)
@given(changes)
def test_set_parameters_all_or_none(warmed_engine_calls, values):
    engine = RollMonitor({"ship.beam_m": 16.0})
    for t, q in warmed_engine_calls[:1000]:
        engine.add_imu(t, q)
    before = dict(engine.parameters)
    ok, expected = expected_outcome(before, values)
    if ok:
        engine.set_parameters(values)
        assert engine.parameters == expected
    else:
        with pytest.raises(params.ParameterError) as error:
            engine.set_parameters(values)
        assert any(str(error.value).startswith(f"{name}:") for name in expected)
        assert engine.parameters == before
    for t, q in warmed_engine_calls[1000:]:  # the engine keeps working with what was applied
        engine.add_imu(t, q)
    assert non_finite(engine.snapshot()) == []


yaml_trees = st.recursive(
    any_value,
    lambda children: st.dictionaries(
        st.one_of(
            st.sampled_from(["ship", "beam_m", "estimation", "min_cycles", "limits", "roll_warn_deg", "waves"]),
            st.text(max_size=6),
            st.integers(-3, 3),
        ),
        children,
        max_size=4,
    ),
    max_leaves=12,
)


@examples(150)
@given(
    st.one_of(
        st.builds(lambda tree: {"roll_monitor": {"ros__parameters": tree}}, yaml_trees),
        st.builds(lambda tree: {"roll_monitor": tree}, yaml_trees),
        yaml_trees,
        st.text(max_size=80),
    )
)
def test_params_file_fuzz(tmp_path_factory, document):
    path = tmp_path_factory.mktemp("params") / "fuzz.yaml"
    text = document if isinstance(document, str) else yaml.safe_dump(document)
    path.write_text(text)
    try:
        result = params.load_yaml(path)
    except params.ParameterError as error:
        assert str(error).startswith(str(path)) and "\n" not in str(error).split(": ", 1)[0]
        return
    assert result.keys() == params.SPECS.keys()
    assert params.validate(result) == result  # whatever loads is valid


def test_huge_integer_for_a_float_parameter_is_rejected_with_a_reason():
    """An int beyond 1.8e308 cannot become a float: a reason, not an OverflowError."""
    with pytest.raises(params.ParameterError, match="ship.beam_m"):
        params.validate({"ship.beam_m": 10**400})

"""The /diagnostics statuses from the engine's levels, alerts and input ages
(`roll_monitor.ros.diagnostics`), without DDS: latched levels with their reasons, notices held for
node.event_hold_s, and an IMU clock ahead of the node clock."""

from roll_monitor.core.alerts import Alert, AlertKind, alerts_in
from roll_monitor.core.results import ERROR, OK, WARN, InputHealth
from roll_monitor.ros import diagnostics as ros_convert


def test_latched_levels_raise_their_status_with_the_reason():
    """snap.alert_levels drives the statuses; the latest alert of each kind says why (in the
    message and as alert_<kind> KeyValues), and a one-off input notice counts only for node.event_hold_s."""
    parts = {name: ros_convert.Part(name, OK, "fine", {}) for name in ("stability", "roll", "resonance", "inputs")}
    alerts = [
        Alert(1.0, AlertKind.LOW_GM, WARN, "GM 0.12 m below the minimum 0.15 m", {"gm_m": 0.12}),
        Alert(
            1.0,
            AlertKind.ENCOUNTER_CHECK,
            WARN,
            "encounter period from waves 9.0 s and from pitch 5.0 s disagree",
            {"encounter_period_waves_s": 9.0, "encounter_period_pitch_s": 5.0},
        ),
        Alert(2.0, AlertKind.INPUT, WARN, "gap of 3.000 s in the IMU samples", {}),
    ]
    assert [a.kind.latched for a in alerts] == [True, True, False]
    messages = {AlertKind.LOW_GM: alerts[0].message, AlertKind.ENCOUNTER_CHECK: alerts[1].message}
    levels = {
        AlertKind.LOW_GM: WARN,
        AlertKind.GM_LOSS: OK,
        AlertKind.ROLL_LIMIT: ERROR,
        AlertKind.SYNCHRONOUS_RISK: ERROR,
        AlertKind.PARAMETRIC_ONSET: OK,
        AlertKind.ENCOUNTER_CHECK: WARN,
    }
    ros_convert.apply_levels(parts, levels, messages)
    assert (parts["stability"].level, parts["stability"].message) == (WARN, "low_gm: " + alerts[0].message)
    assert alerts_in(parts["stability"].values) == {AlertKind.LOW_GM: ("WARN", alerts[0].message)}
    assert (parts["roll"].level, parts["roll"].message) == (ERROR, "roll_limit: ERROR")  # no message kept
    assert parts["resonance"].level == OK  # the risk kinds are resonance_part's own
    assert parts["inputs"].level == WARN and "disagree" in parts["inputs"].message
    assert alerts_in(parts["inputs"].values) == {AlertKind.ENCOUNTER_CHECK: ("WARN", alerts[1].message)}
    notices = {AlertKind.INPUT: (100.0, alerts[2])}
    held = ros_convert.Part("inputs", OK, "all inputs fresh", {})
    ros_convert.apply_notices(held, notices, now_s=160.0, hold_s=60.0)
    assert held.level == WARN and "gap of 3.000 s" in held.message
    assert alerts_in(held.values) == {AlertKind.INPUT: ("WARN", alerts[2].message)}
    gone = ros_convert.Part("inputs", OK, "all inputs fresh", {})
    ros_convert.apply_notices(gone, notices, now_s=160.5, hold_s=60.0)
    assert gone.level == OK


def test_an_imu_clock_far_ahead_of_the_node_clock_is_flagged():
    """The engine ages speed, heading and waves against the newest stamp it saw: IMU stamps 40 s
    ahead of the node clock (Float64 inputs carry node-clock times) make them stale at 30 s."""
    inputs = {name: ros_convert.InputState() for name in ("imu", "speed", "heading", "wave_period", "wave_direction")}
    inputs["imu"].last_rx_s = 99.9

    def part(lag_s):
        return ros_convert.inputs_part(
            InputHealth(samples=1),
            inputs,
            100.0,
            0.0,
            2.0,
            30.0,
            {},
            {"callback_errors": 0, "imu_queue_full": 0},
            lag_s,
        )

    assert part(-40.0).level == WARN and "40 s ahead" in part(-40.0).message
    assert part(-20.0).level == OK and part(+3600.0).level == OK  # an IMU clock behind harms nothing

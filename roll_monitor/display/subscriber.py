"""The display's ROS side: a node that listens to the roll monitor and feeds a BridgeState.

Subscribes to /diagnostics (the statuses "roll_monitor: <part>") and to the latched
/roll_monitor/risk and /roll_monitor/advisory (transient local: a display started late gets
the node's current risk and advice at once). It publishes nothing and calls no service: the
page cannot change the node. A message that cannot be read is counted and skipped.
"""

from __future__ import annotations

import threading
import time

from roll_monitor.display.state import PREFIX, BridgeState, status_from_msg

NODE_NAME = "roll_monitor"  # the monitor node's name (roll_monitor.core.config.NODE_NAME)
SPIN_PERIOD_S = 0.1  # the spinning thread looks at its stop flag this often


class Listener:
    """rclpy context, node and executor in a daemon thread; `close()` ends them."""

    def __init__(
        self, state: BridgeState, domain_id: int | None = None, monitor_name: str = NODE_NAME, clock=time.monotonic
    ):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        self.state, self.clock = state, clock
        self.context = Context()
        kwargs = {} if domain_id is None else {"domain_id": domain_id}
        rclpy.init(context=self.context, **kwargs)
        self.node = rclpy.create_node("roll_monitor_display", context=self.context)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        latched = QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
        )
        for topic in ("risk", "advisory"):
            self.node.create_subscription(DiagnosticStatus, f"/{monitor_name}/{topic}", self._on_latched, latched)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._spin, name="ros-listener", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        try:
            while not self._stopping.is_set():
                self.executor.spin_once(timeout_sec=SPIN_PERIOD_S)
        except ExternalShutdownException:
            pass

    def _on_diagnostics(self, msg) -> None:
        try:
            statuses = [status_from_msg(s) for s in msg.status if s.name.startswith(PREFIX)]
            if statuses:
                stamp_s = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                self.state.update(statuses, self.clock(), stamp_s)
        except Exception as error:  # noqa: BLE001 - a bad message must not stop the display
            self._rejected(error)

    def _on_latched(self, msg) -> None:
        try:
            status = status_from_msg(msg)
            if status.name in ("resonance", "advisory"):
                self.state.update([status], self.clock(), latched=True)
        except Exception as error:  # noqa: BLE001
            self._rejected(error)

    def _rejected(self, error: Exception) -> None:
        self.state.rejected += 1
        self.node.get_logger().warning(
            f"unreadable status: {type(error).__name__}: {error}", throttle_duration_sec=10.0
        )

    def publishers_of_diagnostics(self) -> int:
        return self.node.count_publishers("/diagnostics")

    def close(self) -> None:
        """End the spinning thread first, then executor, node and context from this thread:
        shutting the executor down under a thread still in its wait can hang the interpreter."""
        import rclpy

        self._stopping.set()
        self._thread.join()  # at most SPIN_PERIOD_S and the callback under way
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

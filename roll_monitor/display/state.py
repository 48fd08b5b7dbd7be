"""What the bridge page shows, from the node's statuses: pure (no ROS, no clock of its own).

`BridgeState` keeps the latest status of each part with its receipt time (the caller's
monotonic clock) and the roll of the last TREND_S of status stamps; `view(now_s)` turns them
into the page's JSON: levels, fixed-decimal texts (roll_monitor.display.fields), warnings in
words, input ages, the trend. A status older than `stale_after_s` is shown STALE, whatever it
said: the page never presents an old OK as current.
"""

from __future__ import annotations

import math
import re
import threading
from collections import deque
from dataclasses import dataclass

from roll_monitor.display.fields import FIELDS, INPUT_AGES, PARTS

LEVEL_NAMES = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
TREND_S = 15 * 60.0  # roll trend window, s of status time
TREND_STEP_S = 1.0  # at most one trend point per second of status time
PREFIX = "roll_monitor: "
EVENT = re.compile(r"^([a-z][a-z0-9_]*): ")  # an engine event in a status message ("roll_limit: ...")
SOURCE_WORDS = {
    "decay": "roll decay",
    "seaway": "seaway (frequency response)",
    "random_decrement": "random decrement",
    "prior": "prior (ship.gm_reference_m)",
    "none": "none",
    "waves": "waves",
    "pitch": "pitch",
}


@dataclass(frozen=True)
class Status:
    """One DiagnosticStatus as plain data (name without the prefix, level 0..3, text values)."""

    name: str
    level: int
    message: str
    values: dict


def status_from_msg(msg) -> Status:
    """diagnostic_msgs/DiagnosticStatus -> Status (rclpy gives the level as a byte)."""
    level = msg.level[0] if isinstance(msg.level, bytes) else int(msg.level)
    return Status(msg.name.removeprefix(PREFIX), level, msg.message, {kv.key: kv.value for kv in msg.values})


def number(text) -> float | None:
    """A KeyValue's number; None for "n/a", text or NaN ("inf" stays inf: Te riding the waves)."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return None if math.isnan(value) else value


def shown(text, decimals: int | None) -> str:
    """The page text of a value: fixed decimals, "∞", or "n/a"."""
    if decimals is None:
        return "n/a" if text in (None, "", "n/a") else str(text)
    value = number(text)
    if value is None:
        return "n/a"
    if math.isinf(value):
        return "∞" if value > 0 else "-∞"
    text = f"{value:.{decimals}f}"
    return text.lstrip("-") if float(text) == 0.0 else text  # no "-0.0" on the screen


class BridgeState:
    """Latest statuses, thread-safe: the ROS thread updates, the HTTP threads read."""

    def __init__(self, stale_after_s: float = 5.0, source: str = "live"):
        self.stale_after_s = stale_after_s
        self.source = source
        self._lock = threading.Lock()
        self._latest: dict[str, tuple] = {}  # part -> (status, received_s, latched)
        self._stamp_s: float | None = None  # header stamp of the latest array
        self._trend: deque = deque()  # (stamp_s, roll_deg, amplitude_deg)
        self.version = 0  # bumped on every update
        self.rejected = 0  # updates that could not be read

    def update(
        self, statuses: list[Status], received_s: float, stamp_s: float | None = None, latched: bool = False
    ) -> None:
        """A /diagnostics array (stamp_s: its header stamp; not finite: ignored) or a latched status.

        A latched status (~/risk, ~/advisory) is for a display that starts late: it stands in
        for its part only while /diagnostics has not brought that part fresh (within
        stale_after_s), so a late latched copy never overwrites a newer status."""
        if stamp_s is not None and not math.isfinite(stamp_s):
            stamp_s = None
        with self._lock:
            for status in statuses:
                if status.name not in PARTS:
                    continue
                held = self._latest.get(status.name)
                if latched and held is not None and not held[2] and received_s - held[1] <= self.stale_after_s:
                    continue
                self._latest[status.name] = (status, received_s, latched)
            if stamp_s is not None:
                if self._stamp_s is not None and stamp_s < self._stamp_s:
                    self._trend.clear()  # time went back: another voyage or a restarted replay
                self._stamp_s = stamp_s
                roll = next((s for s in statuses if s.name == "roll"), None)
                if roll is not None:
                    self._add_trend(stamp_s, roll.values)
            self.version += 1

    def _add_trend(self, stamp_s: float, values: dict) -> None:
        if self._trend and stamp_s - self._trend[-1][0] < TREND_STEP_S:
            return
        self._trend.append(
            (stamp_s, number(values.get(FIELDS["roll_deg"].key)), number(values.get(FIELDS["roll_amplitude_deg"].key)))
        )
        while self._trend and stamp_s - self._trend[0][0] > TREND_S:
            self._trend.popleft()

    def view(self, now_s: float) -> dict:
        """The page's JSON at monotonic time now_s."""
        with self._lock:
            latest, stamp_s, trend = dict(self._latest), self._stamp_s, list(self._trend)
        levels, values = {}, {}
        for part in PARTS:
            levels[part] = self._level(latest.get(part), now_s)
            if part in latest:
                values[part] = latest[part][0].values
        fields = {name: shown(values.get(f.part, {}).get(f.key), f.decimals) for name, f in FIELDS.items()}
        received = [entry[1] for entry in latest.values()]
        age_s = now_s - max(received) if received else None
        return {
            "source": self.source,
            "stamp_s": stamp_s,
            "age_s": age_s,
            "stale": age_s is None or age_s > self.stale_after_s,
            "levels": levels,
            "fields": fields,
            "sources": {
                "t0": SOURCE_WORDS.get(fields["t0_source"], fields["t0_source"]),
                "te": SOURCE_WORDS.get(fields["te_source"], fields["te_source"]),
            },
            "why": self._why(latest, fields),
            "warnings": warnings(levels),
            "inputs": self._inputs(fields, values.get("inputs", {}), levels["inputs"]["level"] == "STALE"),
            "trend": _trend_json(trend, stamp_s),
        }

    def _level(self, entry, now_s: float) -> dict:
        if entry is None:
            return {"level": "STALE", "message": "no status from the node yet"}
        status, received_s, _ = entry
        age = now_s - received_s
        if age > self.stale_after_s:
            return {
                "level": "STALE",
                "message": f"no status from the node for {age:.0f} s "
                f"(it last said {LEVEL_NAMES.get(status.level, '?')}: {status.message})",
            }
        return {"level": LEVEL_NAMES.get(status.level, "STALE"), "message": status.message}

    @staticmethod
    def _why(latest: dict, fields: dict) -> dict:
        """Why T0 or GM is missing: the stability status says it in words."""
        if "stability" not in latest:
            message = "no status from the node yet"
            return {"t0": message if fields["t0_s"] == "n/a" else "", "gm": message if fields["gm_m"] == "n/a" else ""}
        status = latest["stability"][0]
        reason = status.values.get("no_estimate_reason")
        no_gm = status.values.get("no_gm_reason")
        return {
            "t0": (reason if reason not in (None, "n/a") else status.message) if fields["t0_s"] == "n/a" else "",
            "gm": (no_gm if no_gm not in (None, "n/a") else status.message) if fields["gm_m"] == "n/a" else "",
        }

    @staticmethod
    def _inputs(fields: dict, raw: dict, node_stale: bool) -> list[dict]:
        rows = []
        for name, (field, limit) in INPUT_AGES.items():
            age = number(raw.get(FIELDS[field].key))
            rows.append(
                {
                    "name": name,
                    "age": fields[field],
                    "state": "none" if age is None else ("STALE" if node_stale or age >= limit else "OK"),
                }
            )
        return rows


def warnings(levels: dict) -> list[dict]:
    """Each reason of each status above OK on its own line: worst level first; within a level
    the statuses' headlines, then their events ("kind: text", the kind in words), then their
    notes (so the fifth line of one status never hides the headline of another)."""
    lines = []
    for order, part in enumerate(PARTS):
        level, message = levels[part]["level"], levels[part]["message"]
        if level == "OK":
            continue
        head, *rest = message.split("; ")
        for text in (head, *rest):
            match = EVENT.match(text)
            kind = 0 if text is head else (1 if match else 2)
            if match:
                text = match.group(1).replace("_", " ") + text[match.end(1) :]
            lines.append((-_rank(level), kind, order, {"part": part, "level": level, "message": text}))
    return [line for *_, line in sorted(lines, key=lambda line: line[:3])]


def _rank(level: str) -> int:
    return {"OK": 0, "WARN": 1, "STALE": 2, "ERROR": 3}.get(level, 2)


def _trend_json(trend: list, stamp_s: float | None) -> dict:
    """Trend points as seconds before the latest stamp (negative), roll and amplitude in deg."""
    if stamp_s is None:
        return {"window_s": TREND_S, "t": [], "roll": [], "amplitude": []}
    return {
        "window_s": TREND_S,
        "t": [round(t - stamp_s, 2) for t, _, _ in trend],
        "roll": [_finite(r) for _, r, _ in trend],
        "amplitude": [_finite(a) for _, _, a in trend],
    }


def _finite(value):
    return None if value is None or not math.isfinite(value) else round(value, 3)

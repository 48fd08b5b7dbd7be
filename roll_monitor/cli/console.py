"""The demo's console view (pure: plain statuses in, text lines out): one line per change of a
status level or per new alert, and the key numbers every HEARTBEAT_S of voyage time."""

from __future__ import annotations

from dataclasses import dataclass, field

from roll_monitor.core.alerts import alerts_in
from roll_monitor.core.results import ERROR, LEVEL_NAMES as LEVELS, WARN

HEARTBEAT_S = 60.0  # voyage seconds between two lines of the key numbers when nothing changes


@dataclass(frozen=True)
class Status:
    """One DiagnosticStatus as plain data: name without the "roll_monitor: " prefix,
    level 0..3, message, KeyValues as text."""

    name: str
    level: int
    message: str
    values: dict


def events_in(status: Status) -> list[str]:
    """The alerts a status names in its KeyValues (core.alerts.alert_values), as "kind: message"."""
    return [f"{kind.value}: {message}" for kind, (_, message) in alerts_in(status.values).items()]


def _number(values: dict, key: str) -> float | None:
    try:
        return float(values[key])
    except (KeyError, ValueError):
        return None  # absent or "n/a"


def key_numbers(latest: dict[str, Status]) -> str:
    """T0, GM, Te, Te/T0, roll amplitude and the advice, from the latest status of each part.

    Te/T0 near 0.5 is the principal parametric zone, near 1 synchronous roll and the second
    parametric zone (MSC.1/Circ.1228 §4.2.3; docs/method.md)."""

    def value(part, key):
        return _number(latest[part].values, key) if part in latest else None

    def shown(label, number, unit="", digits=2):
        return f"{label} n/a" if number is None else f"{label} {number:.{digits}f}{unit}"

    t0, te = value("stability", "natural_period_s"), value("resonance", "encounter_period_s")
    source = latest["stability"].values.get("period_source") if "stability" in latest else None
    ratio = te / t0 if te is not None and t0 else None
    gm, gm_std = value("stability", "gm_m"), value("stability", "gm_std_m")
    gm_field = shown("GM", gm, " m") if gm is None or gm_std is None else f"GM {gm:.2f} ± {gm_std:.2f} m"
    if gm is not None and latest["stability"].values.get("gm_basis") == "calibrated_reference":
        gm_field += " (calibrated reference)"
    fields = [
        shown("T0", t0, " s") + (f" ({source})" if source else ""),
        gm_field,
        shown("Te", te, " s"),
        shown("Te/T0", ratio),
        shown("roll", value("roll", "roll_amplitude_deg"), " deg", 1),
    ]
    return "  ".join(fields) + "  advice: " + advice(latest.get("advisory"))


def advice(status: Status | None) -> str:
    if status is None or "recommended_heading_deg" not in status.values:
        return "n/a" if status is None or "current_heading_deg" not in status.values else "none within the limits"
    v = status.values
    heading, speed = _number(v, "recommended_heading_deg"), _number(v, "recommended_speed_kn")
    if (heading, speed) == (_number(v, "current_heading_deg"), _number(v, "current_speed_kn")):
        return "hold heading and speed"
    if heading is None or speed is None:
        return "n/a"
    return f"heading {heading:03.0f} deg at {speed:.1f} kn"


def format_line(t_s: float, status: Status, detail: str | None = None) -> str:
    """`t= 81.0 s  ERROR  resonance  <message>` (voyage time: seconds from the bag's start)."""
    return f"t={t_s:7.1f} s  {LEVELS.get(status.level, '?'):5s}  {status.name:10s} {detail or status.message}"


@dataclass
class ConsoleView:
    """Turns the 1 Hz stream of statuses into the lines worth a reader's attention: a status
    whose level changed, a new alert (an `alert_<kind>` KeyValue), T0 or the advice changing
    its source or value; and, when nothing happened for HEARTBEAT_S of voyage, the key numbers."""

    heartbeat_s: float = HEARTBEAT_S
    latest: dict = field(default_factory=dict)  # name -> Status
    seen_events: set = field(default_factory=set)  # (name, event text)
    warnings: list = field(default_factory=list)  # (t_s, Status, detail) of each WARN/ERROR line
    _last_line_t: float | None = None

    def update(self, t_s: float, statuses: list[Status]) -> list[str]:
        lines = []
        for status in statuses:
            before = self.latest.get(status.name)
            self.latest[status.name] = status
            news = [e for e in events_in(status) if (status.name, e) not in self.seen_events]
            self.seen_events.update((status.name, e) for e in news)
            changed = before is None or before.level != status.level or self._notable(before, status)
            if not (changed or news):
                continue
            detail = "; ".join(news) if news and not changed else None
            lines.append(format_line(t_s, status, detail))
            if status.level in (WARN, ERROR):
                self.warnings.append((t_s, status, detail))
        if lines or self._last_line_t is None or t_s - self._last_line_t >= self.heartbeat_s:
            if not lines:
                lines.append(f"t={t_s:7.1f} s  {'':5s}  {'':10s} (no change)")
            lines.append(" " * 11 + key_numbers(self.latest))
            self._last_line_t = t_s
        return lines

    @staticmethod
    def _notable(before: Status, now: Status) -> bool:
        if now.name == "stability":
            return before.values.get("period_source") != now.values.get("period_source")
        if now.name == "advisory":
            return advice(before) != advice(now)
        return False

    def summary(self) -> list[str]:
        """What was warned and when, then the final estimates."""
        lines = ["Summary (t = seconds from the start of the bag):"]
        if not self.warnings:
            lines.append("  no warnings")
        for t_s, status, detail in self.warnings:
            lines.append("  " + format_line(t_s, status, detail))
        lines.append("  final: " + key_numbers(self.latest))
        if "stability" in self.latest:
            lines.append(f"  stability: {self.latest['stability'].message}")
        return lines

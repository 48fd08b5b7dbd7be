"""Speed/heading advice: the smallest change that leaves every resonance band, and what-if checks.

For the current state (T0, D, speed, heading, wave period and direction) every (heading, speed)
cell of a grid is assessed with `resonance.assess`, its bands widened by `advisory.margin`, and
with the surf-riding zone of MSC.1/Circ.1228 §4.2.1 (its speed limit lowered by the same
margin, as a fraction)::

    surf-riding / broaching-to danger when 135 deg < alpha < 225 deg and
    V [kn] > 1.8 sqrt(L [m]) / cos(180 deg - alpha)

(alpha = Circ.1228 angle of encounter, 0 = head seas; L = length between perpendiculars).
The recommendation is the safe cell of least cost

    cost = |d heading| / advisory.heading_cost_deg + |d speed| / advisory.speed_cost_kn

so a 10 deg alteration counts as much as 2 kn by default. A course change sweeps the ship
through the headings in between (ONE Apus, 2020: the turn itself started parametric roll), so
each option also reports the worst level met on the way (`path_level`), at the new speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from roll_monitor.core.config import AdvisoryConfig, ResonanceConfig, ShipConfig
from roll_monitor.core.risk.encounter import KNOT, circ1228_alpha_deg, encounter, mu_from_compass
from roll_monitor.core.risk.resonance import assess
from roll_monitor.core.results import ERROR, OK


@dataclass(frozen=True)
class Settings:
    """What the advisory is configured with: its own grid and costs, the resonance bands it
    keeps clear of, the ship (length for surf-riding and λ/L, service speed)."""

    advisory: AdvisoryConfig = AdvisoryConfig()
    resonance: ResonanceConfig = ResonanceConfig()
    ship: ShipConfig = ShipConfig()


@dataclass(frozen=True)
class State:
    """What the advisory needs; SI except compass angles (deg true)."""

    natural_period_s: float
    speed_m_s: float
    heading_deg: float
    wave_period_s: float
    waves_from_deg: float
    damping: float | None = None
    natural_period_source: str = "decay"


@dataclass(frozen=True)
class Option:
    """One heading and speed, assessed."""

    heading_deg: float
    speed_kn: float
    encounter_period_s: float  # inf when riding with the waves
    synchronous_level: int
    parametric_level: int
    surf_riding: bool
    safe: bool  # no band (with margin) and no surf-riding danger
    cost: float
    path_level: int  # worst level met while turning to this heading at this speed

    @property
    def level(self) -> int:
        return max(self.synchronous_level, self.parametric_level, ERROR if self.surf_riding else OK)


@dataclass(frozen=True)
class Advice:
    current: Option
    recommendation: Option | None  # None: no safe cell in the grid (or already safe: == current)
    proposal: Option | None
    notes: tuple[str, ...]


def surf_riding(speed_kn: float, mu_rad: float, length_m: float, factor: float, margin: float = 0.0) -> bool:
    """MSC.1/Circ.1228 §4.2.1: 135 < alpha < 225 deg and V > factor sqrt(L) / cos(180 - alpha);
    with `margin`, V above (1 - margin) times that limit already counts."""
    alpha = circ1228_alpha_deg(mu_rad)
    if length_m <= 0.0 or not 135.0 < alpha < 225.0:
        return False
    limit = factor * math.sqrt(length_m) / math.cos(math.radians(180.0 - alpha))
    return speed_kn > (1.0 - margin) * limit


def assess_cell(state: State, heading_deg: float, speed_kn: float, settings: Settings, margin: float = 0.0):
    """(Encounter, RiskAssessment, surf_riding) at one heading (deg true) and speed (kn)."""
    mu = mu_from_compass(heading_deg, state.waves_from_deg)
    enc = encounter(state.wave_period_s, speed_kn * KNOT, mu)
    risk = assess(
        state.natural_period_s,
        enc.period_s,
        settings.resonance,
        ship_length_m=settings.ship.length_m,
        damping=state.damping,
        mu_rad=mu,
        wavelength_m=enc.wavelength_m,
        natural_period_source=state.natural_period_source,
        margin=margin,
    )
    surf = surf_riding(speed_kn, mu, settings.ship.length_m, settings.advisory.surf_riding_factor, margin)
    return enc, risk, surf


def cell_level(state: State, heading_deg: float, speed_kn: float, settings: Settings, margin: float = 0.0) -> int:
    """Worst of synchronous, parametric and surf-riding levels at one heading and speed."""
    _, risk, surf = assess_cell(state, heading_deg, speed_kn, settings, margin)
    return max(risk.level, ERROR if surf else OK)


def _turn(start_deg: float, end_deg: float, step_deg: float) -> list[float]:
    delta = (end_deg - start_deg + 180.0) % 360.0 - 180.0
    steps = max(1, int(math.ceil(abs(delta) / step_deg)))
    return [(start_deg + delta * k / steps) % 360.0 for k in range(1, steps + 1)]  # after the start


def evaluate(state: State, heading_deg: float, speed_kn: float, settings: Settings) -> Option:
    """Assess one heading and speed (what-if): levels without margin, safety with margin, the turn."""
    enc, risk, surf = assess_cell(state, heading_deg, speed_kn, settings, 0.0)
    _, risk_margin, surf_margin = assess_cell(state, heading_deg, speed_kn, settings, settings.advisory.margin)
    d_heading = abs((heading_deg - state.heading_deg + 180.0) % 360.0 - 180.0)
    d_speed = abs(speed_kn - state.speed_m_s / KNOT)
    cost = d_heading / settings.advisory.heading_cost_deg + d_speed / settings.advisory.speed_cost_kn
    path = max(
        cell_level(state, h, speed_kn, settings)
        for h in _turn(state.heading_deg, heading_deg, settings.advisory.heading_step_deg)
    )
    return Option(
        heading_deg % 360.0,
        speed_kn,
        enc.period_s,
        risk.synchronous_level,
        risk.parametric_level,
        surf,
        risk_margin.level == OK and not surf_margin,
        cost,
        path,
    )


def advise(state: State, settings: Settings, proposal: tuple[float, float] | None = None) -> Advice:
    """Current risk, the least-cost safe (heading, speed), and the verdict on a proposed one."""
    current = evaluate(state, state.heading_deg, state.speed_m_s / KNOT, settings)
    notes = []
    if state.natural_period_source == "prior":
        notes.append("T0 is a prior from the loading-computer GM, not measured")
    if state.natural_period_s > 2.5 * state.wave_period_s:
        notes.append("low-GM ship (T0 >> wave period): linear theory under-predicts roll; keep extra margin")
    recommendation = current if current.safe else _search(state, settings)
    if recommendation is None:
        notes.append("no heading/speed within the search limits leaves every band")
    elif recommendation is not current and recommendation.path_level > OK:
        notes.append("the turn to the recommended heading crosses a risk band: reduce speed first or turn quickly")
    chosen = None
    if proposal is not None:
        chosen = evaluate(state, proposal[0], proposal[1], settings)
    return Advice(current, recommendation, chosen, tuple(notes))


def _search(state: State, settings: Settings) -> Option | None:
    step_h, step_v = settings.advisory.heading_step_deg, settings.advisory.speed_step_kn
    n_h = int(settings.advisory.max_heading_change_deg // step_h)
    v_now = state.speed_m_s / KNOT
    v_min, v_max = settings.advisory.min_speed_kn, settings.ship.max_speed_kn
    steps = {v_now} | {v_now + k * step_v for k in range(-int(v_now / step_v), int(v_max / step_v) + 1)}
    speeds = sorted(v for v in steps if v == v_now or v_min - 1e-9 <= v <= v_max + 1e-9)
    cells = []
    for k in range(-n_h, n_h + 1):
        d_heading = abs(k) * step_h
        for v in speeds:
            cost = d_heading / settings.advisory.heading_cost_deg + abs(v - v_now) / settings.advisory.speed_cost_kn
            cells.append((cost, abs(k), v, (state.heading_deg + k * step_h) % 360.0))
    for _cost, _, v, heading in sorted(cells):
        if cell_level(state, heading, v, settings, settings.advisory.margin) == OK:
            return evaluate(state, heading, v, settings)
    return None

"""Where the encounter period comes from: the wave input (topics first, else the waves.*
parameters) with speed and heading (the heading topic, else the IMU yaw), else pitch.

Te from waves: `encounter.encounter(Tw, V, μ)` (deep-water dispersion, ITTC μ); Te from pitch:
`PitchEncounter`. The two are compared (`encounter.encounter_periods_disagree`) when both exist.
"""

from __future__ import annotations

import math

from roll_monitor.core.config import InputsConfig, WavesConfig
from roll_monitor.core.estimation.pitch import PitchEncounter
from roll_monitor.core.inputs import InputGate
from roll_monitor.core.risk import encounter


class EncounterSource:
    """Reads the engine's inputs (`InputGate`, fresh values only) and the pitch Te."""

    def __init__(self, inputs: InputGate, pitch: PitchEncounter, waves: WavesConfig, freshness: InputsConfig):
        self.inputs, self.pitch = inputs, pitch
        self.configure(waves, freshness)
        self.yaw_rad: float | None = None  # the latest IMU yaw (ENU), the heading when no topic gives one

    def configure(self, waves: WavesConfig, freshness: InputsConfig) -> None:
        self.waves_config, self.timeout_s = waves, freshness.timeout_s

    def value(self, name: str) -> float | None:
        return self.inputs.value(name, self.timeout_s)

    def waves(self):
        """(wave period s, waves-from deg true): topics first, else the waves.* parameters."""
        config = self.waves_config
        period = self.value("wave_period")
        period = period if period is not None else (config.period_s or None)
        wave_from = self.value("wave_from")
        if wave_from is not None:
            return period, math.degrees(wave_from)
        return period, config.from_deg if period is not None and config.period_s > 0 else None

    def heading_deg(self) -> float | None:
        """Compass heading (deg true): the heading topic, else the IMU yaw (compass = 90° − ENU yaw)."""
        heading = self.value("heading")
        if heading is not None:
            return math.degrees(heading)
        return None if self.yaw_rad is None else (90.0 - math.degrees(self.yaw_rad)) % 360.0

    def from_waves(self):
        """(Te from speed, heading and waves or None, μ or None)."""
        period, waves_from = self.waves()
        heading = self.heading_deg()
        mu = None if heading is None or waves_from is None else encounter.mu_from_compass(heading, waves_from)
        speed = self.value("speed")
        if period is not None and mu is not None and speed is not None:
            return encounter.encounter(period, speed, mu).period_s, mu
        return None, mu

    def encounter(self, from_waves=None):
        """(Te, source, μ): from speed, heading and waves when all are known, else from pitch
        (`from_waves`: what `from_waves()` gives now, if the caller has it already)."""
        te, mu = from_waves or self.from_waves()
        if te is not None:
            return te, "waves", mu
        if self.pitch.period_s is not None:
            return self.pitch.period_s, "pitch", mu
        return None, "none", mu

    def wave_periods_from_pitch(self) -> tuple[float, ...]:
        """The wave period without a wave sensor: every Tw consistent with the Te measured from
        pitch at the current speed and encounter angle (`encounter.wave_periods_from_encounter`;
        up to three in following seas). Needs the direction the waves come from on its topic."""
        te_pitch = self.pitch.period_s
        speed, heading, wave_from = self.value("speed"), self.heading_deg(), self.value("wave_from")
        if te_pitch is None or speed is None or heading is None or wave_from is None:
            return ()
        mu = encounter.mu_from_compass(heading, math.degrees(wave_from))
        return tuple(encounter.wave_periods_from_encounter(te_pitch, speed, mu))

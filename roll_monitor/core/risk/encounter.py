"""Wave encounter: frequency, period, wave length, and the inverse (wave period from Te).

Deep water (Taylan 2010, Roll Motion of Ships, "Encounter period of ship and waves")::

    omega   = 2 pi / Tw,  omega^2 = g k,  lambda = g Tw^2 / (2 pi),  c = g Tw / (2 pi)
    omega_e = omega - (omega^2 V / g) cos(mu)           Te = 2 pi / |omega_e|

mu is the angle between the ship's heading and the direction the waves travel
(the ITTC convention): 0 = following, 90 deg = beam, 180 deg = head seas. From compass
values (both deg true: ship heading psi, waves coming FROM beta)::

    mu = (beta + 180 deg - psi) mod 360 deg

MSC.1/Circ.1228 (table of symbols) uses the angle of encounter alpha with alpha = 0 in
head seas and alpha = 90 deg for a sea from starboard: alpha = (beta - psi) mod 360 deg
= (mu + 180 deg) mod 360 deg (`circ1228_alpha_deg`, `mu_from_circ1228`).

In following seas omega_e <= 0 once V cos(mu) >= c (the waves' phase speed): the ship
overtakes the waves (`overtaking`); at omega_e = 0 she rides with them and Te is infinite
(`math.inf`, never a division by zero).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

STANDARD_GRAVITY = 9.80665  # m/s^2 (CGPM 1901). Taylan's (2010) worked examples use 9.81 (0.03 % apart).
KNOT = 1852.0 / 3600.0  # m/s


@dataclass(frozen=True)
class Encounter:
    """Encounter of regular deep-water waves; SI units. `period_s` is inf when omega_e == 0."""

    wave_period_s: float
    wavelength_m: float
    wave_speed_m_s: float
    omega_e_rad_s: float  # signed: negative when the ship overtakes the waves
    period_s: float  # Te = 2 pi / |omega_e|
    overtaking: bool  # omega_e <= 0: following seas, ship faster than the waves' projected speed


def mu_from_compass(heading_deg: float, waves_from_deg: float) -> float:
    """mu (rad, ITTC convention, 0 following .. pi head) from ship heading and waves-from, deg true."""
    return math.radians((waves_from_deg + 180.0 - heading_deg) % 360.0)


def circ1228_alpha_deg(mu_rad: float) -> float:
    """MSC.1/Circ.1228 angle of encounter alpha (0 head, 90 sea from starboard, 180 following), deg."""
    return (math.degrees(mu_rad) + 180.0) % 360.0


def mu_from_circ1228(alpha_deg: float) -> float:
    """Inverse of `circ1228_alpha_deg`: ITTC-convention mu (rad) from Circ.1228 alpha (deg)."""
    return math.radians((alpha_deg + 180.0) % 360.0)


def wavelength(wave_period_s: float, g: float = STANDARD_GRAVITY) -> float:
    """Deep-water wave length lambda = g Tw^2 / (2 pi), m."""
    return g * wave_period_s**2 / (2.0 * math.pi)


def encounter(wave_period_s: float, speed_m_s: float, mu_rad: float, g: float = STANDARD_GRAVITY) -> Encounter:
    """Encounter frequency and period for waves of period Tw met at speed V and angle mu.

    Raises ValueError for a wave period that is not a positive finite number (callers check inputs)."""
    if not (math.isfinite(wave_period_s) and wave_period_s > 0.0):
        raise ValueError(f"wave period must be positive and finite, got {wave_period_s!r}")
    omega = 2.0 * math.pi / wave_period_s
    omega_e = omega - omega**2 * speed_m_s * math.cos(mu_rad) / g
    if abs(omega_e) <= 1e-12 * omega:
        omega_e = 0.0
    period = math.inf if omega_e == 0.0 else 2.0 * math.pi / abs(omega_e)
    return Encounter(
        wave_period_s=wave_period_s,
        wavelength_m=wavelength(wave_period_s, g),
        wave_speed_m_s=g * wave_period_s / (2.0 * math.pi),
        omega_e_rad_s=omega_e,
        period_s=period,
        overtaking=omega_e <= 0.0,
    )


def wave_periods_from_encounter(
    encounter_period_s: float, speed_m_s: float, mu_rad: float, g: float = STANDARD_GRAVITY
) -> list[float]:
    """All wave periods Tw that a measured Te is consistent with at speed V and angle mu.

    Solves |omega - a omega^2| = omega_e exactly, a = V cos(mu) / g, omega_e = 2 pi / Te::

        a omega^2 - omega + omega_e = 0   (ship slower than the waves, omega_e > 0)
        a omega^2 - omega - omega_e = 0   (ship overtaking the waves, omega_e < 0)

    Head and beam seas (a <= 0): exactly one root. Following seas (a > 0): two roots of the
    first equation when 1 - 4 a omega_e >= 0 (one double root at equality) plus one of the
    second: up to three. Returned sorted ascending, seconds; [] for a Te that is not a positive
    finite number.
    """
    if not (math.isfinite(encounter_period_s) and encounter_period_s > 0.0):
        return []
    omega_e = 2.0 * math.pi / encounter_period_s
    a = speed_m_s * math.cos(mu_rad) / g
    if abs(a) * omega_e < 1e-12:
        return [encounter_period_s]
    omegas = []
    for sign in (+1.0, -1.0):  # omega - a omega^2 = sign * omega_e
        disc = 1.0 - 4.0 * a * sign * omega_e
        if disc < 0.0:
            continue
        root = math.sqrt(disc)
        for candidate in {(1.0 + root) / (2.0 * a), (1.0 - root) / (2.0 * a)}:
            if candidate > 0.0:
                omegas.append(candidate)
    return sorted(2.0 * math.pi / omega for omega in omegas)


def encounter_periods_disagree(te_waves_s: float, te_pitch_s: float, tolerance: float) -> bool:
    """True when Te from the wave input and Te from pitch differ by more than `tolerance`
    (relative to their mean, |a - b| / ((a + b) / 2) > tolerance). Infinite Te from waves
    disagrees with any finite pitch period."""
    if math.isinf(te_waves_s) or math.isinf(te_pitch_s):
        return math.isinf(te_waves_s) != math.isinf(te_pitch_s)
    return abs(te_waves_s - te_pitch_s) > tolerance * 0.5 * (te_waves_s + te_pitch_s)

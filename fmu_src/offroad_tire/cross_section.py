"""Tire cross-section under vertical and lateral deflection: the Rotta model used by Karafiath (seed 004).

The undeformed section is a circle of diameter B (the tire width) cut by the rim flange at the section height
H above the ground. Deflected by f, the section has a flat of width b on the ground and two circular sidewalls of
radii r_1, r_2 that leave the flange at the departure angles gamma_1, gamma_2; the carcass length is conserved.
A lateral deflection f_s (the contact patch moved sideways against the rim, f_s = C_l F_y, ref. 9.2) makes the
section asymmetric. Equations: ref. 9.3, seed 004 eqs. (1)-(4), with the readings of decision D15:
- the flange width is the chord of the circle at height H, B_F = 2 sqrt(H (B - H)) (the printed sqrt(4HB - H^2)
  is not a chord of that circle);
- the lateral term of eq. (1) carries the side sign delta of eq. (4) (delta = -1 on side 1, +1 on side 2);
- eq. (3) uses the natural logarithm (checked against eq. 2 in tests/test_cross_section.py); here eq. (2) is
  solved exactly instead.
Written for any aspect ratio: the printed pi - arcsin(psi) is the half-perimeter angle phi_0 below the flange,
which equals arccos(1 - 2H/B) and also covers sections lower than half their width.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Section:
    """Deflected cross-section (SI units; side 1 is the right-hand side, y < 0, side 2 the left)."""

    flange_width: float  # B_F (m)
    flat_width: float  # b: width of the flat on the ground (m)
    sidewall_radius: tuple[float, float]  # r_1, r_2 (m)
    departure_angle: tuple[float, float]  # gamma_1, gamma_2 (rad)


def _shape(gamma: float) -> float:
    """Seed 004 eq. (2): kappa(gamma) = (1 + cos gamma) / (pi - gamma - sin gamma), increasing on (-pi, pi)."""
    return (1.0 + math.cos(gamma)) / (math.pi - gamma - math.sin(gamma))


def departure_angle(kappa: float) -> float:
    """gamma with eq. (2) = kappa. Eq. (2) has no explicit inverse: Newton from the eq. (3) estimate, bracketing
    as the fallback (a steady evaluation of a flexible tire calls this twice, so it must be cheap)."""
    if not kappa > 0.0:
        raise ValueError(f"kappa = {kappa!r} must be positive (the section is flattened beyond its height)")
    lo, hi = -math.pi + 1e-6, math.pi - 1e-3  # kappa(hi) is about 3000; closer to pi eq. (2) is round-off
    if kappa >= _shape(hi):
        return hi
    gamma = min(max(departure_angle_approx(kappa), lo + 0.1), hi - 0.1)
    for _ in range(12):
        d = math.pi - gamma - math.sin(gamma)
        num = 1.0 + math.cos(gamma)
        slope = (num * num - math.sin(gamma) * d) / (d * d)
        step = (num / d - kappa) / slope
        gamma -= step
        if not lo < gamma < hi:
            break
        if abs(step) < 1e-13:
            return gamma
    from scipy.optimize import brentq  # the fallback only: importing scipy.optimize costs 0.2-0.5 s at instantiate

    return brentq(lambda g: _shape(g) - kappa, lo, hi, xtol=1e-13)


def departure_angle_approx(kappa: float) -> float:
    """Seed 004 eq. (3), the printed approximate inverse of eq. (2), natural logarithm (D15)."""
    return 1.576 * math.log(1.58 * kappa)


def section(height: float, width: float, deflection: float, lateral_deflection: float = 0.0) -> Section:
    """Rotta section of a tire of section ``height`` H and ``width`` B deflected by f and laterally by f_s."""
    H, B, f, fs = height, width, deflection, lateral_deflection
    if not (0.0 < H <= B):
        raise ValueError(f"section height = {H!r} m must lie in (0, width = {B!r} m] for the circular Rotta section")
    if not (0.0 <= f < H):
        raise ValueError(f"deflection = {f!r} m must lie in [0, section height = {H!r} m)")
    c = 2.0 * H / B - 1.0  # height of the flange above the circle's centre, in radii
    phi_0 = math.acos(-c)  # half-perimeter angle below the flange (printed as pi - arcsin psi)
    psi = math.sin(phi_0)  # B_F / B, eq. (1)
    lam, lam_s = f / B, fs / B
    radii, angles = [], []
    for delta in (-1.0, 1.0):  # side 1, side 2 (eq. 4)
        perimeter = phi_0 - psi + delta * 2.0 * lam_s
        if perimeter <= 0.0:
            raise ValueError(f"lateral deflection = {fs!r} m is larger than the sidewall can take")
        gamma = departure_angle((1.0 + c - 2.0 * lam) / perimeter)  # eq. (1) with (2)
        angles.append(gamma)
        radii.append(0.5 * B * perimeter / (math.pi - gamma - math.sin(gamma)))  # eq. (4)
    flange = B * psi
    flat = flange - radii[0] * math.sin(angles[0]) - radii[1] * math.sin(angles[1])
    return Section(flange, max(flat, 0.0), (radii[0], radii[1]), (angles[0], angles[1]))

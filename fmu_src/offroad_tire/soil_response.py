"""Soil response functions: pressure-sinkage with slip-sinkage and soil memory.

Everything here is a pure function of SI values. References are to ../shared/reference/terramechanics.md
("ref. 2.1" = its section 2.1) and to the seed documents.
"""

from __future__ import annotations

import math

import numpy as np

from .parameters import Soil
from .soil_laws import SOIL_LAWS

def slip_parts(slip_ratio: float, lateral_slip: float = 0.0) -> tuple[float, float, float]:
    """Digging, skidding and lateral parts of the slip, the slip-sinkage variables (D24).

    With V the total travel speed, as in Pavlov & Johnson's slip (reference 6): digging max(0, omega R - V) and
    skidding max(0, V - omega R), each over max(omega R, V) (their s split by its sign), and the lateral share of
    the travel |v_y| / V. ``lateral_slip`` q = v_y / max(omega R, v_x). At zero slip angle digging is the Wong slip
    s (driving), skidding |s| (braking) and the lateral part 0, so the law below is the one-dimensional one there.
    """
    s = min(max(slip_ratio, -1.0), 1.0)
    q = abs(lateral_slip)
    roll, v_x = (1.0, 1.0 - s) if s >= 0.0 else (1.0 + s, 1.0)  # in units of max(omega R, v_x)
    v = math.hypot(v_x, q)
    ref = max(roll, v)
    return max(roll - v, 0.0) / ref, max(v - roll, 0.0) / ref, (q / v if v > 0.0 else 0.0)


def total_slip(slip_ratio: float, lateral_slip: float = 0.0) -> float:
    """abs(omega R - V) / max(omega R, V) with V the total travel speed: Pavlov & Johnson's slip (the digging plus the
    skidding part of ``slip_parts``), the slip of the exit-angle law (D29). abs(s) at zero slip angle, 1 for a locked
    wheel at any slip angle (90 deg included), 0 for a wheel whose rim speed equals its travel speed."""
    dig, skid, _ = slip_parts(slip_ratio, lateral_slip)
    return dig + skid


def slip_exponent(soil: Soil, slip_ratio: float, lateral_slip: float = 0.0, aspect: float = 1.0) -> float:
    """Pressure-sinkage exponent under slip (ref. 6, seed 000 Table 3 n0, n1; decisions D6, D24).

    n = base + n_1 s_dig + max(n_2 s_skid, n_3 |v_y|/V) (``slip_parts``): digging, or sliding over the soil
    lengthwise (skid) or sideways (a smooth wheel cannot roll sideways), whichever is larger. -1 in a soil file
    means n_2 = n_1 (seed 000's symmetric law n + n_1 |s| at zero slip angle) and n_3 = n_2 (a sideways slide sinks
    the wheel as a skid does). Pavlov & Johnson's two-sided law (reference 6) has n_2 != n_1.
    base: "added" (default, D6 reading b) the static exponent n of the soil file; "replace" (D6 reading a) n_0.
    """
    base = soil.n if soil.slip_sinkage == "added" else soil.n_0
    dig, skid, lateral = slip_parts(slip_ratio, lateral_slip)
    if soil.lateral_sweep > 0.0:
        travel = 1.0 - slip_ratio if slip_ratio >= 0.0 else 1.0
        sweep = abs(lateral_slip) / max(travel, 1e-300) * aspect  # widths slid sideways per radius travelled
        lateral = -math.expm1(-sweep / soil.lateral_sweep)
    n_2 = soil.n_1 if soil.n_2 < 0.0 else soil.n_2
    n_3 = n_2 if soil.n_3 < 0.0 else soil.n_3
    return base + soil.n_1 * dig + max(n_2 * skid, n_3 * lateral)


def sinkage_modulus(soil: Soil, width: float, exponent: float) -> float:
    """k in p = k h^exponent for the virgin loading curve, in N/m^(exponent+2), by the soil's law
    (``soil_laws``: Bekker ref. 2.1, Reece ref. 2.2). b is the tire width (the smaller dimension of the loaded area).
    """
    return SOIL_LAWS[soil.pressure_sinkage].modulus(soil, width, exponent)  # the name was checked by Soil.create


class PressureSinkage:
    """Normal pressure as a function of depth below the undisturbed surface, with the soil's memory.

    Virgin soil: p = k h^n. Soil already compacted to ``memory_sinkage`` z_u by an earlier pass reloads
    along Wong's unloading/reloading line p = p_u - k_u (z_u - h), k_u = k_0 + A_u z_u (ref. 2.4, ref. 7
    option 3, decision D7), from the rebounded rut surface z_r = z_u - p_u / k_u up to (z_u, p_u), and
    follows the virgin curve beyond z_u.
    """

    __slots__ = ("k", "n", "memory_sinkage", "rut_surface", "k_u", "p_u")

    def __init__(self, k: float, n: float, memory_sinkage: float, k_0: float, A_u: float):
        self.k = k
        self.n = n
        self.memory_sinkage = z_u = max(0.0, memory_sinkage)
        if z_u > 0.0:
            self.p_u = k * z_u**n
            self.k_u = k_0 + A_u * z_u
            rebound = self.p_u / self.k_u if self.k_u > 0.0 else z_u
            self.rut_surface = max(0.0, z_u - rebound)
            # with rebound clipped at the full sinkage, the reloading line runs from (0, 0) to (z_u, p_u)
            self.k_u = self.p_u / (z_u - self.rut_surface)
        else:
            self.p_u = self.k_u = self.rut_surface = 0.0

    def pressure(self, depth: np.ndarray) -> np.ndarray:
        """Pressure (Pa) at ``depth`` (m) below the undisturbed surface; zero above the soil."""
        h = np.maximum(depth, 0.0)
        virgin = self.k * h**self.n
        if self.memory_sinkage <= 0.0:
            return virgin
        reload = np.maximum(self.k_u * (h - self.rut_surface), 0.0)
        return np.where(h > self.memory_sinkage, virgin, reload)

    def pressure_scalar(self, depth: float) -> float:
        h = max(depth, 0.0)
        if h > self.memory_sinkage:
            return self.k * h**self.n
        return max(self.k_u * (h - self.rut_surface), 0.0)

    def depth_at(self, pressure: float) -> float:
        """Depth below the undisturbed surface at which the soil carries ``pressure`` (inverse of pressure)."""
        if self.memory_sinkage > 0.0 and pressure <= self.p_u:
            return self.rut_surface + pressure / self.k_u
        return (pressure / self.k) ** (1.0 / self.n)

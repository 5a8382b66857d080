"""Sand magic formula: the Goodyear Wrangler HT 235/75R15 on sand at 200 kPa, fitted by seed 001 (Grujicic et al.)
to finite-element results (reference section 11).

Gross longitudinal force: the modified Pacejka-96 formula of seed 001 eq. 5 with Table I; motion resistance
R_x, gross lateral force F_y and lateral resistance R_y: seed 001's bilinear fits (ref. 11.4).

Decision D13 (reference section 14), settled here:

* slip is SAE/Pacejka, I_x = (omega r_e - v_x) / v_x with r_e = r_0 - delta (seed 001's effective radius);
  braking I_x equals the Wong slip, driving I_x = s / (1 - s) of the Wong slip s;
* Table I in the consistent units of ref. 11.3: F_x in N, F_z in kN, I_x in % (a2 is N/kN, a1 N/kN^2 ...);
* E = a6 Fz^2 + a7 Fz + a8 (a7 kept: Table I lists it and Pacejka-96 has it) and arctan in eq. 5; with tan
  the curve is not a Pacejka curve, with arctan it has the shape seed 001 reports for Fig. 3(a): linear near
  I_x = 0, an extreme value near |I_x| = 40 %, then a decrease, and F_x != 0 at I_x = 0;
* R_x takes I_x as a fraction and is the magnitude of the resistance, acting against the travel: net
  F_x = F_gross - R_x. Reopened under issue 15 and kept: both readings of the slip unit were checked against
  every statement of seed 001 (docs/models.md, "D13: the slip unit of R_x"); the percent reading contradicts
  four (R_x grows with F_z at every slip; R_x rises with I_x from compaction, so never turns propulsive; more
  slip under severe braking lengthens the braking distance; R_x increases in magnitude with I_x, over most of
  the range), the fraction reading two (the +0.4 "driving wheel" with P_x > 0 at 10 kN, and R_x increasing
  with I_x, by 4 %). Consequence: R_x exceeds the gross traction peak at every fitted load, so the fitted wheel
  cannot pull net positive on this sand; the hosts hold the cruise speed before braking by prescribing it, as
  seed 001's FE runs do (example_hosts/manoeuvres.py). At a slip angle R_x stays along the wheel's x axis and
  R_y is the lateral part (seed 001 splits the resistance in the tire's axes, l. 176 / 246); so a free-rolling
  steered wheel's resistance, 0.7 F_z, beats the fitted side force; driven at the slip of least net resistance
  a car follows seed 001's 10 m circle up to about 8 km/h, not at 15 km/h (docs/models.md, "Curve braking on
  sand_mf");
* the lateral fits are one-sided (alpha = 0..16 deg, SAE axes: the force grows negative). Their magnitudes
  act against the lateral slip velocity (ISO Fy = -sign(alpha) |F|); the fits' alpha = 0 intercepts are
  regression offsets (a symmetric tire carries no side force at alpha = 0), so the magnitude is interpolated
  linearly from 0 at alpha = 0 to the fit at the first fitted angle 2 deg, and a fitted value of the wrong sign
  (R_y below about 5 deg) counts as 0.

Outside the fitted range the inputs are clamped: |I_x| to 80 %, |alpha| to 16 deg, and F_z to 6-10 kN with the
forces scaled by F_z / F_z,clamped (so they vanish with the load); ``out_of_range`` reports it.

Combined slip is not in the fits (seed 001 fits F_y at I_x = 0 only). The gross lateral force, the contact
shear that shares the Coulomb friction with F_x, is weighted by the Magic Formula combined-slip function
G_yk = cos(C_yk arctan(B_yk kappa)) (Pacejka, Tire and Vehicle Dynamics, 2nd ed. 2006, sec. 4.3.2, the MF
combined-slip weighting function, with S_Hyk = E_yk = 0 and B_yk independent of alpha): C_yk = 1 makes it
1/sqrt(1 + (B_yk kappa)^2), 1 at kappa = 0 and strictly decreasing in |kappa| (monotone, unlike an ellipse on
eq. 5's oscillating F_x).
B_yk = 3.31 is an estimate: at the fit's braking limit kappa = -0.8 (where the clamp also holds a locked
wheel) it leaves |F_x| tan(alpha) of gross lateral force at 8 kN and 16 deg, the share that a Coulomb contact
(seed 001's, mu = 0.4), whose force opposes the sliding velocity, gives a sliding wheel. The lateral
resistance R_y (sand pushed aside by the rut wall, not friction) is kept as fitted. The longitudinal fit is
used as fitted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .carcass import numeric_slip_stiffness
from .empirical import EmpiricalTire
from .parameters import Soil, Tire
from .specs import check_finite
from .tire_model import TransientResult, WheelInputs, register_model, relaxed

# seed 001 Table I (consistent units of ref. 11.3: N, kN, %)
TABLE_I = {"C": 23.568, "a1": -4.6838, "a2": -33.331, "a3": 39367.0, "a4": 1.319e5, "a5": 0.11878,
           "a6": -0.012162, "a7": -3.213, "a8": 74.286, "a9": -2567.3, "a10": -1.5557e5, "a11": 9.0708,
           "Sh1": -14.409, "Sh2": 2.4581, "Sv1": -496.49, "Sv2": 149.1}
R_X_FIT = (215.31, -148.89, 673.07)  # a + b I_x + c F_z[kN], N (seed 001 sec. 3.2)
F_Y_FIT = (413.4, -78.462, -67.371)  # a + b alpha[deg] + c F_z[kN], N (seed 001 sec. 3.3)
R_Y_FIT = (278.82, -41.945, -22.718)  # a + b alpha[deg] + c F_z[kN], N (seed 001 sec. 3.3)
LOAD_RANGE = (6.0, 10.0)  # kN, seed 001: accurate only there
SLIP_LIMIT = 80.0  # %, fitted I_x = -0.8 .. 0.8
ALPHA_LIMIT = 16.0  # deg, fitted 0 .. 16 deg
ALPHA_FIRST = 2.0  # deg, first fitted non-zero slip angle
COMBINED_B, COMBINED_C = 3.31, 1.0  # B_yk, C_yk of the combined-slip weighting (module docstring)


def gross_longitudinal(slip_percent: float, fz_kN: float) -> float:
    """Gross longitudinal force F_x (N) of seed 001 eq. 5 (modified Pacejka-96, Table I), no clamping."""
    t = TABLE_I
    C = t["C"]
    D = (t["a1"] * fz_kN + t["a2"]) * fz_kN + t["a9"]
    B = (t["a3"] * fz_kN ** 2 + t["a4"] * fz_kN + t["a10"]) * math.exp(-t["a5"] * fz_kN - t["a11"]) / (C * D)
    E = t["a6"] * fz_kN ** 2 + t["a7"] * fz_kN + t["a8"]
    x = slip_percent + t["Sh1"] + t["Sh2"] * fz_kN
    return D * math.sin(C * math.atan(B * (1.0 - E) * x + E * math.atan(B * x))) + t["Sv1"] + t["Sv2"] * fz_kN


def motion_resistance(slip_fraction: float, fz_kN: float) -> float:
    """Longitudinal motion resistance magnitude R_x (N), I_x as a fraction (D13)."""
    a, b, c = R_X_FIT
    return max(a + b * slip_fraction + c * fz_kN, 0.0)


def _lateral_fit(fit: tuple[float, float, float], alpha_deg: float, fz_kN: float) -> float:
    a, b, c = fit
    magnitude = lambda al: max(-(a + b * al + c * fz_kN), 0.0)  # SAE fits grow negative (ref. 11.4)
    if alpha_deg < ALPHA_FIRST:
        return magnitude(ALPHA_FIRST) * alpha_deg / ALPHA_FIRST
    return magnitude(alpha_deg)


def lateral_gross(alpha_deg: float, fz_kN: float) -> float:
    """Gross lateral force magnitude |F_y| (N) at |alpha| in deg (0 .. 16)."""
    return _lateral_fit(F_Y_FIT, alpha_deg, fz_kN)


def lateral_resistance(alpha_deg: float, fz_kN: float) -> float:
    """Lateral motion resistance magnitude |R_y| (N) at |alpha| in deg (0 .. 16)."""
    return _lateral_fit(R_Y_FIT, alpha_deg, fz_kN)


def combined_slip_weight(kappa: float) -> float:
    """G_yk of the MF combined-slip law (Pacejka 2006 sec. 4.3.2) at SAE slip ``kappa`` (fraction): 1 at 0,
    strictly decreasing in |kappa| (module docstring)."""
    return math.cos(COMBINED_C * math.atan(COMBINED_B * kappa))


@dataclass
class SandForces:
    gross: float  # gross longitudinal force, travel frame (N)
    resistance: float  # motion resistance magnitude (N), net Fx = gross - resistance
    lateral: float  # gross lateral force, ISO y (N)
    lateral_resistance: float  # lateral resistance, ISO y (N)
    out_of_range: bool


def sand_forces(Fz: float, slip_sae: float, tan_alpha: float) -> SandForces:
    """Forces at vertical load ``Fz`` (N), SAE slip ``slip_sae`` (fraction) and ``tan_alpha`` (ISO)."""
    check_finite(Fz=Fz, slip_sae=slip_sae, tan_alpha=tan_alpha)
    if Fz <= 0.0:
        return SandForces(0.0, 0.0, 0.0, 0.0, False)
    fz = Fz / 1000.0
    fz_c = min(max(fz, LOAD_RANGE[0]), LOAD_RANGE[1])
    scale = fz / fz_c
    ix = 100.0 * slip_sae
    ix_c = min(max(ix, -SLIP_LIMIT), SLIP_LIMIT)
    alpha = math.degrees(math.atan(abs(tan_alpha)))
    alpha_c = min(alpha, ALPHA_LIMIT)
    outside = fz_c != fz or ix_c != ix or alpha_c != alpha
    gross = gross_longitudinal(ix_c, fz_c)
    lateral = lateral_gross(alpha_c, fz_c) * combined_slip_weight(ix_c / 100.0)
    side = -1.0 if tan_alpha > 0.0 else 1.0  # opposes the lateral slip velocity
    resistance_y = lateral_resistance(alpha_c, fz_c)
    return SandForces(gross * scale, motion_resistance(ix_c / 100.0, fz_c) * scale, side * lateral * scale,
                      side * resistance_y * scale, outside)


@register_model
class SandMFTire(EmpiricalTire):
    """The sand magic formula stepped in time: the longitudinal force rides on the shared deflection state
    (carcass.py), the slip angle relaxes over the lateral relaxation length (as in ``TransientTire``; seed 001
    gives no dynamics); no aligning moment (seed 001 fits none)."""

    name = "sand_mf"

    def __init__(self, tire: Tire, soil: Soil | None = None, *, mode: str = "kinematic", low_speed: float = 0.05,
                 vertical_stiffness: float | None = None):
        super().__init__(tire, soil, mode=mode, low_speed=low_speed, vertical_stiffness=vertical_stiffness)
        self.state = {"slip": 0.0, "tan_alpha": 0.0, "initialised": False, "carcass_force": 0.0, "lateral_force": 0.0}
        self.out_of_range_seen = False  # latched: the FMU warns once

    def _advance(self, st: dict, w: WheelInputs, dt: float, commit: bool) -> TransientResult:
        R = self.tire.unloaded_radius
        k = self._kinematics(w, dt, R)
        roll_e = k.roll * (R - k.deflection) / R  # omega r_e, seed 001 eq. 3
        v_min = self.standstill_speed
        slip_target = max(-1.0, min(1.0, (roll_e - k.v_x) / max(abs(roll_e), k.v_x, v_min)))
        first = not st["initialised"]
        if first:
            st.update(slip=slip_target, tan_alpha=k.tan_alpha, initialised=dt > 0.0)
        else:
            rate = (max(k.v_x, abs(k.roll)) + v_min) * dt  # as TransientTire
            # with the deflection states the slips are the kinematic ones: their lags are the states (carcass.py)
            st["tan_alpha"] = k.tan_alpha if self.deflection_state else \
                relaxed(st["tan_alpha"], k.tan_alpha, rate, self.tire.relaxation_length_y)
            st["slip"] = slip_target if self.deflection_state else \
                relaxed(st["slip"], slip_target, rate, self.tire.relaxation_length_x)
        s = st["slip"]
        forces = sand_forces(k.Fz, _sae(s), st["tan_alpha"])

        def net(slip: float) -> float:
            f = sand_forces(k.Fz, _sae(slip), st["tan_alpha"])
            return f.gross - f.resistance

        longitudinal = lateral_force = None
        if self.deflection_state:
            st["carcass_force"], Fx, target = self._deflection(st["carcass_force"], k,
                                                             forces.gross - forces.resistance,
                                                             numeric_slip_stiffness(net), dt, first)
            longitudinal = (Fx, target)

            def side(tan_alpha: float) -> float:
                f = sand_forces(k.Fz, _sae(s), tan_alpha)
                return f.lateral + f.lateral_resistance

            st["lateral_force"], lateral_force = self._lateral_deflection(
                st["lateral_force"], k, forces.lateral + forces.lateral_resistance, side, dt, first)
        outside = forces.out_of_range and k.fade >= 1.0  # a wheel creeping at rest is not a fit violation
        if commit and outside:
            self.out_of_range_seen = True
        contact = self.geometric_contact_length(R, k.deflection)
        return self._result(w, k, s, gross=forces.gross, resistance=forces.resistance, lateral=forces.lateral,
                            lateral_resistance=forces.lateral_resistance, Mz=0.0, contact_length=contact,
                            out_of_range=outside, longitudinal=longitudinal, lateral_force=lateral_force)

    def to_data(self) -> dict:
        return {"state": [self.state["slip"], self.state["tan_alpha"], self.state["initialised"],
                          self.state["carcass_force"], self.state["lateral_force"]],
                "out_of_range_seen": self.out_of_range_seen}

    def from_data(self, data: dict) -> None:
        s = data["state"]
        state = {"slip": float(s[0]), "tan_alpha": float(s[1]), "initialised": bool(s[2]),
                 "carcass_force": float(s[3]) if len(s) > 3 else 0.0,
                 "lateral_force": float(s[4]) if len(s) > 4 else 0.0}
        self.out_of_range_seen = bool(data.get("out_of_range_seen", False))
        self.state = state


def _sae(wong: float) -> float:
    """Wong slip to SAE slip I_x (D13)."""
    return wong if wong <= 0.0 else wong / max(1.0 - wong, 1e-9)

"""Stresses along the contact patch and their integrals: one steady evaluation at a given geometry.

Axes and signs (docs/physics.md, "Axes"): wheel frame W of ISO 8855, x forward along the wheel heading,
y to the left, z up; forces and moments act on the wheel at its centre. theta is the wheel angle from the
downward vertical, positive towards the front (ref. 1.2). Slip ratio s is Wong's (ref. 1.2): driving
s = 1 - V/(omega R) in [0, 1], braking s = omega R / V - 1 in [-1, 0). Slip angle alpha = atan(v_y / v_x)
(ref. 1.2, seed 001 eq. 4): positive when the wheel centre slides to the left; the lateral force opposes it.

The integral runs over Gauss-Legendre nodes on the front region [theta_m, theta_top] and the
rear region [theta_r, theta_m] (from -theta_top at a slip angle, for the rear sidewall: D26). The Wong-Reece rear
stress (ref. 4.1, Chan eq. 4.15) is the front profile at the mapped angle. Decisions D8, D16, D24-D29 are in
docs/physics.md. The integral runs in C (contact_kernel.c through native.py) where it compiled, else in numpy
(``integrate_numpy``, also the reference the C is tested against).
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass

import numpy as np

from . import native as native_core
from .native import kernel as native_kernel
from .parameters import Soil, Tire
from .soil_response import PressureSinkage, sinkage_modulus, slip_exponent, total_slip
from .specs import SETTING_SPECS, check_value

MAX_LATERAL_SLIP = 1e6  # |v_y| / max(omega R, v_x): a wheel sliding sideways that neither rolls nor travels


def lateral_slip_from_angle(slip_ratio: float, slip_angle: float) -> float:
    """q = v_y / max(omega R, v_x) from the Wong slip and the slip angle (driving v_x = (1 - s) omega R)."""
    # no clamp on tan(alpha): near 90 deg a driven wheel's q = tan(alpha) (1 - s) stays finite as s -> 1
    travel = 1.0 - slip_ratio if slip_ratio >= 0.0 else 1.0
    q = math.sin(slip_angle) * travel / max(math.cos(slip_angle), 1e-300)
    return max(min(q, MAX_LATERAL_SLIP), -MAX_LATERAL_SLIP)


def _width_mean_shear(e_front: np.ndarray, side_depth: np.ndarray, width: float) -> np.ndarray:
    """Mean over the width of 1 - exp(-e) when soil also enters the contact across its leading side (D24).

    An element at y from the leading side edge has been under the wheel since the front passed it (displacement
    ``e_front`` in units of K) or since the side edge passed it, whichever is later: its displacement is
    e_front min(1, y / y*), with y* = ``side_depth`` the lateral displacement since the front (|j_y|).
    """
    e = np.maximum(e_front, 1e-12)
    y_star = np.maximum(side_depth, 1e-300)

    def g(u):  # (1 - exp(-u)) / u, -> 1 at u -> 0
        u = np.maximum(u, 1e-12)
        return -np.expm1(-u) / u

    all_side = 1.0 - g(e * width / y_star)  # y* >= b: every element entered across the side
    frac = np.minimum(y_star / width, 1.0)
    part = frac * (1.0 - g(e)) + (1.0 - frac) * -np.expm1(-e)
    return np.where(side_depth >= width, all_side, part)


def contact_fields(values, hub_height, deflection, R: float, lateral_compliance: float) -> tuple:
    """The wheel-centre resultants from the integrals (``integrate_numpy``'s order): Fx, Fy, Mx, My, Mz, sinkage,
    contact length, lateral deflection, patch centre x. Floats, or numpy arrays of many points (batch.py)."""
    (gross, compaction, Fz, torque, Fys, Mx, Mz, Fyb, bull_mx, bull_mz, max_depth, _, _, _, x_r, x_f) = values
    # Karafiath's lateral deflection (seed 004, ref. 9.2): the patch moves sideways by f_s = C_l F_y, so the
    # vertical force acts off the wheel plane. Its effect on the lateral slip velocity is neglected (V_py).
    lateral_offset = lateral_compliance * (Fys + Fyb)
    if isinstance(deflection, np.ndarray):
        deepest = np.where(deflection > 0.0, max_depth, R)
    else:
        deepest = max_depth if deflection > 0.0 else R
    return (gross - compaction, Fys + Fyb, Mx + bull_mx + lateral_offset * Fz, -torque, Mz + bull_mz,
            deepest - hub_height, x_f - x_r, lateral_offset, 0.5 * (x_f + x_r))


@dataclass
class ContactState:
    """The full steady contact state at the wheel centre (SI units, W frame)."""

    Fx: float  # drawbar pull = gross_traction - compaction_resistance (N)
    Fy: float  # lateral force = lateral_shear_force + bulldozing_force (N)
    Fz: float  # vertical force on the wheel, up positive (N)
    Mx: float  # overturning moment (N m)
    My: float  # moment of the soil forces about the axle; -driving_torque (N m)
    Mz: float  # moment about the vertical through the wheel centre (N m)
    sinkage: float  # deepest point of the tire below the undisturbed surface (m)
    entry_angle: float  # theta_f (rad)
    exit_angle: float  # theta_r (rad, <= 0)
    max_stress_angle: float  # theta_m (rad)
    max_normal_stress: float  # sigma at theta_m (Pa)
    contact_length: float  # horizontal length of the contact patch (m)
    deflection: float  # tire deflection delta (m), 0 for the rigid wheel
    rolling_radius: float  # R_u - delta (m)
    flexible: bool
    gross_traction: float  # b int tau_x cos(theta) R dtheta (N)
    compaction_resistance: float  # b int sigma sin(theta) R dtheta, part of Fx, not added again (D10) (N)
    lateral_shear_force: float  # F_ys (N)
    bulldozing_force: float  # F_ybd, lateral bulldozing on the in-ground sidewall (N)
    bulldozing_Mx: float  # part of Mx from F_ybd (N m)
    bulldozing_Mz: float  # part of Mz from F_ybd (N m)
    driving_torque: float  # torque the axle must supply for this slip (N m)
    slip_ratio: float
    slip_angle: float
    exponent: float  # slip-sinkage exponent used (-)
    rut_surface: float  # depth of the surface the tire met (0 on virgin soil, the old rut otherwise) (m)
    lateral_deflection: float = 0.0  # f_s = C_l F_y: contact patch offset from the wheel plane, W y (m)
    patch_centre_x: float = 0.0  # centre of the contact length ahead of the wheel centre, W x (m)
    section_flat_width: float = 0.0  # Rotta cross-section: width of the carcass flat (m), 0 when rigid

    @property
    def patch_aligning_moment(self) -> float:
        """Aligning moment about the vertical through the contact patch centre (N m), decision D11.

        The tarmac tire models seed 000 compares with take M_z about the patch centre, which on a hard road lies
        under the wheel centre; on soft soil it lies ahead of the axle by ``patch_centre_x``.
        """
        return self.Mz - self.patch_centre_x * self.Fy


class ContactModel:
    """One tire on one soil. Holds what does not change between evaluations."""

    def __init__(self, tire: Tire, soil: Soil, nodes: int = 16, *, native: bool = True):
        """``native=False`` integrates with numpy even where the compiled kernel is available (native.py)."""
        check_value("nodes", nodes, SETTING_SPECS["nodes"])
        self.tire = tire
        self.soil = soil
        x, w = np.polynomial.legendre.leggauss(nodes)
        u = 0.5 * (x + 1.0)  # ascending in [0, 1], symmetric: u[::-1] == 1 - u
        self._u_front = u
        self._w_half = 0.5 * w
        self.tan_phi = math.tan(soil.friction_angle)
        # D8 (issue 13): passive earth pressure on the leading in-ground sidewall per unit length of the wheel,
        # R_b = 1/2 gamma h^2 cot^2 X_c (1 + 1/2 cot X_c tan phi) + 2 c h cot X_c, X_c = 45 deg - phi/2 (Wong 2008,
        # the sidewall form Pavlov & Johnson use; ref. 8.5 form 2). cot X_c = sqrt(N_phi): Rankine's passive wedge
        # (ref. 8.5 form 3) with the wall-friction factor in brackets. Reece's equation with Terzaghi's bearing
        # factors, used before, is a footing's failure, not a wall's, and was 3-8 times larger.
        cot_x = math.tan(math.pi / 4 + soil.friction_angle / 2)
        self.bulldoze_gamma = 0.5 * soil.unit_weight * cot_x**2 * (1.0 + 0.5 * cot_x * self.tan_phi)
        self.bulldoze_c = 2.0 * soil.cohesion * cot_x
        self._kernel = native_kernel() if native else None
        if self._kernel is not None:  # the constants in contact_kernel.c's order (M_R .. M_EXIT_ANGLE)
            self._model = (ctypes.c_double * 11)(
                tire.unloaded_radius, tire.width, self.tan_phi, soil.cohesion, soil.K_x, soil.K_y,
                self.bulldoze_gamma, self.bulldoze_c, soil.exit_ratio_0, soil.exit_ratio_1, soil.exit_angle)
            self._u_c = (ctypes.c_double * nodes)(*u)
            self._w_c = (ctypes.c_double * nodes)(*self._w_half)
            self._nodes = nodes
            # contact_call reads only the integral's constants; the solves' (SteadyTire's context) are NaN here
            solves = [math.nan] * (native_core.MODEL_CONSTANTS - 11)
            self._ctx = native_core.context([*self._model, *solves], u, self._w_half)
            self._call = native_core.LIBRARY.contact_call

    def pressure_law(self, slip_ratio: float, memory_sinkage: float, lateral_slip: float = 0.0) -> PressureSinkage:
        n = slip_exponent(self.soil, slip_ratio, lateral_slip, self.tire.unloaded_radius / self.tire.width)
        k = sinkage_modulus(self.soil, self.tire.width, n)
        return PressureSinkage(k, n, memory_sinkage, self.soil.k_0, self.soil.A_u)

    # --- geometry -------------------------------------------------------------------------------
    def entry_angle(self, surface_depth: float, deflection: float) -> float:
        """theta_f: where the profile crosses the soil surface ``surface_depth`` below the hub (ref. 3.1).

        The flat of the deflected tire is horizontal at R_u - delta below the hub, so the front of the
        contact is always on the undeformed circle; a flat at or above the surface means no contact.
        """
        R = self.tire.unloaded_radius
        if surface_depth >= R - deflection:
            return 0.0
        return math.acos(max(surface_depth / R, -1.0))  # beyond pi/2: the hub below the surface (D25)

    def _radius(self, theta: np.ndarray, deflection: float) -> np.ndarray | float:
        """Profile radius: R_u on the circle, (R_u - delta)/cos(theta) on the flat (seed 000 eq. 2.4, branch 1)."""
        R = self.tire.unloaded_radius
        if deflection <= 0.0:
            return R
        c = np.cos(theta)
        return np.where(c > (R - deflection) / R, (R - deflection) / np.maximum(c, 1e-12), R)

    # --- one evaluation -------------------------------------------------------------------------
    def evaluate(self, hub_height: float, slip_ratio: float, slip_angle: float, *, memory_sinkage: float = 0.0,
                 deflection: float = 0.0, peak_fraction: float | None = None,
                 law: PressureSinkage | None = None, lateral_slip: float | None = None) -> ContactState:
        """Stresses and forces with the hub ``hub_height`` above the undisturbed surface.

        ``deflection`` > 0 flattens the tire (flexible shape, seed 000 eq. 2.4, decision D3). ``peak_fraction``
        is theta_m / theta_f; by default the rigid law (c_0 + c_1 |s|) of ref. 4.2 (decision D5: |s|).
        ``lateral_slip`` q = v_y / max(omega R, v_x) (D24); by default from the slip angle, which cannot express a
        wheel sliding at 90 deg (v_x = 0) at a given spin: hosts of that case pass q.
        """
        tire, soil = self.tire, self.soil
        R, b = tire.unloaded_radius, tire.width
        s = min(max(slip_ratio, -1.0), 1.0)
        q = lateral_slip_from_angle(s, slip_angle) if lateral_slip is None else lateral_slip
        q = min(max(q, -MAX_LATERAL_SLIP), MAX_LATERAL_SLIP)
        law = law or self.pressure_law(s, memory_sinkage, q)
        if peak_fraction is None:
            peak_fraction = soil.c_0 + soil.c_1 * abs(s)
        peak_fraction = min(max(peak_fraction, 0.0), 1.0)

        theta_f = self.entry_angle(hub_height + law.rut_surface, deflection)
        if theta_f <= 0.0:
            return self._airborne(hub_height, s, slip_angle, law, deflection)
        if self._kernel is None:
            values = self.integrate_numpy(hub_height, s, q, peak_fraction, deflection, theta_f, law)
        else:
            io = native_core.IO_ARRAY(  # per call: a model may be evaluated from several threads
                hub_height, s, q, peak_fraction, deflection, theta_f, law.k, law.n, law.memory_sinkage,
                law.rut_surface, law.k_u)
            self._call(self._ctx, io)
            values = io[native_core.IO_OUT:native_core.IO_OUT + native_core.OUTPUTS]
        return self._state(values, hub_height, s, slip_angle, deflection, theta_f, law)

    def _state(self, values, hub_height, s, slip_angle, deflection, theta_f, law,
               section_flat_width: float = 0.0) -> ContactState:
        gross, compaction, Fz, torque, Fys, _, _, Fyb, bull_mx, bull_mz, _, sigma_peak, theta_r, theta_m = values[:14]
        R = self.tire.unloaded_radius
        Fx, Fy, Mx, My, Mz, sinkage, contact_length, lateral_offset, patch_centre_x = contact_fields(
            values, hub_height, deflection, R, self.tire.lateral_compliance)
        return ContactState(
            Fx=Fx, Fy=Fy, Fz=Fz, Mx=Mx, My=My, Mz=Mz, sinkage=sinkage,
            entry_angle=theta_f, exit_angle=theta_r, max_stress_angle=theta_m,
            max_normal_stress=sigma_peak,
            contact_length=contact_length, deflection=deflection, rolling_radius=R - deflection,
            flexible=bool(deflection > 0.0), gross_traction=gross, compaction_resistance=compaction,
            lateral_shear_force=Fys, bulldozing_force=Fyb, bulldozing_Mx=bull_mx, bulldozing_Mz=bull_mz,
            driving_torque=torque,
            slip_ratio=s, slip_angle=slip_angle, exponent=law.n, rut_surface=law.rut_surface,
            lateral_deflection=lateral_offset, patch_centre_x=patch_centre_x, section_flat_width=section_flat_width,
        )

    def integrate_numpy(self, hub_height: float, s: float, q: float, peak_fraction: float, deflection: float,
                        theta_f: float, law: PressureSinkage) -> tuple:
        """The contact integrals with numpy over the nodes: the fallback where contact_kernel.c cannot be
        compiled, and the reference the compiled kernel is tested against (tests/test_contact_kernel.py).

        Returns (gross, compaction, Fz, torque, Fys, Mx, Mz, Fyb, bull_mx, bull_mz, max_depth, sigma_peak,
        theta_r, theta_m, x_r, x_f), the order of contact_kernel.c's outputs.
        """
        soil = self.soil
        R, b = self.tire.unloaded_radius, self.tire.width
        # D25: the rim carries normal stress up to the axle level; ahead of and above it the soil flows over the
        # sunk wheel (a wheel sunk to or past its axle stays evaluable, its load capacity grows with depth)
        theta_top = min(theta_f, 0.5 * math.pi)
        # D24: rear contact region, Chan's fixed exit angle plus Ding et al.'s theta_r / theta_f = e_0 + e_1 s, read
        # with |s| as the theta_m law (D5): the rear region grows (e_1 > 0) in driving and in braking alike. D29: the
        # slip there is Pavlov & Johnson's, against the total travel speed V (their exit-angle law), as in the
        # slip-sinkage: abs(s) at zero slip angle; a wheel rolling at omega R = V at a slip angle digs no rear region
        ratio = max(soil.exit_ratio_0 + soil.exit_ratio_1 * total_slip(s, q), 0.0)
        theta_r = -min(soil.exit_angle + ratio * theta_f, theta_top)
        theta_m = peak_fraction * theta_top

        # D26: travelling at a slip angle, the rear of the wheel leaves its own rut sideways: behind the exit point
        # the leading sidewall meets soil the wheel has not dug, over the part of the width it has moved sideways
        # by since the front passed, (x_f - x) |v_y| / v_x (Karafiath's leading side, seed 004). The rim itself
        # rises from the soil there (it recedes at v_x sin|theta|) and carries no stress: the rear nodes behind
        # theta_r serve the sidewall only.
        roll, travel = (1.0, 1.0 - s) if s >= 0.0 else (1.0 + s, 1.0)  # omega R, v_x in units of max of the two
        theta_lo = theta_r if q == 0.0 else -theta_top

        # nodes, one Gauss rule per region so that no integrand jumps inside a rule: front [theta_m, theta_top],
        # rear in the rut [theta_r, theta_m], and behind the exit point [theta_lo, theta_r] (the sidewall only, D26;
        # empty at zero slip angle). One rule across theta_r made Fy step by 7 % whenever a node crossed it.
        u, w_half, n = self._u_front, self._w_half, len(self._u_front)
        span_f, span_rut, span_side = theta_top - theta_m, theta_m - theta_r, theta_r - theta_lo
        theta = np.concatenate([theta_m + u * span_f, theta_r + u * span_rut, theta_lo + u * span_side])
        weight = np.concatenate([w_half * span_f, w_half * span_rut, w_half * span_side])
        cos_t, sin_t = np.cos(theta), np.sin(theta)
        r = self._radius(theta, deflection)

        # normal stress: front from the local depth; in the rut by the Wong & Reece mapping of the front onto
        # [theta_r, theta_m] (ref. 4.1, Chan eqs 4.14, 4.15); none behind the exit point, where the rim has risen
        depth = r * cos_t
        mapped = theta_top - (theta[n:2 * n] - theta_r) / max(theta_m - theta_r, 1e-12) * (theta_top - theta_m)
        x = r * sin_t
        x_top = R * math.sin(theta_top)
        if q == 0.0:
            side_share_rear = np.zeros(n)
        else:
            side_share_rear = np.minimum((x_top - x[2 * n:]) * abs(q) / max(travel, 1e-300), b) / b
        sigma_front = law.pressure(depth[:n] - hub_height)
        sigma = np.concatenate([sigma_front, law.pressure(self._radius(mapped, deflection) * np.cos(mapped)
                                                          - hub_height), np.zeros(n)])
        on_rim = np.concatenate([np.ones(2 * n), np.zeros(n)])  # where the rim touches the soil
        side_share = np.concatenate([np.ones(2 * n), side_share_rear])

        # shear displacement from the slip velocities and the contact time of each soil element (D24): an element
        # at theta has been under the rim for t = R (theta_f - theta) / max(omega R, v_x), the faster of the rim
        # sweeping past the soil and the wheel travelling over it (Wong, Theory of Ground Vehicles: j = i x under
        # a slipping track and j = i_s x under a skidding one). In units of max(omega R, v_x): driving
        # j_x = arc - (1 - s)(x_f - x) (Wong & Reece 1967, Chan eq. 4.9), braking j_x = (1 + s) arc - (x_f - x),
        # lateral j_y = q arc (Ishigami et al. 2007, j_y = (theta_f - theta) V_y / omega, ref. 3.3). Locked (s = -1)
        # j_x = -(x_f - x); at 90 deg (v_x = 0) j_y = v_y t, finite for a spinning wheel.
        r_f = R
        arc = R * (theta_f - theta)
        j_x = roll * arc - travel * (r_f * math.sin(theta_f) - x)
        j_y = q * arc
        # resultant shear along the slip displacement (decision D9), Janosi-Hanamoto with K_x, K_y (ref. 4.3 b),
        # averaged over the width: a sideways-sliding wheel takes in soil across its leading side too (D24)
        e = np.sqrt((j_x / soil.K_x) ** 2 + (j_y / soil.K_y) ** 2)
        j = np.maximum(np.sqrt(j_x * j_x + j_y * j_y), 1e-300)
        tau = on_rim * (soil.cohesion + sigma * self.tan_phi) * _width_mean_shear(e, np.abs(j_y), b) / j
        tau_x = tau * j_x
        tau_y = tau * j_y

        dA = weight * (b * r)  # contact area element per node
        gross = float(np.dot(dA, tau_x * cos_t))
        compaction = float(np.dot(dA, sigma * sin_t))
        Fz = float(np.dot(dA, sigma * cos_t + tau_x * sin_t))
        rdA = dA * r
        torque = float(np.dot(rdA, tau_x))
        Fys = -float(np.dot(dA, tau_y))
        Mx = -float(np.dot(rdA, cos_t * tau_y))
        Mz = -float(np.dot(rdA, sin_t * tau_y))

        # lateral bulldozing on the leading in-ground sidewall, opposing the lateral slip (decisions D8, D24):
        # the passive wedge is mobilised by the sidewall's sideways displacement into the soil beside it since the
        # wheel reached it, (x_f - x) |v_y| / v_x, or since the disk point entered the soil if that is shorter (D27),
        # with the lateral shear law (Janosi-Hanamoto, K_y); the face spans the depths from d_top (the disk's upper
        # edge, below the surface only when the hub is) to d_bottom at each x
        d_bottom = np.maximum(r * cos_t - hub_height, 0.0)
        d_top = np.minimum(np.maximum(-hub_height - r * cos_t, 0.0), d_bottom)
        # D28: the face's in-plane slip velocity against the soil beside it, at the depth of the passive wedge's
        # resultant (2/3 of the face depth): (v_x - omega z_a, -omega x), z_a below the axle, in units of
        # max(omega R, v_x)
        z_a = np.maximum(hub_height + (2.0 / 3.0) * d_bottom, 0.0)
        slide_x = travel - roll * z_a / R
        slide_z = -roll * x / R
        slide = np.sqrt(slide_x * slide_x + slide_z * slide_z)
        if q == 0.0:
            mobilised = np.zeros_like(theta)
        else:
            # D27: soil stays against a point of the face for the shorter of two times, the rim's contact-time rule
            # (D24): since the wheel's front passed it, (x_top - x)/v_x, and since that point of the disk entered
            # the soil, R (theta_f - theta)/(omega R) (a spinning face drags the soil beside it away, as the rim
            # renews the soil under it); the sideways push over that time mobilises the passive wedge
            since_front = np.maximum(x_top - x, 0.0) / max(travel, 1e-300)
            since_entry = R * (theta_f - theta) / max(roll, 1e-300)
            pushed = abs(q) * np.minimum(since_front, since_entry)
            mobilised = -np.expm1(-pushed / soil.K_y)
        mobilised = mobilised * side_share  # behind the exit point, only where the rear meets uncompacted soil
        q_g = self.bulldoze_gamma * (d_bottom * d_bottom - d_top * d_top) * mobilised
        q_c = self.bulldoze_c * (d_bottom - d_top) * mobilised
        dx = weight * r * cos_t
        side = math.copysign(1.0, q) if q != 0.0 else 0.0
        Fyb = -side * float(np.dot(dx, q_g + q_c))
        # the gamma part acts 2/3 and the cohesion part 1/2 of the depth below the surface
        lever_z = hub_height * (q_g + q_c) + d_bottom * (q_g * (2.0 / 3.0) + q_c * 0.5)
        bull_mx = -side * float(np.dot(dx, lever_z))
        bull_mz = -side * float(np.dot(dx, x * (q_g + q_c)))
        # D28: Coulomb friction on the pressed face along its slip velocity (Karafiath, seed 004: the sidewall's
        # passive resistance enters the drawbar pull; the shear along the slip velocity, sideways part included, as
        # the rim's): the in-plane share of the face's slip (slide_x, v_y, slide_z) rubs, the sideways share pushes
        # (the passive pressure). A spinning face is pushed forward, a dragged one held back.
        friction = self.tan_phi * dx * (q_g + q_c) / np.maximum(np.sqrt(slide * slide + q * q), 1e-300)
        side_fx = -friction * slide_x
        side_fz = -friction * slide_z
        gross += float(np.sum(side_fx))
        Fz += float(np.sum(side_fz))
        torque += float(np.dot(z_a, side_fx) + np.dot(x, side_fz))
        bull_mx += side * 0.5 * b * float(np.sum(side_fz))
        bull_mz -= side * 0.5 * b * float(np.sum(side_fx))

        x_r = float(self._radius(np.array(theta_r), deflection)) * math.sin(theta_r)
        x_f = r_f * math.sin(theta_top)
        return (gross, compaction, Fz, torque, Fys, Mx, Mz, Fyb, bull_mx, bull_mz, float(np.max(r * cos_t)),
                float(sigma_front[0]), theta_r, theta_m, x_r, x_f)

    def _airborne(self, hub_height, s, slip_angle, law, deflection) -> ContactState:
        R = self.tire.unloaded_radius
        return ContactState(
            Fx=0.0, Fy=0.0, Fz=0.0, Mx=0.0, My=0.0, Mz=0.0, sinkage=max(R - deflection - hub_height, 0.0),
            entry_angle=0.0, exit_angle=0.0, max_stress_angle=0.0, max_normal_stress=0.0, contact_length=0.0,
            deflection=deflection, rolling_radius=R - deflection, flexible=bool(deflection > 0.0), gross_traction=0.0,
            compaction_resistance=0.0, lateral_shear_force=0.0, bulldozing_force=0.0, bulldozing_Mx=0.0,
            bulldozing_Mz=0.0, driving_torque=0.0,
            slip_ratio=s, slip_angle=slip_angle, exponent=law.n, rut_surface=law.rut_surface,
        )

"""Longitudinal tire dynamics shared by every tire model: a deflection state with stiffness and damping.

TMeasy's first-order tire dynamics (Rill, "Road Vehicle Dynamics", ch. 3 "first order tire dynamics"; the form
Project Chrono implements in ``ChTMeasyTire::Advance``: dynamic force c x + d x', the steady force written as a
slip-velocity conductance): the contact patch is tied to the rim by a spring c and damper d in series with the
slip of the contact over the ground. With the steady model's force ``F_kin`` at the kinematic slip and the
soil's slip conductance ``G`` = C_s / V_T (the slip stiffness C_s = dF/ds over the slip-normalising speed V_T)

    c x + d x' = F_kin - G x'      ->      x' = (F_kin - c x) / (d + G),

a first-order lag of x towards F_kin / c with time constant (d + G) / c. Rolling at speed V its relaxation
length is V (d + G) / c ~ C_s / c: stiffness over slip stiffness (Pacejka's sigma = C_F / c for the carcass),
not a separate constant. The lag is solved exactly with the inputs held over the step, so it is stable for any
step and the steady force is reached exactly once it settles, at any speed. At rest G = C_s / v_N is very
large: the state barely moves, so the patch holds the force the deflection carries (parking on a slope), up to
the steady model's limit force, which the kinematic force reaches as soon as the wheel creeps at v_N.

Soft soil: the stiffness is the carcass stiffness in series with the soil's elastic shear, F_lim / K (the
initial slope of Janosi-Hanamoto, ref. 4.3, for a patch that translates as a whole), and the slip stiffness
follows from the same law (``soil_slip_stiffness``), so the state rides on the soil shear displacement.
"""

from __future__ import annotations

import math

STANDSTILL_SPEED = 1e-4  # v_N (m/s): a wheel holding a force creeps at a fraction of it
# damping ratio of the carcass against the mass its load carries once the wheel has stopped (standstill_damping):
# overdamped, so the spring-back of a braked stop is a slow return (50-70 mm/s in the 4x4 host), not a jerk.
# Critically damped (1) the return reached 0.2 m/s within 25 ms and lifted wheels in the host (issue 14; D30)
STANDSTILL_DAMPING_RATIO = 4.0
# ... only while the wheel turns slower than this share of low_speed: the damper's force turns the wheel too, and
# on a wheel spinning up from rest (|omega R| dithering about low_speed, 600 N m on sand) the overdamped carcass
# made the host's explicit wheel-spin update unstable (r^2 d dt / I ~ 12)
STANDSTILL_WHEEL_SHARE = 0.01


def slip_weight(rolling_speed: float, v_n: float) -> float:
    """Share of the steady force the kinematics ask for: 1 once the contact moves at ``v_n`` or more, 0 at rest.

    The steady models carry rolling resistance (compaction, R_x) even at zero slip; a wheel at rest has none,
    so the kinematic force goes to zero with the motion (Chrono's TMeasy ramps its rolling resistance the same
    way). Only the target of the deflection state is weighted: the force itself is the state's, with no fade.
    """
    return min(1.0, rolling_speed / v_n)


def kinematic_force(steady_force: float, slip: float, slip_stiffness: float, weight: float) -> float:
    """The target of the state: the steady model's force at the kinematic slip once the contact moves at v_N or
    more, and below that its linearisation C_s s (Rill's standstill form, F ~ dF0 s), so that at rest the
    slip velocity and the conductance G = C_s / V_T agree and the patch sticks (the state takes up the motion)."""
    return weight * steady_force + (1.0 - weight) * slip_stiffness * slip


def series_stiffness(carcass: float, soil: float) -> float:
    """Carcass and soil shear springs in series (N/m); a non-positive or infinite soil term means a rigid ground."""
    if not soil > 0.0 or math.isinf(soil):
        return carcass
    return carcass * soil / (carcass + soil)


def soil_shear_limit(cohesion: float, tan_phi: float, area: float, load: float) -> float:
    """Mohr-Coulomb limit force of the patch, c A + W tan(phi) (N)."""
    return cohesion * area + max(load, 0.0) * tan_phi


def soil_slip_stiffness(limit_force: float, contact_length: float, K: float) -> float:
    """dF/ds at zero slip from Janosi-Hanamoto (ref. 4.3): j = s x from the front of the patch, tau ~ tau_max j / K
    for j << K, integrated over the patch length L gives F_lim s L / (2 K) (N per unit slip)."""
    return limit_force * contact_length / (2.0 * K)


def numeric_slip_stiffness(force_of_slip, delta: float = 0.02) -> float:
    """dF/ds at zero slip of an empirical force function (N per unit slip), by a central difference."""
    return abs(force_of_slip(delta) - force_of_slip(-delta)) / (2.0 * delta)


def torque_lever(lever: float, kinematic_force: float, kinematic_torque: float, radius: float) -> float:
    """The lever (m) that turns the state's extra force into M_y: the steady model's -M_y / F_x at the kinematic
    slip while that force is well defined, else the last one (a wheel at rest keeps the lever of its last motion:
    the compaction part of a locked wheel's force passes through the axle, its shear part does not).
    Bounded to [0, 2 R]."""
    if abs(kinematic_force) > 1.0:
        lever = -kinematic_torque / kinematic_force
    return min(max(lever, 0.0), 2.0 * radius)


def secant_slip_stiffness(target_force: float, slip: float, slip_stiffness: float) -> float:
    """|F / s| of the steady characteristic at the kinematic slip, at most its initial slope C_s (N per unit slip).

    TMeasy's first-order dynamics write the steady force as F = (F/s) s with the secant F/s of the generalised
    slip (Rill, "Road Vehicle Dynamics", first-order tire dynamics; Chrono's ``ChTMeasyTire`` passes it as
    ``fos``), not the initial slope: a sliding patch (large s, saturated F) has a small conductance, so the state
    follows the sliding force within a fraction of a second instead of holding a braking force after the stop.
    Near zero slip (and at rest, where the target is C_s s) it is the initial slope."""
    if abs(target_force) >= slip_stiffness * abs(slip):
        return slip_stiffness
    return abs(target_force) / abs(slip)


def standstill_damping(damping: float, stiffness: float, load: float, hub_speed: float, wheel_speed: float,
                       low_speed: float, dt: float = 0.0) -> float:
    """The damper (N s/m) of the state: the tire's d_x, rising to STANDSTILL_DAMPING_RATIO times the critical
    damping 2 sqrt(c m) of the carcass spring against the mass it carries, m = F_z / g, when the wheel has stopped
    turning and the hub is slow.

    A wheel braked to rest holds its carcass deflection; the vehicle then rides on that spring: with d_x alone the
    mode is weakly damped (zeta ~ 0.1), so the vehicle rocks on its tires and Fx changes sign. Overdamped, the
    stored deflection is returned once, slowly and without overshoot. The wheel's load stands in for the mass it
    carries (the tire does not know the vehicle). The extra damping fades in linearly as the wheel's rolling speed
    ``wheel_speed`` (|omega R|) falls below ``low_speed`` and the hub speed falls below the speed scale of that
    mode, 2 F_z / sqrt(c m) (twice the peak speed of the undamped mode released from a spring force F_z, friction
    coefficient 1), or ``low_speed`` if larger. The scale is fixed by the load, not by the spring force, so the
    damping does not fade out while the deflection returns. A wheel that still turns keeps d_x (finding 7's wheel),
    and the damping changes no steady force (x' = 0 at steady state). With the communication step ``dt`` the extra
    damping is at most m / dt: beyond it a host that couples explicitly (velocity += dt F / m) overshoots the
    damper every step and the vehicle zig-zags at rest (20-50 um per 10 ms step in the 4x4 host at zeta = 4)."""
    spin = STANDSTILL_WHEEL_SHARE * low_speed
    if wheel_speed >= spin or load <= 0.0:  # the common case, a turning wheel: d_x (runs twice per step)
        return damping
    impedance = math.sqrt(stiffness * load / 9.80665)
    band = max(low_speed, 2.0 * load / impedance)
    share = (1.0 - wheel_speed / spin) * max(0.0, 1.0 - hub_speed / band)
    target = 2.0 * STANDSTILL_DAMPING_RATIO * impedance
    if dt > 0.0:
        target = min(target, load / 9.80665 / dt)
    return damping + share * max(0.0, target - damping)


def advance(spring_force: float, target_force: float, slip_stiffness: float, normalising_speed: float,
            loading_stiffness: float, unloading_stiffness: float, damping: float,
            dt: float) -> tuple[float, float]:
    """One step of the deflection state, kept as its spring force S = c x (N), with the target force and the
    conductance held: (new S, force on the wheel).

    ``slip_stiffness`` is the secant F/s at the kinematic slip (``secant_slip_stiffness``), ``normalising_speed``
    V_T (rolling speed plus v_N, > 0). Loading (the target beyond S in S's direction)
    deflects the carcass and the soil's elastic shear in series, ``loading_stiffness``; unloading springs back
    through the carcass alone, ``unloading_stiffness``: the soil's shear displacement is plastic once it slid
    (Janosi-Hanamoto describes loading only), so a wheel that stopped sliding gives back only the carcass
    deflection. The force is c x + d x' at the end of the step, (G S + d F_kin) / (d + G): the state's spring
    force at rest, tending to the kinematic force when the damper is much stiffer than the slip (fast rolling).
    """
    loading = target_force * spring_force >= 0.0 and abs(target_force) >= abs(spring_force)
    stiffness = loading_stiffness if loading else unloading_stiffness
    resist = damping + slip_stiffness / normalising_speed
    if resist <= 0.0:  # neither damper nor slip stiffness (no contact): the carcass follows the force at once
        return target_force, target_force
    # S' = c (F_kin - S) / (d + G): a first-order lag of S towards F_kin, solved exactly
    spring_force = target_force + (spring_force - target_force) * math.exp(-dt * stiffness / resist)
    return spring_force, spring_force + damping * (target_force - spring_force) / resist


def deflect(spring_force: float, steady_force: float, slip: float, slip_stiffness: float, weight: float,
            normalising_speed: float, loading_stiffness: float, unloading_stiffness: float, damping: float,
            dt: float, first: bool) -> tuple[float, float, float]:
    """One step of a deflection state from the steady model's force at the kinematic slip (either axis, one sign
    convention: F ~ C_s s near zero slip): (new spring force, force on the wheel, the target). A model starts
    settled (``first``)."""
    target = kinematic_force(steady_force, slip, slip_stiffness, weight)
    if first:
        spring_force = target
    spring_force, force = advance(spring_force, target, secant_slip_stiffness(target, slip, slip_stiffness),
                                  normalising_speed, loading_stiffness, unloading_stiffness, damping, dt)
    return spring_force, force, target

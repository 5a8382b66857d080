"""Tire-rim slip (seed 003, Collings et al. 2024; reference section 12): a bead that transmits a limited torque,
for every tire model.

Bead (decisions D14 and D33; reference 12.4 candidate made concrete): Coulomb friction at the
bead seat, as seed 003's contact ("the peak tangential force ... was mu F_z"). The inflation pressure
presses the beads onto the rim over the sidewall's pressure area; the vertical load, which a pneumatic tire
carries by a drop of the carcass cord tension in the loaded sector, takes part of that seating force off the
beads there (issue 15). So the torque the bead can transmit is

    T_cap = mu_rim max(A_seat p_inf - (k_unseat - c_z) F_z, 0) r_b,

r_b the bead (rim) radius R_u - H, A_seat = k_seat 2 pi (r_b H + H^2/4) the annulus from the bead to mid
section height on both sides, k_unseat the seat force lost per newton of vertical load, c_z an optional
vertical-load seating share (default 0). Seed 003's trends follow: less rim slip with higher mu_rim and p_inf
(capacity up); more with higher drawbar and vertical load (the torque demand grows with both, the capacity
falls with the load); none with speed (no speed term); more on soil, whose motion resistance adds to the
demand. Not in partial slip on the loam since issue 13's physics: a carcass held back by the bead runs braked
(slip about -0.3 to -0.4), where the soil's torque demand grows with p_inf about as fast as the capacity, so at
a held speed 276 kPa slips less than 379 kPa; seed 003's own pressure cases (60 % drawbar, stationary wheel)
hold.

Drawbar (D14, re-read under issue 15): seed 003's F_x is "the towed weight used in a tire-rim slip test",
applied at the rim centre, in % with no reference quantity; read as a fraction of F_z. Either way the rig's
torque demand is bounded by what the ground transmits: seed 003's own tire-soil contact is Coulomb with
mu = 0.6 ("the peak tangential force transmitted ... was mu F_z"), and with the terramechanics model the
315/80R22.5 on the seed's loam pulls at most 0.17 F_z net (at zero slip; slip-sinkage lowers it) and passes at
most 12.9 kN m at 41 kN. A drawbar the soil cannot hold slows the wheel until it spins on the soil (seed
003's sensor then switches the drawbar off), so the bead then passes the soil's largest torque
(``soil_torque_demand``). Read as a fraction of the largest pull instead, the demand would still vary only
from 10.9 to 12.6 kN m over 20-90 %, where the seed's cases need a ratio above 1.5 (20 % at mu 0.2 holds,
90 % at mu 0.3 slips): neither reading gives the seed's drawbar threshold in this chain.

Calibration (``SEED003_OBSERVATIONS``, ``CHAIN_MISSES``, tested, issue 15): in the full chain (terramechanics model,
goodyear_rhd_315_80r22_5 on upland_sandy_loam_seed003; the hard surface with rolling resistance 0.01 F_z and
the seed's Coulomb mu 0.6), the bead slips when its capacity is below the demand. With K = A_seat r_b and
C = -k_unseat r_b, 14 of the 15 reported cases hold for (K, C) in a polygon (K 0.183-0.235 m^3, C -1.16 to
-0.64 m); the one case of partial slip (29 %, soil, 30 %, mu 0.05, 482 kPa, 13 kN) puts the bead at its limit
there, which cuts the polygon to K 0.1960-0.1977 m^3, C -0.823 to -0.760 m, and k_seat = 1.248, k_unseat = 2.77
is that segment's middle. The 15th case cannot hold in this chain with any bead (``CHAIN_MISSES``): 20 % and
40 % drawbar at mu 0.2, 379 kPa, 41 kN have the same demand (neither can be held by the soil), and the seed
reports none and slip. Without the load term (k_unseat 0) at most 12 hold (k_seat 0.688-0.721), as before.

In a step the rim spin omega_rim is the input. When the tire model's torque demand -My at omega_rim exceeds
T_cap, the carcass spins at the omega_tire for which |My| = T_cap: found by bracketing and Brent's method on
trial steps of the model (``step(..., commit=False)``: the transient state and terrain are untouched), then
committed. This is quasi-static in the bead (no carcass inertia): the carcass settles within the step, which
holds for communication steps longer than the carcass-on-bead spin-up time (milliseconds). A model whose force
lags its slip (STIREMOD's LONGLAG) may not reach the limit within one step; the carcass then sits at its bound
(at rest when driven, twice free rolling when braked) until the lag catches up. The rim-slip rate
is seed 003 eq. 1 (torque driving the tire) or eq. 2 (braking), as a fraction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .empirical import default_vertical_stiffness
from .parameters import Tire
from .specs import BEAD_SPECS, check_value
from .steady import OperatingPoint
from .tire_model import TireModel, TransientResult, WheelInputs, check_step

SEAT_FACTOR = 1.248  # k_seat, calibrated with UNSEAT_FACTOR on seed 003 in the full chain (module docstring)
UNSEAT_FACTOR = 2.77  # k_unseat: bead seat force lost per newton of vertical load (module docstring)
RHO_HARD = 0.01  # rolling resistance over load on seed 003's hard surface
GROUND_FRICTION = 0.6  # seed 003's Coulomb tire-ground contact friction

# seed 003 (ref. 12.3): surface, drawbar fraction of F_z, mu_rim, p_inf (Pa), F_z (N), rim slip reported
SEED003_OBSERVATIONS = [
    ("soil", 0.2, 0.2, 379e3, 41e3, False), ("soil", 0.4, 0.2, 379e3, 41e3, True),
    ("soil", 0.6, 0.2, 379e3, 41e3, True), ("soil", 0.9, 0.3, 379e3, 41e3, True),
    ("soil", 0.9, 0.4, 379e3, 41e3, False), ("soil", 0.6, 0.2, 482e3, 41e3, True),
    ("soil", 0.6, 0.2, 758e3, 41e3, False), ("soil", 0.6, 0.2, 276e3, 27e3, True),
    ("soil", 0.6, 0.2, 379e3, 27e3, False), ("soil", 0.6, 0.2, 276e3, 13e3, False),
    ("hard", 0.4, 0.2, 379e3, 41e3, False), ("soil", 0.3, 0.05, 379e3, 13e3, True),
    ("hard", 0.3, 0.05, 276e3, 13e3, False), ("soil", 0.3, 0.05, 758e3, 27e3, True),
    ("hard", 0.3, 0.05, 482e3, 27e3, True),
]
# the seed's one case of partial slip (29 %): surface, drawbar, mu_rim, p_inf (Pa), F_z (N); the calibration puts
# the bead at its limit there (module docstring)
SEED003_PARTIAL = ("soil", 0.3, 0.05, 482e3, 13e3)
# the cases the full chain cannot reproduce with any bead, and why (index: reason)
CHAIN_MISSES = {
    0: "the soil cannot hold 20 % of 41 kN (at most 17.1 %): the wheel spins on it at 12.93 kN m, the same "
       "demand as at 40 % (case 1, slip) with the same mu_rim, p_inf and F_z, so no bead separates the two",
}


@dataclass(frozen=True)
class Bead:
    """Tire-rim contact. ``friction`` 0 is the ideal bead (rim slip off)."""

    friction: float = 0.0  # mu_rim (seed 003 studied 0.1-0.9)
    seat_area: float = 0.0  # A_seat (m^2); 0: k_seat times the geometric annulus of the tire
    bead_radius: float = 0.0  # r_b (m); 0: R_u - H
    load_share: float = 0.0  # c_z

    def __post_init__(self):
        for key, spec in BEAD_SPECS.items():
            check_value(f"rim.{key}", getattr(self, key), spec)

    @property
    def ideal(self) -> bool:
        return self.friction == 0.0

    def for_tire(self, tire: Tire) -> Bead:
        """This bead with the geometric defaults of ``tire`` filled in."""
        r_b = self.bead_radius or tire.unloaded_radius - tire.section_height
        H = tire.unloaded_radius - r_b
        area = self.seat_area or SEAT_FACTOR * 2.0 * math.pi * (r_b * H + 0.25 * H * H)
        return replace(self, seat_area=area, bead_radius=r_b)

    def capacity(self, pressure: float, load: float) -> float:
        """T_cap (N m) at inflation ``pressure`` (Pa) and vertical ``load`` (N); inf for the ideal bead."""
        if self.ideal:
            return math.inf
        seat = self.seat_area * pressure + (self.load_share - UNSEAT_FACTOR) * max(load, 0.0)
        return self.friction * max(seat, 0.0) * self.bead_radius


def rim_slip_rate(omega_rim: float, omega_tire: float) -> float:
    """Seed 003 eqs. 1-2 as a fraction: the faster of rim and tire is the reference (0 .. 1)."""
    if abs(omega_rim) >= abs(omega_tire):  # eq. 1, the rim drives the tire
        return 0.0 if omega_rim == 0.0 else 1.0 - omega_tire / omega_rim
    return 1.0 - omega_rim / omega_tire  # eq. 2, the tire overruns a braked rim


def hard_surface_demand(drawbar: float, load: float, loaded_radius: float) -> float:
    """Seed 003's hard-surface rig: drawbar plus rolling resistance, at most what the Coulomb contact passes."""
    return min(drawbar + RHO_HARD, GROUND_FRICTION) * load * loaded_radius


def soil_torque_demand(soil_tire, drawbar: float, load: float, pressure: float) -> float:
    """Torque (N m) the bead passes in seed 003's soil rig, from a steady tire model on the soil
    (``steady.SteadyTire``): at the slip where the net pull holds drawbar * F_z; if no slip does, the wheel
    slows until it spins on the soil, passing the largest torque the soil transmits (module docstring)."""
    def point(slip: float):
        return soil_tire.at_load(load, OperatingPoint(slip_ratio=slip, inflation_pressure=pressure))

    slips = [-0.5 + 0.05 * i for i in range(31)]
    pulls = [point(s).Fx for s in slips]
    best = max(range(len(slips)), key=pulls.__getitem__)
    if pulls[best] < drawbar * load:
        return max(-point(s).My for s in slips if s >= 0.0)
    from scipy.optimize import brentq  # here, not at module level: scipy.optimize costs 0.2-0.5 s at instantiate

    slip = brentq(lambda s: point(s).Fx - drawbar * load, slips[0], slips[best], xtol=1e-7)
    return -point(slip).My


def chain_slips(bead: Bead, surface: str, drawbar: float, load: float, pressure: float, soil_tire) -> bool:
    """Does seed 003's rig slip in the full chain? Soil: the demand from ``soil_tire``; hard: the bounded rig."""
    if surface == "soil":
        demand = soil_torque_demand(soil_tire, drawbar, load, pressure)
    else:
        tire = soil_tire.tire
        demand = hard_surface_demand(drawbar, load, tire.unloaded_radius - load / default_vertical_stiffness(tire))
    return demand > bead.capacity(pressure, load)


class RimSlipTire:
    """Any tire model behind a bead of limited torque; the same interface (tire_model.TireModel) as the model it
    wraps, ``inner``."""

    def __init__(self, inner: TireModel, bead: Bead):
        inner.quasi_static_carcass = True  # the bead solve needs a torque that follows the carcass spin
        self.inner = inner
        self.bead = bead.for_tire(inner.tire)
        self.name = inner.name
        self.used_inputs = inner.used_inputs | {"omega", "inflation_pressure"}  # the bead capacity reads p_i
        self.uses_soil = inner.uses_soil
        self.uses_surface = inner.uses_surface

    # --- the common interface, forwarded ---------------------------------------------------------
    @property
    def tire(self):
        return self.inner.tire

    @property
    def state(self):
        return self.inner.state

    @state.setter
    def state(self, value):
        self.inner.state = value

    def set_soil(self, soil) -> None:
        self.inner.set_soil(soil)

    def __getattr__(self, name):  # model-specific extras (set_surface, out_of_range_seen, terrain, ...)
        return getattr(self.__dict__["inner"], name)

    def to_data(self) -> dict:
        return self.inner.to_data()  # the bead is quasi-static: no state of its own

    def from_data(self, data: dict) -> None:
        self.inner.from_data(data)

    # --- stepping ---------------------------------------------------------------------------------
    def step(self, w: WheelInputs, dt: float, *, commit: bool = True) -> TransientResult:
        """As ``TireModel.step``: the inputs are checked once here, the trial steps of the model do not repeat it."""
        check_step(w, dt)
        return self.step_checked(w, dt, commit=commit)

    def step_checked(self, w: WheelInputs, dt: float, *, commit: bool = True) -> TransientResult:
        """``step`` without the boundary check, as ``TireModel.step_checked`` (the FMU checked at fmi2Set*)."""
        trial = self.inner.step_checked(w, dt, commit=False)
        limit = self.bead.capacity(w.inflation_pressure, trial.state.Fz)
        demand = -trial.state.My  # torque the rim must pass to the carcass (no carcass inertia)
        if abs(demand) <= limit:
            result = self.inner.step_checked(w, dt, commit=commit) if commit else trial
            return replace(result, bead_torque_limit=limit, carcass_omega=w.omega)
        target = math.copysign(limit, demand)

        def excess(omega: float) -> float:
            return -self.inner.step_checked(replace(w, omega=omega), dt, commit=False).state.My - target

        # the demand grows with the carcass spin. Driving through the bead, the carcass falls back towards rest;
        # braking, it overruns the rim, at most to twice the free-rolling spin.
        speed = math.hypot(w.vx, w.vy)
        sense = math.copysign(1.0, w.omega if w.omega != 0.0 else (w.vx or 1.0))
        overrun = max(2.0 * speed / self.tire.unloaded_radius, 1.0)
        lower = demand > 0.0  # a lower spin lowers the demand
        if lower == (sense > 0.0):
            bound = 0.0
        else:
            bound = w.omega + (-overrun if lower else overrun)
        # walk towards the bound; a spin the model cannot evaluate (e.g. a load it cannot carry) ends the walk
        near, omega_tire = w.omega, None
        for fraction in (0.125, 0.25, 0.5, 0.75, 1.0):
            far = w.omega + fraction * (bound - w.omega)
            try:
                crossed = (excess(far) > 0.0) != lower
            except ValueError:
                break
            if crossed:
                a, b = sorted((near, far))
                from scipy.optimize import brentq  # only when the bead slips (import cost at instantiate)

                omega_tire = brentq(excess, a, b, xtol=1e-12 * max(abs(a), abs(b), 1.0), rtol=1e-12)
                break
            near = far
        if omega_tire is None:
            # a lagged model whose force cannot follow within this step: the carcass sits at the last spin
            # reached and the ground torque exceeds the limit until the lag catches up (no carcass inertia)
            omega_tire = near
        result = self.inner.step_checked(replace(w, omega=omega_tire), dt, commit=commit)
        return replace(result, bead_torque_limit=limit, carcass_omega=omega_tire,
                       rim_slip_rate=rim_slip_rate(w.omega, omega_tire))

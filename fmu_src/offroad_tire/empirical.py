"""What the empirical tire models (STIREMOD, sand magic formula) share: kinematics, vertical load, outputs.

The empirical models give horizontal forces from slip and load; they have no soil contact geometry. This
base turns wheel-centre kinematics into slip in the frame of travel (reversing is forward travel of the wheel
turned by 180 deg about z, as in ``transient.TransientTire``), supplies the vertical load (a linear tire
spring over the terrain surface in kinematic mode, the prescribed load in load mode), carries the longitudinal
force through the shared deflection state (``carcass.py``), fades the lateral forces at rest and fills the
common ``TransientResult``. Outputs a model cannot compute take
the values documented in docs/models.md ("What each model cannot compute").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import carcass
from .contact import ContactState
from .parameters import Soil, Tire
from .specs import SETTING_SPECS, check_value
from .tire_model import ModelSettings, TireModel, TransientResult, WheelInputs, check_settings, travel_frame
from .transient import TerrainMemory


def default_vertical_stiffness(tire: Tire) -> float:
    """Estimate of the tire's vertical stiffness (N/m): rated load over the nominal deflection f R_u.

    Reading seed 000 Table 2 f (``deflection_ratio``) as the deflection at the rated load gives 330 kN/m for
    the ContiTrac, 298 kN/m for the Wrangler HT and 854 kN/m for the 315/80R22.5, the usual magnitudes.
    """
    deflection = max(tire.deflection_ratio, 0.02) * tire.unloaded_radius
    return tire.rated_load / deflection


@dataclass
class Kinematics:
    """One step's wheel motion in the frame of travel (SI)."""

    direction: int  # +1 forward, -1 reversing
    v_x: float  # forward speed in the travel frame (>= 0 unless creeping backwards at rest)
    v_y: float  # lateral velocity in the travel frame
    roll: float  # omega * R in the travel frame
    slip: float  # Wong slip target, -1 (locked) .. 1 (spinning in place)
    tan_alpha: float  # tan of the slip angle target (v_y / |v_x|)
    distance: float  # ground rolled over in the step (m)
    fade: float  # lateral forces at rest: 0 at rest .. 1 once anything moves at low_speed
    Fz: float  # vertical load (N)
    deflection: float  # tire deflection (m)
    slip_angle_out: float  # atan2(v_lat, max(|v_long|, v_min)), the FMU's slip_angle output


class EmpiricalTire(TireModel):
    """Base of the empirical models: subclasses supply ``_advance`` and their own state."""

    # a slip-and-load fit: it reads no wheel position (no terrain memory) and no inflation input
    used_inputs = frozenset(("z", "vx", "vy", "yaw", "omega", "load", "terrain_z", "prior_rut_depth", "prior_passes"))

    def __init__(self, tire: Tire, soil: Soil | None = None, *, mode: str = "kinematic", low_speed: float = 0.05,
                 vertical_stiffness: float | None = None):
        check_settings(mode, low_speed)
        k = default_vertical_stiffness(tire) if vertical_stiffness in (None, 0.0) else vertical_stiffness
        check_value("vertical_stiffness", k, SETTING_SPECS["vertical_stiffness"])
        self.tire = tire
        self.soil = soil
        self.mode = mode
        self.low_speed = float(low_speed)
        self.vertical_stiffness = float(k)
        self.terrain = TerrainMemory()  # the common interface: empty, ruts pass through (terrain.rut_depth)

    @classmethod
    def from_settings(cls, tire: Tire, soil: Soil, settings: ModelSettings) -> EmpiricalTire:
        return cls(tire, soil, mode=settings.mode, low_speed=settings.low_speed,
                   vertical_stiffness=settings.vertical_stiffness)

    # --- kinematics ---------------------------------------------------------------------------
    def _kinematics(self, w: WheelInputs, dt: float, radius: float) -> Kinematics:
        v_min = self.standstill_speed
        v_long, v_lat, direction, v_x, v_y, roll_x, slip = travel_frame(w, radius, v_min)
        tan_alpha = max(-1e3, min(1e3, v_y / max(v_x, v_min)))
        R = self.tire.unloaded_radius
        if self.mode == "load":
            Fz = w.load
            deflection = min(Fz / self.vertical_stiffness, 0.5 * R)
        else:
            deflection = max(0.0, min(R - (w.z - w.terrain_z), 0.5 * R))
            Fz = self.vertical_stiffness * deflection
        fade = min(1.0, max(v_x, abs(roll_x), abs(v_y)) / v_min)
        return Kinematics(direction, v_x, v_y, roll_x, slip, tan_alpha, max(v_x, abs(roll_x)) * dt, fade, Fz,
                          deflection, math.atan2(v_lat, max(abs(v_long), v_min)))

    def _deflection(self, x: float, k: Kinematics, net: float, slip_stiffness: float, dt: float,
                    first: bool) -> tuple[float, float, float]:
        """(new spring force, Fx in W, the kinematic target in W) of the shared deflection state (carcass.py) for the
        net travel-frame force ``net`` at the kinematic slip; the carcass alone is the spring (no soil shear)."""
        rolling = max(k.v_x, abs(k.roll))
        target = k.direction * carcass.kinematic_force(net, k.slip, slip_stiffness,
                                                       carcass.slip_weight(rolling, carcass.STANDSTILL_SPEED))
        c = self.tire.longitudinal_stiffness
        if first:
            x = target
        damping = carcass.standstill_damping(self.tire.longitudinal_damping, c, k.Fz, k.v_x, abs(k.roll),
                                              self.low_speed, dt)
        x, Fx = carcass.advance(x, target, carcass.secant_slip_stiffness(target, k.slip, slip_stiffness),
                                rolling + carcass.STANDSTILL_SPEED, c, c, damping, dt)
        return x, Fx, target

    def _lateral_deflection(self, y: float, k: Kinematics, net: float, force_of_tan, dt: float,
                            first: bool) -> tuple[float, float]:
        """(new spring force, Fy in W) of the shared lateral deflection state (carcass.py) for the travel-frame
        lateral force ``net`` at the kinematic slip angle; ``force_of_tan`` is the model's lateral force as a
        function of tan(alpha), for the slip stiffness. The carcass alone is the spring (no soil shear)."""
        rise = force_of_tan(0.02) - force_of_tan(-0.02)
        c = self.tire.lateral_stiffness
        damping = carcass.standstill_damping(self.tire.lateral_damping, c, k.Fz, math.hypot(k.v_x, k.v_y),
                                              abs(k.roll), self.low_speed, dt)
        y, Fy, _ = carcass.deflect(y, k.direction * net, math.copysign(1.0, rise) * k.direction * k.tan_alpha,
                                   abs(rise) / 0.04, k.fade, k.v_x + carcass.STANDSTILL_SPEED, c, c, damping, dt,
                                   first)
        return y, Fy

    # --- output -------------------------------------------------------------------------------
    def _result(self, w: WheelInputs, k: Kinematics, slip_ratio: float, *, gross: float, resistance: float,
                lateral: float, lateral_resistance: float, Mz: float, contact_length: float,
                out_of_range: bool = False, longitudinal: tuple[float, float] | None = None,
                lateral_force: float | None = None) -> TransientResult:
        """Travel-frame forces to the W-frame result. Fx = gross - resistance; lateral resistance is part of Fy.

        The forces act at the contact centre, the loaded radius below the wheel centre: My = -r Fx_gross (the
        resistance is taken to pass through the axle, as compaction does in the terramechanics model) and
        Mx = r Fy. As in ``TransientTire``, gross_traction, compaction_resistance and lateral_shear_force stay in
        the frame of travel; bulldozing_force (here the lateral resistance) is turned with Fy. ``longitudinal``:
        (Fx in W, its kinematic target in W) from ``_deflection``; the difference acts at the contact.
        ``lateral_force``: Fy in W from ``_lateral_deflection`` (it replaces the faded lateral force).
        """
        d, f = k.direction, k.fade
        r = self.tire.unloaded_radius - k.deflection
        Fx_w, target = longitudinal if longitudinal is not None else (d * (gross - resistance) * f,) * 2
        wx = carcass.slip_weight(max(k.v_x, abs(k.roll)), carcass.STANDSTILL_SPEED) if longitudinal is not None else f
        Fy = (lateral + lateral_resistance) * f if lateral_force is None else d * lateral_force
        state = ContactState(
            Fx=Fx_w, Fy=d * Fy, Fz=k.Fz, Mx=d * r * Fy, My=-d * r * gross * wx - r * (Fx_w - target), Mz=Mz * f,
            sinkage=0.0, entry_angle=0.0, exit_angle=0.0, max_stress_angle=0.0, max_normal_stress=0.0,
            contact_length=contact_length if k.Fz > 0.0 else 0.0, deflection=k.deflection, rolling_radius=r,
            flexible=bool(k.deflection > 0.0), gross_traction=gross * wx, compaction_resistance=resistance * wx,
            lateral_shear_force=lateral * f, bulldozing_force=d * lateral_resistance * f,
            bulldozing_Mx=0.0, bulldozing_Mz=0.0, driving_torque=d * r * gross * wx,
            slip_ratio=slip_ratio, slip_angle=math.atan(k.tan_alpha), exponent=0.0, rut_surface=0.0)
        passes = w.prior_passes + (1 if k.Fz > 0.0 else 0)
        return TransientResult(state, slip_ratio, k.slip_angle_out, passes, w.prior_rut_depth, d,
                               out_of_range=out_of_range)

    @staticmethod
    def geometric_contact_length(radius: float, deflection: float) -> float:
        """Chord of the unloaded circle at the deflected flat, 2 sqrt(delta (2R - delta))."""
        return 2.0 * math.sqrt(max(deflection * (2.0 * radius - deflection), 0.0))

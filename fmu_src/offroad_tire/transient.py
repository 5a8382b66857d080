"""Behaviour over time: slip relaxation, bulldozing build-up and terrain memory.

Knows nothing of FMI. ``TransientTire.step(inputs, dt)`` takes the wheel-centre kinematics of one
communication step and returns the contact state at its end. The state equations are linear first-order
lags in time or travelled distance with inputs held over the step, integrated exactly (exponential
update), so the result is stable for any step and converges as the step shrinks.
"""

from __future__ import annotations

import ctypes
import math
import struct
from collections import OrderedDict
from dataclasses import dataclass

from . import carcass
from . import native as native_core
from .parameters import Soil, Tire
from .specs import INPUT_SPECS, OPERATING_POINT_SPECS, SETTING_SPECS, check_value
from .steady import OperatingPoint, SteadyTire
from .tire_model import (ModelSettings, TireModel, TransientResult, WheelInputs, check_settings, check_step,
                         register_model, travel_frame)

__all__ = ["INPUT_RANGES", "TerrainMemory", "TransientResult", "TransientState", "TransientTire", "WheelInputs",
           "check_settings", "check_step", "travel_frame"]


# field -> (low, high, unit) of the WheelInputs with a range (specs.INPUT_SPECS); every field must be finite. The FMU
# declares the same ranges for its inputs from this table (fmu_src/OffroadTire.py).
INPUT_RANGES = {name: (spec.low, spec.high, spec.unit) for name, spec in INPUT_SPECS.items()
                if math.isfinite(spec.low + spec.high)}

# slip difference (kinematic - relaxed) below which the contact's steady force stands for the force at the kinematic
# slip (no second steady solve): the force error is at most the slip stiffness times this, 0.2 % of F_lim on sand
KINEMATIC_SLIP_TOLERANCE = 1e-3

# carcass_step.c (the deflection states' step, compiled; the Python of _longitudinal / _lateral is its reference):
# its io packed and read by struct, one call each way
_CARCASS_IO = ctypes.c_double * (native_core.CARCASS_INPUTS + native_core.CARCASS_OUTPUTS)
_pack_carcass = struct.Struct(f"{native_core.CARCASS_INPUTS}d").pack_into
_unpack_carcass = struct.Struct(f"{native_core.CARCASS_OUTPUTS}d").unpack_from
_CARCASS_OFFSET = native_core.CARCASS_INPUTS * ctypes.sizeof(ctypes.c_double)



@dataclass
class TransientState:
    """Everything the tire remembers between steps (plain numbers: saved and restored as data)."""

    slip_ratio: float = 0.0  # relaxed Wong slip, in the frame of travel
    tan_slip_angle: float = 0.0  # relaxed tan(alpha), W frame (unchanged when the travel direction flips)
    bulldozing_force: float = 0.0  # built-up lateral bulldozing force, forward-travel frame (N)
    bulldozing_Mx: float = 0.0
    bulldozing_Mz: float = 0.0
    travelled: float = 0.0  # distance rolled over the ground (m)
    cell: tuple[int, int] | None = None  # terrain cell under the hub
    cell_sinkage: float = 0.0  # deepest sinkage reached in that cell on this pass
    initialised: bool = False
    load_depth: float = 0.0  # load mode: depth of the tire bottom found last step, the next solve's start (m)
    sinkage_slip: float = 0.0  # slip of the slip-sinkage exponent, lagged over one contact length (D22)
    contact_length: float = 0.0  # last step's contact length (m), the lag distance of sinkage_slip
    normal_load: float = 0.0  # last step's Fz (N): bounds the carcass wind-up (D23)
    carcass_force: float = 0.0  # spring force of the longitudinal deflection state, W frame (N): carcass.py
    carcass_lever: float = 0.0  # lever that turns the state's force into M_y (m): carcass.torque_lever
    lateral_force: float = 0.0  # spring force of the lateral deflection state, W frame (N): carcass.py
    # cells this pass left within a wheel radius of the hub: (key, depth and passes recorded before this pass,
    # this pass's deepest sinkage there). Soil that close is still this pass's contact and rut: a hub that comes
    # back into it (a stop's spring-back, rocking over a cell edge, the start of a reversal) goes on with this pass
    own_cells: tuple = ()

    def copy(self) -> "TransientState":
        # every field is a number, a bool or a tuple: a shallow copy of the instance dict is a full copy, at a
        # fifth of dataclasses.replace's cost (it runs twice per FMU step)
        new = object.__new__(TransientState)
        new.__dict__.update(self.__dict__)
        return new


class TerrainMemory:
    """Ruts left on the ground: deepest sinkage and pass count per square cell, bounded in size.

    The oldest cells are forgotten first once ``max_cells`` are stored (default 200 000 cells, 10 km of
    track at 5 cm), so memory stays bounded over any run.
    """

    def __init__(self, cell_size: float = 0.05, max_cells: int = 200_000):
        self.cell_size = cell_size
        self.max_cells = max_cells
        self.cells: OrderedDict[tuple[int, int], tuple[float, int]] = OrderedDict()

    def key(self, x: float, y: float) -> tuple[int, int]:
        return (math.floor(x / self.cell_size), math.floor(y / self.cell_size))

    def get(self, key: tuple[int, int]) -> tuple[float, int]:
        return self.cells.get(key, (0.0, 0))

    def restore(self, key: tuple[int, int], depth: float, passes: int) -> None:
        """Put back a cell's record as it was before ``record_pass`` (the pass goes on in it)."""
        self.cells.pop(key, None)
        if passes:
            self.cells[key] = (depth, passes)

    def record_pass(self, key: tuple[int, int], sinkage: float) -> None:
        depth, passes = self.cells.pop(key, (0.0, 0))
        self.cells[key] = (max(depth, sinkage), passes + 1)
        while len(self.cells) > self.max_cells:
            self.cells.popitem(last=False)

    def to_data(self) -> list:
        return [[k[0], k[1], v[0], v[1]] for k, v in self.cells.items()]

    def from_data(self, data: list) -> None:
        self.cells = OrderedDict(((int(a), int(b)), (float(d), int(p))) for a, b, d, p in data)


@register_model
class TransientTire(TireModel):
    """One tire rolling over one soil, stepped in time: the semi-empirical terramechanics model (seed 000)."""

    name = "terramechanics"
    used_inputs = frozenset(("x", "y", "z", "vx", "vy", "yaw", "omega", "load", "terrain_z", "inflation_pressure",
                             "prior_rut_depth", "prior_passes"))
    uses_soil = True

    def __init__(self, tire: Tire, soil: Soil, *, mode: str = "kinematic", low_speed: float = 0.05,
                 cell_size: float = 0.05, max_cells: int = 200_000):
        check_settings(mode, low_speed)
        check_value("cell_size", cell_size, SETTING_SPECS["cell_size"])
        check_value("max_cells", max_cells, SETTING_SPECS["max_cells"])
        self.mode = mode
        self.low_speed = low_speed
        self._use(SteadyTire(tire, soil))
        self.terrain = TerrainMemory(cell_size, max_cells)
        self.state = TransientState()

    @classmethod
    def from_settings(cls, tire: Tire, soil: Soil, settings: ModelSettings) -> TransientTire:
        return cls(tire, soil, mode=settings.mode, low_speed=settings.low_speed, cell_size=settings.cell_size,
                   max_cells=settings.max_cells)

    @property
    def tire(self) -> Tire:
        return self.steady.tire

    @property
    def soil(self) -> Soil:
        return self.steady.soil

    def set_soil(self, soil: Soil) -> None:
        # the FMU passes the same object every step: identity first spares the field-by-field comparison
        if soil is not self.steady.soil and soil != self.steady.soil:
            self._use(SteadyTire(self.steady.tire, soil))

    def _use(self, steady: SteadyTire) -> None:
        """Evaluate with ``steady`` from now on; the compiled deflection step (carcass_step.c) gets its constants."""
        self.steady = steady
        self._carcass_call = self._carcass_ctx = self._carcass_io = None
        if steady._native is not None:  # a steady core built compiled (native.py) has the deflection step too
            tire, soil = steady.tire, steady.soil
            self._carcass_ctx = (ctypes.c_double * native_core.CARCASS_CONSTANTS)(
                soil.cohesion, math.tan(soil.friction_angle), tire.width, soil.K_x, soil.K_y,
                tire.longitudinal_stiffness, tire.longitudinal_damping, tire.lateral_stiffness, tire.lateral_damping,
                self.low_speed, tire.unloaded_radius, carcass.STANDSTILL_SPEED, carcass.STANDSTILL_DAMPING_RATIO,
                carcass.STANDSTILL_WHEEL_SHARE)
            self._carcass_io = _CARCASS_IO()
            self._carcass_call = steady._native.carcass_step

    def _advance(self, st: TransientState, w: WheelInputs, dt: float, record: bool) -> TransientResult:
        """One step from ``st``; the terrain memory is written only if ``record`` (a committed step)."""
        # the tire, soil and dynamics choice read once: the properties behind them cost a call each per use
        tire, soil, deflection_state = self.steady.tire, self.steady.soil, self.deflection_state
        v_min = carcass.STANDSTILL_SPEED if deflection_state else self.low_speed  # = self.standstill_speed
        v_long, v_lat, direction, v_x, v_y, roll_x, slip_target = travel_frame(w, tire.unloaded_radius, v_min)
        # min / max of two floats written as conditional expressions below (the hot path): the builtins' value (they
        # keep the first argument unless the second is strictly smaller / larger) without the cost of a call
        roll = abs(roll_x)
        v_floor = v_min if v_min > v_x else v_x  # max(v_x, v_min)
        rolling = roll if roll > v_x else v_x  # max(v_x, |roll_x|)
        tan_target = v_lat / v_floor  # W frame: the lateral state does not flip with the travel direction
        distance = rolling * dt  # ground rolled over in this step
        speed_xy = math.hypot(v_x, v_y)
        expm1 = math.expm1  # tire_model.relaxed inlined below: value + (target - value) * -expm1(-progress / length)

        # a model starts settled at the first inputs over which time passes: a zero-length step (the FMU's
        # evaluation at fmi2ExitInitializationMode, before the host has moved the wheel to its start speed) leaves
        # the next step the first one (issue 14: the deflection states otherwise began from rest at speed)
        first = not st.initialised
        if first:
            st.slip_ratio, st.tan_slip_angle, st.initialised = slip_target, tan_target, dt > 0.0
            st.sinkage_slip = slip_target
        else:
            # relaxation lengths: first-order lags in the distance the contact moves over the ground (rolled, and
            # for the lateral lag also slid sideways), plus v_min so that they settle at rest. With the deflection
            # state the relaxed longitudinal slip only drives the slip-sinkage (D22): the force takes the kinematic
            # slip and its lag is the state (carcass.py, issue 14)
            rate = (rolling + v_min) * dt
            rate_y = ((roll if roll > speed_xy else speed_xy) + v_min) * dt
            value = st.slip_ratio
            st.slip_ratio = slip_ratio = value + (slip_target - value) * -expm1(-rate / tire.relaxation_length_x)
            value = st.tan_slip_angle
            tan_slip = value + (tan_target - value) * -expm1(-rate_y / tire.relaxation_length_y)
            # D23: the lag is the carcass winding up while the contact sticks. Once the lateral shear displacement
            # over the patch exceeds 3 K_y (Janosi shear 95 % developed) the contact slides and the force follows
            # the slip direction: the relaxed slip stays within that band of the current one
            span = st.contact_length
            if tire.relaxation_length_x > span:
                span = tire.relaxation_length_x
            band = 3.0 * soil.K_y / span
            if tire.lateral_compliance > 0.0:
                # nor can the carcass wind up beyond its deflection at the Mohr-Coulomb limit force, C_l F_lim:
                # tan(alpha) relaxes over sigma_y, so the band in tan(alpha) is C_l F_lim / sigma_y
                limit = soil.cohesion * st.contact_length * tire.width + st.normal_load * math.tan(
                    soil.friction_angle)
                band = min(band, tire.lateral_compliance * limit / tire.relaxation_length_y)
            low, high = tan_target - band, tan_target + band
            tan_slip = low if low > tan_slip else tan_slip
            st.tan_slip_angle = high if high < tan_slip else tan_slip
            # D22: slip-sinkage develops as fresh soil passes under the slipping tire, over one contact length
            value = st.sinkage_slip
            st.sinkage_slip = value + (slip_ratio - value) * -expm1(-rate / span)
        tan_slip = st.tan_slip_angle
        slip_angle = direction * math.atan(max(-1e3, min(1e3, tan_slip)))  # in the frame of travel
        # the steady solve (the contact's stress field: Fz at a fixed height, sinkage, M_y) takes the slip relaxed over
        # rolled distance with either dynamics; with the deflection state the force target below takes the
        # kinematic slip near rest (issue 14)
        slip = st.slip_ratio

        # ground memory: ruts in our own track (terrain cells) and what the host says other wheels left
        terrain = self.terrain
        size = terrain.cell_size
        key = (math.floor(w.x / size), math.floor(w.y / size))  # terrain.key
        own = None
        if key != st.cell:  # back into a cell this pass left: not a new pass (the record before it holds)
            own = next((c for c in st.own_cells if c[0] == key), None)
        cell_depth, cell_passes = (own[1], own[2]) if own else terrain.cells.get(key, (0.0, 0))  # terrain.get
        prior = w.prior_rut_depth
        memory = prior if prior > cell_depth else cell_depth
        height = w.z - w.terrain_z
        # built from checked inputs and bounded states, so the steady solve is not asked to check it again.
        # D24: the lateral slip q = v_y / max(omega R, v_x) from the relaxed tan(alpha) = v_y / max(v_x, v_min),
        # defined at 90 deg (v_x = 0) and for a locked wheel, where the slip angle alone does not say how fast
        # the wheel spins
        spin_floor = roll_x if roll_x > v_x else v_x
        spin_floor = v_min if v_min > spin_floor else spin_floor  # max(v_x, roll_x, v_min)
        lateral = direction * tan_slip * v_floor / spin_floor
        lateral = lateral if lateral < 1e6 else 1e6  # max(-1e6, min(1e6, lateral))
        lateral = lateral if lateral > -1e6 else -1e6
        sinkage_slip = st.sinkage_slip
        sinkage_slip = sinkage_slip if sinkage_slip < 1.0 else 1.0
        point = OperatingPoint(slip, slip_angle, memory, w.inflation_pressure,
                               sinkage_slip if sinkage_slip > -1.0 else -1.0, lateral)
        if self.mode == "load":
            state = self.steady.solve_load(w.load, point, guess=st.load_depth or None)
            st.load_depth = state.deflection + state.sinkage if state.Fz > 0.0 else 0.0
        else:
            if height.__class__ is not float or not -math.inf < height < math.inf:  # z - terrain_z may overflow
                check_value("hub_height", height, OPERATING_POINT_SPECS["hub_height"])
            state = self.steady.solve_height(height, point)

        # lateral bulldozing builds up over travelled distance (seed 002 X_c, ref. 10.3). It is a passive earth
        # resistance: it only opposes the lateral slip, so a wedge built up before the slip reversed is gone
        if st.bulldozing_force * state.bulldozing_force < 0.0:
            st.bulldozing_force = st.bulldozing_Mx = st.bulldozing_Mz = 0.0
        # over the distance the wheel moves into the soil it pushes: sideways sliding included (D24: at 90 deg the
        # wheel rolls over nothing and the wedge builds with the slide alone)
        pushed = (roll if roll > speed_xy else speed_xy) * dt
        build_up, X_c = pushed + v_min * dt, tire.bulldozing_length
        grown = -expm1(-build_up / X_c)  # the three relax over the same distance: one expm1 (the same double)
        value = st.bulldozing_force
        st.bulldozing_force = value + (state.bulldozing_force - value) * grown
        bull_mx, bull_mz = state.bulldozing_Mx, state.bulldozing_Mz
        value = st.bulldozing_Mx
        st.bulldozing_Mx = value + (bull_mx - value) * grown
        value = st.bulldozing_Mz
        st.bulldozing_Mz = value + (bull_mz - value) * grown

        Fy_contact = state.lateral_shear_force + st.bulldozing_force  # travel frame
        Mx_contact = state.Mx - bull_mx + st.bulldozing_Mx
        if deflection_state:
            # the targets of the states are the steady forces at the kinematic slips; the contact's stress field
            # follows the relaxed slips. Where they differ (a transient: braking onset, lock-up, a stop, a steering
            # input) a second solve at the kinematic slips gives the forces, carried by the contact's load
            q_kin = v_y / spin_floor  # D24 lateral slip, travel frame
            q_kin = q_kin if q_kin < 1e6 else 1e6
            q_kin = q_kin if q_kin > -1e6 else -1e6
            kinematic, kinematic_y = state.Fx, state.lateral_shear_force
            if abs(slip_target - slip) > KINEMATIC_SLIP_TOLERANCE or \
                    abs(q_kin - point.lateral_slip) > KINEMATIC_SLIP_TOLERANCE:
                kin = self.steady.solve_height(
                    tire.unloaded_radius - st.load_depth if self.mode == "load" else height,
                    OperatingPoint(slip_target, direction * math.atan(max(-1e3, min(1e3, tan_target))), memory,
                                   w.inflation_pressure, point.sinkage_slip, q_kin))
                scale = state.Fz / kin.Fz if kin.Fz > 0.0 else 0.0
                kinematic, kinematic_y = kin.Fx * scale, kin.lateral_shear_force * scale
            io = self._carcass_io
            if io is not None:  # compiled: the same arithmetic as the Python below, the same doubles
                _pack_carcass(io, 0, st.carcass_force, st.lateral_force, st.carcass_lever, kinematic, kinematic_y,
                              st.bulldozing_force, direction, slip_target, q_kin, v_x, v_y, roll_x, speed_xy, dt,
                              first, state.Fz, state.contact_length, state.Fx, state.My, state.rolling_radius,
                              Mx_contact, Fy_contact, state.Mz, bull_mz, st.bulldozing_Mz)
            if io is not None and self._carcass_call(self._carcass_ctx, io) == 0:
                st.carcass_force, st.lateral_force, st.carcass_lever, Fx, My, Fy, Mx, Mz, fade = \
                    _unpack_carcass(io, _CARCASS_OFFSET)
            else:  # no compiled core, or a division by zero the Python reports
                Fx, Fy, Mx, My, Mz, fade = self._deflection_forces(st, state, kinematic, kinematic_y, direction,
                                                                    slip_target, q_kin, v_x, v_y, roll_x, dt, first,
                                                                    Mx_contact, Fy_contact, bull_mz)
        else:
            # low-speed fade of the horizontal forces: they vanish with the slip velocities at rest; Fx with the
            # longitudinal motion only: a wheel sliding purely sideways has no Fx
            fade = min(1.0, max(v_x, abs(roll_x), abs(v_y)) / v_min)
            fade_x = min(1.0, max(v_x, abs(roll_x)) / v_min)
            Fx, My = direction * state.Fx * fade_x, direction * state.My * fade_x
            Fy, Mx = direction * Fy_contact * fade, direction * Mx_contact * fade
            Mz = (state.Mz - bull_mz + st.bulldozing_Mz) * fade
        # the steady solve returned a new ContactState that nothing else holds: the step's forces are written into
        # it rather than into a copy (dataclasses.replace was an eighth of a kinematic step). Only Fz, sinkage and
        # contact_length are read below, and they are not overwritten
        out = state
        out.Fx, out.Fy, out.Mx, out.My, out.Mz = Fx, Fy, Mx, My, Mz
        out.bulldozing_force = direction * st.bulldozing_force * fade
        out.patch_centre_x = direction * state.patch_centre_x

        # terrain: when the hub leaves a cell, the cell remembers this pass
        if st.cell is None:
            st.cell, st.cell_sinkage = key, 0.0
        if key != st.cell:
            st.cell, st.cell_sinkage = self._leave_cell(st, key, own, w.x, w.y, record)
        Fz, sinkage = state.Fz, state.sinkage
        if Fz > 0.0 and sinkage > st.cell_sinkage:  # max(st.cell_sinkage, sinkage)
            st.cell_sinkage = sinkage
        st.travelled += distance
        st.contact_length, st.normal_load = state.contact_length, 0.0 if 0.0 > Fz else Fz
        prior_passes, speed_long = w.prior_passes, abs(v_long)
        passes = (prior_passes if prior_passes > cell_passes else cell_passes) + (1 if Fz > 0.0 else 0)
        cell_sinkage = st.cell_sinkage
        return TransientResult(out, st.slip_ratio,
                               math.atan2(v_lat, v_min if v_min > speed_long else speed_long), passes,
                               cell_sinkage if cell_sinkage > memory else memory, direction)

    def _leave_cell(self, st: TransientState, key: tuple[int, int], own, x: float, y: float,
                    record: bool) -> tuple[tuple[int, int], float]:
        """The hub moves from ``st.cell`` into ``key``: the cell left records this pass, a cell of this pass that the
        hub comes back into (``own``) has that record taken back; the new cell and the sinkage this pass had there."""
        terrain, kept, resumed = self.terrain, st.own_cells, 0.0
        if own is not None:
            if record:
                terrain.restore(key, own[1], own[2])
            kept, resumed = tuple(c for c in kept if c[0] != key), own[3]
        depth, passes = terrain.get(st.cell)
        if record:
            terrain.record_pass(st.cell, st.cell_sinkage)
        kept += ((st.cell, depth, passes, st.cell_sinkage),)
        size, reach = terrain.cell_size, self.tire.unloaded_radius + terrain.cell_size
        st.own_cells = tuple(c for c in kept
                             if math.hypot((c[0][0] + 0.5) * size - x, (c[0][1] + 0.5) * size - y) <= reach)
        return key, resumed

    def _deflection_forces(self, st: TransientState, state, kinematic: float, kinematic_y: float, direction: int,
                           slip: float, q_kin: float, v_x: float, v_y: float, roll_x: float, dt: float, first: bool,
                           Mx_contact: float, Fy_contact: float, bull_mz: float) -> tuple:
        """(Fx, Fy, Mx, My, Mz, share of the steady forces the motion asks for) from both deflection states: the
        reference of carcass_step.c, and the path without a compiled core."""
        soil, tire = self.soil, self.tire
        limit = carcass.soil_shear_limit(soil.cohesion, math.tan(soil.friction_angle),
                                         tire.width * state.contact_length, state.Fz)
        Fx, My = self._longitudinal(st, state, limit, kinematic, direction, slip, v_x, roll_x, dt, first)
        Fy, moving = self._lateral(st, state, limit, direction * (kinematic_y + st.bulldozing_force),
                                   direction * q_kin, v_x, v_y, roll_x, dt, first)
        # the contact's moments with the motion; the state's extra lateral force acts at the contact, the
        # rolling radius below the hub
        Mx = direction * moving * Mx_contact + state.rolling_radius * (Fy - direction * moving * Fy_contact)
        Mz = (state.Mz - bull_mz + st.bulldozing_Mz) * moving
        return Fx, Fy, Mx, My, Mz, moving

    def _longitudinal(self, st: TransientState, state, limit: float, kinematic: float, direction: int, slip: float,
                      v_x: float, roll_x: float, dt: float, first: bool) -> tuple[float, float]:
        """Fx and My (W frame) from the deflection state riding on the soil shear (carcass.py, issue 14).
        ``state`` is the contact at the contact slip, ``kinematic`` the steady force (travel frame) at the
        kinematic slip ``slip``: the same number from low_speed up."""
        soil, tire = self.soil, self.tire
        rolling = max(v_x, abs(roll_x))
        weight = carcass.slip_weight(rolling, carcass.STANDSTILL_SPEED)
        slip_stiffness = carcass.soil_slip_stiffness(limit, state.contact_length, soil.K_x)
        # the steady model's force at the kinematic slip
        damping = carcass.standstill_damping(tire.longitudinal_damping, tire.longitudinal_stiffness, state.Fz,
                                             v_x, abs(roll_x), self.low_speed, dt)
        st.carcass_force, Fx, target = carcass.deflect(
            st.carcass_force, direction * kinematic, direction * slip, slip_stiffness, weight,
            rolling + carcass.STANDSTILL_SPEED, carcass.series_stiffness(tire.longitudinal_stiffness, limit / soil.K_x),
            tire.longitudinal_stiffness, damping, dt, first)
        # the force the state adds to the contact's steady force turns the wheel with the lever of that force
        contact = direction * weight * state.Fx
        torque = direction * weight * state.My
        st.carcass_lever = carcass.torque_lever(st.carcass_lever or state.rolling_radius, contact, torque,
                                                tire.unloaded_radius)
        return Fx, torque - st.carcass_lever * (Fx - contact)

    def _lateral(self, st: TransientState, state, limit: float, target: float, lateral_slip: float, v_x: float,
                 v_y: float, roll_x: float, dt: float, first: bool) -> tuple[float, float]:
        """(Fy in W, the share of the steady forces the motion asks for) from the lateral deflection state riding on
        the soil's lateral shear (carcass.py, issue 14). ``target`` is the steady Fy (W) at the kinematic slip,
        ``lateral_slip`` the kinematic q (D24) in W: F ~ -C_y q."""
        soil, tire = self.soil, self.tire
        weight = carcass.slip_weight(max(v_x, abs(roll_x), abs(v_y)), carcass.STANDSTILL_SPEED)
        damping = carcass.standstill_damping(tire.lateral_damping, tire.lateral_stiffness, state.Fz,
                                             math.hypot(v_x, v_y), abs(roll_x), self.low_speed, dt)
        st.lateral_force, Fy, _ = carcass.deflect(
            st.lateral_force, target, -lateral_slip, carcass.soil_slip_stiffness(limit, state.contact_length, soil.K_y),
            weight, max(v_x, abs(roll_x)) + carcass.STANDSTILL_SPEED,
            carcass.series_stiffness(tire.lateral_stiffness, limit / soil.K_y), tire.lateral_stiffness, damping, dt,
            first)
        return Fy, weight

    # --- state as data ------------------------------------------------------------------------
    def to_data(self) -> dict:
        st = self.state
        return {"state": [st.slip_ratio, st.tan_slip_angle, st.bulldozing_force, st.bulldozing_Mx, st.bulldozing_Mz,
                          st.travelled, list(st.cell) if st.cell else None, st.cell_sinkage,
                          st.initialised, st.load_depth, st.sinkage_slip, st.contact_length, st.normal_load,
                          st.carcass_force, st.carcass_lever, st.lateral_force,
                          [[k[0], k[1], d, p, z] for (k, d, p, z) in st.own_cells]],
                "terrain": self.terrain.to_data()}

    def from_data(self, data: dict) -> None:
        s = data["state"]
        cell = s[6]
        state = TransientState(*(float(v) for v in s[:6]), (int(cell[0]), int(cell[1])) if cell else None,
                               float(s[7]), bool(s[8]), float(s[9]), float(s[10]), float(s[11]), float(s[12]),
                               *(float(v) for v in s[13:16]))
        state.own_cells = tuple(((int(a), int(b)), float(d), int(p), float(z)) for a, b, d, p, z in s[16])
        self.terrain.from_data(data["terrain"])  # parses all cells before it replaces them
        self.state = state

"""Steady operating points: rigid or flexible tire, posed by wheel-centre height or by vertical load.

Solution sequence of seed 000 (ref. 5.6): slip-sinkage exponent, rigid-wheel stresses, carcass check, and
the flexible shape when the soil pressure exceeds what the inflated carcass carries.
"""

from __future__ import annotations

import ctypes
import math
import struct
import threading
from dataclasses import fields, replace
from typing import NamedTuple

from .contact import ContactModel, ContactState, lateral_slip_from_angle
from .cross_section import section
from . import native as native_core
from .native import LIBRARY as native_library_loaded, MODEL_CONSTANTS, POSE_OUTPUTS
from .parameters import Soil, Tire
from .specs import OPERATING_POINT_SPECS, check_value

# D25: the load solve brackets the tire bottom down to two diameters below the rut surface: a wheel sunk past its
# axle still carries more load the deeper it is (contact.py), so every load a real wheel carries has a solution
MAX_SINKAGE_RADII = 4.0
# D20: the carcass deflects at most half its section height; soft-soil tire tests run at about 35 % (ref. 9.5,
# WES 1976). Beyond it the carcass nears the rim and the flat is pushed into the soil instead, so the vertical
# force keeps growing with hub depth (an unbounded deflection made it fall, even below zero, on stiff clay).
MAX_DEFLECTION_FRACTION = 0.5
# The load solve's first phase runs on a coarse Gauss rule (load_solve.c says why): 4 nodes per region cost a
# quarter of the 16 and put a rigid point's root within 1e-5 to 5e-4 of the depth of the full rule's
COARSE_NODES = 4


class OperatingPoint(NamedTuple):
    """Slip state, soil memory and inflation of one steady evaluation (SI, radians).

    Immutable; a NamedTuple rather than a frozen dataclass because a transient step makes one per step and a
    frozen dataclass costs three times as much to construct (benchmarks/bench_steady.py)."""

    slip_ratio: float = 0.0  # Wong slip, -1 (locked) .. 1 (spinning in place)
    slip_angle: float = 0.0  # rad, -pi/2 .. pi/2
    memory_sinkage: float = 0.0  # deepest sinkage earlier passes left in this ground (m); 0 = virgin
    inflation_pressure: float | None = None  # Pa; None = the tire file's value
    sinkage_slip: float | None = None  # slip of the slip-sinkage exponent (D6); None = slip_ratio (steady state)
    lateral_slip: float | None = None  # q = v_y / max(omega R, v_x) (D24); None = from slip_ratio and slip_angle

    def validate(self) -> None:
        s, alpha, memory, p_i, sinkage_slip, q = self
        # a point of plain floats inside the ranges in one test (an evaluation or a step validates its point each
        # time); anything else field by field below, check_value naming a bad value
        if (s.__class__ is float and _SLIP_LOW <= s <= _SLIP_HIGH and alpha.__class__ is float
                and _ANGLE_LOW <= alpha <= _ANGLE_HIGH and memory.__class__ is float
                and _MEMORY_LOW <= memory <= _MEMORY_HIGH
                and (p_i is None or p_i.__class__ is float and _PRESSURE_LOW <= p_i <= _PRESSURE_HIGH)
                and (sinkage_slip is None or sinkage_slip.__class__ is float
                     and _SINKAGE_SLIP_LOW <= sinkage_slip <= _SINKAGE_SLIP_HIGH)
                and (q is None or q.__class__ is float and _LATERAL_LOW <= q <= _LATERAL_HIGH)):
            return
        for name, value in zip(self._fields, self):
            if value is not None:
                spec = _SPECS[name]
                # check_value's test, done here for the common case (it formats the message of a bad value)
                if value.__class__ is not float or not spec.low <= value <= spec.high:
                    check_value(name, value, spec)

    def lateral(self) -> float:
        """q = v_y / max(omega R, v_x), given or from the slip angle."""
        if self.lateral_slip is not None:
            return self.lateral_slip
        return lateral_slip_from_angle(self.slip_ratio, self.slip_angle)


_SPECS = OPERATING_POINT_SPECS
(_SLIP_LOW, _SLIP_HIGH), (_ANGLE_LOW, _ANGLE_HIGH), (_MEMORY_LOW, _MEMORY_HIGH), (_PRESSURE_LOW, _PRESSURE_HIGH), \
    (_SINKAGE_SLIP_LOW, _SINKAGE_SLIP_HIGH), (_LATERAL_LOW, _LATERAL_HIGH) = \
    [(_SPECS[name].low, _SPECS[name].high) for name in OperatingPoint._fields]
_HUB_HEIGHT, _LOAD = OPERATING_POINT_SPECS["hub_height"], OPERATING_POINT_SPECS["load"]
_COARSE_TOLERANCE = 1e-4  # load_solve.c's COARSE_TOLERANCE: the coarse phase's stop, a fraction of the depth
# the state calls' io by struct (one call each way, about half the cost of ctypes slices): inputs from io[0],
# ContactState's fields from io[STATE_OUT]
_pack_height, _pack_load = struct.Struct("12d").pack_into, struct.Struct("13d").pack_into
_unpack_state = struct.Struct(f"{len(native_core.STATE_FIELDS)}d").unpack_from
_STATE_OFFSET = native_core.STATE_OUT * ctypes.sizeof(ctypes.c_double)


class SteadyTire:
    """The steady terramechanics model of one tire on one soil (seed 000, ref. 2-8)."""

    def __init__(self, tire: Tire, soil: Soil, nodes: int = 16, *, native: bool = True):
        """``native=False``: the Python solves and the numpy integral, even where the compiled ones load (native.py);
        they are the fallback and the reference the compiled path is tested against."""
        self.contact = ContactModel(tire, soil, nodes, native=native)
        self.tire = tire
        self.soil = soil
        self._native = native_library_loaded if self.contact._kernel is not None else None
        self._state_ctx = None
        # the same tire on the coarse rule of the load solve's first phase (_power_secant)
        self._coarse = self if nodes <= COARSE_NODES else SteadyTire(tire, soil, COARSE_NODES, native=native)
        if self._native is not None:  # contact_kernel.c's model constants: the integral's, then the solves'
            self._model = (ctypes.c_double * MODEL_CONSTANTS)(
                *self.contact._model, soil.c_0, soil.c_1, soil.c_0f, soil.c_1f, tire.section_height,
                tire.deflection_ratio, tire.nominal_pressure, tire.carcass_load, tire.carcass_pressure,
                MAX_DEFLECTION_FRACTION, MAX_SINKAGE_RADII)
            coarse = self._coarse.contact
            self._coarse_rule = (ctypes.c_double * (1 + 2 * len(coarse._u_front)))(
                *native_core.coarse_rule(coarse._u_front, coarse._w_half))
            self._ctx = native_core.state_context(self._model, self.contact._u_front, self.contact._w_half,
                                                  tire.lateral_compliance, self._coarse_rule[:])
            self._height_call = self._native.height_call
            self._load_call = self._native.load_solve_call  # load_solve.c
            # load_solve.c's state calls write the ContactState fields too (2 us of Python less per evaluation);
            # only while ContactState has the fields they write, in their order (else the Python construction)
            if tuple(f.name for f in fields(ContactState)) == native_core.STATE_FIELDS:
                self._state_ctx = self._ctx
                self._height_state_call = self._native.height_state_call
                self._load_state_call = self._native.load_state_call
        # the io buffer of the compiled calls, one per thread (a model may be evaluated from several threads)
        self._local = threading.local()
        # pressure laws by (sinkage slip, memory sinkage, lateral slip): a map, a load solve or a steady run asks
        # for the same few laws many times (a load solve for two); laws are never changed after they are made
        self._laws: dict = {}
        # the state calls' first io values by operating point (law, s, q, p_i, slip angle):
        # a sweep or a load solve asks for the same point many times; a transient run makes a new one per step
        self._points: dict = {}

    def _io(self) -> ctypes.Array:
        io = getattr(self._local, "io", None)
        if io is None:
            io = self._local.io = native_core.STATE_IO_ARRAY()
        return io

    def _point_inputs(self, point: OperatingPoint) -> tuple:
        """The io values 0-9 of the state calls for ``point`` (law, s, q, p_i, slip angle), cached by point."""
        entry = self._points.get(point)
        if entry is None:
            s, q = point.slip_ratio, point.lateral()
            law = self._pressure_law(s if point.sinkage_slip is None else point.sinkage_slip, point.memory_sinkage, q)
            p_i = self.tire.inflation_pressure if point.inflation_pressure is None else point.inflation_pressure
            entry = (law.k, law.n, law.memory_sinkage, law.rut_surface, law.k_u, law.p_u, s, q, p_i, point.slip_angle)
            # a point with a zero is not kept: 0.0 == -0.0, so a kept (0.0, ...) would answer (-0.0, ...), whose
            # slip angle and lateral slip keep their sign in the state
            if 0.0 not in point:
                if len(self._points) >= 64:  # as the law cache: small, a transient run misses it every step
                    self._points.clear()
                self._points[point] = entry
        return entry

    def _state_of(self, io) -> ContactState:
        """The ContactState a state call wrote into ``io``: the fields as C wrote them, the flexible flag a bool,
        and the Rotta section of a deflected carcass."""
        state = ContactState(*_unpack_state(io, _STATE_OFFSET))
        if state.deflection > 0.0:
            state.flexible = True
            state.section_flat_width = self._flat_width(state.deflection, state.lateral_deflection)
        else:
            state.flexible = False
        return state

    def _pressure_law(self, sinkage_slip: float, memory_sinkage: float, q: float):
        key = (sinkage_slip, memory_sinkage, q)
        law = self._laws.get(key)
        if law is None:
            law = self.contact.pressure_law(sinkage_slip, memory_sinkage, q)
            if len(self._laws) >= 64:  # a transient run makes a new law most steps: keep the cache small
                self._laws.clear()
            self._laws[key] = law
        return law

    # --- kinematic pose ---------------------------------------------------------------------------
    def at_height(self, hub_height: float, point: OperatingPoint = OperatingPoint(), *,
                  load_hint: float | None = None) -> ContactState:
        """Contact state with the wheel centre ``hub_height`` above the undisturbed surface (vertical force out).

        ``load_hint`` is the vertical force used in seed 000 eq. 2.5 for the flexible tire; by default it is
        iterated to consistency with the result.
        """
        point.validate()
        # check_value's test inline (x - x is NaN for an infinite x); any height above the ground: airborne
        if hub_height.__class__ is not float or hub_height - hub_height != 0.0 or \
                not _HUB_HEIGHT.low <= hub_height <= _HUB_HEIGHT.high:
            check_value("hub_height", hub_height, _HUB_HEIGHT)
        return self.solve_height(hub_height, point, load_hint=load_hint)

    def solve_height(self, hub_height: float, point: OperatingPoint, *, load_hint: float | None = None) -> ContactState:
        """``at_height`` for arguments checked already (by ``at_height``, ``at_load`` or a tire model's step)."""
        if self._state_ctx is not None:  # first: the per-step path (height_kernel checks the depth bound)
            try:
                io = self._local.io
            except AttributeError:
                io = self._io()
            inputs = self._points.get(point) or self._point_inputs(point)
            _pack_height(io, 0, *inputs, hub_height, math.nan if load_hint is None else load_hint)
            if self._height_state_call(self._state_ctx, io) == 0:
                return self._state_of(io)
        model, tire, soil = self.contact, self.tire, self.soil
        s = point.slip_ratio
        q = point.lateral()
        law = self._pressure_law(s if point.sinkage_slip is None else point.sinkage_slip, point.memory_sinkage, q)
        p_i = tire.inflation_pressure if point.inflation_pressure is None else point.inflation_pressure
        if self._native is not None and self._state_ctx is None:  # ContactState changed: built in Python
            io = self._io()
            io[0:11] = (law.k, law.n, law.memory_sinkage, law.rut_surface, law.k_u, law.p_u, hub_height, s, q, p_i,
                        math.nan if load_hint is None else load_hint)
            if self._height_call(self._ctx, io) == 0:
                return self._native_state(io[native_core.IO_OUT:native_core.IO_SIZE], point, law)
        R = tire.unloaded_radius
        lowest = law.rut_surface + (MAX_SINKAGE_RADII - 1.0) * R
        if hub_height < -lowest:
            # D25: sunk to or past the axle is evaluable; a wheel buried deeper than the load solve's bound is not
            raise ValueError(f"hub_height = {hub_height!r} m is outside the allowed range (>= {-lowest:g} m): it puts "
                             f"the wheel centre more than {MAX_SINKAGE_RADII - 1.0:g} wheel radii below the soil "
                             f"surface it meets, and the tire would be buried beyond the model")
        # Rigid or flexible (ref. 3.2): the carcass carries at most p_i + p_c. Where the rigid wheel's bottom
        # would sink deeper than the depth at which the soil carries that pressure (Bekker's critical
        # pressure = bottom pressure k z^n), the tire flattens: a horizontal flat at that depth (seed 000
        # eq. 2.4 first branch). delta grows continuously from zero, so the forces are continuous.
        depth_limit = law.depth_at(p_i + tire.carcass_pressure)
        deflection = min(max(0.0, R - hub_height - depth_limit), MAX_DEFLECTION_FRACTION * tire.section_height)
        if deflection <= 0.0:
            return model.evaluate(hub_height, s, point.slip_angle, law=law, lateral_slip=q)

        kappa_rigid = soil.c_0 + soil.c_1 * abs(s)
        # D3: the rigid theta_m law hands over to seed 000 eq. 2.5 over the nominal deflection f R_u
        # (seed 000 Table 2 f), so that theta_m, and with it the forces, stay continuous at the switch
        handover = min(deflection / max(tire.deflection_ratio * R, 1e-6), 1.0)
        load = load_hint
        if load is None:
            load = model.evaluate(hub_height, s, point.slip_angle, law=law, deflection=deflection, lateral_slip=q).Fz
        state = None
        for _ in range(12 if load_hint is None else 1):
            kappa_flex = soil.c_0f * p_i * load / (tire.nominal_pressure * tire.carcass_load) + soil.c_1f * abs(s)
            kappa = kappa_rigid + (min(max(kappa_flex, 0.0), 1.0) - kappa_rigid) * handover
            state = model.evaluate(hub_height, s, point.slip_angle, law=law, deflection=deflection,
                                   peak_fraction=kappa, lateral_slip=q)
            if abs(state.Fz - load) <= 1e-9 * max(load, 1.0):
                break
            load = state.Fz
        return replace(state, section_flat_width=self._flat_width(deflection, state.lateral_deflection))

    def _native_state(self, values, point: OperatingPoint, law) -> ContactState:
        """The ContactState of a pose height_kernel or load_kernel ended at (``values``), with its carcass
        section."""
        hub_height, deflection, theta_f = values[POSE_OUTPUTS - 3:]
        s = min(max(point.slip_ratio, -1.0), 1.0)
        if theta_f <= 0.0:
            state = self.contact._airborne(hub_height, s, point.slip_angle, law, deflection)
            return state if deflection <= 0.0 else replace(state, section_flat_width=self._flat_width(deflection, 0.0))
        Fy = values[4] + values[7]  # lateral_shear_force + bulldozing_force: the patch offset of the section
        flat = self._flat_width(deflection, self.tire.lateral_compliance * Fy) if deflection > 0.0 else 0.0
        return self.contact._state(values[:POSE_OUTPUTS - 3], hub_height, s, point.slip_angle, deflection, theta_f,
                                   law, section_flat_width=flat)

    def _flat_width(self, deflection: float, lateral_deflection: float) -> float:
        """The deflected carcass section's flat (seed 004 Rotta, ref. 9.3), reported: the contact integrals keep the
        full width b of seed 000's formulation (D21)."""
        tire = self.tire
        return section(min(tire.section_height, tire.width), tire.width, deflection,
                       max(-0.5 * tire.section_height, min(lateral_deflection, 0.5 * tire.section_height))).flat_width

    # --- load pose --------------------------------------------------------------------------------
    def at_load(self, load: float, point: OperatingPoint = OperatingPoint(), *,
                guess: float | None = None) -> ContactState:
        """Contact state carrying the vertical ``load`` (N): the sinkage that balances it is solved.

        ``guess``: a depth z of the tire bottom (hub height R_u - z) near the answer, e.g. the last step's; without
        one the solve starts from Bekker's static sinkage. The secant on log Fz against log depth, first on the coarse
        rule, then on the full one (load_solve.c says why), needs about 3 coarse and 2 full evaluations; where it gives
        up, the secant on z from the guess and then the bracketed solve.
        """
        if load.__class__ is not float or load - load != 0.0 or not _LOAD.low <= load <= _LOAD.high:
            check_value("load", load, _LOAD)
        point.validate()
        return self.solve_load(load, point, guess=guess)

    def solve_load(self, load: float, point: OperatingPoint, *, guess: float | None = None) -> ContactState:
        """``at_load`` for arguments checked already; its iterations do not check them again."""
        R = self.tire.unloaded_radius
        if load == 0.0:
            return self.solve_height(R + 1e-3, point)
        surface = self._pressure_law(point.slip_ratio, point.memory_sinkage, 0.0).rut_surface
        if self._state_ctx is not None:
            try:
                io = self._local.io
            except AttributeError:
                io = self._io()
            inputs = self._points.get(point) or self._point_inputs(point)
            _pack_load(io, 0, *inputs, load, surface, math.nan if guess is None else guess)
            if self._load_state_call(self._state_ctx, io) == 0:
                return self._state_of(io)
            # failed (a load it cannot carry, a pose beyond the model): the Python solve below names the reason
        if self._native is not None and self._state_ctx is None:
            # the law solve_height makes for every pose of this point, made once
            s, q = point.slip_ratio, point.lateral()
            law = self._pressure_law(s if point.sinkage_slip is None else point.sinkage_slip, point.memory_sinkage, q)
            p_i = self.tire.inflation_pressure if point.inflation_pressure is None else point.inflation_pressure
            io = self._io()
            io[0:12] = (law.k, law.n, law.memory_sinkage, law.rut_surface, law.k_u, law.p_u, s, q, p_i, load,
                        surface, math.nan if guess is None else guess)
            if self._load_call(self._ctx, io) == 0:
                return self._native_state(io[native_core.IO_OUT:native_core.IO_SIZE], point, law)
            # failed (a load it cannot carry, a pose beyond the model): the Python solve below names the reason
        z_low = surface  # first touch of the (rut) surface: no force
        z_max = surface + MAX_SINKAGE_RADII * R

        def residual(z: float) -> float:
            return self.solve_height(R - z, point, load_hint=load).Fz - load

        # load_solve.c's sequence: the power-law secant from the guess or Bekker's depth, then (where it gives up)
        # the secant on z from the guess and the bracket with Brent's method (contact_kernel.c's load_kernel)
        state = self._power_secant(point, load, z_low, z_max, guess)
        if state is not None:
            return state
        if guess is not None and z_low < guess < z_max:
            z = self._secant(residual, guess, load, z_low, z_max)
            if z is not None:
                return self.solve_height(R - z, point, load_hint=load)
        z_high = surface + 0.01 * R
        while residual(z_high) < 0.0:
            if z_high >= z_max:
                raise ValueError(
                    f"load = {load!r} N cannot be carried by tire '{self.tire.name}' on soil '{self.soil.name}': "
                    f"the sinkage would exceed {z_max:.3f} m ({MAX_SINKAGE_RADII:g} wheel radii)"
                )
            z_low, z_high = z_high, min(2.0 * z_high, z_max)
        from scipy.optimize import brentq  # the Python fallback only: scipy.optimize costs 0.2-0.5 s to import

        z = brentq(residual, z_low, z_high, xtol=1e-10, rtol=1e-10)
        return self.solve_height(R - z, point, load_hint=load)

    def _power_secant(self, point: OperatingPoint, load: float, surface: float, z_max: float,
                      guess: float | None) -> ContactState | None:
        """The state carrying ``load`` by the two-level secant on log(Fz) against log(z - surface) (load_solve.c,
        which says why), or None where it gives up: a step out of (surface, z_max], a force that is not positive,
        20 steps in a phase."""
        R = self.tire.unloaded_radius
        law = self.contact.pressure_law(point.slip_ratio if point.sinkage_slip is None else point.sinkage_slip,
                                        point.memory_sinkage, point.lateral())
        if guess is None:
            k, n = law.k, law.n
            if not (0.0 < n < 3.0 and k > 0.0):
                return None
            # Bekker's static sinkage (ref. 8.1): z_0 = [3 W / ((3 - n) b k sqrt(D))]^(2/(2n+1))
            z0 = surface + (3.0 * load / ((3.0 - n) * k * self.tire.width * math.sqrt(2.0 * R))) ** (2.0 / (2.0 * n + 1.0))
        else:
            z0 = guess
        if not surface < z0 < z_max:
            return None
        target, tolerance = math.log(load), 1e-6 * max(load, 1.0)
        coarse = self._coarse
        # the coarse rule's root, from z0 with Bekker's slope n + 1/2
        f = coarse.solve_height(R - z0, point, load_hint=load).Fz
        if not f > 0.0:
            return None
        x0, y0, slope = math.log(z0 - surface), math.log(f) - target, law.n + 0.5
        for _ in range(20):
            x1 = x0 - y0 / slope
            z1 = surface + math.exp(x1)
            if not surface < z1 <= z_max:
                return None
            f = coarse.solve_height(R - z1, point, load_hint=load).Fz
            if not f > 0.0 or x1 == x0:
                return None
            y1 = math.log(f) - target
            slope = (y1 - y0) / (x1 - x0)
            if not (slope > 0.0 and math.isfinite(slope)):
                return None
            x0, y0 = x1, y1
            if abs(y1 / slope) <= _COARSE_TOLERANCE:
                break
        else:
            return None
        # the full rule from the coarse root with the coarse slope: the first depth carrying the load to the tolerance
        x, x_last, y_last = x0 - y0 / slope, 0.0, 0.0
        for i in range(20):
            z = surface + math.exp(x)
            if not surface < z <= z_max:
                return None
            state = self.solve_height(R - z, point, load_hint=load)
            if not state.Fz > 0.0:
                return None
            if abs(state.Fz - load) <= tolerance:
                return state
            y = math.log(state.Fz) - target
            if i > 0:
                if x == x_last:
                    return None
                slope = (y - y_last) / (x - x_last)
                if not (slope > 0.0 and math.isfinite(slope)):
                    return None
            x_last, y_last = x, y
            x = x - y / slope
        return None

    @staticmethod
    def _secant(residual, guess: float, load: float, z_low: float, z_max: float) -> float | None:
        """Root of ``residual`` near ``guess`` in (z_low, z_max] by the secant method, or None (the caller then
        brackets, and names a load that cannot be carried); a step out of the bracket gives up."""
        z0, z1 = guess, min(guess * (1.0 + 1e-3) + 1e-7, z_max)
        f0, f1 = residual(z0), residual(z1)
        for _ in range(12):
            if f1 == f0:
                return None
            z0, z1, f0 = z1, z1 - f1 * (z1 - z0) / (f1 - f0), f1
            if not z_low < z1 <= z_max:
                return None
            f1 = residual(z1)
            if abs(z1 - z0) <= 1e-10 * max(z1, 1e-3) and abs(f1) <= 1e-6 * max(load, 1.0):
                return z1
        return None

    def towed(self, load: float, point: OperatingPoint = OperatingPoint()) -> ContactState:
        """Free-rolling (zero axle torque) state at ``load``: the slip that makes the driving torque vanish."""

        def torque(s: float) -> float:
            return self.at_load(load, OperatingPoint(s, point.slip_angle, point.memory_sinkage,
                                                     point.inflation_pressure, point.sinkage_slip)).driving_torque

        from scipy.optimize import brentq  # not at module level: importing it is most of a cold instantiate

        s = brentq(torque, -0.5, 0.5, xtol=1e-9)
        return self.at_load(load, OperatingPoint(s, point.slip_angle, point.memory_sinkage, point.inflation_pressure,
                                                 point.sinkage_slip))

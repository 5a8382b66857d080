"""The tire-model contract: what goes into a step, what comes out, and the base every tire model derives from.

A tire model (Project Chrono's ``ChTire`` is the pattern: synchronize / advance / report) is stepped in time::

    result = model.step(inputs: WheelInputs, dt, commit=True)   # -> TransientResult

``step`` checks the inputs once (``check_step``, the Python boundary), evaluates the step from a copy of the
model's ``state`` and keeps that copy only when ``commit`` is true: ``commit=False`` is a pure evaluation, and a
step that raises leaves the model exactly as it was. A model writes its evaluation once, in ``_advance``; the
commit logic lives here only. ``MODELS`` maps each registered name to its class (``register_model``), in
registration order; ``models.make_tire_model`` builds one by name, and the FMU, the docs and the hosts read the
class attributes ``name``, ``used_inputs``, ``uses_soil`` and ``uses_surface``. docs/architecture.md has the recipe.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

from .carcass import STANDSTILL_SPEED
from .contact import ContactState
from .parameters import Soil, Tire
from .specs import INPUT_SPECS, MODES, SETTING_SPECS, STEP_SPEC, check_choice, check_value


@dataclass
class WheelInputs:
    """Wheel-centre kinematics in the ground frame (ISO 8855: x, y horizontal, z up), SI units."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.4  # wheel-centre height, same datum as terrain_z
    vx: float = 0.0
    vy: float = 0.0
    vz: float = 0.0
    yaw: float = 0.0
    camber: float = 0.0  # accepted, not modelled (docs/physics.md "Camber")
    omega: float = 0.0  # rim spin rate about the wheel y axis, positive rolling forward
    load: float = 0.0  # prescribed vertical load, load mode only
    terrain_z: float = 0.0  # height of the undisturbed soil surface
    inflation_pressure: float = 241e3
    prior_rut_depth: float = 0.0  # sinkage other wheels left in the ground under this wheel (m)
    prior_passes: int = 0  # passes other wheels made over the ground under this wheel


INPUT_FIELDS = tuple(WheelInputs.__dataclass_fields__)
assert INPUT_FIELDS == tuple(INPUT_SPECS), "specs.INPUT_SPECS lists the WheelInputs fields in order"
_RANGED = tuple((name, s.low, s.high) for name, s in INPUT_SPECS.items() if math.isfinite(s.low + s.high))


def check_settings(mode: str, low_speed: float) -> None:
    """The settings every tire model shares: contact mode and the speed below which forces fade."""
    check_choice("mode", mode, MODES)
    check_value("low_speed", low_speed, SETTING_SPECS["low_speed"])


def check_step(w: WheelInputs, dt: float) -> None:
    """The Python boundary of every tire model's ``step``: a ValueError naming the first input that is not finite
    or outside its range, or a bad step size."""
    try:  # the common case in one expression (a NaN or inf anywhere makes the sum non-finite); it runs every step
        if math.isfinite(w.x + w.y + w.z + w.vx + w.vy + w.vz + w.yaw + w.omega + w.terrain_z + dt) \
                and dt >= 0.0 and all(low <= getattr(w, name) <= high for name, low, high in _RANGED):
            return
    except TypeError:
        pass
    # then name the culprit (or find none: a finite sum of huge values that overflowed)
    check_value("dt", dt, STEP_SPEC)
    for name, spec in INPUT_SPECS.items():
        check_value(f"WheelInputs.{name}", getattr(w, name), spec)


def relaxed(value: float, target: float, progress: float, length: float) -> float:
    """First-order lag of ``value`` towards ``target`` held over the step, solved exactly: after ``progress``
    (a distance or a time) of a lag of ``length`` (the same unit), stable for any step."""
    return value + (target - value) * -math.expm1(-progress / length)


class TravelFrame(NamedTuple):
    v_long: float  # wheel-centre velocity along the wheel heading, W frame (m/s)
    v_lat: float  # ... to the left, W frame (m/s)
    direction: int  # +1 forward travel, -1 reversing
    v_x: float  # travel speed in the frame of travel, >= 0 unless the wheel turns faster than it travels
    v_y: float  # lateral velocity in the frame of travel
    roll_x: float  # omega R in the frame of travel
    slip: float  # Wong slip in the frame of travel, -1 .. 1


def travel_frame(w: WheelInputs, radius: float, v_min: float) -> TravelFrame:
    """Wheel-frame velocities and the frame of travel the steady models are evaluated in (every tire model).

    Reversing is forward travel of the wheel turned by 180 deg about z. The Wong slip is taken in the frame of
    travel: when the travel direction flips, the braking slip of a stopping wheel keeps opposing the motion (kept
    in W it pushed a stopped car backwards, see D23).
    """
    c, s = math.cos(w.yaw), math.sin(w.yaw)
    v_long, v_lat = w.vx * c + w.vy * s, -w.vx * s + w.vy * c
    roll = w.omega * radius
    direction = 1 if (v_long if abs(v_long) > 1e-9 else roll) >= 0.0 else -1
    v_x, v_y, roll_x = direction * v_long, direction * v_lat, direction * roll
    slip = max(-1.0, min(1.0, (roll_x - v_x) / max(abs(roll_x), v_x, v_min)))
    return TravelFrame(v_long, v_lat, direction, v_x, v_y, roll_x, slip)


@dataclass
class TransientResult:
    state: ContactState
    slip_ratio: float
    slip_angle: float
    pass_count: int
    rut_depth: float  # deepest sinkage this wheel leaves in the ground under it (m)
    travel_direction: int  # +1 forward, -1 reversing
    # filled by the empirical models and the rim-slip wrapper (docs/models.md); defaults fit the ideal bead
    out_of_range: bool = False  # an empirical fit was clamped (sand_mf)
    rim_slip_rate: float = 0.0  # seed 003 eqs. 1-2 as a fraction (0 = bead sticks)
    carcass_omega: float | None = None  # tire (carcass) spin rate when it differs from the rim's (rad/s)
    bead_torque_limit: float = math.inf  # torque the bead can transmit (N m); inf = ideal bead


@dataclass(frozen=True)
class ModelSettings:
    """The construction settings ``models.make_tire_model`` passes on; each model takes what it uses."""

    mode: str = "kinematic"
    low_speed: float = 0.05
    surface: object = None  # STIREMOD set (name, path or StiremodSet); models with uses_surface only
    vertical_stiffness: float | None = None  # the empirical models' tire spring; None: estimated
    cell_size: float = 0.05  # terrain memory (models that keep one)
    max_cells: int = 200_000
    tire_dynamics: str = "deflection"  # specs.TIRE_DYNAMICS; set on the model by models.make_tire_model


class TireModel:
    """Base of every tire model. A subclass sets the class attributes, a ``state`` with ``copy()``, and writes
    ``_advance``, ``to_data`` / ``from_data`` (``from_data`` parses everything before it assigns, so a bad blob
    leaves the model as it was)."""

    name: ClassVar[str] = ""
    used_inputs: ClassVar[frozenset[str]] = frozenset()  # the WheelInputs fields the model reads
    uses_soil: ClassVar[bool] = False  # the terramechanics soil parameters (Soil) matter
    uses_surface: ClassVar[bool] = False  # takes a STIREMOD surface set (set_surface)
    # True: no deflection state whatever tire_dynamics says (the slip lag and the fade); the rim-slip wrapper sets
    # it: its quasi-static bead needs a torque that follows the carcass spin within the step
    quasi_static_carcass: bool = False
    tire_dynamics: str = "deflection"  # specs.TIRE_DYNAMICS: "fade" for the slip lags and the force fade

    @property
    def deflection_state(self) -> bool:
        """The longitudinal force rides on the deflection state (carcass.py)."""
        return self.tire_dynamics == "deflection" and not self.quasi_static_carcass

    @property
    def standstill_speed(self) -> float:
        """v_min of the slip definitions: low_speed with the fade, carcass.STANDSTILL_SPEED with the state."""
        return STANDSTILL_SPEED if self.deflection_state else self.low_speed

    tire: Tire
    state: object

    @classmethod
    def from_settings(cls, tire: Tire, soil: Soil, settings: ModelSettings) -> TireModel:
        """The model built from the shared settings (override to take more than mode and low_speed)."""
        return cls(tire, soil, mode=settings.mode, low_speed=settings.low_speed)

    def set_soil(self, soil: Soil) -> None:
        """The soil from now on (models with ``uses_soil`` false keep it for the common interface only)."""
        self.soil = soil

    def step(self, inputs: WheelInputs, dt: float, *, commit: bool = True) -> TransientResult:
        """Advance by ``dt`` (s); ``commit=False`` evaluates the same step and leaves the model untouched."""
        check_step(inputs, dt)
        return self.step_checked(inputs, dt, commit=commit)

    def step_checked(self, inputs: WheelInputs, dt: float, *, commit: bool = True) -> TransientResult:
        """``step`` without the boundary check, for a wrapper that checked ``inputs`` once (rim_slip)."""
        state = self.state.copy()
        result = self._advance(state, inputs, dt, commit)
        if commit:
            self.state = state
        return result

    def _advance(self, state, inputs: WheelInputs, dt: float, commit: bool) -> TransientResult:
        """One step from ``state`` (a copy, the model's to change); write to anything else only if ``commit``."""
        raise NotImplementedError

    def to_data(self) -> dict:
        raise NotImplementedError

    def from_data(self, data: dict) -> None:
        raise NotImplementedError


MODELS: dict[str, type[TireModel]] = {}


def register_model(cls: type[TireModel]) -> type[TireModel]:
    """Class decorator: add a tire model to ``MODELS`` under its ``name`` (once)."""
    if not cls.name or cls.name in MODELS:
        raise ValueError(f"tire model name {cls.name!r} is empty or already registered")
    unknown = sorted(set(cls.used_inputs) - set(INPUT_FIELDS))
    if unknown:
        raise ValueError(f"tire model {cls.name!r}: used_inputs {', '.join(unknown)} are not WheelInputs fields")
    MODELS[cls.name] = cls
    return cls

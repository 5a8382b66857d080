"""What a valid value is, stated once: the ``Spec`` of every ranged quantity and the one checker that reads it.

Soil and tire parameters (``parameters.SOIL_SPECS``, ``TIRE_SPECS``), the STIREMOD sets (``stiremod``), the
settings every tire model shares, the bead, the wheel inputs and the steady operating point are all tables of
``Spec``; ``check_value`` and ``check_choice`` are the only places that format an "outside the allowed range"
message, so every error reads the same: ``<owner>: <name> = <value> <unit> is outside the allowed range
[<low>, <high>] <unit> (<meaning>)``. Values are checked once, where they enter the package (a file, a
constructor, a model's ``step``); the physics below trusts them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Spec:
    """What one quantity is: SI unit (a key of ``units.UNITS``), closed range, default, meaning."""

    unit: str
    low: float
    high: float
    description: str
    default: float | None = None  # None: required
    integer: bool = False  # the value must be a Python int (counts, sizes)


def check_value(name: str, value, spec: Spec, owner: str = "") -> None:
    """A ValueError naming ``name``, its value and the allowed range, unless ``value`` is a number inside ``spec``."""
    prefix = f"{owner}: " if owner else ""
    meaning = f" ({spec.description})" if spec.description else ""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{prefix}{name} = {value!r} is not a finite number{meaning}")
    if spec.integer and not isinstance(value, int):
        raise ValueError(f"{prefix}{name} = {value!r} is not an integer{meaning}")
    if not spec.low <= value <= spec.high:
        raise ValueError(f"{prefix}{name} = {value!r} {spec.unit} is outside the allowed range "
                         f"[{spec.low:g}, {spec.high:g}] {spec.unit}{meaning}")


def check_choice(name: str, value, allowed, owner: str = "") -> None:
    """A ValueError naming ``name``, its value and the allowed values, unless ``value`` is one of ``allowed``."""
    if value not in allowed:
        prefix = f"{owner}: " if owner else ""
        raise ValueError(f"{prefix}{name} = {value!r}; allowed: {', '.join(repr(a) for a in allowed)}")


FINITE = Spec("", -math.inf, math.inf, "")  # any finite number


def check_finite(**values) -> None:
    """``check_value`` of each keyword argument against no range but finiteness (arguments of force functions)."""
    for name, value in values.items():
        if not math.isfinite(value):  # runs every step: the common case without the full check
            check_value(name, value, FINITE)


INF = math.inf
MODES = ("kinematic", "load")
# tire dynamics (carcass.py): "deflection", the longitudinal and lateral deflection states (issue 14, the default);
# "fade", the slip lags and the low-speed force fade of the earlier releases, kept for comparison
TIRE_DYNAMICS = ("fade", "deflection")

# the settings every tire model shares (models.make_tire_model)
SETTING_SPECS: dict[str, Spec] = {
    "low_speed": Spec("m/s", 1e-4, 1.0, "standstill speed: a wheel turning slower than 0.01 low_speed has its "
                                         "carcass overdamped (tire_dynamics 'deflection'); horizontal forces fade "
                                         "out linearly below it ('fade')"),
    "cell_size": Spec("m", 0.005, 1.0, "terrain memory cell size"),
    "max_cells": Spec("1", 1, 10_000_000, "terrain memory capacity in cells", integer=True),
    "vertical_stiffness": Spec("N/m", 1e3, 1e9, "tire spring of the empirical models"),
    "nodes": Spec("1", 2, 1000, "Gauss nodes per contact region", integer=True),
}

# the tire-rim contact (rim_slip.Bead; the FMU names them rim.<field>)
BEAD_SPECS: dict[str, Spec] = {
    "friction": Spec("1", 0.0, 2.0, "tire-rim friction coefficient mu_rim; 0: ideal bead"),
    "seat_area": Spec("m^2", 0.0, 10.0, "bead seat pressure area A_seat; 0: from the tire"),
    "bead_radius": Spec("m", 0.0, 3.0, "bead radius r_b; 0: R_u - H"),
    "load_share": Spec("1", 0.0, 1.0, "share of the vertical load that seats the bead c_z"),
}

INFLATION_PRESSURE = Spec("Pa", 1e4, 2e6, "inflation pressure p_i")
LOAD = Spec("N", 0.0, 1e6, "prescribed vertical load")

# the wheel inputs of one step (transient.WheelInputs), in field order; unbounded ones must still be finite
INPUT_SPECS: dict[str, Spec] = {
    "x": Spec("m", -INF, INF, ""), "y": Spec("m", -INF, INF, ""), "z": Spec("m", -INF, INF, ""),
    "vx": Spec("m/s", -INF, INF, ""), "vy": Spec("m/s", -INF, INF, ""), "vz": Spec("m/s", -INF, INF, ""),
    "yaw": Spec("rad", -INF, INF, ""),
    "camber": Spec("rad", -1.0, 1.0, "inclination angle"),
    "omega": Spec("rad/s", -INF, INF, ""),
    "load": LOAD,
    "terrain_z": Spec("m", -INF, INF, ""),
    "inflation_pressure": INFLATION_PRESSURE,
    "prior_rut_depth": Spec("m", 0.0, 10.0, "sinkage other wheels left in the ground"),
    "prior_passes": Spec("1", 0, 1_000_000, "passes other wheels made over the ground"),
}
STEP_SPEC = Spec("s", 0.0, INF, "")  # dt of a step

# one steady evaluation (steady.OperatingPoint, SteadyTire.at_height / at_load)
OPERATING_POINT_SPECS: dict[str, Spec] = {
    "slip_ratio": Spec("1", -1.0, 1.0, "Wong slip ratio"),
    "slip_angle": Spec("rad", -math.pi / 2, math.pi / 2, "slip angle"),
    "memory_sinkage": Spec("m", 0.0, 10.0, "deepest sinkage earlier passes left"),
    "inflation_pressure": INFLATION_PRESSURE,
    "sinkage_slip": Spec("1", -1.0, 1.0, "slip of the slip-sinkage exponent"),
    "lateral_slip": Spec("1", -1e6, 1e6, "lateral slip q = v_y / max(omega R, v_x) (D24)"),
    "hub_height": Spec("m", -INF, INF, "wheel-centre height above the undisturbed surface"),
    "load": LOAD,
}

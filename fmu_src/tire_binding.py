"""The tire binding: every FMU variable of OffroadTire.fmu as one row naming the physics field it feeds or reads.

Targets: ``inputs.<f>`` feeds ``transient.WheelInputs.<f>``; ``soil.<p>`` / ``tire.<p>`` a soil or tire parameter
(``parameters.SOIL_SPECS`` / ``TIRE_SPECS``, whose ranges the rows reference); ``setting.<s>`` an argument of
``models.make_tire_model``; ``bead.<b>`` a ``rim_slip.Bead`` field; ``state.<f>`` / ``result.<f>`` reads a field of
``ContactState`` / ``TransientResult``. From the rows come the input record (``wheel_inputs``), the output mapping
(``output_values``), the model description (build_scripts/build_fmu.py) and the table in docs/fmu.md
(docs/make_variable_table.py). Value references follow the row order: new rows go at the end.

Imported by the build and the docs as a plain module (physics package ``offroad_tire``); inside the FMU,
OffroadTire.py runs it with the FMU's private copy of the package and of fmi_layer (``_PHYSICS_PACKAGE`` and
``_FMI_LAYER`` set before it runs).
"""

from __future__ import annotations

import importlib
import math
import operator

_PHYSICS = globals().get("_PHYSICS_PACKAGE", "offroad_tire")
physics = importlib.import_module(_PHYSICS)
parameters = importlib.import_module(_PHYSICS + ".parameters")
transient = importlib.import_module(_PHYSICS + ".transient")
models = importlib.import_module(_PHYSICS + ".models")
Variable = (globals().get("_FMI_LAYER") or importlib.import_module("fmi_layer")).Variable
SOIL_SPECS = parameters.SOIL_SPECS
TIRE_SPECS = parameters.TIRE_SPECS
INPUT_RANGES = transient.INPUT_RANGES
WheelInputs = transient.WheelInputs

# the FMU state blob's format: 2: load-mode solve start; 3: lagged sinkage slip, W-frame slips; 4: Fz; 5: the
# variables of release 2 (soil.law, soil.override, tire_model, "from the file" zeros, written variables)
STATE_FORMAT = "OffroadTire-state-6"
DEFAULT_SOIL = "dry_sand_seed000"
DEFAULT_TIRE = "contitrac_suv_p265_70r17"
DEFAULT_STIREMOD = "sti_p185_70r13_paved"


def registered() -> tuple[dict[str, tuple[frozenset, bool, bool]], tuple[str, ...]]:
    """Tire model name -> (used WheelInputs fields, uses the soil.* parameters, takes a STIREMOD surface), and the
    names of the pressure-sinkage laws, in registration order (models.MODELS, soil_laws.SOIL_LAWS)."""
    laws = tuple(importlib.import_module(_PHYSICS + ".soil_laws").SOIL_LAWS)
    return {name: (frozenset(cls.used_inputs), bool(cls.uses_soil), bool(cls.uses_surface))
            for name, cls in models.MODELS.items()}, laws


MODEL_TRAITS, SOIL_LAWS = registered()
MODEL_NAMES = tuple(MODEL_TRAITS)
CONTACT_MODES = ("kinematic", "load")
TIRE_DYNAMICS = tuple(importlib.import_module(_PHYSICS + ".specs").TIRE_DYNAMICS)

# unit strings in Modelica syntax (docs/fmu.md); the moduli with a soil-dependent exponent have none
MODELICA_UNITS = {"N/m^3": "N/m3", "m^2": "m2", "N/m^(n+1)": None, "N/m^(n+2)": None}


def _unit(unit: str | None) -> str | None:
    return MODELICA_UNITS.get(unit, unit)


def _wheel(name, field, unit, text, start=0.0):
    low, high = INPUT_RANGES.get(field, (None, None))[:2]
    typ, variability = ("Integer", "discrete") if isinstance(start, int) and not isinstance(start, float) \
        else ("Real", "continuous")
    return Variable(name, typ, "input", variability, _unit(unit), low, high, start, text, f"inputs.{field}")


def _soil(key):
    spec = SOIL_SPECS[key]
    unit = _unit(spec.unit)
    text = spec.description + ("" if unit == spec.unit else f" ({spec.unit})")
    return Variable(f"soil.{key}", "Real", "input", "continuous", unit, spec.low, spec.high,
                    getattr(_DEF_SOIL, key), text + "; used when soil.override = 1 (start: the default soil_file's)",
                    f"soil.{key}")


def _tire(name, key, causality="parameter", text=None):
    spec = TIRE_SPECS[key]
    return Variable(name, "Real", causality, "continuous" if causality == "input" else "fixed", _unit(spec.unit),
                    0.0, spec.high, 0.0, (text or spec.description) + "; 0: tire_file's value",
                    f"tire.{key}" if causality == "parameter" else "inputs.inflation_pressure")


def _setting(name, typ, low, high, start, text, target, unit=None):
    return Variable(name, typ, "parameter", "fixed", unit, low, high, start, text, target)


def _out(name, unit, text, target, typ="Real"):
    return Variable(name, typ, "output", "continuous" if typ == "Real" else "discrete", unit, None, None, None, text,
                    target)


_DEF_SOIL = physics.load_soil(DEFAULT_SOIL)
_DEF_TIRE = physics.load_tire(DEFAULT_TIRE)
_LAW_CHOICES = "; ".join(f"{i}: {name}" for i, name in enumerate(SOIL_LAWS, start=1))
_MODEL_CHOICES = ", ".join(repr(m) for m in MODEL_NAMES)

# tire parameters where 0 means "the tire_file's value" (0 is no valid value of theirs): FMU name -> Tire field
FROM_TIRE_FILE = {"tire.pressure": "inflation_pressure", "tire.radius": "unloaded_radius", "tire.width": "width",
                  "tire.relaxation_length_x": "relaxation_length_x", "tire.relaxation_length_y": "relaxation_length_y",
                  "tire.bulldozing_length": "bulldozing_length"}

VARIABLES = (
    # the start values are a wheel driven at 4 m/s with 20 % slip, 4 cm into the default soil, so that the
    # DefaultExperiment (fmpy.simulate_fmu with no start values) shows a rolling wheel; wheel.x stays put unless the
    # host moves it (only the terrain memory reads it)
    _wheel("wheel.x", "x", "m", "wheel-centre x, ground frame"),
    _wheel("wheel.y", "y", "m", "wheel-centre y, ground frame (left)"),
    _wheel("wheel.z", "z", "m", "wheel-centre height, same datum as terrain.z (z up); must be above terrain.z",
           start=0.36),
    _wheel("wheel.vx", "vx", "m/s", "wheel-centre velocity x, ground frame", start=4.0),
    _wheel("wheel.vy", "vy", "m/s", "wheel-centre velocity y, ground frame"),
    _wheel("wheel.vz", "vz", "m/s", "wheel-centre velocity z (checked, not used)"),
    _wheel("wheel.yaw", "yaw", "rad", "wheel heading about ground z"),
    _wheel("wheel.camber", "camber", "rad",
           "inclination angle about wheel x (ISO, top to -y positive): used by 'stiremod', not by the others"),
    _wheel("wheel.omega", "omega", "rad/s", "rim spin rate about wheel y, positive rolling forward", start=12.5),
    _wheel("wheel.Fz", "load", "N", "prescribed vertical load (load mode only)"),
    _wheel("terrain.z", "terrain_z", "m", "height of the undisturbed soil surface"),
    _wheel("terrain.rut_depth", "prior_rut_depth", "m",
           "deepest sinkage other wheels left in the ground under this wheel (multi-pass)"),
    _wheel("terrain.passes", "prior_passes", None, "passes other wheels made over the ground under this wheel",
           start=0),
    _tire("tire.pressure", "inflation_pressure", "input", "inflation pressure"),
    *(_soil(key) for key in ("n", "k_c", "k_phi", "k_c_reece", "k_phi_reece", "cohesion", "friction_angle", "K_x",
                             "K_y", "unit_weight")),
    # replaced the release-1 Boolean soil.reece at its value reference (issue 11: every registered law)
    Variable("soil.law", "Integer", "input", "discrete", None, 0, len(SOIL_LAWS), 0,
             f"pressure-sinkage law, used when soil.override = 1: 0: soil_file's law; {_LAW_CHOICES}",
             "soil.pressure_sinkage"),
    Variable("stiremod.surface", "String", "input", "discrete", None, None, None, "",
             "STIREMOD set the tire rolls onto (empty: stiremod_file); forces blend over one patch length; "
             "tire_model 'stiremod' only", "setting.surface"),
    _setting("contact_mode", "String", None, None, "kinematic",
             "'kinematic': sinkage from wheel.z, Fz out; 'load': sinkage balances wheel.Fz "
             "(Integer alternative: contact_mode_number)", "setting.mode"),
    _setting("soil_file", "String", None, None, DEFAULT_SOIL,
             "soil property file: catalogue name or path (relative to the FMU resources or absolute)", "soil"),
    _setting("tire_file", "String", None, None, DEFAULT_TIRE, "tire property file: catalogue name or path", "tire"),
    _tire("tire.radius", "unloaded_radius", text="unloaded radius"),
    _tire("tire.width", "width", text="tire width"),
    _tire("tire.relaxation_length_x", "relaxation_length_x"),
    _tire("tire.relaxation_length_y", "relaxation_length_y"),
    _tire("tire.bulldozing_length", "bulldozing_length",
          text="travel over which lateral bulldozing builds up (seed 002)"),
    # the settings have no spec table in the physics package yet: their ranges are those its constructors check
    _setting("low_speed", "Real", 1e-4, 1.0, 0.05,
             "standstill speed: a wheel turning slower than 0.01 low_speed has its carcass overdamped "
             "(tire_dynamics 'deflection'); horizontal forces fade out linearly below it ('fade')", "setting.low_speed",
             "m/s"),
    _setting("terrain.cell_size", "Real", 0.005, 1.0, 0.05, "terrain memory cell size", "setting.cell_size", "m"),
    _setting("terrain.max_cells", "Integer", 1, 10_000_000, 200_000,
             "terrain memory capacity in cells (oldest forgotten first)", "setting.max_cells"),
    # renamed from the release-1 `model` (a Modelica keyword) at its value reference
    _setting("tire_model", "String", None, None, MODEL_NAMES[0],
             f"tire model: {_MODEL_CHOICES} (docs/models.md; Integer alternative: tire_model_number)",
             "setting.name"),
    _setting("stiremod_file", "String", None, None, DEFAULT_STIREMOD,
             "STIREMOD parameter set at the start (tire_model 'stiremod'): catalogue name or path", "setting.surface"),
    _setting("tire.vertical_stiffness", "Real", 0.0, 1e9, 0.0,
             "tire spring of models 'stiremod' and 'sand_mf' (0: rated load / nominal deflection of tire_file)",
             "setting.vertical_stiffness", "N/m"),
    _setting("rim.friction", "Real", 0.0, 2.0, 0.0,
             "tire-rim friction coefficient; 0: ideal bead, rim slip off (seed 003, docs/models.md)", "bead.friction",
             "1"),
    _setting("rim.seat_area", "Real", 0.0, 10.0, 0.0,
             "bead seat pressure area (0: 1.248 x the geometric annulus, less 2.77 N of seat force per N of load; calibrated on seed 003 in the full chain)",
             "bead.seat_area", "m2"),
    _setting("rim.bead_radius", "Real", 0.0, 3.0, 0.0, "bead radius (0: unloaded radius minus section height)",
             "bead.bead_radius", "m"),
    _setting("rim.load_share", "Real", 0.0, 1.0, 0.0,
             "share of the vertical load that seats the bead (0: none, the seed 003 calibration)", "bead.load_share",
             "1"),
    _out("Fx", "N", "longitudinal force on the wheel, W frame", "state.Fx"),
    _out("Fy", "N", "lateral force on the wheel, W frame", "state.Fy"),
    _out("Fz", "N", "vertical force on the wheel, W frame, up", "state.Fz"),
    _out("Mx", "N.m", "overturning moment at the wheel centre", "state.Mx"),
    _out("My", "N.m", "moment about the wheel axis at the centre (positive for a braking ground force)", "state.My"),
    _out("Mz", "N.m", "moment about the vertical through the wheel centre", "state.Mz"),
    _out("sinkage", "m", "deepest point below the undisturbed surface", "state.sinkage"),
    _out("slip_ratio", "1", "relaxed Wong slip ratio", "result.slip_ratio"),
    _out("slip_angle", "rad", "atan(v_y / |v_x|), W frame", "result.slip_angle"),
    _out("entry_angle", "rad", "contact entry angle theta_f", "state.entry_angle"),
    _out("exit_angle", "rad", "contact exit angle theta_r (<= 0)", "state.exit_angle"),
    _out("contact_length", "m", "contact patch length", "state.contact_length"),
    _out("tire_deflection", "m", "carcass deflection (flexible)", "state.deflection"),
    _out("rolling_radius", "m", "unloaded radius minus deflection", "state.rolling_radius"),
    _out("rut_depth", "m",
         "deepest sinkage left in the ground under the wheel (feed to terrain.rut_depth of a following wheel)",
         "result.rut_depth"),
    _out("pass_count", None, "passes over the ground under the wheel, this one included", "result.pass_count",
         "Integer"),
    _out("flexible", None, "true when the tire is deflected (Real alternative: tire_deflection > 0)",
         "state.flexible", "Boolean"),
    _out("compaction_resistance", "N", "soil compaction resistance (contained in Fx)", "state.compaction_resistance"),
    _out("bulldozing_force", "N", "lateral bulldozing force (contained in Fy)", "state.bulldozing_force"),
    _out("lateral_shear_force", "N", "lateral shear force (in Fy)", "state.lateral_shear_force"),
    _out("gross_traction", "N", "gross traction (in Fx)", "state.gross_traction"),
    _out("lateral_deflection", "m",
         "contact patch offset from the wheel plane, C_l Fy (seed 004; 0 for the empirical models)",
         "state.lateral_deflection"),
    _out("section_flat_width", "m", "width of the deflected carcass flat, Rotta section (seed 004); 0 when rigid",
         "state.section_flat_width"),
    _out("rim_slip_rate", "1", "tire-rim slip rate, seed 003 eqs. 1-2 as a fraction (0: the bead sticks)",
         "result.rim_slip_rate"),
    _out("carcass_omega", "rad/s", "tire (carcass) spin rate; equals wheel.omega unless the bead slips",
         "result.carcass_omega"),
    _out("bead_torque_limit", "N.m", "torque the bead can transmit; 0 for the ideal bead (no limit)",
         "result.bead_torque_limit"),
    _out("fit_out_of_range", None, "tire_model 'sand_mf': this step was clamped to the fitted range (warned once)",
         "result.out_of_range", "Boolean"),
    _out("last_message", None, "last warning or error message, empty if none (readable when debug logging is off)",
         None, "String"),
    # appended, not inserted: value references follow this order and hosts may hold them (docs/fmu.md)
    _out("patch_aligning_moment", "N.m",
         "aligning moment about the vertical through the contact patch centre, Mz - patch_centre_x Fy",
         "state.patch_aligning_moment"),
    _out("patch_centre_x", "m", "contact patch centre ahead of the wheel centre, W x (0 for the empirical models)",
         "state.patch_centre_x"),
    _out("max_normal_stress", "Pa", "peak normal stress on the tire, at theta_m (0 for the empirical models)",
         "state.max_normal_stress"),
    Variable("soil.override", "Integer", "parameter", "fixed", None, 0, 1, 0,
             "0: the soil is soil_file's and the soil.* inputs are ignored (reported once); 1: soil.* inputs the "
             "host writes replace soil_file's values", "setting.soil_override"),
    _setting("contact_mode_number", "Integer", 0, len(CONTACT_MODES), 0,
             "Integer alternative to contact_mode: 0: contact_mode decides; "
             + "; ".join(f"{i}: {m}" for i, m in enumerate(CONTACT_MODES, start=1)), "setting.mode"),
    _setting("tire_model_number", "Integer", 0, len(MODEL_NAMES), 0,
             "Integer alternative to tire_model: 0: tire_model decides; "
             + "; ".join(f"{i}: {m}" for i, m in enumerate(MODEL_NAMES, start=1)), "setting.name"),
    # issue 14: the deflection states, the default since they replaced the low-speed fade (docs/physics.md)
    _setting("tire_dynamics", "String", None, None, "deflection",
             "'deflection': longitudinal and lateral carcass deflection states, forces held at rest; 'fade': slip "
             "lags, horizontal forces fade below low_speed (docs/physics.md; Integer alternative: "
             "tire_dynamics_number)", "setting.tire_dynamics"),
    _setting("tire_dynamics_number", "Integer", 0, len(TIRE_DYNAMICS), 0,
             "Integer alternative to tire_dynamics: 0: tire_dynamics decides; "
             + "; ".join(f"{i}: {m}" for i, m in enumerate(TIRE_DYNAMICS, start=1)), "setting.tire_dynamics"),
)

BY_NAME = {var.name: var for var in VARIABLES}
INPUT_FIELDS = tuple((var.name, var.target.split(".", 1)[1]) for var in VARIABLES
                     if var.target and var.target.startswith("inputs."))
SOIL_INPUTS = tuple((var.name, var.target.split(".", 1)[1]) for var in VARIABLES  # the soil.* moduli, not soil.law
                    if var.causality == "input" and var.target and var.target.split(".", 1)[1] in SOIL_SPECS)
TIRE_PARAMETERS = {name: key for name, key in FROM_TIRE_FILE.items() if BY_NAME[name].causality == "parameter"}
BEAD_FIELDS = tuple((var.name, var.target.split(".", 1)[1]) for var in VARIABLES
                    if var.target and var.target.startswith("bead."))
_READS = tuple((var.name, var.target.split(".", 1)[0] == "state", var.target.split(".", 1)[1]) for var in VARIABLES
               if var.causality == "output" and var.target)


def wheel_inputs(values: dict, tire) -> "WheelInputs":
    """The input record of one step, field by field from the rows (tire.pressure 0: the tire's own)."""
    inputs = WheelInputs(*_READ_INPUTS(values))  # positional: a dict per step costs more
    if inputs.inflation_pressure == 0.0:
        inputs.inflation_pressure = tire.inflation_pressure
    return inputs


# the FMU names of the WheelInputs fields in the dataclass's order (every field has a row)
_INPUT_NAMES = tuple({field: name for name, field in INPUT_FIELDS}[field] for field in WheelInputs.__dataclass_fields__)
_READ_INPUTS = operator.itemgetter(*_INPUT_NAMES)
# output_values runs every step: the reads are grouped into one attrgetter per source object, built once
_STATE_NAMES = tuple(name for name, from_state, _ in _READS if from_state)
_RESULT_NAMES = tuple(name for name, from_state, _ in _READS if not from_state)
_READ_STATE = operator.attrgetter(*(field for _, from_state, field in _READS if from_state))
_READ_RESULT = operator.attrgetter(*(field for _, from_state, field in _READS if not from_state))


def output_values(result, inputs) -> dict:
    """FMU output name -> value, read from the step's ``TransientResult`` and its ``ContactState``."""
    out = {}
    write_outputs(out, result, inputs)
    return out


def write_outputs(values: dict, result, inputs) -> None:
    """``output_values`` written into ``values`` (the slave's, every step: no dictionary in between)."""
    values.update(zip(_STATE_NAMES, _READ_STATE(result.state)))
    values.update(zip(_RESULT_NAMES, _READ_RESULT(result)))
    # the two outputs a row cannot say plainly: "same as the rim" and "no limit" have FMU values
    if values["carcass_omega"] is None:
        values["carcass_omega"] = inputs.omega
    if math.isinf(values["bead_torque_limit"]):
        values["bead_torque_limit"] = 0.0


def choice(values: dict, string_name: str, number_name: str, choices: tuple[str, ...]) -> str:
    """The choice of a String parameter and its Integer alternative (0: the String decides)."""
    number = values[number_name]
    text = values[string_name]
    if number == 0:
        if text not in choices:
            raise ValueError(f"{string_name} = {text!r}; allowed: {', '.join(repr(c) for c in choices)}")
        return text
    picked = choices[number - 1]
    if text not in (picked, BY_NAME[string_name].start):
        raise ValueError(f"{number_name} = {number} selects {picked!r} but {string_name} = {text!r}: set one of them")
    return picked


def ignored_inputs(values: dict, model: str) -> dict[str, str]:
    """Input or parameter name -> why the model ``model`` ignores it, under the current settings."""
    used, uses_soil, uses_surface = MODEL_TRAITS[model]
    why = {name: f"tire_model {model!r} does not use WheelInputs.{field}" for name, field in INPUT_FIELDS
           if field not in used}
    soil_names = [name for name, _ in SOIL_INPUTS] + ["soil.law"]
    if not uses_soil:
        why.update({name: f"tire_model {model!r} does not use the terramechanics soil parameters"
                    for name in soil_names + ["soil.override"]})
    elif values["soil.override"] == 0:
        why.update({name: "soil.override = 0: the soil is soil_file's (set soil.override = 1 to use soil.* inputs)"
                    for name in soil_names})
    if not uses_surface:
        why.update({name: f"tire_model {model!r} takes no STIREMOD surface"
                    for name in ("stiremod.surface", "stiremod_file")})
    return why


def docs_rows() -> list[tuple]:
    """Rows of the variable table in docs/fmu.md: name, type, causality, variability, unit, range, start, meaning,
    physics field."""
    rows = []
    for var in VARIABLES:
        if var.low is None and var.high is None:
            bounds = ""
        else:
            bounds = "[" + ("-inf" if var.low is None else f"{var.low:g}") + ", " + \
                     ("inf" if var.high is None else f"{var.high:g}") + "]"
        start = "" if var.start is None else (f"{var.start:g}" if isinstance(var.start, float) else str(var.start))
        rows.append((var.name, var.type, var.causality, var.variability, var.unit or "", bounds, start,
                     var.description, var.target or ""))
    return rows

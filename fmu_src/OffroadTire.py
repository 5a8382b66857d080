"""OffroadTire: FMI 2.0 co-simulation slave over the offroad_tire physics (a thin adapter, built by pythonfmu).

The three moves of a tire model map onto FMI: setReal takes the wheel kinematics and soil, doStep advances the
transient state and evaluates the contact, getReal reports forces. The variable table ``VARIABLES`` is the one
source of names, units, ranges and meanings: the class registers from it and build_scripts/build_fmu.py
writes the model description's units, min/max and structure from it. docs/fmu.md documents it.
"""

from __future__ import annotations

import json
import math
import os

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.enums import Fmi2Initial
from pythonfmu.variables import Boolean, Integer, Real, String

from offroad_tire import load_soil, load_tire
from offroad_tire.parameters import SOIL_SPECS, TIRE_SPECS
from offroad_tire.transient import TransientTire, WheelInputs

DEFAULT_SOIL = "dry_sand_seed000"
DEFAULT_TIRE = "contitrac_suv_p265_70r17"
_DEF_SOIL = load_soil(DEFAULT_SOIL)
_DEF_TIRE = load_tire(DEFAULT_TIRE)

# name, type, causality, variability, unit, min, max, start, description
# causality: input / output / parameter; variability: continuous / discrete / fixed / tunable
_SOIL_INPUTS = [("n", "n", "1"), ("k_c", "k_c", "N/m^(n+1)"), ("k_phi", "k_phi", "N/m^(n+2)"),
                ("k_c_reece", "k_c_reece", "1"), ("k_phi_reece", "k_phi_reece", "1"), ("cohesion", "cohesion", "Pa"),
                ("friction_angle", "friction_angle", "rad"), ("K_x", "K_x", "m"), ("K_y", "K_y", "m"),
                ("unit_weight", "unit_weight", "N/m^3")]

VARIABLES = [
    ("wheel.x", "Real", "input", "continuous", "m", None, None, 0.0, "wheel-centre x, ground frame"),
    ("wheel.y", "Real", "input", "continuous", "m", None, None, 0.0, "wheel-centre y, ground frame (left)"),
    ("wheel.z", "Real", "input", "continuous", "m", None, None, _DEF_TIRE.unloaded_radius,
     "wheel-centre height, same datum as terrain.z (z up)"),
    ("wheel.vx", "Real", "input", "continuous", "m/s", None, None, 0.0, "wheel-centre velocity x, ground frame"),
    ("wheel.vy", "Real", "input", "continuous", "m/s", None, None, 0.0, "wheel-centre velocity y, ground frame"),
    ("wheel.vz", "Real", "input", "continuous", "m/s", None, None, 0.0, "wheel-centre velocity z (not used)"),
    ("wheel.yaw", "Real", "input", "continuous", "rad", None, None, 0.0, "wheel heading about ground z"),
    ("wheel.camber", "Real", "input", "continuous", "rad", -1.0, 1.0, 0.0, "camber angle (accepted, not modelled)"),
    ("wheel.omega", "Real", "input", "continuous", "rad/s", None, None, 0.0,
     "rim spin rate about wheel y, positive rolling forward"),
    ("wheel.Fz", "Real", "input", "continuous", "N", 0.0, 1e6, 0.0, "prescribed vertical load (load mode only)"),
    ("terrain.z", "Real", "input", "continuous", "m", None, None, 0.0, "height of the undisturbed soil surface"),
    ("terrain.rut_depth", "Real", "input", "continuous", "m", 0.0, 10.0, 0.0,
     "deepest sinkage other wheels left in the ground under this wheel (multi-pass)"),
    ("terrain.passes", "Integer", "input", "discrete", None, 0, 1000000, 0,
     "passes other wheels made over the ground under this wheel"),
    ("tire.pressure", "Real", "input", "continuous", "Pa", 1e4, 2e6, _DEF_TIRE.inflation_pressure,
     "inflation pressure"),
] + [
    (f"soil.{name}", "Real", "input", "continuous", unit, SOIL_SPECS[key].low, SOIL_SPECS[key].high,
     getattr(_DEF_SOIL, key), SOIL_SPECS[key].description + " (start: soil_file)")
    for name, key, unit in _SOIL_INPUTS
] + [
    ("soil.reece", "Boolean", "input", "discrete", None, None, None, _DEF_SOIL.pressure_sinkage == "reece",
     "true: Reece pressure-sinkage (soil.k_c_reece, soil.k_phi_reece); false: Bekker (soil.k_c, soil.k_phi)"),
    # parameters
    ("contact_mode", "String", "parameter", "fixed", None, None, None, "kinematic",
     "'kinematic': sinkage from wheel.z, Fz out; 'load': sinkage balances wheel.Fz"),
    ("soil_file", "String", "parameter", "fixed", None, None, None, DEFAULT_SOIL,
     "soil property file: catalogue name or path (relative to the FMU resources or absolute)"),
    ("tire_file", "String", "parameter", "fixed", None, None, None, DEFAULT_TIRE,
     "tire property file: catalogue name or path"),
    ("tire.radius", "Real", "parameter", "fixed", "m", TIRE_SPECS["unloaded_radius"].low,
     TIRE_SPECS["unloaded_radius"].high, _DEF_TIRE.unloaded_radius, "unloaded radius (overrides tire_file when set)"),
    ("tire.width", "Real", "parameter", "fixed", "m", TIRE_SPECS["width"].low, TIRE_SPECS["width"].high,
     _DEF_TIRE.width, "tire width (overrides tire_file when set)"),
    ("tire.relaxation_length_x", "Real", "parameter", "fixed", "m", 1e-3, 5.0, _DEF_TIRE.relaxation_length_x,
     "longitudinal relaxation length"),
    ("tire.relaxation_length_y", "Real", "parameter", "fixed", "m", 1e-3, 5.0, _DEF_TIRE.relaxation_length_y,
     "lateral relaxation length"),
    ("tire.bulldozing_length", "Real", "parameter", "fixed", "m", 1e-3, 20.0, _DEF_TIRE.bulldozing_length,
     "travel over which lateral bulldozing builds up (seed 002)"),
    ("low_speed", "Real", "parameter", "fixed", "m/s", 1e-4, 1.0, 0.05,
     "speed below which horizontal forces fade out linearly (standstill)"),
    ("terrain.cell_size", "Real", "parameter", "fixed", "m", 0.005, 1.0, 0.05, "terrain memory cell size"),
    ("terrain.max_cells", "Integer", "parameter", "fixed", None, 1, 10000000, 200000,
     "terrain memory capacity in cells (oldest forgotten first)"),
    # outputs
    ("Fx", "Real", "output", "continuous", "N", None, None, None, "longitudinal force on the wheel, W frame"),
    ("Fy", "Real", "output", "continuous", "N", None, None, None, "lateral force on the wheel, W frame"),
    ("Fz", "Real", "output", "continuous", "N", None, None, None, "vertical force on the wheel, W frame, up"),
    ("Mx", "Real", "output", "continuous", "N.m", None, None, None, "overturning moment at the wheel centre"),
    ("My", "Real", "output", "continuous", "N.m", None, None, None,
     "moment about the wheel axis at the centre (positive for a braking ground force)"),
    ("Mz", "Real", "output", "continuous", "N.m", None, None, None, "aligning moment at the wheel centre"),
    ("sinkage", "Real", "output", "continuous", "m", None, None, None, "deepest point below the undisturbed surface"),
    ("slip_ratio", "Real", "output", "continuous", "1", None, None, None, "relaxed Wong slip ratio"),
    ("slip_angle", "Real", "output", "continuous", "rad", None, None, None, "atan(v_y / |v_x|), W frame"),
    ("entry_angle", "Real", "output", "continuous", "rad", None, None, None, "contact entry angle theta_f"),
    ("exit_angle", "Real", "output", "continuous", "rad", None, None, None, "contact exit angle theta_r (<= 0)"),
    ("contact_length", "Real", "output", "continuous", "m", None, None, None, "contact patch length"),
    ("tire_deflection", "Real", "output", "continuous", "m", None, None, None, "carcass deflection (flexible)"),
    ("rolling_radius", "Real", "output", "continuous", "m", None, None, None, "unloaded radius minus deflection"),
    ("rut_depth", "Real", "output", "continuous", "m", None, None, None,
     "deepest sinkage left in the ground under the wheel (feed to terrain.rut_depth of a following wheel)"),
    ("pass_count", "Integer", "output", "discrete", None, None, None, None,
     "passes over the ground under the wheel, this one included"),
    ("flexible", "Boolean", "output", "discrete", None, None, None, None, "true when the tire is deflected"),
    ("compaction_resistance", "Real", "output", "continuous", "N", None, None, None,
     "soil compaction resistance (contained in Fx)"),
    ("bulldozing_force", "Real", "output", "continuous", "N", None, None, None,
     "lateral bulldozing force (contained in Fy)"),
    ("lateral_shear_force", "Real", "output", "continuous", "N", None, None, None, "lateral shear force (in Fy)"),
    ("gross_traction", "Real", "output", "continuous", "N", None, None, None, "gross traction (in Fx)"),
]

_SOIL_NAMES = [f"soil.{name}" for name, _, _ in _SOIL_INPUTS] + ["soil.reece"]
_REAL_INPUTS = [row[0] for row in VARIABLES if row[2] == "input" and row[1] == "Real"]
_PY = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CAUSALITY = {"input": Fmi2Causality.input, "output": Fmi2Causality.output, "parameter": Fmi2Causality.parameter}
_VARIABILITY = {"continuous": Fmi2Variability.continuous, "discrete": Fmi2Variability.discrete,
                "fixed": Fmi2Variability.fixed, "tunable": Fmi2Variability.tunable}
_CAST = {"Real": float, "Integer": int, "Boolean": bool, "String": str}
_TIRE_OVERRIDES = {"tire.radius": "unloaded_radius", "tire.width": "width",
                   "tire.relaxation_length_x": "relaxation_length_x",
                   "tire.relaxation_length_y": "relaxation_length_y", "tire.bulldozing_length": "bulldozing_length"}


class OffroadTire(Fmi2Slave):
    author = "Offroad tire team"
    description = "Soft-soil (off-road) tire: semi-empirical terramechanics, forces at the wheel centre"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.values: dict[str, object] = {}
        self.overridden: set[str] = set()
        self.model: TransientTire | None = None
        self.soil = None
        self._soil_key = None
        self._soil_current = None
        for name, typ, causality, variability, unit, low, high, start, text in VARIABLES:
            self.values[name] = _CAST[typ](start) if start is not None else _CAST[typ]()
            var = _PY[typ](name, causality=_CAUSALITY[causality], variability=_VARIABILITY[variability],
                           description=text, getter=self._getter(name), setter=self._setter(name, typ, variability),
                           **({"initial": Fmi2Initial.exact} if causality == "parameter" else {}))
            self.register_variable(var, nested=False)

    def _getter(self, name):
        return lambda: self.values[name]

    def _setter(self, name, typ, variability):
        cast = _CAST[typ]

        def set_value(value):
            if self.model is not None and variability == "fixed":
                self.log(f"{name} is a fixed parameter: it cannot be changed after initialisation "
                         f"(value {value!r} ignored)", Fmi2Status.error)
                raise ValueError(f"{name} is fixed after initialisation")
            self.values[name] = cast(value)
            self.overridden.add(name)
        return set_value

    # --- initialisation -------------------------------------------------------------------------
    def _path(self, text: str) -> str:
        # a path relative to the FMU's resources first, then as given (catalogue names resolve in the loader)
        if self.resources and not os.path.isabs(text) and text.endswith(".toml"):
            candidate = os.path.join(self.resources, text)
            if os.path.isfile(candidate):
                return candidate
        return text

    def exit_initialization_mode(self):
        try:
            mode = self.values["contact_mode"]
            if mode not in ("kinematic", "load"):
                raise ValueError(f"contact_mode = {mode!r}; allowed: 'kinematic', 'load'")
            tire = load_tire(self._path(self.values["tire_file"]))
            tire = tire.replace(**{key: self.values[name] for name, key in _TIRE_OVERRIDES.items()
                                   if name in self.overridden})
            soil = load_soil(self._path(self.values["soil_file"]))
            for name, key, _ in _SOIL_INPUTS:  # soil inputs not set by the host start from the soil file
                if f"soil.{name}" not in self.overridden:
                    self.values[f"soil.{name}"] = getattr(soil, key)
            if "soil.reece" not in self.overridden:
                self.values["soil.reece"] = soil.pressure_sinkage == "reece"
            if "tire.pressure" not in self.overridden:
                self.values["tire.pressure"] = tire.inflation_pressure
            for name, key in _TIRE_OVERRIDES.items():
                self.values[name] = getattr(tire, key)
            self.soil = soil
            self.model = TransientTire(tire, self._soil_from_inputs(), mode=mode, low_speed=self.values["low_speed"],
                                       cell_size=self.values["terrain.cell_size"],
                                       max_cells=self.values["terrain.max_cells"])
            self._evaluate(0.0)
        except ValueError as exc:
            self.model = None
            self.log(f"initialisation failed: {exc}", Fmi2Status.error)
            raise

    def _soil_from_inputs(self):
        key = tuple(self.values[name] for name in _SOIL_NAMES)
        if key != self._soil_key:  # validate and rebuild only when the host changed the soil
            values = {k: self.values[f"soil.{name}"] for name, k, _ in _SOIL_INPUTS}
            form = "reece" if self.values["soil.reece"] else "bekker"
            self._soil_current = self.soil.replace(pressure_sinkage=form, **values)
            self._soil_key = key
        return self._soil_current

    # --- stepping -------------------------------------------------------------------------------
    def _inputs(self) -> WheelInputs:
        v = self.values
        for name in _REAL_INPUTS:
            if not math.isfinite(v[name]):
                raise ValueError(f"input {name} = {v[name]!r} is not finite")
        return WheelInputs(v["wheel.x"], v["wheel.y"], v["wheel.z"], v["wheel.vx"], v["wheel.vy"], v["wheel.vz"],
                           v["wheel.yaw"], v["wheel.camber"], v["wheel.omega"], v["wheel.Fz"], v["terrain.z"],
                           v["tire.pressure"], v["terrain.rut_depth"], v["terrain.passes"])

    def _evaluate(self, dt: float) -> None:
        inputs = self._inputs()
        self.model.set_soil(self._soil_from_inputs())
        result = self.model.step(inputs, dt)
        st, v = result.state, self.values
        v.update({"Fx": st.Fx, "Fy": st.Fy, "Fz": st.Fz, "Mx": st.Mx, "My": st.My, "Mz": st.Mz,
                  "sinkage": st.sinkage, "slip_ratio": result.slip_ratio, "slip_angle": result.slip_angle,
                  "entry_angle": st.entry_angle, "exit_angle": st.exit_angle, "contact_length": st.contact_length,
                  "tire_deflection": st.deflection, "rolling_radius": st.rolling_radius,
                  "rut_depth": result.rut_depth, "pass_count": result.pass_count, "flexible": st.flexible,
                  "compaction_resistance": st.compaction_resistance, "bulldozing_force": st.bulldozing_force,
                  "lateral_shear_force": st.lateral_shear_force, "gross_traction": st.gross_traction})

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self.model is None:
            self.log("doStep before a successful initialisation", Fmi2Status.error)
            return False
        if not (math.isfinite(step_size) and step_size >= 0.0):
            self.log(f"communication step {step_size!r} s is not a finite non-negative number", Fmi2Status.error)
            return False
        snapshot = self.model.state.copy()  # the terrain is only written after a successful evaluation
        try:
            self._evaluate(step_size)
        except ValueError as exc:
            self.model.state = snapshot  # a discarded step leaves the state as it was
            self.log(f"step at t = {current_time:g} s discarded: {exc}", Fmi2Status.discard)
            return False
        return True

    # --- FMU state: every internal state as plain data (JSON), never pickle ------------------------
    def _get_fmu_state(self):
        return {"values": dict(self.values), "overridden": sorted(self.overridden),
                "model": self.model.to_data() if self.model is not None else None}

    def _set_fmu_state(self, state):
        try:
            values = state["values"]
            if set(values) != set(self.values):
                raise ValueError("variables do not match this FMU")
            for name, typ, *_ in VARIABLES:
                self.values[name] = _CAST[typ](values[name])
            self.overridden = set(state["overridden"])
            if state["model"] is not None and self.model is not None:
                self.model.from_data(state["model"])
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            self.log(f"FMU state rejected: {exc}", Fmi2Status.error)
            raise ValueError(f"FMU state rejected: {exc}") from None

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return json.dumps(state).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        return json.loads(data.decode("utf-8"))

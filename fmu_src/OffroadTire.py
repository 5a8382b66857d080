"""OffroadTire: the FMI 2.0 co-simulation slave (built by pythonfmu) over the offroad_tire physics.

setReal takes the wheel kinematics and soil, doStep advances the tire model, getReal reports forces (Chrono's
synchronize / advance / report). Three parts (docs/fmi_binding.md): ``fmi_layer.py`` is the generic FMI boundary,
``tire_binding.py`` the table of variables and the physics fields they feed or read, and this file the slave: it
builds the tire model at initialisation and runs one step per doStep.
"""

from __future__ import annotations

import importlib.util
import math
import os
import sys
import types

from pythonfmu import Fmi2Slave  # noqa: F401  the native boundary takes the module's Fmi2Slave subclass
from pythonfmu.enums import Fmi2Status

_PACKAGE = "offroad_tire_fmu"
_HERE = os.path.dirname(os.path.abspath(__file__))


def _load(name: str, path: str, package: bool = False):
    """Import ``path`` under the private ``name``, replacing any earlier copy.

    fmpy extracts each run of an FMU to a new folder and deletes it afterwards, and pythonfmu executes this
    module again for a new copy; a module cached from a deleted folder then fails to read its data (and
    pythonfmu 0.7.0 crashes on an import error). So the modules always come from this folder, and their names
    cannot clash with an ``offroad_tire`` the host itself imported.
    """
    for old in [n for n in sys.modules if n == name or n.startswith(name + ".")]:
        del sys.modules[old]
    location = os.path.join(path, "__init__.py") if package else path
    spec = importlib.util.spec_from_file_location(name, location,
                                                  submodule_search_locations=[path] if package else None)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _run_file(name: str, path: str, **preset) -> types.SimpleNamespace:
    """Execute the plain module ``path`` in a namespace of its own that is no module.

    WORKAROUND (pythonfmu 0.7.0): at interpreter exit Python clears the dictionaries of the modules still alive, and
    freeing the slave's objects there crashed C hosts now and then (tests/test_process_exit.py, a few runs in a
    hundred, when fmi_layer and tire_binding were imported as modules). Objects referenced from this file's
    namespace, which pythonfmu never frees, are never freed, as in the one-file slave before.
    """
    namespace = {"__name__": name, "__file__": path, "__builtins__": __builtins__, **preset}
    with open(path, encoding="utf-8") as source:
        exec(compile(source.read(), path, "exec"), namespace)  # noqa: S102  our own shipped file
    return types.SimpleNamespace(**namespace)


# WORKAROUND (pythonfmu 0.7.0): it executes this file again for every new instance, in the namespace of the module it
# imported first (whose folder a host such as fmpy.simulate_fmu may have deleted since): the modules are loaded on
# the first execution only, and instances read their data files from their own resources folder.
if "_BINDING" not in globals():
    _load(_PACKAGE, os.path.join(_HERE, "offroad_tire"), package=True)
    _LAYER = _run_file(_PACKAGE + "_fmi_layer", os.path.join(_HERE, "fmi_layer.py"))
    _BINDING = _run_file(_PACKAGE + "_binding", os.path.join(_HERE, "tire_binding.py"), _PHYSICS_PACKAGE=_PACKAGE,
                         _FMI_LAYER=_LAYER)
    # WORKAROUND (pythonfmu 0.7.0): it drops one reference to this module's namespace per instance it creates; these
    # references keep the namespace alive for 100 000 instances
    _NAMESPACE_ANCHOR = [globals()] * 100_000
    # every physics module used here is imported now: a later lazy import could find the first instance's folder
    # deleted
    from offroad_tire_fmu import load_soil, load_tire
    from offroad_tire_fmu.models import make_tire_model
    from offroad_tire_fmu.rim_slip import Bead

b = _BINDING
TableSlave, range_problem = _LAYER.TableSlave, _LAYER.range_problem
VARIABLES = b.VARIABLES
STATE_FORMAT = b.STATE_FORMAT
_SOIL_NAMES = tuple(name for name, _ in b.SOIL_INPUTS) + ("soil.law",)
_SOIL_SET = frozenset(_SOIL_NAMES)
# (low, high) of the numeric rows checked against their declared range only (not "0: the file's value", not the
# soil.* inputs): check_value's per-step path for the wheel inputs, one comparison instead of range_problem
_PLAIN_BOUNDS = {var.name: (-math.inf if var.low is None else var.low, math.inf if var.high is None else var.high)
                 for var in VARIABLES if var.type in ("Real", "Integer") and var.name not in b.FROM_TIRE_FILE
                 and var.name not in _SOIL_SET}


class OffroadTire(TableSlave):
    author = "Offroad tire team"
    description = "Soft-soil (off-road) tire: semi-empirical terramechanics, forces at the wheel centre"
    VARIABLES = b.VARIABLES
    STATE_FORMAT = STATE_FORMAT

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.written: set[str] = set()  # variables the host set: soil.* not written come from soil_file
        self.model = None  # a tire model from offroad_tire.models
        self.model_name = None
        self.file_soil = None
        self.tire = None
        self._soil_key = None
        self._soil_current = None
        self._surface_paths: dict[str, str] = {}  # STIREMOD set name -> resolved file
        self._ignored: dict[str, str] = {}
        self._reported: set[str] = set()
        self._fit_warned = False

    # --- values at the boundary -------------------------------------------------------------------
    def check_value(self, var, value, values) -> str | None:
        bounds = _PLAIN_BOUNDS.get(var.name)
        if bounds is not None and bounds[0] <= value <= bounds[1] and value - value == 0:  # range_problem's test
            return None
        if var.type not in ("Real", "Integer"):
            return None
        if var.name in b.FROM_TIRE_FILE:  # 0: the tire_file's value; otherwise the tire parameter's range
            spec = b.TIRE_SPECS[b.FROM_TIRE_FILE[var.name]]
            if value == 0.0:
                return None
            problem = range_problem(_LAYER.Variable(var.name, var.type, var.causality, var.variability, var.unit,
                                                    spec.low, spec.high, None, ""), value)
            return problem and problem + " (or 0: tire_file's value)"
        if var.name in _SOIL_SET and values["soil.override"] == 0:
            # ignored while soil.override is 0 (a host may ground it to 0): only a number is required; checked
            # against its range at initialisation if soil.override is 1 by then
            return None if value - value == 0 else range_problem(var, value)
        return range_problem(var, value)

    def fast_set_names(self) -> frozenset:
        return frozenset(name for name in _PLAIN_BOUNDS if b.BY_NAME[name].causality == "input")

    def fast_set_allowed(self, name: str) -> bool:
        # value_set does nothing more for a written input that is not ignored, or ignored and reported already
        return name in self.written and (name not in self._ignored or name in self._reported)

    def value_set(self, name: str) -> None:
        self.written.add(name)
        if name in _SOIL_SET:
            self._soil_key = None  # a written soil.* value replaces soil_file's even when it is the same number
        if name in self._ignored:
            self._report_ignored(name)

    def _report_ignored(self, name: str) -> None:
        # an input the chosen model ignores is reported once, never silently accepted (its start value is no news)
        if name not in self._reported and self.values[name] != b.BY_NAME[name].start:
            self._reported.add(name)
            self.report(f"{name} = {self.values[name]!r} is ignored: {self._ignored[name]} (reported once)",
                        Fmi2Status.warning)

    def _path(self, kind: str, text: str) -> str:
        # a catalogue name or a relative path is looked up in this instance's resources, then taken as given
        if self.resources and not os.path.isabs(text):
            name = text if text.endswith(".toml") else os.path.join("offroad_tire", "data", f"{kind}s", text + ".toml")
            candidate = os.path.join(self.resources, name)
            if os.path.isfile(candidate):
                return candidate
        return text

    # --- initialisation -------------------------------------------------------------------------
    def _build(self):
        """The tire model the current values describe, and its name, tire and soil_file's soil."""
        v = self.values
        if v["soil.override"] == 1:
            for name in _SOIL_NAMES:
                if name in self.written:
                    problem = range_problem(b.BY_NAME[name], v[name])
                    if problem:
                        raise ValueError(problem)
        mode = b.choice(v, "contact_mode", "contact_mode_number", b.CONTACT_MODES)
        name = b.choice(v, "tire_model", "tire_model_number", b.MODEL_NAMES)
        dynamics = b.choice(v, "tire_dynamics", "tire_dynamics_number", b.TIRE_DYNAMICS)
        tire = load_tire(self._path("tire", v["tire_file"]))
        tire = tire.replace(**{key: v[fmu] for fmu, key in b.TIRE_PARAMETERS.items() if v[fmu] != 0.0})
        soil = load_soil(self._path("soil", v["soil_file"]))
        bead = Bead(**{field: v[fmu] for fmu, field in b.BEAD_FIELDS})
        surface = self._path("stiremod", v["stiremod_file"]) if b.MODEL_TRAITS[name][2] else None
        model = make_tire_model(name, tire, self._soil(soil), mode=mode, low_speed=v["low_speed"], bead=bead,
                                surface=surface, vertical_stiffness=v["tire.vertical_stiffness"],
                                cell_size=v["terrain.cell_size"], max_cells=v["terrain.max_cells"],
                                tire_dynamics=dynamics)
        return model, name, tire, soil

    def initialise(self):
        self.model, self.model_name, self.tire, self.file_soil = self._build()
        self._soil_given = None  # the soil object last passed to model.set_soil
        self._uses_surface = b.MODEL_TRAITS[self.model_name][2]
        v = self.values
        self._ignored = b.ignored_inputs(v, self.model_name)
        for name in self._ignored:  # set before initialisation
            self._report_ignored(name)
        # the values in use are readable: "from the file" variables show the file's values
        for fmu, key in b.FROM_TIRE_FILE.items():
            v[fmu] = getattr(self.tire, key)
        soil = self._soil(self.file_soil)
        for fmu, key in b.SOIL_INPUTS:
            v[fmu] = getattr(soil, key)
        self._fit_warned = False
        self.evaluate(0.0)

    def preview(self):
        # Initialization Mode: the outputs the initial inputs give, from a model that is not kept
        model, _, tire, _ = self._build()
        inputs = b.wheel_inputs(self.values, tire)
        result = model.step(inputs, 0.0, commit=False)
        self.values.update(b.output_values(result, inputs))

    def _soil(self, file_soil):
        """The soil in use: soil_file's, or with soil.override = 1 the soil.* inputs the host wrote."""
        v = self.values
        if v["soil.override"] == 0:
            return file_soil
        key = tuple(v[name] for name in _SOIL_NAMES)
        if key != self._soil_key or self._soil_current is None:  # validate and rebuild only when it changed
            changes = {field: v[name] for name, field in b.SOIL_INPUTS if name in self.written or self.initialised}
            law = v["soil.law"]
            if law != 0 and ("soil.law" in self.written or self.initialised):
                changes["pressure_sinkage"] = b.SOIL_LAWS[law - 1]
            self._soil_current = file_soil.replace(**changes)
            self._soil_key = key
        return self._soil_current

    # --- stepping -------------------------------------------------------------------------------
    def evaluate(self, dt: float) -> None:
        inputs = b.wheel_inputs(self.values, self.tire)  # range-checked where they entered: fmi2Set*, state blobs
        model = self.model
        soil = self._soil(self.file_soil)
        if soil is not self._soil_given:  # the same object every step until an input changes it
            model.set_soil(soil)
            self._soil_given = soil
        if self._uses_surface:
            name = self.values["stiremod.surface"] or self.values["stiremod_file"]
            if name not in self._surface_paths:  # resolve a set's file once, not every step
                self._surface_paths[name] = self._path("stiremod", name)
            model.set_surface(self._surface_paths[name])
        # a step that raises leaves the model as it was (TireModel.step keeps its state copy only on success), so a
        # discarded step needs no snapshot here
        # the inputs were range-checked where they entered (fmi2Set*, a state blob) against the same specs as
        # check_step's, and dt by do_step: validated once at the boundary, so the step does not check them again
        result = model.step_checked(inputs, dt)
        if result.out_of_range and not self._fit_warned:  # sand_mf left its fit: say so once (docs/models.md)
            self._fit_warned = True
            self.report(f"tire_model sand_mf: load {result.state.Fz:.0f} N, slip or slip angle outside the fitted "
                        "range (6-10 kN, |I_x| <= 80 %, |alpha| <= 16 deg): clamped; warned once", Fmi2Status.warning)
        b.write_outputs(self.values, result, inputs)

    # --- FMU state ------------------------------------------------------------------------------
    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["written"] = sorted(self.written)
        state["reported"] = sorted(self._reported)
        return state

    def restore_values(self, state: dict) -> dict:
        values = state["values"]
        if not isinstance(values, dict) or "soil.override" not in values:
            raise ValueError("its variables do not match this FMU")
        restored = super().restore_values(state)
        written, reported = set(state["written"]), set(state["reported"])
        if not written <= set(self.values) or not reported <= set(self.values):
            raise ValueError("it names variables this FMU does not have")
        self._restored_sets = written, reported
        return restored

    def _restore(self, state) -> None:
        super()._restore(state)
        self.written, self._reported = self._restored_sets
        self._soil_key = None  # the soil is rebuilt from the restored inputs

    def model_data(self):
        return self.model.to_data()

    def restore_model_data(self, data) -> None:
        # the contract: a from_data that raises leaves the model as it was (tests/test_transient.py), so no backup
        self.model.from_data(data)
        self._soil_given = None  # the restored model gets its soil again on the next step

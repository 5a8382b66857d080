"""The one fmpy (FMU2Slave) wrapper of this repository, for the hosts and the tests: one OffroadTire instance, set
inputs, doStep, read outputs; and the one rule for when dist/OffroadTire.fmu is rebuilt (``ensure_fmu``).

``Instance`` is the plain wrapper (set by name, ``step`` returns the status); ``TireInstance`` initialises in its
constructor and turns a failure into a ``HostError`` with the FMU's own message. Hosts call
``set_reals``/``get_reals`` with value-reference lists resolved once, so one communication step costs one FMI call
per group of variables rather than one per name.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from ctypes import byref
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    addLoggerProxy,
    calloc,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Integer,
    fmi2OK,
    fmi2Real,
    fmi2ValueReference,
    free,
)

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_FMU = ROOT / "dist" / "OffroadTire.fmu"
# the tire models of a release-1 FMU (String parameter `model`); a later FMU names its registered models in its own
# model description (``ModelDescription.tire_models``): hosts drive only the FMU, never the physics package
MODELS = ("terramechanics", "stiremod", "sand_mf")
DEFAULT_MODEL = MODELS[0]
# release-1 names a host may still use -> (release-2 name, value conversion); docs/fmu.md "Renamed in release 2"
RENAMED = {"model": ("tire_model", str),
           "soil.reece": ("soil.law", lambda reece: 2 if reece else 1)}  # soil.law: 1 bekker, 2 reece

# the wheel inputs an Instance starts from unless told otherwise: the start values of release 1 (a wheel at rest, hub
# 0.4 m), so that hosts which set their inputs only after initialisation run as before; the FMU's own start values
# are a rolling wheel (its DefaultExperiment). Pass initial_inputs={} to keep them.
AT_REST = {"wheel.z": 0.4, "wheel.vx": 0.0, "wheel.omega": 0.0}

# the FMU may call the logger while an instance is freed, so callback objects live as long as the process
_KEEP_ALIVE: list = []

# fmpy's addLoggerProxy (the C proxy that formats the FMU's printf-style message) keeps ONE logger per process, the
# last one registered: with a logger per instance, every instance's messages reached the last instance's logger. So
# one process-wide logger is registered with the proxy, and it routes each message by the componentEnvironment the
# FMU passes back (FMI 2.0: the host's own pointer, here a key into _ROUTES).
_ROUTES: dict[int, list] = {}
_NEXT_KEY = [0]


def _route(component, instance_name, status, category, message):
    messages = _ROUTES.get(component or 0)
    if messages is not None:
        messages.append((status, message.decode(errors="replace") if isinstance(message, bytes) else str(message)))


_ROUTER = fmi2CallbackLoggerTYPE(_route)


class HostError(RuntimeError):
    """A problem a user can fix (missing FMU, parameter the FMU does not have, failed initialisation)."""


def _sources() -> list[Path]:
    folders = [ROOT / "fmu_src", ROOT / "build_scripts"]
    # the studies package is not shipped in the FMU, so editing it does not make the FMU stale
    return [p for folder in folders for p in folder.rglob("*")
            if p.is_file() and "__pycache__" not in p.parts and ".egg-info" not in str(p)
            and "offroad_tire_studies" not in p.parts]


def is_stale(fmu: Path = DEFAULT_FMU) -> bool:
    """The one staleness rule: missing, or older than any file under fmu_src/ or build_scripts/."""
    return not fmu.exists() or fmu.stat().st_mtime < max((p.stat().st_mtime for p in _sources()), default=0.0)


def ensure_fmu(path: Path | str | None = None, *, quiet: bool = True) -> Path:
    """The FMU to drive. The default dist/OffroadTire.fmu is built when ``is_stale``, so a fresh clone needs only the
    install command; another path must exist."""
    if path is not None and Path(path) != DEFAULT_FMU:
        if not Path(path).is_file():
            raise HostError(f"--fmu {path}: no such file")
        return Path(path)
    if is_stale(DEFAULT_FMU):
        print(f"building {DEFAULT_FMU.relative_to(ROOT)} (missing or older than its sources) ...", flush=True)
        subprocess.run([sys.executable, str(ROOT / "build_scripts" / "build_fmu.py")], check=True,
                       stdout=subprocess.DEVNULL if quiet else None)
    return DEFAULT_FMU


class ModelDescription:
    """Value references and types of one FMU, read once and extracted once, shared by its instances."""

    def __init__(self, fmu_path: Path | str):
        self.path = Path(fmu_path)
        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.dir = extract(str(fmu_path), tempfile.mkdtemp(prefix="offroad_host_"))

    def name(self, name: str) -> str:
        name = name.replace("__", ".")
        return RENAMED[name][0] if name not in self.vr and name in RENAMED else name

    def refs(self, names) -> list[int]:
        names = [self.name(n) for n in names]
        missing = [n for n in names if n not in self.vr]
        if missing:
            raise HostError(f"{self.path.name} has no variable(s) {', '.join(missing)}")
        return [self.vr[n] for n in names]

    def tire_models(self) -> tuple[str, ...]:
        """The tire models this FMU has registered, in their order: the Integer alternative ``tire_model_number``
        enumerates them in its description ("1: terramechanics; 2: stiremod; ...", docs/fmu.md); a release-1 FMU
        has the three of ``MODELS``."""
        var = next((v for v in self.md.modelVariables if v.name == "tire_model_number"), None)
        if var is None:
            return MODELS
        return tuple(name for _number, name in re.findall(r"(\d+): ([A-Za-z_][A-Za-z0-9_]*)", var.description or "")
                     if _number != "0")

    def model_parameters(self, model: str) -> dict:
        """The tire-model parameter to set: only when the FMU has it; asking for a non-default model of an FMU
        without it is an error (the FMU would silently run the terramechanics model)."""
        models = self.tire_models()
        if model not in models:
            raise HostError(f"--model {model!r}: allowed values are {', '.join(models)} (the models of {self.path.name})")
        for name in ("tire_model", "model"):  # release 2, release 1
            if name in self.vr:
                return {name: model}
        if model != DEFAULT_MODEL:
            raise HostError(f"--model {model}: {self.path} has no String parameter 'model' (release 1) or "
                            f"'tire_model', so only the default '{DEFAULT_MODEL}' model is available (rebuild the FMU "
                            "from sources that have it)")
        return {}

    def cleanup(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)


class Instance:
    """One instance of the tire FMU in Initialization Mode, with ``parameters`` (name -> value) set; call
    ``initialise()``. ``messages``: (status, text) of everything the FMU logged. ``initial_inputs`` are set first
    (default ``AT_REST``)."""

    def __init__(self, fmu: Path | str | ModelDescription, name: str = "tire", parameters: dict | None = None,
                 start: float = 0.0, *, logging: bool = True, initial_inputs: dict | None = None):
        self.desc = fmu if isinstance(fmu, ModelDescription) else ModelDescription(fmu)
        self._owns_desc = not isinstance(fmu, ModelDescription)
        self.md, self.vr, self.types, self.dir = self.desc.md, self.desc.vr, self.desc.types, self.desc.dir
        self.name = name
        self.messages: list[tuple[int, str]] = []
        self._arrays: dict = {}  # (value references, value type) -> ctypes arrays: _refs

        _NEXT_KEY[0] += 1
        key = _NEXT_KEY[0]
        _ROUTES[key] = self.messages  # kept: the FMU may log while it is freed
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = _ROUTER
        self.callbacks.componentEnvironment = key
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))
        _KEEP_ALIVE.append(self.callbacks)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(loggingOn=logging, callbacks=self.callbacks)
        self._alive = True
        self.time = start
        self.fmu.setupExperiment(startTime=start)
        self.fmu.enterInitializationMode()
        self.initial_inputs = AT_REST if initial_inputs is None else initial_inputs
        self.set(**self.initial_inputs)
        self.set(**(parameters or {}))

    def texts(self) -> list[str]:
        return [text for _, text in self.messages]

    def set(self, **values) -> None:
        """Set variables by name (``wheel__vx`` for ``wheel.vx``; release-1 names are translated, ``RENAMED``)."""
        for key, value in values.items():
            name = key.replace("__", ".")
            if name not in self.vr and name in RENAMED:
                name, convert = RENAMED[name]
                value = convert(value)
            vr, typ = self.desc.refs([name]), self.types[name]
            if typ == "Real":
                self.fmu.setReal(vr, [float(value)])
            elif typ == "Integer":
                self.fmu.setInteger(vr, [int(value)])
            elif typ == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            else:
                self.fmu.setString(vr, [str(value)])

    def get(self, *names):
        out = []
        for name in names:
            vr = self.desc.refs([name])
            getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                      "Boolean": self.fmu.getBoolean, "String": self.fmu.getString}[self.types[self.desc.name(name)]]
            value = getter(vr)[0]
            out.append(value.decode() if isinstance(value, bytes) else value)
        return out if len(out) > 1 else out[0]

    def initialise(self):
        self.fmu.exitInitializationMode()
        return self

    def reset(self, start: float = 0.0):
        """fmi2Reset, then back into Initialization Mode with the ``initial_inputs`` (parameters may be set again)."""
        self.fmu.reset()
        self.time = start
        self.fmu.setupExperiment(startTime=start)
        self.fmu.enterInitializationMode()
        self.set(**self.initial_inputs)
        return self

    def step(self, dt: float) -> int:
        """One communication step; returns the FMI status (the time advances on fmi2OK only)."""
        try:
            self.fmu.doStep(self.time, dt)
            status = fmi2OK
        except FMICallException as exc:
            status = exc.status
        if status == fmi2OK:
            self.time += dt
        return status

    # fmpy's setReal/getReal build a ctypes array of the value references on every call: a host's per-step calls
    # reuse one per reference list (and, for gets, one for the values), made on first use; the calls are fmpy's own
    # fmi2SetReal/fmi2GetReal, with its status check
    def _refs(self, refs, value_type):
        key = (tuple(refs), value_type)
        arrays = self._arrays.get(key)
        if arrays is None:
            arrays = self._arrays[key] = ((fmi2ValueReference * len(refs))(*refs), value_type * len(refs))
        return arrays

    def set_reals(self, refs: list[int], values) -> None:
        vr, array = self._refs(refs, fmi2Real)
        self.fmu.fmi2SetReal(self.fmu.component, vr, len(vr), array(*values))

    def set_integers(self, refs: list[int], values) -> None:
        vr, array = self._refs(refs, fmi2Integer)
        self.fmu.fmi2SetInteger(self.fmu.component, vr, len(vr), array(*values))

    def get_reals(self, refs: list[int]) -> list[float]:
        vr, array = self._refs(refs, fmi2Real)
        values = array()
        self.fmu.fmi2GetReal(self.fmu.component, vr, len(vr), values)
        return values[:]

    def get_integers(self, refs: list[int]) -> list[int]:
        vr, array = self._refs(refs, fmi2Integer)
        values = array()
        self.fmu.fmi2GetInteger(self.fmu.component, vr, len(vr), values)
        return values[:]

    def close(self) -> None:
        # free the instance even when terminate fails (after a failed initialisation)
        if not self._alive:
            return
        self._alive = False
        try:
            self.fmu.terminate()
        except FMICallException:
            pass
        try:
            self.fmu.freeInstance()
        finally:
            if self._owns_desc:
                self.desc.cleanup()


class TireInstance(Instance):
    """An initialised instance for a host: a failed initialisation or step is a ``HostError`` with the FMU's
    message."""

    def __init__(self, desc: ModelDescription, name: str, parameters: dict | None = None, start: float = 0.0):
        super().__init__(desc, name, start=start)
        try:
            self.set(**{key.replace(".", "__"): value for key, value in (parameters or {}).items()})
            self.initialise()
        except FMICallException as exc:
            text = "; ".join(self.texts()) or str(exc)
            self.close()
            raise HostError(f"tire FMU instance {name!r} failed to initialise: {text}") from None

    def set(self, name: str | None = None, value=None, **values) -> None:  # noqa: D102  host style: set(name, value)
        if name is not None:
            values[name.replace(".", "__")] = value
        super().set(**values)

    def step(self, dt: float) -> None:
        """One communication step; anything but fmi2OK stops the host with the FMU's own message."""
        status = super().step(dt)
        if status != fmi2OK:
            text = "; ".join(self.texts()[-3:])
            raise HostError(f"tire FMU {self.name!r}: doStep at t = {self.time:.4f} s returned status "
                            f"{status}: {text}")

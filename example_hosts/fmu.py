"""A small fmpy (FMU2Slave) wrapper for one OffroadTire instance: set inputs, doStep, read outputs.

Hosts call ``set_reals``/``get_reals`` with value-reference lists resolved once, so that one communication step
costs one FMI call per group of variables rather than one per name.
"""

from __future__ import annotations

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
    free,
)

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_FMU = ROOT / "dist" / "OffroadTire.fmu"
MODELS = ("terramechanics", "stiremod", "sand_mf")  # values of the FMU String parameter `model`
DEFAULT_MODEL = "terramechanics"

# the FMU may call the logger while an instance is freed, so callback objects live as long as the process
_KEEP_ALIVE: list = []


class HostError(RuntimeError):
    """A problem a user can fix (missing FMU, parameter the FMU does not have, failed initialisation)."""


def ensure_fmu(path: Path | str | None = None) -> Path:
    """The FMU to drive. The default dist/OffroadTire.fmu is built when missing or older than its sources
    (the same rule as the test fixture), so a fresh clone needs only the install command."""
    if path is not None and Path(path) != DEFAULT_FMU:
        if not Path(path).is_file():
            raise HostError(f"--fmu {path}: no such file")
        return Path(path)
    sources = [p for p in (ROOT / "fmu_src").rglob("*") if p.is_file() and "__pycache__" not in p.parts
               and ".egg-info" not in str(p)] + [ROOT / "build_scripts" / "build_fmu.py"]
    newest = max((p.stat().st_mtime for p in sources if p.exists()), default=0.0)
    if not DEFAULT_FMU.exists() or DEFAULT_FMU.stat().st_mtime < newest:
        print(f"building {DEFAULT_FMU.relative_to(ROOT)} (missing or older than its sources) ...", flush=True)
        subprocess.run([sys.executable, str(ROOT / "build_scripts" / "build_fmu.py")], check=True,
                       stdout=subprocess.DEVNULL)
    return DEFAULT_FMU


class ModelDescription:
    """Value references and types of one FMU, read once and shared by its instances."""

    def __init__(self, fmu_path: Path):
        self.path = Path(fmu_path)
        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.dir = extract(str(fmu_path), tempfile.mkdtemp(prefix="offroad_host_"))

    def refs(self, names) -> list[int]:
        missing = [n for n in names if n not in self.vr]
        if missing:
            raise HostError(f"{self.path.name} has no variable(s) {', '.join(missing)}")
        return [self.vr[n] for n in names]

    def model_parameters(self, model: str) -> dict:
        """The `model` parameter to set: only when the FMU has it; asking for a non-default model of an FMU
        without it is an error (the FMU would silently run the terramechanics model)."""
        if model not in MODELS:
            raise HostError(f"--model {model!r}: allowed values are {', '.join(MODELS)}")
        if "model" in self.vr:
            return {"model": model}
        if model != DEFAULT_MODEL:
            raise HostError(f"--model {model}: {self.path} has no String parameter 'model', so only the default "
                            f"'{DEFAULT_MODEL}' model is available (rebuild the FMU from sources that have it)")
        return {}

    def cleanup(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)


class TireInstance:
    """One instance of the tire FMU, initialised with ``parameters`` (name -> value)."""

    def __init__(self, desc: ModelDescription, name: str, parameters: dict | None = None, start: float = 0.0):
        self.desc = desc
        self.name = name
        self.messages: list[str] = []
        self.time = start

        def collect(component, instance_name, status, category, message):
            self.messages.append(message.decode(errors="replace") if isinstance(message, bytes) else str(message))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(collect)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))
        _KEEP_ALIVE.append(self.callbacks)
        md = desc.md
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=desc.dir, modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(loggingOn=True, callbacks=self.callbacks)
        self._alive = True
        try:
            self.fmu.setupExperiment(startTime=start)
            self.fmu.enterInitializationMode()
            for key, value in (parameters or {}).items():
                self.set(key, value)
            self.fmu.exitInitializationMode()
        except FMICallException as exc:
            text = "; ".join(self.messages) or str(exc)
            self.close()
            raise HostError(f"tire FMU instance {name!r} failed to initialise: {text}") from None

    def set(self, name: str, value) -> None:
        vr, typ = self.desc.refs([name]), self.desc.types[name]
        if typ == "Real":
            self.fmu.setReal(vr, [float(value)])
        elif typ == "Integer":
            self.fmu.setInteger(vr, [int(value)])
        elif typ == "Boolean":
            self.fmu.setBoolean(vr, [bool(value)])
        else:
            self.fmu.setString(vr, [str(value)])

    def set_reals(self, refs: list[int], values) -> None:
        self.fmu.setReal(refs, values)

    def set_integers(self, refs: list[int], values) -> None:
        self.fmu.setInteger(refs, values)

    def get_reals(self, refs: list[int]) -> list[float]:
        return self.fmu.getReal(refs)

    def get_integers(self, refs: list[int]) -> list[int]:
        return self.fmu.getInteger(refs)

    def step(self, dt: float) -> None:
        """One communication step; anything but fmi2OK stops the host with the FMU's own message."""
        try:
            self.fmu.doStep(self.time, dt)
        except FMICallException as exc:
            text = "; ".join(self.messages[-3:]) or str(exc)
            raise HostError(f"tire FMU {self.name!r}: doStep at t = {self.time:.4f} s returned status "
                            f"{exc.status}: {text}") from None
        self.time += dt

    def close(self) -> None:
        # free the instance even when terminate fails (after a failed initialisation)
        if not self._alive:
            return
        self._alive = False
        try:
            self.fmu.terminate()
        except FMICallException:
            pass
        self.fmu.freeInstance()

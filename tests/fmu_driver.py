"""A small fmpy-based driver used by the tests: one FMU instance, set inputs, doStep, read outputs."""

from __future__ import annotations

import shutil
import tempfile

from ctypes import byref

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, addLoggerProxy, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2OK, free)


_KEEP_ALIVE: list = []


class Instance:
    def __init__(self, fmu_path, name="tire", parameters=None, start=0.0, logger=None):
        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.dir = extract(str(fmu_path), tempfile.mkdtemp())
        self.messages: list[tuple[int, str]] = []

        def collect(component, instance_name, status, category, message):
            self.messages.append((status, message.decode() if isinstance(message, bytes) else message))

        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(collect)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))
        self.fmu.instantiate(loggingOn=True, callbacks=self.callbacks)
        self.time = start
        self.fmu.setupExperiment(startTime=start)
        self.fmu.enterInitializationMode()
        self.set(**(parameters or {}))

    def set(self, **values):
        for name, value in values.items():
            name = name.replace("__", ".")
            typ = self.types[name]
            if typ == "Real":
                self.fmu.setReal([self.vr[name]], [float(value)])
            elif typ == "Integer":
                self.fmu.setInteger([self.vr[name]], [int(value)])
            elif typ == "Boolean":
                self.fmu.setBoolean([self.vr[name]], [bool(value)])
            else:
                self.fmu.setString([self.vr[name]], [str(value)])

    def reset(self, start=0.0):
        """fmi2Reset, then back into initialisation mode (parameters may be set again)."""
        self.fmu.reset()
        self.time = start
        self.fmu.setupExperiment(startTime=start)
        self.fmu.enterInitializationMode()
        return self

    def initialise(self):
        self.fmu.exitInitializationMode()
        return self

    def get(self, *names):
        out = []
        for name in names:
            typ = self.types[name]
            getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                      "Boolean": self.fmu.getBoolean, "String": self.fmu.getString}[typ]
            value = getter([self.vr[name]])[0]
            out.append(value.decode() if isinstance(value, bytes) else value)
        return out if len(out) > 1 else out[0]

    def step(self, dt):
        try:
            self.fmu.doStep(self.time, dt)
            status = fmi2OK
        except FMICallException as exc:
            status = exc.status
        if status == fmi2OK:
            self.time += dt
        return status

    def close(self):
        # free the instance even when terminate fails (after a failed initialisation); the logger callback
        # is kept alive for the process lifetime, since the FMU may still call it while being freed
        _KEEP_ALIVE.append(self.callbacks)
        try:
            self.fmu.terminate()
        except FMICallException:
            pass
        try:
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)

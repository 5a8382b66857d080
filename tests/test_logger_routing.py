"""Two FMU instances in one process, each with its own logger: a message of the first reaches the first's logger only.

The 4-FMU hosts counted warnings of one instance in another's log. The cause was on the host side: fmpy's
``addLoggerProxy`` (the C proxy that formats the printf-style message) keeps one logger per process, the last one
registered. The FMU itself calls the logger of the instance that logged (first test, without fmpy's proxy); the
hosts' wrapper registers one router and tells the instances apart by componentEnvironment (second test).
"""

import platform
import tempfile
from ctypes import CFUNCTYPE, c_char_p, c_int, c_void_p, cast

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

from fmu_driver import Instance

IGNORED = "soil.friction_angle"  # with soil.override = 0 (the default) the FMU warns that the input is ignored


@pytest.mark.skipif(platform.machine() != "x86_64", reason="reads the first variadic argument as a fixed one")
def test_the_fmu_calls_the_logger_of_the_instance_that_logged(fmu_path):
    # no fmpy proxy: on x86-64 the FMU's logger(env, name, status, category, "%s", text) passes text where a sixth
    # fixed argument would be, so a ctypes callback with six arguments receives the message text
    logger_type = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p, c_char_p)
    md = read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    received = {"first": [], "second": []}
    keep, slaves = [], []
    for name in received:
        def log(env, instance, status, category, fmt, text, name=name):
            received[name].append((instance.decode(), text.decode() if fmt == b"%s" else fmt.decode()))

        function = logger_type(log)
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = cast(function, fmi2CallbackLoggerTYPE)
        keep.append((function, callbacks))
        slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu_path), tempfile.mkdtemp()),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        slave.instantiate(callbacks=callbacks, loggingOn=True)
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slaves.append(slave)
    for name in received:
        received[name].clear()
    slaves[0].setReal([vr[IGNORED]], [0.5])
    for slave in slaves:
        slave.terminate()
        slave.freeInstance()
    assert any("is ignored" in text for _, text in received["first"]), received
    assert {instance for instance, _ in received["first"]} == {"first"}
    assert not any("is ignored" in text for _, text in received["second"]), received


def test_host_wrapper_routes_each_message_to_its_own_instance(fmu_path):
    first = Instance(fmu_path, name="first").initialise()
    second = Instance(fmu_path, name="second").initialise()  # registered last: fmpy's proxy held only its logger
    try:
        first.messages.clear()
        second.messages.clear()
        first.set(**{IGNORED.replace(".", "__"): 0.5})
        assert any("is ignored" in text for text in first.texts()), first.texts()
        assert not any("is ignored" in text for text in second.texts()), second.texts()
        second.set(**{IGNORED.replace(".", "__"): 0.6})
        assert sum("is ignored" in text for text in first.texts()) == 1
        assert sum("is ignored" in text for text in second.texts()) == 1
    finally:
        first.close()
        second.close()

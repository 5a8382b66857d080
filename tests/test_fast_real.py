"""The native boundary's fast fmi2SetReal/fmi2GetReal and fmi2SetInteger/fmi2GetInteger
(build_scripts/native/fast_values.c) keep every semantic of the Python path: the same error and message for a bad value, nothing of a bad call applied, values after an FMU
state restore and a reset, the ignored-input warning, outputs in Initialization Mode."""

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2OK, fmi2Warning

from fmu_driver import Instance

FMI2_ERROR = 3


def _set(inst, name, value) -> None:
    (inst.fmu.setInteger if inst.types[name] == "Integer" else inst.fmu.setReal)([inst.vr[name]], [value])


def _bad_set(inst, name, value) -> str:
    with pytest.raises(FMICallException) as failure:
        _set(inst, name, value)
    assert failure.value.status == FMI2_ERROR
    return inst.messages[-1][1]


@pytest.mark.parametrize("name, value", [("wheel.camber", 2.0), ("wheel.camber", float("nan")),
                                         ("wheel.vx", float("inf")), ("wheel.Fz", -1.0),
                                         ("terrain.passes", -1), ("terrain.passes", 2_000_000)])
def test_a_bad_value_gets_the_same_message_once_the_input_takes_the_fast_path(fmu_path, name, value):
    fresh, used = Instance(fmu_path).initialise(), Instance(fmu_path).initialise()
    try:
        good = fresh.get(name)
        for _ in range(3):  # written and stepped: its sets now bypass Python
            _set(used, name, good)
            assert used.step(1e-3) == fmi2OK
        fresh_text, used_text = _bad_set(fresh, name, value), _bad_set(used, name, value)
        assert used_text == fresh_text and name in used_text
        assert "allowed range" in used_text or "not finite" in used_text
        assert used.get(name) == good and used.get("last_message") == fresh.get("last_message")
    finally:
        fresh.close()
        used.close()


def test_fast_sets_and_gets_follow_state_restore_and_reset(fmu_path):
    inst = Instance(fmu_path).initialise()
    try:
        refs = [inst.vr[n] for n in ("wheel.vx", "wheel.omega")]
        inst.fmu.setReal(refs, [3.0, 9.0])
        inst.step(1e-3)
        saved, outputs = inst.fmu.getFMUstate(), inst.get("Fx", "Fz")
        inst.fmu.setReal(refs, [1.0, 2.0])
        inst.step(1e-3)
        assert inst.fmu.getReal(refs) == [1.0, 2.0]
        inst.fmu.setFMUstate(saved)
        assert inst.fmu.getReal(refs) == [3.0, 9.0] and inst.get("Fx", "Fz") == outputs
        inst.fmu.setReal(refs, [4.0, 12.0])  # after the restore the sets reach the restored values dict
        assert inst.step(1e-3) == fmi2OK and inst.fmu.getReal(refs) == [4.0, 12.0]
        inst.fmu.freeFMUstate(saved)
        inst.reset()
        inst.initialise()
        assert inst.get("wheel.vx") == 0.0  # AT_REST: the new slave's values, not the old one's
        inst.fmu.setReal(refs, [2.5, 7.0])
        assert inst.step(1e-3) == fmi2OK and inst.fmu.getReal(refs) == [2.5, 7.0]
    finally:
        inst.close()


def test_an_ignored_input_still_warns_once_when_first_changed(fmu_path):
    inst = Instance(fmu_path, parameters={"tire_model": "stiremod"}).initialise()
    try:
        name = "wheel.vz"  # stiremod does not use it
        for value in (0.0, 0.0, 0.01, 0.02):  # the start value is no news; the first change warns, once
            inst.fmu.setReal([inst.vr[name]], [value])
            inst.step(1e-3)
        warned = [text for status, text in inst.messages if status == fmi2Warning and name in text]
        assert len(warned) == 1 and "is ignored" in warned[0]
        assert inst.get(name) == 0.02
    finally:
        inst.close()


def test_outputs_in_initialization_mode_follow_the_inputs(fmu_path):
    inst = Instance(fmu_path)  # in Initialization Mode: outputs come from the model's preview, not stale values
    try:
        inst.set(wheel__vx=3.0, wheel__omega=3.0 / 0.38, wheel__z=0.36)
        high = inst.get("Fz")
        inst.set(wheel__z=0.34)
        low = inst.get("Fz")
        assert low > high > 0.0
    finally:
        inst.close()

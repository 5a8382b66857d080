"""The exported OffroadTire.fmu, driven through fmpy exactly as docs/fmu.md documents it."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2OK
from fmpy.validation import validate_fmu

from fmu_driver import Instance
from offroad_tire import OperatingPoint, SteadyTire, load_soil, load_tire

R = 0.4  # ContiTrac unloaded radius (default tire)
SPEED = 15 / 3.6


def rolling(inst, dt, steps, *, slip=0.0, alpha=0.0, height=0.352, speed=SPEED, yaw=0.0):
    """Drive the wheel straight along its heading ``yaw`` at ``speed``, at Wong slip ``slip``."""
    heading_speed = speed * math.cos(alpha)
    lateral = speed * math.sin(alpha)
    # W-frame (heading_speed, lateral) rotated by yaw into the ground frame
    vx = heading_speed * math.cos(yaw) - lateral * math.sin(yaw)
    vy = heading_speed * math.sin(yaw) + lateral * math.cos(yaw)
    if slip >= 0:
        omega = heading_speed / (R * (1 - slip))
    else:
        omega = heading_speed * (1 + slip) / R
    inst.set(wheel__vx=vx, wheel__vy=vy, wheel__omega=omega, wheel__z=height, wheel__yaw=yaw)
    x = y = 0.0
    for _ in range(steps):
        x += vx * dt
        y += vy * dt
        inst.set(wheel__x=x, wheel__y=y)
        assert inst.step(dt) == fmi2OK
    return inst


def test_fmu_passes_fmpy_validation_without_messages(fmu_path):
    assert validate_fmu(str(fmu_path)) == []


def test_released_value_references_do_not_move(fmu_path):
    # C hosts and tool configurations keep value references; new variables may only be added after them
    released = json.loads((Path(__file__).parent / "data" / "released_value_references.json").read_text())
    variables = read_model_description(str(fmu_path)).modelVariables
    now = {v.name: [v.valueReference, v.type, v.causality] for v in variables}
    # release 2 (issue 11/12): `model` (a Modelica keyword) renamed in place; the Boolean soil.reece replaced in
    # place by the Integer soil.law that can name every registered law (docs/fmu.md "Renamed in release 2")
    replaced = {"model": ("tire_model", None), "soil.reece": ("soil.law", "Integer")}
    moved = {}
    for name, old in released["variables"].items():
        new_name, new_type = replaced.get(name, (name, None))
        expected = [old[0], new_type or old[1], old[2]]
        if now.get(new_name) != expected:
            moved[name] = (old, new_name, now.get(new_name))
    assert not moved
    assert "model" not in now and "soil.reece" not in now


@pytest.mark.parametrize("slip, alpha_deg", [(0.0, 0.0), (0.25, 0.0), (-0.3, 0.0), (0.1, 8.0)])
def test_settled_outputs_equal_the_physics_core(tire_fmu, slip, alpha_deg):
    alpha = math.radians(alpha_deg)
    rolling(tire_fmu, 1e-3, 3000, slip=slip, alpha=alpha, yaw=0.3)
    core = SteadyTire(load_tire("contitrac_suv_p265_70r17"), load_soil("dry_sand_seed000"))
    expected = core.at_height(0.352, OperatingPoint(slip, math.atan(math.tan(alpha))))
    for name in ("Fx", "Fy", "Fz", "Mx", "My", "Mz", "patch_aligning_moment", "patch_centre_x", "sinkage"):
        got = tire_fmu.get(name)
        assert got == pytest.approx(getattr(expected, name), rel=2e-3, abs=0.5), name
    assert tire_fmu.get("slip_ratio") == pytest.approx(slip, abs=1e-4)
    assert tire_fmu.get("slip_angle") == pytest.approx(alpha, abs=1e-6)


def test_aligning_moment_about_the_patch_turns_negative_at_large_slip_angle_on_sand(fmu_path):
    # docs/fmu.md: Mz is about the wheel centre, patch_aligning_moment about the patch centre (physics.md D11)
    moments = []
    for alpha_deg in (5.0, 80.0):
        inst = Instance(fmu_path).initialise()
        try:
            rolling(inst, 1e-3, 3000, alpha=math.radians(alpha_deg))
            fy, mz, aligning = inst.get("Fy", "Mz", "patch_aligning_moment")
            assert fy < 0.0 and mz < 0.0  # at the wheel centre: the sign of Fy, the patch is ahead of the axle
            moments.append(aligning)
        finally:
            inst.close()
    assert moments[0] > 0.0 > moments[1]  # aligning at 5 deg, negative at 80 deg


def test_reversing_mirrors_the_forces(fmu_path):
    ahead, back = Instance(fmu_path).initialise(), Instance(fmu_path).initialise()
    try:
        rolling(ahead, 1e-3, 2000, slip=-0.2)
        rolling(back, 1e-3, 2000, slip=-0.2, speed=-SPEED)
        fx_a, fx_b = ahead.get("Fx"), back.get("Fx")
        assert fx_a < 0.0 < fx_b  # braking force opposes the travel either way
        assert fx_b == pytest.approx(-fx_a, rel=1e-6)
        assert back.get("My") == pytest.approx(-ahead.get("My"), rel=1e-6)
        assert back.get("Fz") == pytest.approx(ahead.get("Fz"), rel=1e-9)
        # the patch lies ahead of the wheel centre in the direction of travel: behind it in W x when reversing
        assert ahead.get("patch_centre_x") > 0.0
        assert back.get("patch_centre_x") == pytest.approx(-ahead.get("patch_centre_x"), rel=1e-6)
    finally:
        ahead.close()
        back.close()


def test_wheel_at_rest_stays_at_rest_without_force(tire_fmu):
    tire_fmu.set(wheel__z=0.352, wheel__vx=0.0, wheel__omega=0.0)
    fx = []
    for _ in range(500):
        assert tire_fmu.step(1e-3) == fmi2OK
        fx.append(tire_fmu.get("Fx"))
    assert np.all(np.isfinite(fx))
    assert max(abs(v) for v in fx) == 0.0
    assert tire_fmu.get("Fz") > 1000.0  # it still carries its load


def quarter_vehicle_stop(inst, steps=6000):
    """A 500 kg quarter vehicle on a locked wheel from 2 m/s, explicit Euler at 1 ms: speeds, positions, forces."""
    mass, v, x, dt = 500.0, 2.0, 0.0, 1e-3
    speeds, positions, forces = [], [], []
    inst.set(wheel__z=0.352, wheel__omega=0.0)
    for _ in range(steps):
        inst.set(wheel__vx=v, wheel__x=x)
        assert inst.step(dt) == fmi2OK
        fx = inst.get("Fx")
        v = max(v + fx / mass * dt, 0.0) if v > 0 else v + fx / mass * dt
        x += v * dt
        speeds.append(v)
        positions.append(x)
        forces.append(fx)
    return np.array(speeds), np.array(positions), np.array(forces)


def test_braked_wheel_decelerating_to_standstill_has_no_chatter_with_the_fade(fmu_path):
    # tire_dynamics = fade (the default is the deflection state, next test): speed falls to zero monotonically,
    # force without sign flips
    inst = Instance(fmu_path, parameters={"tire_dynamics": "fade"}).initialise()
    try:
        speeds, _, forces = quarter_vehicle_stop(inst)
    finally:
        inst.close()
    assert speeds[-1] < 1e-3
    assert np.all(np.diff(speeds) <= 1e-12)
    assert all(f <= 1e-9 for f in forces)  # never pushes the wheel backwards


def test_braked_wheel_with_the_deflection_state_gives_its_deflection_back_once(fmu_path):
    """The same quarter vehicle with tire_dynamics = deflection (issue 14): a stopped wheel keeps its carcass
    deflection and the vehicle rides back on it. The rollback is bounded by the deflection the braking force
    stored (here 3.7 mm for 2.9 mm of F / c_x; it was 12 mm with 21 Fx sign changes before the carcass-vehicle mode
    was critically damped at rest) and the return does not oscillate: after the deceleration of the rollback Fx
    keeps its sign (counter-force 0.6 % of the stop force) and the wheel does not creep forward again."""
    from offroad_tire import load_tire
    stiffness = load_tire("contitrac_suv_p265_70r17").longitudinal_stiffness  # the FMU's default tire
    inst = Instance(fmu_path, parameters={"tire_dynamics": "deflection"}).initialise()
    try:
        _, positions, forces = quarter_vehicle_stop(inst)
    finally:
        inst.close()
    stop = int(np.argmax(positions))
    stored = abs(forces[stop]) / stiffness
    rollback = positions[stop] - positions[stop:].min()
    assert 0.0 < rollback < 2.0 * stored
    after = forces[stop:]
    signs = np.sign(after[np.abs(after) > 0.02 * abs(forces[stop])])
    assert np.count_nonzero(signs[1:] != signs[:-1]) <= 1  # only the deceleration of the rollback
    assert positions[-1] - positions[stop:].min() < 0.1 * rollback  # settled, not rocking forward again
    assert abs(forces[-1]) < 1.0


@pytest.mark.parametrize("dt", [10e-3, 5e-3])
def test_step_size_convergence_and_large_step_stability(fmu_path, dt):
    # a slip-angle step response: the relaxed lateral force at t = 0.2 s converges as the step shrinks
    def lateral_force_after(step):
        inst = Instance(fmu_path).initialise()
        try:
            rolling(inst, step, int(round(0.05 / step)), slip=0.0)
            rolling(inst, step, int(round(0.15 / step)), alpha=math.radians(6.0))
            return inst.get("Fy")
        finally:
            inst.close()

    fine = lateral_force_after(1e-4)
    coarse = lateral_force_after(dt)
    assert math.isfinite(coarse)
    assert abs(coarse - fine) < 0.02 * abs(fine)


def test_tiny_and_variable_steps_are_accepted(tire_fmu):
    rolling(tire_fmu, 1e-3, 100, slip=0.1)
    for dt in (1e-13, 3e-4, 1e-9, 7e-3, 1e-13):
        assert tire_fmu.step(dt) == fmi2OK
        assert math.isfinite(tire_fmu.get("Fx"))


def test_state_save_restore_repeats_bit_identical(tire_fmu):
    rolling(tire_fmu, 1e-3, 300, slip=0.2, alpha=0.1)
    saved = tire_fmu.fmu.getFMUstate()
    blob = tire_fmu.fmu.serializeFMUstate(saved)
    t0 = tire_fmu.time

    def run():
        out = []
        for i in range(50):
            tire_fmu.set(wheel__x=i * 0.004)
            tire_fmu.step(1e-3)
            out.append(tire_fmu.get("Fx", "Fy", "Mz", "sinkage"))
        return out

    first = run()
    tire_fmu.fmu.setFMUstate(saved)
    tire_fmu.time = t0
    assert run() == first
    restored = tire_fmu.fmu.deSerializeFMUstate(blob)
    tire_fmu.fmu.setFMUstate(restored)
    tire_fmu.time = t0
    assert run() == first


@pytest.mark.parametrize("name, value, text", [("tire.radius", -0.4, "tire.radius = -0.4"),
                                               ("soil.friction_angle", math.radians(95), "soil.friction_angle"),
                                               ("soil.n", 0.0, "soil.n = 0"),
                                               ("contact_mode", "sideways", "contact_mode"),
                                               ("soil_file", "no_such_soil", "no_such_soil")])
def test_bad_parameters_fail_initialisation_with_a_message(fmu_path, name, value, text):
    inst = Instance(fmu_path, parameters={"soil.override": 1})  # soil.* inputs count only when switched on
    try:
        with pytest.raises(FMICallException):
            inst.set(**{name.replace(".", "__"): value})
            inst.initialise()
        assert any(text in message for _, message in inst.messages), inst.messages
    finally:
        inst.close()


@pytest.mark.parametrize("name", ["wheel.z", "wheel.vx", "wheel.omega", "soil.cohesion"])
def test_nan_input_is_rejected_when_set_and_the_run_goes_on(tire_fmu, name):
    rolling(tire_fmu, 1e-3, 50, slip=0.1)
    before = tire_fmu.get(name)
    with pytest.raises(FMICallException) as failure:
        tire_fmu.set(**{name.replace(".", "__"): float("nan")})
    assert failure.value.status == 3  # fmi2Error (docs/fmu.md "Errors")
    assert any(name in message for _, message in tire_fmu.messages)
    assert tire_fmu.get(name) == before  # not applied
    assert tire_fmu.step(1e-3) == fmi2OK and math.isfinite(tire_fmu.get("Fx"))


def test_second_pass_over_a_rut_sinks_less(fmu_path):
    # load mode: the same wheel load on fresh ground and on ground a front wheel has rutted
    front, rear = Instance(fmu_path, parameters={"contact_mode": "load"}).initialise(), None
    try:
        front.set(wheel__Fz=6672.0)
        rolling(front, 1e-3, 200)
        rut, first_sinkage = front.get("rut_depth", "sinkage")
        rear = Instance(fmu_path, parameters={"contact_mode": "load"}).initialise()
        rear.set(wheel__Fz=6672.0, terrain__rut_depth=rut, terrain__passes=front.get("pass_count"))
        rolling(rear, 1e-3, 200)
        assert rut == pytest.approx(first_sinkage)
        assert rear.get("pass_count") == 2
        assert rear.get("compaction_resistance") < front.get("compaction_resistance")
        # the second pass reloads the compacted soil (Wong) and digs on below the first pass's deepest point, by
        # less than half what the first pass sank: with the memory ignored the increment would be 0, with the rut
        # taken as a fresh surface it would equal the first sinkage
        assert 0.0 < rear.get("sinkage") - rut < 0.5 * first_sinkage
    finally:
        front.close()
        if rear:
            rear.close()


def test_four_instances_are_independent(fmu_path):
    slips = [0.0, 0.2, -0.2, 0.4]
    many = [Instance(fmu_path, name=f"wheel{i}").initialise() for i in range(4)]
    try:
        for _ in range(300):
            for inst, s in zip(many, slips):
                rolling(inst, 1e-3, 1, slip=s)
        together = [inst.get("Fx") for inst in many]
    finally:
        for inst in many:
            inst.close()
    alone = []
    for s in slips:
        inst = Instance(fmu_path).initialise()
        try:
            rolling(inst, 1e-3, 300, slip=s)
            alone.append(inst.get("Fx"))
        finally:
            inst.close()
    assert together == alone

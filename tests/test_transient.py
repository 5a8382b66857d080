"""transient.TransientTire's own behaviour at the Python level, so that a change to transient.py is caught without
building the FMU: slip relaxation, bulldozing build-up, terrain memory, reversing, and the step contract
(commit=False is pure, a step that raises changes nothing, the state round-trips as JSON)."""

import dataclasses
import json
import math

import pytest

from offroad_tire import OperatingPoint, SteadyTire, load_soil, load_tire
from offroad_tire.models import MODELS, make_tire_model
from offroad_tire.transient import TransientTire, WheelInputs

TIRE = load_tire("contitrac_suv_p265_70r17")  # R_u 0.4 m, sigma_x 0.1 m, sigma_y 0.3 m, X_c 0.6 m
SOIL = load_soil("dry_sand_seed000")
HEIGHT = 0.36  # hub height above the sand: in contact, rigid
V = 2.0  # m/s


def rolling(slip: float = 0.0, *, x: float = 0.0, vy: float = 0.0, direction: int = 1) -> WheelInputs:
    """Wheel inputs for travel at V with Wong slip ``slip`` (driving > 0), forward or reversing."""
    roll = V / (1.0 - slip) if slip >= 0.0 else V * (1.0 + slip)  # omega R
    return WheelInputs(x=x, z=HEIGHT, vx=direction * V, vy=vy, omega=direction * roll / TIRE.unloaded_radius)


def run(model, inputs: WheelInputs, steps: int, dt: float, x0: float = 0.0):
    """``steps`` committed steps moving the hub along x at the inputs' vx; the results."""
    out = []
    for i in range(steps):
        out.append(model.step(dataclasses.replace(inputs, x=x0 + inputs.vx * dt * (i + 1)), dt))
    return out


# --- relaxation ----------------------------------------------------------------------------------------
def test_slip_relaxes_over_the_relaxation_length_exactly():
    tire = TransientTire(TIRE, SOIL)
    tire.step(rolling(0.0), 1e-3)  # initialised at free rolling
    target, dt, steps = 0.2, 1e-3, 40
    results = run(tire, rolling(target), steps, dt)
    roll = V / (1.0 - target)
    distance = steps * (max(V, roll) + tire.standstill_speed) * dt  # rolled distance plus v_min, as the lag runs
    expected = target * -math.expm1(-distance / TIRE.relaxation_length_x)
    assert results[-1].slip_ratio == pytest.approx(expected, rel=1e-9)
    assert 0.0 < results[0].slip_ratio < results[-1].slip_ratio < target  # a lag, not a jump


def test_relaxation_does_not_depend_on_the_step_size():
    # inputs held over the step and the lag solved exactly: one long step = many short ones
    coarse, fine = TransientTire(TIRE, SOIL), TransientTire(TIRE, SOIL)
    for tire in (coarse, fine):
        tire.step(rolling(0.0), 1e-3)
    a = coarse.step(rolling(-0.3, x=0.0), 0.05).slip_ratio
    b = [fine.step(rolling(-0.3, x=0.0), 0.001) for _ in range(50)][-1].slip_ratio
    assert a == pytest.approx(b, rel=1e-12)


def test_slip_angle_lags_behind_a_side_slip_and_settles():
    tire = TransientTire(TIRE, SOIL)
    tire.step(rolling(0.0), 1e-3)
    steps, dt = 400, 1e-3
    results = run(tire, rolling(0.0, vy=0.05 * V), steps, dt)
    # tan(alpha) of the contact relaxes to v_y / v_x over sigma_y of the distance the contact moves (rolled and
    # slid sideways, plus v_min); the side slip is small enough that the D23 band does not cut it short
    distance = steps * (max(math.hypot(V, 0.05 * V), V) + tire.standstill_speed) * dt
    expected = math.atan(0.05 * -math.expm1(-distance / TIRE.relaxation_length_y))
    angles = [r.state.slip_angle for r in results]
    assert 0.0 < angles[0] < angles[50] < angles[-1] == pytest.approx(expected, rel=1e-9)


# --- bulldozing build-up -------------------------------------------------------------------------------
def test_bulldozing_builds_up_over_the_bulldozing_length():
    tire = TransientTire(TIRE, SOIL)
    side = rolling(0.0, vy=0.1 * V)
    dt = 1e-3
    # per step: the distance the wheel moves into the soil it pushes (rolled or slid, D24) plus v_min dt
    travel = (max(math.hypot(V, 0.1 * V), V) + tire.standstill_speed) * dt
    steps = round(TIRE.bulldozing_length / travel)  # one X_c
    results = run(tire, side, steps, dt)
    # the slips start at their targets (first step), so the steady bulldozing force is the same every step
    slip_angle = math.atan(0.1)
    steady = SteadyTire(TIRE, SOIL).at_height(HEIGHT, OperatingPoint(0.0, slip_angle, 0.0, side.inflation_pressure,
                                                                     0.0)).bulldozing_force
    assert steady < 0.0  # it opposes the side slip to the left
    built = -math.expm1(-steps * travel / TIRE.bulldozing_length)
    assert results[-1].state.bulldozing_force == pytest.approx(steady * built, rel=1e-9)
    assert abs(results[0].state.bulldozing_force) < 0.01 * abs(steady)  # none at the first touch


def test_a_bulldozing_wedge_is_gone_when_the_side_slip_reverses():
    tire = TransientTire(TIRE, SOIL)
    run(tire, rolling(0.0, vy=0.1 * V), 1000, 1e-3)
    # passive earth resistance only opposes the slip: after the reversal no force of the old sign survives
    after = tire.step(rolling(0.0, x=2.1, vy=-0.1 * V), 1e-3)
    assert after.state.bulldozing_force >= 0.0


# --- terrain memory ------------------------------------------------------------------------------------
def test_a_second_pass_counts_and_meets_compacted_ground():
    tire = TransientTire(TIRE, SOIL)
    first = run(tire, rolling(0.0), 500, 1e-3)  # x from 0 to 1 m
    second = run(tire, rolling(0.0), 500, 1e-3)  # the same ground again (the hub jumps back to x = 0)
    mid_first, mid_second = first[250], second[250]
    assert mid_first.pass_count == 1 and mid_second.pass_count == 2
    assert mid_second.rut_depth >= mid_first.state.sinkage > 0.0
    # Wong's reloading line lies below the virgin curve (n < 1): at the same hub height the rut carries less
    assert mid_second.state.Fz < mid_first.state.Fz
    assert mid_second.state.rut_surface > 0.0  # the tire meets the rebounded rut, not the old surface


def test_a_hub_that_comes_back_into_the_cell_it_just_left_stays_on_the_same_pass():
    """A stop's spring-back or a wheel rocking over a cell edge is not a second pass over the wheel's own rut: with
    the rut read as an earlier pass (before the fix) the wheel, at the hub height it had, lost contact with it."""
    tire = TransientTire(TIRE, SOIL, cell_size=0.05)
    ahead = run(tire, rolling(0.0), 60, 1e-3)  # x 0 -> 0.12 m: two cell edges behind the hub
    x, steps = 0.12, 0
    while x > 0.09:  # 3 cm back over the edge at 0.10 m, rolling backwards
        x -= V * 1e-3
        back = tire.step(dataclasses.replace(rolling(0.0, direction=-1), x=x), 1e-3)
        assert back.pass_count == 1 and back.state.Fz > 0.9 * ahead[-1].state.Fz
        steps += 1
    for i in range(steps + 30):  # and forward again, over the same edge
        x += V * 1e-3
        again = tire.step(dataclasses.replace(rolling(0.0), x=x), 1e-3)
        assert again.pass_count == 1 and again.state.Fz > 0.9 * ahead[-1].state.Fz
    # every cell left behind holds one pass, however often the hub crossed its edge
    assert {passes for _, passes in tire.terrain.cells.values()} == {1}


def test_the_terrain_memory_is_bounded_and_forgets_the_oldest_cells():
    tire = TransientTire(TIRE, SOIL, cell_size=0.05, max_cells=3)
    run(tire, rolling(0.0), 500, 1e-3)  # 20 cells
    assert len(tire.terrain.cells) == 3
    assert min(key[0] for key in tire.terrain.cells) >= 16  # the last cells left behind


def test_ruts_of_other_wheels_count_as_ground_memory():
    fresh, behind = TransientTire(TIRE, SOIL), TransientTire(TIRE, SOIL)
    a = fresh.step(rolling(0.0), 1e-3)
    b = behind.step(dataclasses.replace(rolling(0.0), prior_rut_depth=a.state.sinkage, prior_passes=1), 1e-3)
    assert b.pass_count == 2 and b.state.Fz < a.state.Fz


# --- reversing -----------------------------------------------------------------------------------------
def test_reversing_is_forward_travel_turned_about_z():
    ahead, back = TransientTire(TIRE, SOIL), TransientTire(TIRE, SOIL)
    a = run(ahead, rolling(-0.2), 200, 1e-3)[-1]
    b = run(back, rolling(-0.2, direction=-1), 200, 1e-3)[-1]
    assert (a.travel_direction, b.travel_direction) == (1, -1)
    assert b.slip_ratio == pytest.approx(a.slip_ratio, rel=1e-12)
    assert b.state.Fz == pytest.approx(a.state.Fz, rel=1e-12)
    assert b.state.Fx == pytest.approx(-a.state.Fx, rel=1e-12) and a.state.Fx < 0.0  # braking opposes travel
    assert b.state.My == pytest.approx(-a.state.My, rel=1e-12)


# --- the step contract, for every registered model ---------------------------------------------------
@pytest.mark.parametrize("name", list(MODELS))
def test_a_trial_step_is_pure(name):
    model = make_tire_model(name, TIRE, SOIL)
    run(model, rolling(0.1), 30, 1e-3)
    saved = json.dumps(model.to_data())
    w = rolling(0.3, x=0.5)
    trial = model.step(w, 1e-3, commit=False)
    again = model.step(w, 1e-3, commit=False)
    assert json.dumps(model.to_data()) == saved
    assert again == trial
    assert model.step(w, 1e-3) == trial  # and committing that step gives the same result


@pytest.mark.parametrize("name", list(MODELS))
def test_the_state_round_trips_as_json(name):
    model = make_tire_model(name, TIRE, SOIL)
    run(model, rolling(0.15, vy=0.1), 60, 1e-3)
    copy = make_tire_model(name, TIRE, SOIL)
    copy.from_data(json.loads(json.dumps(model.to_data())))
    w = rolling(0.2, x=0.2)
    assert copy.step(w, 1e-3) == model.step(w, 1e-3)
    assert copy.to_data() == model.to_data()


@pytest.mark.parametrize("name", list(MODELS))
def test_bad_saved_data_leave_the_model_as_it_was(name):
    model = make_tire_model(name, TIRE, SOIL)
    run(model, rolling(0.1), 30, 1e-3)
    saved = model.to_data()
    other_state = [0.5] + saved["state"][1:]  # a valid state, with a broken part beside it
    broken = [{**saved, "state": saved["state"][:2]}, {"state": None}]
    if "terrain" in saved:
        broken.append({**saved, "state": other_state, "terrain": [[0, 0, "deep", 1]]})
    if "sets" in saved:
        broken.append({**saved, "state": other_state, "sets": {}})
    for data in broken:
        with pytest.raises((ValueError, TypeError, IndexError, KeyError)):
            model.from_data(data)
        assert model.to_data() == saved


def test_a_step_that_raises_changes_neither_state_nor_terrain():
    snow = load_soil("wong_snow_us")
    tire = TransientTire(TIRE, snow, mode="load")
    light = WheelInputs(vx=V, omega=V / TIRE.unloaded_radius, load=1000.0)
    for i in range(100):
        tire.step(dataclasses.replace(light, x=V * 1e-3 * i), 1e-3)
    saved = json.dumps(tire.to_data())
    heavy = dataclasses.replace(light, x=0.5, omega=0.5 * V / TIRE.unloaded_radius, load=900e3)
    with pytest.raises(ValueError, match="cannot be carried"):  # fails inside the load solve, after the lags ran
        tire.step(heavy, 1e-3)
    assert json.dumps(tire.to_data()) == saved

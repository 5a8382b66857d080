"""Issue 14, Python level: the longitudinal deflection state (carcass.py) at and near standstill, for every model.

A wheel at rest holds a static force up to the traction limit; rolling at 1 cm/s it reaches the steady forces;
the force is continuous through zero speed and reversal; the step size does not matter. The FMU-level facts are
in tests/test_fmu_low_speed.py."""

import dataclasses
import math

import pytest

from offroad_tire import OperatingPoint, SteadyTire, carcass, load_soil, load_tire
from offroad_tire.models import MODELS, make_tire_model
from offroad_tire.transient import WheelInputs

TIRE = load_tire("contitrac_suv_p265_70r17")
SOIL = load_soil("dry_sand_seed000")
G = 9.80665
MASS = 680.0  # kg on the wheel (issue 14)
HEIGHT = 0.36  # hub height on the sand: in contact


def park(grade: float, seconds: float, dt: float = 1e-3, tilt: float = 2.0):
    """A locked wheel carrying MASS on a tilting table (load mode, Fz = m g cos): the slope rises from level to
    ``grade`` over ``tilt`` seconds and stays; the positions down the slope once per second."""
    tire = make_tire_model("terramechanics", TIRE, SOIL, mode="load", tire_dynamics="deflection")
    x = v = 0.0
    positions = [0.0]
    for i in range(round(seconds / dt)):
        theta = math.atan(grade * min(1.0, (i + 1) * dt / tilt))
        r = tire.step(WheelInputs(x=x, z=0.4, vx=v, load=MASS * G * math.cos(theta)), dt)
        v += (G * math.sin(theta) + r.state.Fx / MASS) * dt
        x += v * dt
        if (i + 1) % round(1.0 / dt) == 0:
            positions.append(x)
    return positions


def locked_limit_grade() -> float:
    """The steady model's |Fx| / Fz of a locked wheel at the parked wheel's sinkage (no slip-sinkage developed:
    the parked wheel has not slid), at the load of the slope it limits (iterated: Fz = m g cos)."""
    steady, grade = SteadyTire(TIRE, SOIL), 1.0
    for _ in range(20):
        state = steady.at_load(MASS * G / math.hypot(1.0, grade), OperatingPoint(-1.0, sinkage_slip=0.0))
        grade = -state.Fx / state.Fz
    return grade


def test_a_parked_locked_wheel_holds_on_a_15_percent_grade():
    x = park(0.15, 20.0)
    assert x[10] > 0.0  # it settles by deflecting a few cm downhill (carcass and soil shear)
    assert x[20] - x[10] < 1e-3  # then creeps less than 1 mm in 10 s (was 126 mm with the low-speed fade)


def breakaway_grade(rate: float = 0.1, dt: float = 1e-3) -> float:
    """Tilting table: the slope under the locked wheel rises at ``rate`` (grade per second) until the wheel slides
    faster than 5 cm/s; the grade then."""
    tire = make_tire_model("terramechanics", TIRE, SOIL, mode="load", tire_dynamics="deflection")
    x = v = t = 0.0
    while v <= 0.05:
        t += dt
        theta = math.atan(rate * t)
        r = tire.step(WheelInputs(x=x, z=0.4, vx=v, load=MASS * G * math.cos(theta)), dt)
        v += (G * math.sin(theta) + r.state.Fx / MASS) * dt
        x += v * dt
        assert t < 60.0, "no breakaway"
    return rate * t


def test_past_the_traction_limit_the_wheel_slides():
    # the held force ends at the steady locked-wheel force: the breakaway grade of a table tilted at 0.1 per second
    # agrees with the steady model's |Fx| / Fz of the locked wheel within 5 % (tilted slower, the creeping wheel
    # digs in by slip-sinkage first and breaks away later, towards the fully developed locked-wheel value)
    limit = locked_limit_grade()
    assert 0.5 < limit < 2.0
    assert breakaway_grade(0.1) == pytest.approx(limit, rel=0.05)


@pytest.mark.parametrize("name", list(MODELS))
@pytest.mark.parametrize("slip", [-0.3, 0.2])
def test_rolling_at_1_cm_s_reaches_the_steady_forces(name, slip):
    """At 1 cm/s the forces settle to the same steady values as at 2 m/s (the steady models do not depend on
    speed): within 2 %. The fade made them a fifth at 1 cm/s."""
    def settled(speed: float) -> float:
        model = make_tire_model(name, TIRE, SOIL, tire_dynamics="deflection")
        roll = speed / (1.0 - slip) if slip >= 0.0 else speed * (1.0 + slip)
        dt = 0.2 / speed * 1e-3 * 10  # 2 mm of travel per step
        x, result = 0.0, None
        for _ in range(1500):  # 3 m of travel: many relaxation lengths and contact lengths
            x += speed * dt
            result = model.step(WheelInputs(x=x, z=HEIGHT, vx=speed, omega=roll / TIRE.unloaded_radius), dt)
        return result.state.Fx

    fast, slow = settled(2.0), settled(0.01)
    assert abs(fast) > 100.0
    assert slow == pytest.approx(fast, rel=0.02)


def test_the_terramechanics_model_settles_on_the_steady_model_at_1_cm_s():
    model = make_tire_model("terramechanics", TIRE, SOIL, tire_dynamics="deflection")
    speed, slip, dt = 0.01, -0.3, 0.2
    x, result = 0.0, None
    for _ in range(1500):
        x += speed * dt
        result = model.step(WheelInputs(x=x, z=HEIGHT, vx=speed, omega=speed * (1 + slip) / TIRE.unloaded_radius), dt)
    steady = SteadyTire(TIRE, SOIL).at_height(HEIGHT, OperatingPoint(slip, 0.0, 0.0, TIRE.inflation_pressure, slip))
    assert result.state.Fx == pytest.approx(steady.Fx, rel=0.02)
    assert result.state.My == pytest.approx(steady.My, rel=0.02)


def braked_to_rest(name: str, vx_after: float, omega_after: float):
    """Finding 7 (docs/hosts.md): roll 0.5 s at s = -0.5, then vx = +0.005, omega R = 0.10 m/s for 10 ms, then
    vx = ``vx_after``: the Fx of the steps before and after the change."""
    model = make_tire_model(name, TIRE, SOIL, tire_dynamics="deflection")
    x, dt = 0.0, 1e-3
    for _ in range(500):
        x += 4.167 * dt
        model.step(WheelInputs(x=x, z=0.35, vx=4.167, omega=5.21), dt)
    before = [model.step(WheelInputs(x=x, z=0.35, vx=0.005, omega=0.26), dt).state.Fx for _ in range(10)]
    after = [model.step(WheelInputs(x=x, z=0.35, vx=vx_after, omega=omega_after), dt).state.Fx for _ in range(100)]
    return before, after


def test_the_deflection_state_is_exact_for_any_step():
    # inputs held over the step and the lag solved exactly: one long step = many short ones
    args = (-3000.0, 9000.0, 2.0, 80e3, 350e3, 4000.0)  # target force, C_s, V_T, c load / unload, d
    x_long, f_long = carcass.advance(0.0, *args, 0.05)
    x = 0.0
    for _ in range(50):
        x, f = carcass.advance(x, *args, 0.001)
    assert (x, f) == pytest.approx((x_long, f_long), rel=1e-12)


def test_the_dynamics_are_chosen_by_name():
    with pytest.raises(ValueError, match="tire_dynamics"):
        make_tire_model("terramechanics", TIRE, SOIL, tire_dynamics="springy")
    assert make_tire_model("sand_mf", TIRE, SOIL).tire_dynamics == "deflection"  # the default (issue 14)


@pytest.mark.parametrize("name", list(MODELS))
def test_finding_7_no_sign_flip_for_a_tiny_vx_sign_change(name):
    before, after = braked_to_rest(name, -0.005, 0.26)
    assert before[-1] != 0.0
    assert math.copysign(1.0, after[0]) == math.copysign(1.0, before[-1])  # the flip was -2221 N -> +2221 N
    # the state carries the force; only the damper's share d / (d + G) of the kinematic force's change passes at
    # once (for the terramechanics model that change is the whole -F(+0.95) to +F(-1) of the turned frame of
    # travel: 114 N of 3600 N). Bounded against the force of the 10 ms before the flip: the force is on its way from
    # braking to driving (the wheel turns faster than it travels), so its last value may be near zero
    assert abs(after[0] - before[-1]) < 0.2 * max(abs(f) for f in before)


@pytest.mark.parametrize("name", list(MODELS))
def test_the_force_is_continuous_through_reversal(name):
    """Travel speed swept smoothly from +0.5 to -0.5 m/s with a rolling wheel: no jump larger than what the
    sweep itself produces in a step (a sign change of the travel direction at once flipped the force)."""
    model = make_tire_model(name, TIRE, SOIL, tire_dynamics="deflection")
    dt, x, forces = 1e-3, 0.0, []
    for i in range(2001):
        v = 0.5 * math.cos(math.pi * i / 2000)
        x += v * dt
        forces.append(model.step(WheelInputs(x=x, z=HEIGHT, vx=v, omega=v * 0.9 / TIRE.unloaded_radius), dt).state.Fx)
    jumps = [abs(b - a) for a, b in zip(forces, forces[1:])]
    assert all(math.isfinite(f) for f in forces)
    assert max(jumps[100:]) < 0.05 * max(abs(f) for f in forces)


@pytest.mark.parametrize("name", list(MODELS))
def test_communication_steps_converge(name):
    """A lock from rolling, stepped at 0.25, 1 and 10 ms: Fx after 0.3 s agrees (differences in docs/physics.md)."""
    def locked_force(dt: float) -> float:
        model = make_tire_model(name, TIRE, SOIL, tire_dynamics="deflection")
        x, result = 0.0, None
        for i in range(round(0.3 / dt)):
            x += 2.0 * dt
            result = model.step(WheelInputs(x=x, z=HEIGHT, vx=2.0, omega=0.0 if i else 5.0), dt)
        return result.state.Fx
    fine, mid, coarse = (locked_force(dt) for dt in (0.25e-3, 1e-3, 10e-3))
    assert mid == pytest.approx(fine, rel=0.01)
    assert coarse == pytest.approx(fine, rel=0.05)


def test_a_wheel_starts_from_rest_under_drive_torque():
    """Wheel spin and hub mass integrated by a host: from rest with 600 N m the wheel pulls away smoothly."""
    model = make_tire_model("terramechanics", TIRE, SOIL, mode="load", tire_dynamics="deflection")
    dt, inertia, x, v, omega, speeds = 1e-3, 2.0, 0.0, 0.0, 0.0, []
    for _ in range(3000):
        r = model.step(WheelInputs(x=x, z=0.4, vx=v, omega=omega, load=MASS * G), dt)
        omega += (600.0 + r.state.My) / inertia * dt
        v += r.state.Fx / MASS * dt
        x += v * dt
        speeds.append(v)
    assert speeds[-1] > 0.3  # it pulls away (0.48 m/s after 3 s on the default sand)
    assert min(speeds) > -1e-3  # no roll-back at the start
    assert all(b >= a - 1e-3 for a, b in zip(speeds, speeds[1:]))  # no chatter


def test_the_relaxation_length_is_stiffness_over_slip_stiffness():
    # rolling at V, the state reaches 1 - 1/e of a force step after V (d + C_s / V) / c of travel
    c, C_s, V, d = 80e3, 9000.0, 3.0, 4000.0
    sigma = V * (d + C_s / V) / c
    S, steps = 0.0, 1000
    for _ in range(steps):
        S, _ = carcass.advance(S, -1000.0, C_s, V, c, c, d, sigma / V / steps)
    assert S == pytest.approx(-1000.0 * (1.0 - math.exp(-1.0)), rel=1e-9)
    assert sigma == pytest.approx(C_s / c + V * d / c)


def test_state_round_trips_with_the_deflection():
    model = make_tire_model("terramechanics", TIRE, SOIL, tire_dynamics="deflection")
    model.step(WheelInputs(z=HEIGHT, vx=2.0, omega=3.0), 1e-3)
    other = make_tire_model("terramechanics", TIRE, SOIL, tire_dynamics="deflection")
    other.from_data(model.to_data())
    assert other.state == model.state
    w = dataclasses.replace(WheelInputs(z=HEIGHT, vx=2.0, omega=3.0), x=0.002)
    assert other.step(w, 1e-3) == model.step(w, 1e-3)


def test_the_carcass_vehicle_mode_is_overdamped_at_rest():
    # a wheel that stopped turning, its hub at rest: zeta = STANDSTILL_DAMPING_RATIO (4) for the mass its load
    # carries; a turning wheel keeps d_x
    c, load, d = 350e3, 680.0 * G, 4000.0
    critical = 2.0 * math.sqrt(c * load / G)
    assert carcass.standstill_damping(d, c, load, 0.0, 0.0, 0.05) == pytest.approx(
        carcass.STANDSTILL_DAMPING_RATIO * critical)
    assert carcass.standstill_damping(d, c, load, 0.0, 0.1, 0.05) == d  # finding 7's turning wheel
    assert carcass.standstill_damping(d, c, load, 4.0, 0.0, 0.05) == d  # a locked wheel sliding fast
    # a spring-mass released from a 3 kN deflection with the state's damper: no overshoot, and a slow return (its
    # peak speed a fraction of the undamped one, x0 omega), not the jerk that lifted wheels in the 4x4 host
    m, x, v, dt = load / G, -3000.0 / c, 0.0, 1e-4
    positions, speeds = [], []
    for _ in range(20000):
        a = -(c * x + carcass.standstill_damping(d, c, load, abs(v), 0.0, 0.05) * v) / m
        v += a * dt
        x += v * dt
        positions.append(x)
        speeds.append(abs(v))
    assert max(positions) < 0.02 * 3000.0 / c
    assert abs(positions[-1]) < 0.05 * 3000.0 / c  # returned within 2 s
    assert max(speeds) < 0.2 * 3000.0 / c * math.sqrt(c / m)


def test_the_conductance_is_the_secant_of_the_steady_force():
    # Rill's / Chrono's TMeasy F/s: the initial slope near zero slip, F / s once the force saturates
    assert carcass.secant_slip_stiffness(100.0, 0.001, 9000.0) == 9000.0
    assert carcass.secant_slip_stiffness(-2000.0, -1.0, 9000.0) == pytest.approx(2000.0)


def side_park(name: str, grade: float, seconds: float, tire_dynamics: str = "deflection", dt: float = 1e-3):
    """A wheel carrying MASS on a side slope tilting from level to ``grade`` over 2 s (load mode, Fz = m g cos, the
    hub integrated sideways under m g sin); its lateral positions once per second and the last Fy."""
    model = make_tire_model(name, TIRE, SOIL, mode="load", tire_dynamics=tire_dynamics)
    y = v = 0.0
    positions, result = [0.0], None
    for i in range(round(seconds / dt)):
        theta = math.atan(grade * min(1.0, (i + 1) * dt / 2.0))
        result = model.step(WheelInputs(y=y, z=0.4, vy=v, load=MASS * G * math.cos(theta)), dt)
        v += (G * math.sin(theta) + result.state.Fy / MASS) * dt
        y += v * dt
        if (i + 1) % round(1.0 / dt) == 0:
            positions.append(y)
    return positions, result.state.Fy


@pytest.mark.parametrize("name", list(MODELS))
def test_a_parked_wheel_holds_on_a_15_percent_side_slope(name):
    """The lateral deflection state: after settling (a few mm to 2 cm of carcass and soil deflection) the wheel
    creeps less than 1 mm in 10 s and carries the slope force; with the fade it slides on (10-27 cm in 10 s)."""
    y, fy = side_park(name, 0.15, 20.0)
    assert 0.0 < y[10] < 0.05
    assert y[20] - y[10] < 1e-3
    assert fy == pytest.approx(-MASS * G * math.sin(math.atan(0.15)), abs=5.0)
    faded, _ = side_park(name, 0.15, 12.0, tire_dynamics="fade")
    assert faded[12] - faded[2] > 0.05  # the failure the state cures


@pytest.mark.parametrize("name", list(MODELS))
def test_the_lateral_force_is_continuous_through_zero_speed(name):
    """A wheel at 5 deg slip angle, rolling, its speed swept smoothly from +0.5 through zero to -0.5 m/s: Fy has no
    jump larger than what the sweep itself produces in a step (with the fade it vanished within 0.1 mm/s)."""
    model = make_tire_model(name, TIRE, SOIL, mode="load", tire_dynamics="deflection")
    dt, x, y, forces = 1e-3, 0.0, 0.0, []
    for i in range(2001):
        v = 0.5 * math.cos(math.pi * i / 2000)
        x, y = x + v * dt, y + v * math.tan(math.radians(5.0)) * dt
        w = WheelInputs(x=x, y=y, z=0.4, vx=v, vy=v * math.tan(math.radians(5.0)), omega=v / TIRE.unloaded_radius,
                        load=MASS * G)
        forces.append(model.step(w, dt).state.Fy)
    jumps = [abs(b - a) for a, b in zip(forces, forces[1:])]
    assert all(math.isfinite(f) for f in forces)
    assert max(abs(f) for f in forces) > 100.0
    assert max(jumps[100:]) < 0.05 * max(abs(f) for f in forces)


def test_the_lateral_state_round_trips():
    model = make_tire_model("terramechanics", TIRE, SOIL, tire_dynamics="deflection")
    model.step(WheelInputs(z=HEIGHT, vx=2.0, vy=0.2, omega=5.0), 1e-3)
    model.step(WheelInputs(x=0.002, z=HEIGHT, vx=2.0, vy=0.3, omega=5.0), 1e-3)
    assert model.state.lateral_force != 0.0
    other = make_tire_model("terramechanics", TIRE, SOIL, tire_dynamics="deflection")
    other.from_data(model.to_data())
    assert other.state == model.state

"""Issue 14 through the exported FMU with its default tire_dynamics ("deflection"): parking on a slope and on a side
slope, and docs/hosts.md finding 7 (the deflection states, fmu_src/offroad_tire/carcass.py)."""

import math

from fmu_driver import Instance

G = 9.80665
MASS = 680.0


def parked(fmu_path, axis: str):
    """Load mode, wheel.omega = 0, the hub integrated under m g sin on the default sand along ``axis`` ("x": down a
    grade, "y": down a side slope); the slope tilts from level to 15 % in 2 s and stays for 18 s. The hub positions
    once per second and the last force along the axis."""
    force = {"x": "Fx", "y": "Fy"}[axis]
    inst = Instance(fmu_path, parameters={"contact_mode": "load"}).initialise()  # default dynamics
    try:
        s = v = 0.0
        dt, positions = 1e-3, []
        for i in range(20000):
            theta = math.atan(0.15 * min(1.0, (i + 1) * dt / 2.0))
            inst.set(**{f"wheel__{axis}": s, f"wheel__v{axis}": v}, wheel__Fz=MASS * G * math.cos(theta),
                     wheel__omega=0.0)
            assert inst.step(dt) == 0
            v += (G * math.sin(theta) + inst.get(force) / MASS) * dt
            s += v * dt
            if (i + 1) % 1000 == 0:
                positions.append(s)
        return positions, inst.get(force)
    finally:
        inst.close()


def test_a_parked_locked_wheel_holds_on_a_15_percent_grade(fmu_path):
    """After settling the wheel creeps less than 1 mm in 10 s (126 mm with the low-speed fade) and holds the slope
    force."""
    positions, fx = parked(fmu_path, "x")
    assert 0.0 < positions[9] < 0.2
    assert positions[19] - positions[9] < 1e-3
    assert abs(fx + MASS * G * math.sin(math.atan(0.15))) < 5.0


def test_finding_7_fx_keeps_its_sign_for_a_tiny_vx_sign_change(fmu_path):
    """docs/hosts.md finding 7: kinematic, dry sand, wheel.z = 0.35, roll 0.5 s at s = -0.5, then vx = +0.005 and
    omega R = 0.10 m/s for 10 ms, then vx = -0.005: Fx was -2221 N, then +2221 N after one step."""
    inst = Instance(fmu_path).initialise()  # default dynamics
    try:
        x, dt = 0.0, 1e-3
        for _ in range(500):
            x += 4.167 * dt
            inst.set(wheel__x=x, wheel__z=0.35, wheel__vx=4.167, wheel__omega=5.21)
            inst.step(dt)
        forces = []
        for _ in range(10):
            inst.set(wheel__vx=0.005, wheel__omega=0.26)
            inst.step(dt)
            forces.append(inst.get("Fx"))
        before = forces[-1]
        inst.set(wheel__vx=-0.005)
        inst.step(dt)
        after = inst.get("Fx")
        assert before < -300.0 and after < 0.0  # was -2221 N, then +2221 N
        # the jump is the damper's share of the target's change, small against the force of the 10 ms before
        # (the force is on its way from braking to driving: the wheel turns faster than it travels)
        assert abs(after - before) < 0.2 * max(abs(f) for f in forces)
    finally:
        inst.close()


def test_a_parked_wheel_holds_on_a_15_percent_side_slope(fmu_path):
    """The lateral state: after settling the wheel creeps less than 1 mm in 10 s sideways and carries the slope
    force (with tire_dynamics = "fade" it slid 10-27 cm in 10 s)."""
    positions, fy = parked(fmu_path, "y")
    assert 0.0 < positions[9] < 0.05
    assert positions[19] - positions[9] < 1e-3
    assert abs(fy + MASS * G * math.sin(math.atan(0.15))) < 5.0

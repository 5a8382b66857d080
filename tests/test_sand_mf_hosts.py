"""Seed 001's manoeuvres on the sand magic formula through the exported FMU (decision D13, example_hosts)."""

import pytest
from example_hosts import manoeuvres

CRUISE = 15.0 / 3.6  # m/s, seed 001's cruise speed


@pytest.fixture(scope="module")
def desc(fmu_path):
    from example_hosts.fmu import ModelDescription
    d = ModelDescription(fmu_path)
    yield d
    d.cleanup()


def test_a_vehicle_on_sand_mf_holds_15_kmh_before_braking_and_stops(desc):
    # D13: the fitted R_x exceeds the gross traction, so the host holds the cruise speed as seed 001's FE
    # runs do (prescribed, here a tow through the CG) and releases it with the brake ramp
    r = manoeuvres.run(manoeuvres.Manoeuvre(kind="straight", model="sand_mf", torque=800.0, hold=0.1), desc)
    assert r.summary["stopped"] and r.summary["speed_at_brake"] == pytest.approx(CRUISE, rel=0.03)
    assert 0.5 < r.summary["braking_distance"] < 3.0


def test_under_its_own_drive_torque_a_vehicle_on_sand_mf_cannot_hold_cruise_speed(desc):
    # the consequence of the D13 reading, seen at the vehicle: net pull is negative at every slip
    r = manoeuvres.run(manoeuvres.Manoeuvre(kind="straight", model="sand_mf", approach="drive", torque=800.0,
                                            hold=0.1), desc)
    assert r.summary["speed_at_brake"] < 0.6 * CRUISE
    with pytest.raises(ValueError, match="approach = 'push'"):
        manoeuvres.Manoeuvre(approach="push").towed


def test_with_free_rolling_wheels_the_steered_front_axle_pushes_the_car_out_of_the_10_m_circle(desc):
    # docs/models.md, "Curve braking on sand_mf": towed with free-rolling wheels, the controller steers to the
    # limit, and the front wheels' force across the body (F_y cos(delta) + F_x sin(delta), W-frame outputs) points
    # out of the turn, as the net resistance along the steered wheel beats the fitted side force; the car is
    # metres outside the circle at brake start
    import numpy as np
    r = manoeuvres.run(manoeuvres.Manoeuvre(kind="curve", model="sand_mf", torque=800.0, hold=0.1, drive_slip=0.0),
                       desc)
    h = r.history
    settled = (h["t"] > 2.0) & (h["t"] < r.summary["brake_start"])
    d = h["steer"][settled]
    across = sum(h[f"Fy_{w}"][settled] * np.cos(d) + h[f"Fx_{w}"][settled] * np.sin(d) for w in ("fl", "fr"))
    assert np.all(across < 0.0)
    assert np.all(d > 0.55)  # at the 0.60 rad limit
    assert r.summary["path_deviation_at_brake"] < -5.0  # m, outside
    # the saturated steering then drives the front slip angles far past the fitted 16 deg: the FMUs warn
    assert np.degrees(np.abs(h["slip_angle_fl"][settled])).min() > 30.0
    assert r.summary["fit_out_of_range"] == 4  # every instance warned once


def test_driven_at_the_slip_of_least_resistance_a_car_on_sand_mf_follows_the_10_m_circle_at_low_speed(desc):
    # the host's default sand_mf curve drives the towed wheels at SAND_MF_DRIVE_SLIP: at 6 km/h the car settles on
    # the circle with the steering inside its limit, brakes and stops there. Seed 001 states no speed for its
    # curve; at its FE cruise 15 km/h the car still leaves the circle (the remaining miss, docs/models.md)
    import numpy as np
    slow = manoeuvres.run(manoeuvres.Manoeuvre(kind="curve", model="sand_mf", torque=800.0, hold=0.1,
                                               speed=6.0 / 3.6), desc)
    h, s = slow.history, slow.summary
    settled = (h["t"] > 3.0) & (h["t"] < s["brake_start"])  # the drive's spin-up overshoots the speed before
    assert s["stopped"] and abs(s["path_deviation_at_brake"]) < 0.5 and s["max_path_deviation"] < 0.5
    assert s["speed_at_brake"] == pytest.approx(6.0 / 3.6, rel=0.03)
    assert np.all(h["steer"][settled] < 0.45)  # rad, the limit is 0.60
    assert np.all(h["drive"][settled] > 0.0)
    fast = manoeuvres.run(manoeuvres.Manoeuvre(kind="curve", model="sand_mf", torque=800.0, hold=0.1), desc)
    assert fast.summary["speed_at_brake"] == pytest.approx(CRUISE, rel=0.03)
    assert -8.0 < fast.summary["path_deviation_at_brake"] < -3.0  # m, outside (12 m with free-rolling wheels)


def test_in_seed001s_configuration_severe_braking_lengthens_the_braking_distance(desc):
    # seed 001 l. 335: under very severe braking, extensive slip lengthens the braking distance. In its own
    # configuration (the Wrangler HT at 8 kN a wheel, from 15 km/h, the brake torque applied at once) the vehicle
    # stops shortest at a moderate torque that keeps the wheels near the fit's braking peak (-40 %) and about 4 %
    # later with the wheels locked (-80 %, net braking force 8 % lower at 8 kN). With the hosts' 0.2 s ramp the
    # quicker rise of a large torque hides it; on the default suv_4x4 (5.2 kN a wheel, below the fit, clamped at
    # 6 kN where the drop is 5 %) too (docs/models.md)
    from example_hosts.vehicle import DEFAULT_VEHICLE
    seed001 = str(DEFAULT_VEHICLE.parent / "seed001_wrangler_8kn.toml")

    def distance(torque):
        m = manoeuvres.Manoeuvre(kind="straight", model="sand_mf", torque=torque, ramp=0.0, hold=0.05, settle=2.0,
                                 vehicle=seed001)
        r = manoeuvres.run(m, desc)
        assert r.summary["stopped"] and r.summary["speed_at_brake"] == pytest.approx(CRUISE, rel=0.03)
        return r.summary["braking_distance"], r.summary["locked_time_fraction"]

    moderate, locked = distance(700.0), distance(4000.0)
    assert moderate[1] < 0.1 and locked[1] > 0.9
    assert locked[0] > 1.02 * moderate[0]
    assert distance(200.0)[0] > moderate[0]  # a light brake stops later again

"""Facts measured on the CMU smooth wheel in sand (Pavlov & Johnson; ../shared/validation/cmu_smooth_wheel, README
there), stated as facts of the model with the catalogue's `cmu_k10_smooth_wheel` on `cmu_sand_fitted` and on the
published `cmu_sand_pavlov2022`. The force error against the trials is the benchmark's (benchmarks/validate_cmu.py),
not a test's. Rig kinematics: travel speed V = 10 mm/s at the slip angle beta (the wheel slides to its right),
rim speed omega R; the source's slip is (omega R - V) / max(omega R, V).
"""

import math
import sys
from pathlib import Path

import pytest

from fmu_driver import Instance
from offroad_tire import OperatingPoint, SteadyTire, load_soil, load_tire
from offroad_tire.soil_response import slip_exponent

V = 0.01  # m/s, the rig's carriage speed
LOW_SPEED = 1e-4  # m/s, the FMU's low_speed in the validation
SOILS = ["cmu_sand_fitted", "cmu_sand_pavlov2022"]


@pytest.fixture(scope="module", params=SOILS)
def wheel(request):
    return SteadyTire(load_tire("cmu_k10_smooth_wheel"), load_soil(request.param))


@pytest.fixture(scope="module")
def fitted():
    return SteadyTire(load_tire("cmu_k10_smooth_wheel"), load_soil("cmu_sand_fitted"))


def rig_point(beta_deg: float, source_slip: float, radius: float = 0.058) -> OperatingPoint:
    """The steady operating point of the FMU (transient.TransientTire) for a rig trial."""
    beta = math.radians(beta_deg)
    roll = V / (1.0 - source_slip) if source_slip >= 0.0 else V * (1.0 + source_slip)  # omega R
    v_x, v_y = V * math.cos(beta), -V * math.sin(beta)
    v_x = 0.0 if abs(v_x) < 1e-15 else v_x
    slip = max(-1.0, min(1.0, (roll - v_x) / max(abs(roll), v_x, LOW_SPEED)))
    tan_a = max(-1e3, min(1e3, v_y / max(v_x, LOW_SPEED)))
    lateral = tan_a * max(v_x, LOW_SPEED) / max(v_x, roll, LOW_SPEED)
    return OperatingPoint(slip, math.atan(tan_a), lateral_slip=lateral)


@pytest.mark.parametrize("beta", [30.0, 60.0])
def test_lateral_force_at_a_fixed_slip_angle_falls_with_driving_slip(wheel, beta):
    # measured: Fy at 30 and 60 deg falls to 0.20 and 0.24 of its free-rolling value at 90 % driving slip (the
    # spinning face renews the soil it pushes, D27: the bulldozing falls with the lateral shear). Before D27 the
    # model kept 0.54 and 0.74 (the bulldozing part stayed, and grew with the slip-sinkage)
    fy = [wheel.at_load(22.0, rig_point(beta, s)).Fy for s in (0.0, 0.5, 0.9)]
    assert fy[0] > fy[1] > fy[2] > 0.0  # positive: it opposes the slide to the right
    assert fy[2] < 0.4 * fy[0], fy


@pytest.mark.parametrize("beta", [30.0, 60.0])
def test_bulldozing_at_a_fixed_slip_angle_falls_with_driving_slip(wheel, beta):
    # D27: soil stays against a point of the spinning face only until the face's sweep carries it off
    bulldozing = [wheel.at_load(22.0, rig_point(beta, s)).bulldozing_force for s in (0.0, 0.9)]
    assert 0.0 < bulldozing[1] < 0.6 * bulldozing[0], bulldozing


@pytest.mark.parametrize("beta", [30.0, 60.0])
def test_a_wheel_rolling_at_the_travel_speed_at_a_slip_angle_is_held_back(wheel, beta):
    # measured: Fx = -4.7 N at 30 deg and -5.5 N at 60 deg with omega R = V (the source's slip 0), although omega R
    # exceeds v_x there (Wong slip 0.13 and 0.5): the lateral slide resists, the longitudinal slip does not pull
    assert wheel.at_load(22.0, rig_point(beta, 0.0)).Fx < 0.0


def test_a_wheel_with_small_driving_slip_at_60_deg_is_still_held_back(wheel):
    # measured: Fx = -2.9 N at 60 deg with the source's slip 0.23 (omega R = 1.3 V, Wong slip 0.61). D29: the rear
    # region grows with the slip against the total travel speed, not with the Wong slip, so this wheel does not get
    # the rear region (and its forward push) of a wheel digging at 61 % slip; before D29 the fitted soil gave +0.6 N
    assert wheel.at_load(21.0, rig_point(60.0, 0.23)).Fx < 0.0


def test_the_rear_region_of_a_wheel_rolling_at_its_travel_speed_does_not_grow_with_the_slip_angle(fitted):
    # D29: omega R = V at 60 deg is a Wong slip of 0.5, but no slip against the travel: the rear region is the
    # free-rolling one; a locked wheel's is the same at every slip angle (90 deg included, where v_x = 0)
    free = [fitted.at_load(21.0, rig_point(beta, 0.0)) for beta in (0.0, 60.0)]
    ratio = [-(st.exit_angle + fitted.soil.exit_angle) / st.entry_angle for st in free]
    assert ratio == pytest.approx([fitted.soil.exit_ratio_0] * 2, abs=1e-9)
    locked = [fitted.at_load(21.0, rig_point(beta, -1.0)) for beta in (30.0, 90.0)]
    ratio = [-(st.exit_angle + fitted.soil.exit_angle) / st.entry_angle for st in locked]
    assert ratio[1] == pytest.approx(ratio[0], rel=0.02) and ratio[0] > 0.0


def test_fx_at_90_deg_rises_with_spin_to_well_above_the_straight_ahead_traction(fitted):
    # measured at 90 deg: -7.1 N locked, +5.7 N at omega R = V, +12.1 N at the source's slip 0.5, +20.8 N at 0.9;
    # straight ahead at 0.9 only +1.5 N. The spinning sidewall, pressed on the soil by the passive pressure, rubs
    # it backwards and is pushed forwards (D28); the rim alone gives a few newtons
    fx = [fitted.at_load(17.0, rig_point(90.0, s)).Fx for s in (-1.0, 0.0, 0.5)]
    assert fx[0] < 0.0 < fx[1] < fx[2], fx
    spun_sideways = fitted.at_load(17.0, rig_point(90.0, 0.9)).Fx
    assert spun_sideways > 2.0 * fitted.at_load(25.0, rig_point(0.0, 0.9)).Fx > 0.0


def test_a_sideways_sliding_wheel_that_does_not_turn_has_no_sidewall_thrust(fitted):
    # D28: the face of a locked wheel sliding sideways does not move in its own plane, so its friction has no
    # forward part: a spinning one at the same pose is pushed forwards by it
    locked = fitted.at_height(0.0, OperatingPoint(0.0, math.pi / 2, lateral_slip=-1e6))
    spinning = fitted.at_height(0.0, OperatingPoint(1.0, math.pi / 2, lateral_slip=-0.1))
    assert locked.bulldozing_force > 0.0 and spinning.bulldozing_force > 0.0
    assert spinning.gross_traction > locked.gross_traction + 0.2 * spinning.bulldozing_force


def test_sinkage_grows_with_slip_angle(wheel):
    # measured (source's values, offset included): 14, 22, 33, 66 mm at 0, 30, 60, 90 deg, free rolling
    sinkage = [wheel.at_load(22.0, rig_point(beta, 0.0)).sinkage for beta in (0.0, 30.0, 60.0, 90.0)]
    assert sinkage == sorted(sinkage) and sinkage[-1] > 1.5 * sinkage[0], sinkage


@pytest.mark.parametrize("beta", [0.0, 30.0, 60.0, 90.0])
def test_a_locked_20_N_wheel_is_evaluable(wheel, beta):
    # every locked trial was refused before ("cannot be carried ... entry angle 85 deg")
    state = wheel.at_load(20.0, rig_point(beta, -1.0))
    assert state.Fz == pytest.approx(20.0, rel=1e-6)
    assert state.Fx < 0.0  # a locked wheel is dragged: the soil resists
    if beta > 0.0:
        assert state.Fy > 0.0


def test_a_wheel_sunk_past_its_axle_is_evaluable_and_carries_more_the_deeper_it_is(wheel):
    radius = wheel.tire.unloaded_radius
    loads = [wheel.at_height(h, rig_point(90.0, 0.0)).Fz for h in (0.2 * radius, 0.0, -0.3 * radius)]
    assert 0.0 < loads[0] < loads[1] < loads[2], loads
    assert wheel.at_height(-0.3 * radius, rig_point(90.0, 0.0)).entry_angle > math.pi / 2


@pytest.mark.parametrize("source_slip", [-1.0, 0.0, 0.9])
def test_lateral_force_at_90_deg_comes_from_shear_as_well_as_bulldozing(wheel, source_slip):
    state = wheel.at_load(18.0, rig_point(90.0, source_slip))
    assert state.lateral_shear_force > 0.0 and state.bulldozing_force > 0.0
    assert state.lateral_shear_force > 0.03 * state.Fy and state.bulldozing_force > 0.2 * state.Fy, \
        (state.lateral_shear_force, state.bulldozing_force)


def test_lateral_shear_at_90_deg_does_not_vanish_and_joins_the_limit_from_below(fitted):
    # the old j_y = V_x/(omega R) tan(alpha) arc was 0 at V_x = 0; j_y = v_y t is continuous as alpha -> 90 deg
    spinning = OperatingPoint(1.0, math.pi / 2, lateral_slip=-0.5)  # omega R = 2 |v_y|, v_x = 0
    at_90 = fitted.at_height(0.03, spinning)
    near = fitted.at_height(0.03, OperatingPoint(1.0 - 1e-7, math.atan(-0.5 / 1e-7)))
    assert at_90.lateral_shear_force > 0.1 * at_90.Fz
    assert near.lateral_shear_force == pytest.approx(at_90.lateral_shear_force, rel=1e-3)


def test_pure_spin_in_place_digs_forward_with_no_lateral_force(fitted):
    state = fitted.at_height(0.04, OperatingPoint(1.0, 0.0, lateral_slip=0.0))
    assert state.Fx > 0.0 and state.Fy == 0.0 and state.Fz > 0.0


def test_locked_wheel_shear_displacement_is_the_distance_from_the_front(fitted):
    # Wong's skid: j = x from the front of the contact; the old (x_f - x)/(1 + s) was infinite at s = -1
    locked = fitted.at_height(0.04, OperatingPoint(-1.0))
    nearly = fitted.at_height(0.04, OperatingPoint(-1.0 + 1e-9))
    assert math.isfinite(locked.Fx) and locked.Fx == pytest.approx(nearly.Fx, rel=1e-6)


def test_net_traction_at_high_driving_slip_has_the_measured_sign(fitted):
    # measured at zero slip angle, 90 % slip: Fx = +1.5 N
    assert fitted.at_load(25.0, rig_point(0.0, 0.9)).Fx > 0.0


def test_braked_wheel_has_a_rear_contact_region(fitted):
    free = fitted.at_load(23.0, rig_point(0.0, 0.0))
    braked = fitted.at_load(23.0, rig_point(0.0, -0.5))
    assert braked.exit_angle < free.exit_angle < 0.0


def test_pavlov_two_sided_slip_sinkage_maps_onto_ours_at_zero_slip_angle():
    soil = load_soil("cmu_sand_pavlov2022")
    assert slip_exponent(soil, 0.5) == pytest.approx(1.46 + 0.01 * 0.5)
    assert slip_exponent(soil, -0.5) == pytest.approx(1.46 + 0.55 * 0.5)


def test_the_fmu_carries_a_locked_wheel_sliding_sideways_in_load_mode(fmu_path):
    # the rig's 90 deg locked trial, through the exported FMU as validate_cmu.py drives it
    inst = Instance(fmu_path, parameters={"contact_mode": "load", "soil_file": "cmu_sand_fitted",
                                          "tire_file": "cmu_k10_smooth_wheel", "low_speed": LOW_SPEED,
                                          "tire__bulldozing_length": 0.01, "wheel__z": 0.0, "wheel__vx": 0.0,
                                          "wheel__vy": -V, "wheel__omega": 0.0, "wheel__Fz": 19.3}).initialise()
    try:
        for _ in range(60):
            assert inst.step(0.1) == 0
        fx, fy, fz = inst.get("Fx", "Fy", "Fz")
        assert fz == pytest.approx(19.3, rel=1e-6) and fy > 0.5 * fz and abs(fx) < fy
    finally:
        inst.close()


def test_the_fit_script_models_what_the_fmu_returns_for_a_rig_trial(fmu_path):
    # benchmarks/fit_cmu_sand.py fits the soil to the steady state the FMU settles to in load mode. The locked wheel
    # at 90 deg (v_x = 0, omega = 0) was the exception: the FMU fades Fx with the longitudinal motion (docs/fmu.md,
    # below low_speed), so it returns 0 there, while the fit took the steady core's -16 N at the slip 0 / low_speed
    # that pose is regularised to. The fit now applies the same fade
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import fit_cmu_sand

    soil = load_soil("cmu_sand_fitted")
    for beta, source_slip, load in ((90.0, -1.0, 20.9), (60.0, 0.23, 20.2), (0.0, -0.5, 23.0)):
        point = rig_point(beta, source_slip)
        b = math.radians(beta)
        roll = V / (1.0 - source_slip) if source_slip >= 0.0 else V * (1.0 + source_slip)
        trial = {"v_x_m_s": 0.0 if beta == 90.0 else V * math.cos(b), "v_y_m_s": -V * math.sin(b),
                 "omega_rad_s": roll / 0.058, "Fz_N": load}
        posed = fit_cmu_sand.operating_point(trial, 0.058)
        assert (posed.slip_ratio, posed.lateral_slip) == (point.slip_ratio, point.lateral_slip)
        fx_fit, fy_fit, _ = fit_cmu_sand.predict(soil, [trial])[0]
        inst = Instance(fmu_path, parameters={
            "contact_mode": "load", "soil_file": "cmu_sand_fitted", "tire_file": "cmu_k10_smooth_wheel",
            "low_speed": LOW_SPEED, "tire__relaxation_length_x": 0.01, "tire__relaxation_length_y": 0.01,
            "tire__bulldozing_length": 0.01, "wheel__z": 0.0, "wheel__vx": trial["v_x_m_s"],
            "wheel__vy": trial["v_y_m_s"], "wheel__omega": trial["omega_rad_s"], "wheel__Fz": load}).initialise()
        try:
            for _ in range(1500):
                assert inst.step(0.1) == 0
            fx, fy = inst.get("Fx", "Fy")
        finally:
            inst.close()
        assert fx == pytest.approx(fx_fit, abs=5e-3) and fy == pytest.approx(fy_fit, abs=5e-3), (beta, source_slip)

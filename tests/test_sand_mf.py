"""Sand magic formula (seed 001, reference section 11; decision D13): fit values, curve shapes, range handling."""

import math

import numpy as np
import pytest
from offroad_tire import load_tire
from offroad_tire.empirical import default_vertical_stiffness
from offroad_tire.sand_mf import (
    SandMFTire,
    gross_longitudinal,
    lateral_gross,
    lateral_resistance,
    motion_resistance,
    sand_forces,
)
from offroad_tire.transient import WheelInputs

TIRE = load_tire("goodyear_wrangler_ht_235_75r15")
LOADS = (6.0, 8.0, 10.0)  # kN, seed 001's FE loads
SLIPS = (-80, -60, -40, -20, 0, 20, 40, 60, 80)  # %, seed 001's FE slips
ANGLES = (2, 4, 6, 8, 10, 12, 14, 16)  # deg


def eq5_as_printed_with_d13(ix, fz):
    """Seed 001 eq. 5 with its listed modifications, Table I typed in again here (arctan, a7 kept: D13)."""
    C = 23.568
    D = (-4.6838 * fz - 33.331) * fz - 2567.3
    B = (39367 * fz ** 2 + 1.319e5 * fz - 1.5557e5) * math.exp(-0.11878 * fz - 9.0708) / (C * D)
    E = -0.012162 * fz ** 2 - 3.213 * fz + 74.286
    Sh, Sv = -14.409 + 2.4581 * fz, -496.49 + 149.1 * fz
    return D * math.sin(C * math.atan(B * (1 - E) * (ix + Sh) + E * math.atan(B * (ix + Sh)))) + Sv


def settle(model, *, slip_sae, alpha_deg=0.0, load_kN=8.0, speed=15 / 3.6, steps=800, dt=2e-3):
    """Roll at seed 001's speed with omega r_e = v (1 + I_x) (D13 slip definition), return the last result."""
    r_e = TIRE.unloaded_radius - load_kN * 1e3 / model.vertical_stiffness
    omega = speed * (1.0 + slip_sae) / r_e
    v_y = speed * math.tan(math.radians(alpha_deg))
    out = None
    for i in range(steps):
        out = model.step(WheelInputs(x=speed * dt * i, vx=speed, vy=v_y, omega=omega, load=load_kN * 1e3), dt)
    return out


def test_gross_traction_reproduces_table_I_at_the_fitted_points():
    for fz in LOADS:
        for ix in SLIPS:
            assert gross_longitudinal(ix, fz) == pytest.approx(eq5_as_printed_with_d13(ix, fz), rel=1e-12)


@pytest.mark.parametrize("ix", [-60, -20, 0, 20, 60])
def test_the_stepped_model_gives_the_fit_at_the_fitted_points(ix):
    # the whole path: kinematics, r_e, Wong-to-SAE slip, clamping (inactive here) and the net force
    model = SandMFTire(TIRE, mode="load")
    r = settle(model, slip_sae=ix / 100.0)
    expected_net = eq5_as_printed_with_d13(ix, 8.0) - (215.31 - 148.89 * ix / 100.0 + 673.07 * 8.0)
    assert r.state.Fx == pytest.approx(expected_net, rel=1e-4)
    assert r.state.gross_traction == pytest.approx(eq5_as_printed_with_d13(ix, 8.0), rel=1e-4)
    assert r.state.My == pytest.approx(-(TIRE.unloaded_radius - 8e3 / model.vertical_stiffness)
                                       * r.state.gross_traction, rel=1e-9)
    assert not r.out_of_range


def test_gross_traction_curve_shape_of_fig_3a():
    # seed 001 on Fig. 3(a): linear around I_x = 0, an extreme value, then a monotonic or oscillatory
    # decrease; non-zero at I_x = 0 (it must overcome R_x); the load effect depends on the slip
    ix = np.linspace(-80, 80, 161)
    for fz in LOADS:
        fx = np.array([gross_longitudinal(i, fz) for i in ix])
        assert fx[80] > 0.0  # F_x(0) != 0 and pushes forward
        i_max, i_min = int(np.argmax(fx)), int(np.argmin(fx))
        assert 15 <= ix[i_max] <= 55 and -55 <= ix[i_min] <= -25  # extremes inside the fitted range
        assert fx[-1] < fx[i_max] and fx[0] > fx[i_min]  # decrease beyond the extremes
        near = fx[75:86]  # -5 .. 5 %
        slope = np.polyfit(ix[75:86], near, 1)
        assert np.abs(np.polyval(slope, ix[75:86]) - near).max() < 0.03 * np.ptp(near)  # linear near zero
    assert abs(gross_longitudinal(-80, 10)) < abs(gross_longitudinal(-80, 6))  # locked: less with load
    assert gross_longitudinal(20, 10) > gross_longitudinal(20, 6)  # driving: more with load


def test_motion_resistance_fit_and_d13_reading():
    # R_x = 215.31 - 148.89 I_x + 673.07 F_z(kN), I_x as a fraction; grows with load at every slip (seed 001)
    for ix in (-0.8, 0.0, 0.8):
        assert motion_resistance(ix, 8.0) == pytest.approx(215.31 - 148.89 * ix + 673.07 * 8.0, rel=1e-12)
        assert motion_resistance(ix, 6.0) < motion_resistance(ix, 8.0) < motion_resistance(ix, 10.0)
    assert 5400 < motion_resistance(0.8, 8.0) < motion_resistance(-0.8, 8.0) < 5800


def test_lateral_fits_at_the_fitted_angles_and_fig_4_trends():
    for fz in LOADS:
        fy = [lateral_gross(a, fz) for a in ANGLES]
        for a, value in zip(ANGLES, fy):
            assert value == pytest.approx(-(413.4 - 78.462 * a - 67.371 * fz), rel=1e-12)
        assert np.all(np.diff(fy) > 0.0)  # F_y grows with the slip angle (Fig. 4a)
    for a in ANGLES:
        assert lateral_gross(a, 6.0) < lateral_gross(a, 8.0) < lateral_gross(a, 10.0)  # and with the load
        ry = [lateral_resistance(a, fz) for fz in LOADS]
        assert ry[0] <= ry[1] <= ry[2]  # R_y grows with the load (Fig. 4b)
    assert lateral_resistance(16, 8.0) == pytest.approx(-(278.82 - 41.945 * 16 - 22.718 * 8.0), rel=1e-12)
    assert lateral_gross(0.0, 8.0) == 0.0 and lateral_resistance(0.0, 8.0) == 0.0


def test_lateral_force_opposes_the_lateral_slip_and_is_continuous_through_zero():
    for t in (-0.2, -1e-4, 1e-4, 0.2):
        f = sand_forces(8000.0, 0.0, t)
        assert f.lateral * t < 0.0 and f.lateral_resistance * t <= 0.0
    # continuity at alpha = 0: the force vanishes in proportion to the angle (no intercept step)
    wide, narrow = sand_forces(8000.0, 0.0, 1e-6).lateral, sand_forces(8000.0, 0.0, 1e-8).lateral
    assert wide / narrow == pytest.approx(100.0, rel=1e-6) and abs(wide) < 0.01
    assert sand_forces(8000.0, 0.0, -1e-6).lateral == pytest.approx(-wide, rel=1e-12)


def test_outside_the_fitted_range_clamps_scales_and_flags():
    inside = sand_forces(8000.0, 0.3, math.tan(math.radians(8)))
    assert not inside.out_of_range
    light = sand_forces(3000.0, 0.3, 0.0)
    assert light.out_of_range
    assert light.gross == pytest.approx(gross_longitudinal(30.0, 6.0) * 0.5, rel=1e-12)  # scaled with the load
    steep = sand_forces(8000.0, 0.0, math.tan(math.radians(30)))
    assert steep.out_of_range and steep.lateral == pytest.approx(-lateral_gross(16.0, 8.0), rel=1e-12)
    locked = sand_forces(8000.0, -1.0, 0.0)
    assert locked.out_of_range and locked.gross == pytest.approx(gross_longitudinal(-80.0, 8.0), rel=1e-12)
    assert sand_forces(0.0, 0.3, 0.2).gross == 0.0


def test_stepped_model_latches_the_range_flag_once_out_of_range():
    model = SandMFTire(TIRE, mode="load")
    settle(model, slip_sae=0.2, steps=50)
    assert not model.out_of_range_seen
    r = settle(model, slip_sae=-1.0, steps=50)  # a locked wheel: slip beyond the fitted -80 %
    assert r.out_of_range and model.out_of_range_seen
    settle(model, slip_sae=0.2, steps=50)
    assert model.out_of_range_seen  # latched for the FMU's once-only warning


def test_combined_slip_lateral_force_falls_monotonically_with_longitudinal_slip():
    # issue 15: the old ellipse on eq. 5's oscillating F_x gave 1955 -> 873 -> 14 -> 1403 N at 8 kN, 16 deg
    # and slip 0, 20, 30, 60 %; the MF weighting G_yk (Pacejka 2006 sec. 4.3.2) must fall monotonically
    for fz in (6000.0, 8000.0, 10000.0):
        for a in (2.0, 4.0, 10.0, 16.0):
            tan_a = math.tan(math.radians(a))
            pure = sand_forces(fz, 0.0, tan_a)
            assert pure.lateral == pytest.approx(-lateral_gross(a, fz / 1e3), rel=1e-12)  # seed 001's fit at I_x = 0
            for side in (1.0, -1.0):  # driving and braking
                slips = side * np.linspace(0.0, 0.8, 81)
                total = [abs(sand_forces(fz, s, tan_a).lateral + sand_forces(fz, s, tan_a).lateral_resistance)
                         for s in slips]
                gross = [abs(sand_forces(fz, s, tan_a).lateral) for s in slips]
                assert np.all(np.diff(gross) < 0.0) and np.all(np.diff(total) < 0.0)
                f = sand_forces(fz, side * 0.3, tan_a)
                assert f.gross == sand_forces(fz, side * 0.3, 0.0).gross  # longitudinal fit used as fitted
    issue = [abs(sum((f.lateral, f.lateral_resistance))) for f in
             (sand_forces(8000.0, s, math.tan(math.radians(16))) for s in (0.0, 0.2, 0.3, 0.6))]
    assert issue[0] == pytest.approx(1955.0, abs=1.0) and issue[0] > issue[1] > issue[2] > issue[3] > 0.3 * issue[0]


def test_combined_slip_weight_leaves_the_coulomb_share_at_the_braking_limit():
    # B_yk estimate: at I_x = -0.8 (8 kN, 16 deg) the gross side force is |F_x| tan(alpha), the share of a
    # Coulomb contact whose force opposes the sliding velocity (seed 001's tire/sand contact, mu = 0.4)
    tan_a = math.tan(math.radians(16.0))
    f = sand_forces(8000.0, -0.8, tan_a)
    assert abs(f.lateral) == pytest.approx(abs(f.gross) * tan_a, rel=2e-3)
    assert sand_forces(8000.0, -1.0, tan_a).lateral == f.lateral  # the locked wheel is held at the fit's limit


def test_vertical_spring_in_kinematic_mode():
    model = SandMFTire(TIRE)
    k = default_vertical_stiffness(TIRE)
    r = model.step(WheelInputs(z=TIRE.unloaded_radius - 0.02, vx=2.0, omega=2.0 / TIRE.unloaded_radius), 1e-3)
    assert r.state.Fz == pytest.approx(k * 0.02, rel=1e-12)
    assert r.state.sinkage == 0.0  # documented: the fit gives no sinkage
    assert 2.5e5 < k < 3.5e5


def test_bad_inputs_name_the_variable():
    with pytest.raises(ValueError, match=r"vertical_stiffness = 5\.0 N/m is outside the allowed range"):
        SandMFTire(TIRE, vertical_stiffness=5.0)
    with pytest.raises(ValueError, match="mode = 'rigid'"):
        SandMFTire(TIRE, mode="rigid")


def percent_reading_resistance(ix_percent, fz):
    """The rejected D13 reading, typed in here: R_x with I_x in % (docs/models.md, D13)."""
    return 215.31 - 148.89 * ix_percent + 673.07 * fz


def test_d13_fraction_reading_against_seed_001_statements():
    # the kept reading of the R_x slip unit, point by point against seed 001 (docs/models.md D13 table)
    for fz in LOADS:
        r = [motion_resistance(ix / 100.0, fz) for ix in SLIPS]
        assert min(r) > 0.0  # sec. 3.2: a motion resistance from compaction, never propulsive
        for ix in SLIPS:  # sec. 3.2: "the vertical force increases the magnitude of R_x at all levels of I_x"
            r6, r8, r10 = (motion_resistance(ix / 100.0, fz) for fz in LOADS)
            assert r6 < r8 < r10
        # sec. 3.5 / Fig. 8a: extensive forward slip under severe braking lengthens the braking distance:
        # the net braking force at the fit's limit is below its largest braking value
        net = [gross_longitudinal(ix, fz) - motion_resistance(ix / 100.0, fz) for ix in range(-80, 1)]
        assert -net[0] < -min(net) * 0.95
        assert gross_longitudinal(-40, fz) < 0.0  # sec. 3.4: I_x = -0.4 is a braked wheel (F_x < 0)
    # the two statements this reading contradicts, stated so that a change of reading is seen:
    # sec. 3.4 calls I_x = +0.4 at 10 kN a driving wheel with P_x > 0; here net pull is negative at every slip
    assert gross_longitudinal(40, 10.0) - motion_resistance(0.4, 10.0) == pytest.approx(-3160.0, abs=1.0)
    # sec. 3.2 "R_x increases in magnitude with I_x": it falls, by 4 % over the fitted slips
    assert motion_resistance(0.8, 8.0) / motion_resistance(-0.8, 8.0) == pytest.approx(0.958, abs=0.001)


def test_d13_percent_reading_contradicts_more_statements():
    # what rejected the % reading (docs/models.md D13): the +0.4 driving wheel would pull (+2736 N at 10 kN) ...
    assert gross_longitudinal(40, 10.0) - percent_reading_resistance(40, 10.0) == pytest.approx(2736.0, abs=1.0)
    # ... but R_x turns propulsive at high driving slip, is not monotone in the load there, and the net
    # braking force grows all the way to I_x = -80 % (locking would shorten the braking distance)
    assert percent_reading_resistance(80, 10.0) < 0.0
    assert abs(percent_reading_resistance(40, 8.0)) < abs(percent_reading_resistance(40, 6.0))
    net = [gross_longitudinal(ix, 8.0) - percent_reading_resistance(ix, 8.0) for ix in range(-80, 1)]
    assert int(np.argmin(net)) == 0 and -net[0] > 2.0 * 8000.0  # braking force 2.4 F_z at the fit's limit


def test_at_a_slip_angle_R_x_stays_along_the_wheel_and_R_y_is_its_lateral_part():
    # seed 001 splits the resistance into a longitudinal (R_x, l. 176) and a lateral part (R_y, l. 246), both
    # in the tire's axes: at 16 deg the wheel-x force is still gross - R_x and the side force F_y + R_y
    # (the velocity-frame reading would add R_x sin(alpha), about 1.5 kN, a second lateral resistance)
    model = SandMFTire(TIRE, mode="load")
    r = settle(model, slip_sae=0.0, alpha_deg=16.0)
    gross = eq5_as_printed_with_d13(0.0, 8.0)
    assert r.state.Fx == pytest.approx(gross - (215.31 + 673.07 * 8.0), rel=1e-4)
    side = -(413.4 - 78.462 * 16 - 67.371 * 8) - (278.82 - 41.945 * 16 - 22.718 * 8)
    assert r.state.Fy == pytest.approx(-side, rel=1e-4)  # ISO: opposes v_y > 0


def steady_circle_front_force(speed, radius=10.0, drive_slip=None, rear_slip=None):
    """Steady circle of the default host vehicle on the fitted forces (bicycle model, static loads, towed): the
    largest body-lateral force one front wheel gives over every steer angle, and the force the yaw balance asks
    of it (N). Wheels free rolling (gross F_x = 0), or all driven at the SAE slip ``drive_slip`` as the host's
    sand_mf curve does (the rear at ``rear_slip`` if given). The rear slip angle is the one that carries the rear's share; it fixes the body slip
    angle and so the front wheel's direction of travel."""
    from example_hosts.vehicle import load_vehicle
    p = load_vehicle()
    m, a, b = p.mass, p.cg_to_front_axle, p.cg_to_rear_axle
    L, ay = a + b, speed ** 2 / radius
    fz_front, fz_rear = m * 9.81 * b / L / 2, m * 9.81 * a / L / 2
    slips = np.linspace(-0.8, 0.8, 3201)

    def wheel(fz, alpha, slip=drive_slip):
        if slip is None:
            gross = np.array([sand_forces(fz, s, math.tan(alpha)).gross for s in slips])
            slip = float(slips[np.argmin(abs(gross))])
        f = sand_forces(fz, slip, math.tan(alpha))
        return f.gross - f.resistance, abs(f.lateral + f.lateral_resistance)

    need_rear = m * ay * a / L / 2
    rear = drive_slip if rear_slip is None else rear_slip
    alpha_rear = next((al for al in np.radians(np.arange(0.0, 16.01, 0.05)) if wheel(fz_rear, al, rear)[1] >= need_rear),
                      None)
    if alpha_rear is None:  # the rear cannot carry its share inside the fit
        return -math.inf, m * ay * b / L / 2
    # body slip angle b/R - alpha_rear, so the front wheel travels at L/R - alpha_rear to the body's x axis
    travel_front = L / radius - alpha_rear
    best = -math.inf
    for delta in np.radians(np.arange(0.1, math.degrees(p.max_steer), 0.1)):
        if delta > travel_front:
            net, side = wheel(fz_front, delta - travel_front)
            best = max(best, side * math.cos(delta) + net * math.sin(delta))
    return best, m * ay * b / L / 2


@pytest.mark.parametrize("kmh", [15.0, 5.0])
def test_free_rolling_wheels_cannot_hold_the_host_vehicle_on_the_10_m_circle(kmh):
    # measured cause of the sand_mf curve failure with towed free-rolling wheels (docs/models.md, "Curve braking on
    # sand_mf"): the steered front wheel's net resistance (about 0.7 F_z, along the wheel) has an outward component
    # R sin(delta) that beats the fitted side force (at most 0.30 F_z at 16 deg) at every steer angle the circle
    # needs; at low speed it is worse, since the body slip angle then asks more steer of the front
    best, need = steady_circle_front_force(kmh / 3.6)
    assert best < 0.2 * need if kmh == 15.0 else best < 0.0


def test_driven_wheels_hold_the_circle_at_low_speed_but_not_at_15_kmh():
    # driven at the slip of least net resistance (SAE 0.33 = Wong 0.25, example_hosts SAND_MF_DRIVE_SLIP) the
    # steered wheel's along-wheel resistance falls from 0.7 to about 0.2 F_z: the side force wins up to about
    # 10 km/h on the 10 m circle; at seed 001's FE cruise 15 km/h it still falls short of the yaw balance
    from example_hosts.manoeuvres import SAND_MF_DRIVE_SLIP
    sae = SAND_MF_DRIVE_SLIP / (1.0 - SAND_MF_DRIVE_SLIP)
    for kmh in (5.0, 10.0):
        best, need = steady_circle_front_force(kmh / 3.6, drive_slip=sae)
        assert best > 1.3 * need, kmh
    best, need = steady_circle_front_force(15.0 / 3.6, drive_slip=sae)
    assert 0.6 * need < best < need


def test_no_split_of_the_drive_holds_the_circle_at_15_kmh():
    # the remaining miss (docs/models.md): over front and rear drive slips inside the fit the best front wheel
    # gives about 917 N (front SAE 0.25, rear 0.6, the rear at the fit's 16 deg edge) where the circle asks 944 N
    results = [steady_circle_front_force(15.0 / 3.6, drive_slip=front, rear_slip=rear)
               for front in (0.15, 0.25, 0.35) for rear in (0.0, 0.2, 0.4, 0.6, 0.8)]
    best = max(b for b, _ in results)
    need = results[0][1]
    assert 0.9 * need < best < need

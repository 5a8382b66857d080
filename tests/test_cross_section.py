"""The Rotta cross-section and Karafiath's lateral deflection (seed 004, ref. 9.2-9.3, decision D15)."""

import math

import pytest

from offroad_tire import OperatingPoint, SteadyTire, load_soil, load_tire
from offroad_tire.cross_section import _shape, departure_angle, departure_angle_approx, section

H, B = 0.1855, 0.264  # ContiTrac P265/70R17 section height and width (its tire file)


def test_undeflected_section_is_the_circle_cut_by_the_flange():
    s = section(H, B, 0.0)
    assert s.flat_width == pytest.approx(0.0, abs=1e-12)
    assert s.sidewall_radius == pytest.approx((B / 2, B / 2), rel=1e-10)
    assert s.flange_width == pytest.approx(2 * math.sqrt(H * (B - H)))  # the chord at height H (D15)


@pytest.mark.parametrize("deflection", [0.005, 0.02, 0.05, 0.09])
@pytest.mark.parametrize("lateral", [0.0, 0.01, -0.02])
def test_carcass_length_and_deflected_height_are_kept(deflection, lateral):
    s = section(H, B, deflection, lateral)
    perimeter_0 = B * math.acos(1 - 2 * H / B)  # section below the flange, undeformed
    perimeter = s.flat_width + sum(r * (math.pi - g) for r, g in zip(s.sidewall_radius, s.departure_angle))
    assert perimeter == pytest.approx(perimeter_0, rel=1e-9)
    for r, g in zip(s.sidewall_radius, s.departure_angle):
        assert r * (1 + math.cos(g)) == pytest.approx(H - deflection, rel=1e-9)  # flange at the deflected height


def test_flat_widens_with_deflection():
    widths = [section(H, B, f).flat_width for f in (0.01, 0.03, 0.06, 0.09)]
    assert widths == sorted(widths) and widths[0] > 0


def test_lateral_deflection_makes_the_section_asymmetric():
    s = section(H, B, 0.03, 0.01)
    assert abs(s.sidewall_radius[1] - s.sidewall_radius[0]) > 1e-3  # eq. (4): delta = -1 and +1 differ
    assert section(H, B, 0.03, -0.01).sidewall_radius == pytest.approx(s.sidewall_radius[::-1])


def test_equation_3_is_read_with_the_natural_logarithm():
    for kappa in (0.4, 0.637, 1.0, 1.5):
        exact = departure_angle(kappa)
        assert _shape(exact) == pytest.approx(kappa, rel=1e-12)
        assert departure_angle_approx(kappa) == pytest.approx(exact, abs=0.15)
    assert abs(1.576 * math.log10(1.58 * 1.0) - departure_angle(1.0)) > 0.3  # the base-10 reading does not fit


@pytest.mark.parametrize("height, width, deflection", [(0.3, 0.2, 0.01), (0.185, 0.264, 0.185), (0.185, 0.264, -0.01)])
def test_impossible_sections_are_refused(height, width, deflection):
    with pytest.raises(ValueError, match="section height|deflection"):
        section(height, width, deflection)


def test_lateral_deflection_moves_the_vertical_force_off_the_wheel_plane():
    soil = load_soil("dry_sand_seed000")
    compliant = load_tire("contitrac_suv_p265_70r17")
    stiff = compliant.replace(lateral_compliance=0.0)
    point = OperatingPoint(0.1, math.radians(8))
    a = SteadyTire(compliant, soil).at_height(0.35, point)
    b = SteadyTire(stiff, soil).at_height(0.35, point)
    assert a.lateral_deflection == pytest.approx(compliant.lateral_compliance * a.Fy)
    assert a.lateral_deflection < 0 < -a.Fy  # the patch moves with the lateral force
    assert a.Mx - b.Mx == pytest.approx(a.lateral_deflection * a.Fz, rel=1e-9)
    assert (a.Fx, a.Fy, a.Fz) == (b.Fx, b.Fy, b.Fz)


def test_flexible_tire_reports_its_carcass_flat():
    model = SteadyTire(load_tire("contitrac_suv_p265_70r17"), load_soil("yolo_loam_seed000"))
    state = model.at_load(10000.0)
    assert state.flexible and state.section_flat_width == pytest.approx(section(H, B, state.deflection).flat_width,
                                                                       rel=1e-6)
    assert model.at_load(2000.0).section_flat_width == 0.0  # rigid at 2 kN

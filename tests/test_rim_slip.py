"""Tire-rim slip (seed 003, reference section 12, decision D14) and the common model interface it wraps."""

import math

import pytest
from offroad_tire import OperatingPoint, SteadyTire, load_soil, load_tire
from offroad_tire.empirical import default_vertical_stiffness
from offroad_tire.models import MODELS, make_tire_model
from offroad_tire.rim_slip import (
    CHAIN_MISSES,
    SEED003_OBSERVATIONS,
    SEED003_PARTIAL,
    UNSEAT_FACTOR,
    Bead,
    RimSlipTire,
    chain_slips,
    rim_slip_rate,
    soil_torque_demand,
)
from offroad_tire.stiremod import StiremodTire
from offroad_tire.transient import WheelInputs
from scipy.optimize import brentq

TRUCK = load_tire("goodyear_rhd_315_80r22_5")
LOAM = load_soil("upland_sandy_loam_seed003")
WRANGLER = load_tire("goodyear_wrangler_ht_235_75r15")
SAND = load_soil("dry_sand_seed000")


def test_calibration_in_the_full_chain_reproduces_the_seed003_cases_it_can():
    # seed 003 (ref. 12.3): 15 slip / no-slip outcomes of the 315/80R22.5 on upland sandy loam and hard surface,
    # evaluated with the terramechanics model of that tire on that loam (issue 15: bead seat force falling with the
    # vertical load); CHAIN_MISSES states the one that no bead can give in this chain, so that a change of the
    # chain that fixes it is seen
    loam = SteadyTire(TRUCK, LOAM)
    for i, (surface, drawbar, mu, pressure, load, slipped) in enumerate(SEED003_OBSERVATIONS):
        bead = Bead(friction=mu).for_tire(TRUCK)
        case = (surface, drawbar, mu, pressure, load)
        expected = (not slipped) if i in CHAIN_MISSES else slipped
        assert chain_slips(bead, surface, drawbar, load, pressure, loam) is expected, case
    assert sorted(CHAIN_MISSES) == [0]


def test_seed003s_partial_slip_case_puts_the_bead_at_its_limit():
    # seed 003 Fig. 9: 29 % rim slip (soil, 30 %, mu 0.05, 482 kPa, 13 kN), the only case between none and about
    # 100 %: a bead at its limit. Issue 15 chose (k_seat, k_unseat) on that line inside the 14-case polygon, so this
    # states the calibration; 379 kPa at the same load slips fully (99.4 %, case 11), demand above capacity
    surface, drawbar, mu, pressure, load = SEED003_PARTIAL
    loam = SteadyTire(TRUCK, LOAM)
    bead = Bead(friction=mu).for_tire(TRUCK)
    demand = soil_torque_demand(loam, drawbar, load, pressure)
    assert demand == pytest.approx(bead.capacity(pressure, load), rel=0.01)
    assert soil_torque_demand(loam, drawbar, load, 379e3) > 1.2 * bead.capacity(379e3, load)


def test_seed003s_figure_8_and_9_statements_hold_in_the_full_chain():
    # the outcomes seed 003's text states beyond its 15 cases (Fig. 9: 30 % drawbar, mu 0.05, the pressures of
    # Table 1's range, taken as 276 / 379 / 482 / 758 kPa): the hard surface at 13 kN essentially none at every
    # pressure, at 27 kN slip at 482 kPa and below (none above); the soil at 27 kN slip at every pressure, at 13 kN
    # slip at 379 kPa and below (482: the partial case, at the limit). Fig. 8 (40 %, 379 kPa, 41 kN): on both
    # surfaces a threshold friction beyond which slip drops to zero, higher on the soil (soil slips at 0.2, the
    # hard surface not)
    loam = SteadyTire(TRUCK, LOAM)
    bead = Bead(friction=0.05).for_tire(TRUCK)
    pressures = (276e3, 379e3, 482e3, 758e3)

    def slips(surface, load, pressure, drawbar=0.3, b=bead):
        return chain_slips(b, surface, drawbar, load, pressure, loam)

    assert [slips("hard", 13e3, p) for p in pressures] == [False] * 4
    assert [slips("hard", 27e3, p) for p in pressures] == [True, True, True, False]
    assert [slips("soil", 27e3, p) for p in pressures] == [True] * 4
    assert [slips("soil", 13e3, p) for p in pressures[:2]] == [True, True]
    soil, hard = ([slips(surface, 41e3, 379e3, 0.4, Bead(friction=mu).for_tire(TRUCK)) for mu in (0.1, 0.2, 0.3, 0.4)]
                  for surface in ("soil", "hard"))
    assert soil == [True, True, True, False] and hard == [True, False, False, False]


def test_the_one_miss_has_the_demand_of_a_case_that_slips():
    # CHAIN_MISSES[0]: 20 % and 40 % drawbar at mu 0.2, 379 kPa, 41 kN; the soil holds neither (at most 17.1 %
    # of F_z), so the chain's demand is the same and no bead, of any form, gives none at 20 % and slip at 40 %
    loam = SteadyTire(TRUCK, LOAM)
    at_20, at_40 = (soil_torque_demand(loam, d, 41e3, 379e3) for d in (0.2, 0.4))
    assert at_20 == at_40
    assert SEED003_OBSERVATIONS[0][1:5] == (0.2, 0.2, 379e3, 41e3) and not SEED003_OBSERVATIONS[0][5]
    assert SEED003_OBSERVATIONS[1][1:5] == (0.4, 0.2, 379e3, 41e3) and SEED003_OBSERVATIONS[1][5]


def test_the_soil_bounds_the_torque_demand():
    # issue 15: the truck tire on the seed's loam pulls at most 0.17 F_z and passes at most 12.9 kN m (41 kN)
    loam = SteadyTire(TRUCK, LOAM)
    pulls = [loam.at_load(41e3, OperatingPoint(s, 0.0, 0.0, 379e3)).Fx / 41e3 for s in (-0.1, 0.0, 0.2, 1.0)]
    assert max(pulls) == pytest.approx(0.171, abs=0.002)
    demands = [soil_torque_demand(loam, d, 41e3, 379e3) for d in (0.1, 0.2, 0.4, 0.9)]
    assert demands[0] < demands[1] == demands[2] == demands[3] == pytest.approx(12.93e3, rel=2e-3)
    capacities = [Bead(friction=mu).for_tire(TRUCK).capacity(379e3, 41e3) for mu in (0.3, 0.4)]
    assert capacities[0] < demands[-1] < capacities[1]  # seed 003: mu must be 0.3 or lower for large rim slip


def test_bead_capacity_grows_with_friction_and_pressure_falls_with_load_not_with_speed():
    bead = Bead(friction=0.2).for_tire(TRUCK)
    assert bead.seat_area == pytest.approx(0.689, rel=0.01)  # k_seat 1.248 times the geometric annulus
    seat = bead.seat_area * 379e3 - UNSEAT_FACTOR * 41e3  # the load takes seat force off the beads
    assert bead.capacity(379e3, 41e3) == pytest.approx(0.2 * seat * bead.bead_radius)
    assert Bead(friction=0.3).for_tire(TRUCK).capacity(379e3, 41e3) > bead.capacity(379e3, 41e3)
    assert bead.capacity(482e3, 41e3) > bead.capacity(379e3, 41e3)
    assert bead.capacity(379e3, 41e3) < bead.capacity(379e3, 27e3) < bead.capacity(379e3, 0.0)
    assert bead.capacity(100e3, 41e3) == 0.0  # never negative: an unseated bead passes no torque
    assert Bead(friction=0.2, load_share=0.5).for_tire(TRUCK).capacity(379e3, 41e3) > bead.capacity(379e3, 41e3)
    assert math.isinf(Bead().capacity(379e3, 41e3))  # friction 0: ideal bead


def test_rim_slip_rate_is_seed003_eqs_1_and_2():
    assert rim_slip_rate(10.0, 10.0) == 0.0
    assert rim_slip_rate(10.0, 2.5) == pytest.approx(0.75)  # eq. 1: the rim drives a slower tire
    assert rim_slip_rate(2.5, 10.0) == pytest.approx(0.75)  # eq. 2: the tire overruns a braked rim
    assert rim_slip_rate(10.0, 0.0) == 1.0 and rim_slip_rate(0.0, 0.0) == 0.0


def drawbar_rig(drawbar, *, speed_kmh=10.0, friction=0.045, dt=5e-3):
    """Seed 003's rig: rim spun at a fixed rate, a drawbar load d Fz on the hub (off below 0.036 km/h), the hub
    mass integrated; STIREMOD on pavement so that the tire itself has grip to spare. Runs long enough for a
    slipping tire to stop (deceleration about 1.2 m/s^2 at d = 0.4) and returns the final rim slip."""
    load = 4000.0
    duration = 1.5 + 1.2 * speed_kmh / 3.6
    model = RimSlipTire(StiremodTire(WRANGLER, surface="sti_p185_70r13_paved", mode="load"), Bead(friction=friction))
    mass, v, x = load / 9.81, speed_kmh / 3.6, 0.0
    omega = v / WRANGLER.unloaded_radius
    result = None
    for _ in range(int(duration / dt)):
        result = model.step(WheelInputs(x=x, vx=v, omega=omega, load=load, inflation_pressure=200e3), dt)
        pull = drawbar * load if v > 0.01 else 0.0
        v = max(v + (result.state.Fx - pull) / mass * dt, 0.0)
        x += v * dt
    return result.rim_slip_rate, model.bead.capacity(200e3, load)


def test_threshold_effect_rim_slip_jumps_from_none_to_nearly_all():
    # seed 003: rim slip changes from about 0 % to about 100 % at a particular drawbar and friction
    low, cap = drawbar_rig(0.2)
    high, _ = drawbar_rig(0.4)
    threshold = cap / (4000.0 * (WRANGLER.unloaded_radius - 4000.0 / default_vertical_stiffness(WRANGLER)))
    assert 0.2 < threshold < 0.4
    assert low < 0.01 and high > 0.9


@pytest.mark.parametrize("speed_kmh", [5.0, 60.0])
def test_threshold_does_not_depend_on_speed(speed_kmh):
    assert drawbar_rig(0.2, speed_kmh=speed_kmh)[0] < 0.01
    assert drawbar_rig(0.4, speed_kmh=speed_kmh)[0] > 0.9


def driven_on_loam(*, friction=0.1, pressure=379e3, load=41e3, speed_kmh=10.0, slip=0.3, steps=20, dt=0.01):
    model = make_tire_model("terramechanics", TRUCK, LOAM, mode="load", bead=Bead(friction=friction))
    v = speed_kmh / 3.6
    omega = v / (TRUCK.unloaded_radius * (1 - slip))
    result = None
    for i in range(steps):
        result = model.step(WheelInputs(x=v * dt * i, vx=v, omega=omega, load=load, inflation_pressure=pressure), dt)
    return result


def test_slipping_bead_transmits_exactly_its_limit():
    r = driven_on_loam()
    assert r.rim_slip_rate > 0.05
    assert -r.state.My == pytest.approx(r.bead_torque_limit, rel=1e-6)


def test_rim_slip_trends_on_soil():
    # seed 003: less with higher rim friction and inflation pressure, more with higher load, none with speed;
    # here in partial slip (rim held at +30 % slip, speed held at 10 km/h, mu 0.1)
    base = driven_on_loam().rim_slip_rate
    assert driven_on_loam(friction=0.15).rim_slip_rate < base
    assert driven_on_loam(load=27e3).rim_slip_rate < base
    # documented miss (docs/models.md): the carcass held back by the bead runs braked (slip about -0.4), where
    # the loam's torque demand grows with p_inf about as fast as the bead capacity: a lower pressure slips LESS
    # (seed: more). Seed 003's own pressure cases (60 % drawbar, wheel stationary) hold in the dynamic run below
    low = driven_on_loam(pressure=276e3)
    assert low.rim_slip_rate < base - 0.02  # 0.472 against 0.500
    assert driven_on_loam(speed_kmh=40.0, steps=80, dt=0.0025).rim_slip_rate == pytest.approx(base, abs=0.02)
    assert driven_on_loam(friction=0.0).rim_slip_rate == 0.0  # ideal bead


def torque_to_pull(pull, hard):
    """Steady axle torque that makes the net ground force equal ``pull`` at 41 kN, 379 kPa."""
    if hard:
        return pull * (TRUCK.unloaded_radius - 41e3 / default_vertical_stiffness(TRUCK))  # no rolling loss
    soil = SteadyTire(TRUCK, LOAM)
    s = brentq(lambda s: soil.at_load(41e3, OperatingPoint(s, 0.0, 0.0, 379e3)).Fx - pull, -0.2, 0.1, xtol=1e-7)
    return soil.at_load(41e3, OperatingPoint(s, 0.0, 0.0, 379e3)).driving_torque


def test_more_likely_on_soil_than_on_a_hard_surface():
    # seed 003: rim slip occurs at lower drawbar on soil: the soil's motion resistance adds to the bead torque
    for pull in (0.0, 2e3, 4e3):
        assert torque_to_pull(pull, hard=False) > torque_to_pull(pull, hard=True) + 1e3


def test_bead_parameters_out_of_range_name_the_variable():
    with pytest.raises(ValueError, match=r"rim.friction = -0.1 1 is outside the allowed range \[0, 2\]"):
        Bead(friction=-0.1)
    with pytest.raises(ValueError, match=r"rim.seat_area = 20"):
        Bead(friction=0.2, seat_area=20.0)


# --- the common interface of every model (models.make_tire_model) -----------------------------------


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("bead", [Bead(), Bead(friction=0.05)], ids=["ideal", "rim-slip"])
def test_every_model_has_the_common_interface(name, bead):
    model = make_tire_model(name, WRANGLER, SAND, mode="load", bead=bead)
    w = WheelInputs(vx=4.0, vy=0.3, omega=4.0 / 0.33, load=8000.0, inflation_pressure=200e3)
    for i in range(20):
        w.x = 0.02 * i  # crosses terrain cells
        model.step(w, 5e-3)
    model.set_soil(SAND)
    saved = model.to_data()
    trial = model.step(w, 5e-3, commit=False)
    assert model.to_data() == saved  # a trial step changes neither state nor terrain
    first = model.step(w, 5e-3)
    assert first.state == trial.state
    again = make_tire_model(name, WRANGLER, SAND, mode="load", bead=bead)
    again.from_data(saved)
    assert again.step(w, 5e-3).state == first.state
    assert model.name == name and model.state is not None
    assert first.state.Fz == pytest.approx(8000.0)
    assert first.state.Fy < 0.0  # v_y > 0: every model pushes back against the side slip


def test_unknown_model_name_is_an_error():
    with pytest.raises(ValueError, match="model = 'magic'; allowed: 'terramechanics', 'stiremod', 'sand_mf'"):
        make_tire_model("magic", WRANGLER, SAND)


def seed003_rig_in_the_chain(drawbar, friction, pressure, load, *, duration=1.0, dt=5e-3):
    """Seed 003's soil rig with the terramechanics model of its tire on its loam: rim spun at 10 km/h, a drawbar
    d F_z on the hub (off below 0.036 km/h, the seed's sensor), the hub mass F_z / g integrated."""
    model = make_tire_model("terramechanics", TRUCK, LOAM, mode="load", bead=Bead(friction=friction))
    v, x, mass = 10.0 / 3.6, 0.0, load / 9.81
    omega = v / TRUCK.unloaded_radius
    result = None
    for _ in range(int(duration / dt)):
        result = model.step(WheelInputs(x=x, vx=v, omega=omega, load=load, inflation_pressure=pressure), dt)
        pull = drawbar * load if v > 0.01 else 0.0
        v = max(v + (result.state.Fx - pull) / mass * dt, 0.0)
        x += v * dt
    return result, v


@pytest.mark.parametrize("case", [3, 4, 5, 6, 7, 8, 9])
def test_seed003_cases_in_a_dynamic_drawbar_run_of_the_full_chain(case):
    # issue 15: 90 % at mu 0.3 gave no rim slip (the wheel spun on the soil); seed 003: large. A slipping bead
    # leaves the wheel virtually stationary (seed 003's sensor); without rim slip the tire spins on the soil.
    # Cases 5-6 are seed 003's pressure trend at 41 kN (482 kPa slips, 758 kPa not), 7-8 at 27 kN (276 slips,
    # 379 not)
    surface, drawbar, friction, pressure, load, slipped = SEED003_OBSERVATIONS[case]
    assert surface == "soil"
    slipped = (not slipped) if case in CHAIN_MISSES else slipped
    result, v = seed003_rig_in_the_chain(drawbar, friction, pressure, load)
    assert v < 0.05  # none of these drawbars can be held by this soil: the wheel stops either way
    if slipped:
        assert result.rim_slip_rate > 0.9
        assert -result.state.My == pytest.approx(result.bead_torque_limit, rel=1e-6)
    else:
        assert result.rim_slip_rate == 0.0 and -result.state.My < result.bead_torque_limit

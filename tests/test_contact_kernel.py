"""The compiled steady core (contact_kernel.c through native.py) against the Python reference it replaces.

The reference is the package's own Python path, kept as the fallback: ``SteadyTire(..., native=False)`` integrates
with numpy (``ContactModel.integrate_numpy``) and solves with the Python fixed point, secant and scipy's brentq.
Every float the ContactState carries must agree to 1e-9 relative (an absolute floor of 1e-9 of the point's force,
moment or length scale where a value crosses zero) over seeded random operating points in every regime.
"""

import dataclasses
import math
import os
import subprocess
import sys
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest

from offroad_tire import OperatingPoint, SteadyTire, load_soil, load_tire, native
from offroad_tire.batch import OUTPUTS, steady_batch

RTOL = 1e-9
# tire x soil pairs: Reece (seed 000) and Bekker soils, sand, loam, clay, snow, a small rigid-ish wheel
PAIRS = [("contitrac_suv_p265_70r17", "dry_sand_seed000"), ("contitrac_suv_p265_70r17", "yolo_loam_seed000"),
         ("goodyear_rhd_315_80r22_5", "wong_lean_clay_22"), ("tire_5_00_16", "wong_snow_us"),
         ("cmu_k10_smooth_wheel", "cmu_sand_fitted"), ("goodyear_wrangler_ht_235_75r15", "wong_sandy_loam_23")]
LENGTH_FIELDS = {"sinkage", "contact_length", "deflection", "rolling_radius", "rut_surface", "lateral_deflection",
                 "patch_centre_x", "section_flat_width"}
MOMENT_FIELDS = {"Mx", "My", "Mz", "bulldozing_Mx", "bulldozing_Mz", "driving_torque"}


def models(tire, soil):
    t, s = load_tire(tire), load_soil(soil)
    return SteadyTire(t, s), SteadyTire(t, s, native=False)


def assert_same(state, reference, context):
    R = reference.rolling_radius + reference.deflection
    force = max(abs(reference.Fz), abs(reference.Fx), abs(reference.Fy), 1.0)
    for field in dataclasses.fields(reference):
        a, b = getattr(state, field.name), getattr(reference, field.name)
        if isinstance(b, bool) or not isinstance(b, float):
            assert a == b, f"{field.name}: {a!r} != {b!r} at {context}"
            continue
        if field.name in LENGTH_FIELDS:
            floor = R
        elif field.name in MOMENT_FIELDS:
            floor = force * R
        elif field.name == "max_normal_stress":
            floor = force / R**2
        elif field.name in ("Fx", "Fy", "Fz", "gross_traction", "compaction_resistance", "lateral_shear_force",
                            "bulldozing_force"):
            floor = force
        else:  # angles, slips, exponent
            floor = 1.0
        assert abs(a - b) <= RTOL * max(abs(b), floor), \
            f"{field.name}: {a!r} != {b!r} (relative {abs(a - b) / max(abs(b), 1e-300):.2e}) at {context}"


def random_point(rng, regime):
    s = rng.uniform(-1.0, 1.0)
    alpha = rng.uniform(-0.5, 0.5)
    memory, lateral, inflation = 0.0, None, None
    if regime == "braking":
        s = rng.uniform(-0.99, -1e-3)
    elif regime == "locked":
        s = -1.0
    elif regime == "sideways":  # 90 deg, and a wheel sliding sideways at a given spin (large q)
        alpha = rng.choice([-1.0, 1.0]) * math.pi / 2 * rng.choice([1.0, 0.999])
        if rng.uniform() < 0.5:
            lateral = float(10.0 ** rng.uniform(0.0, 6.0) * rng.choice([-1.0, 1.0]))
    elif regime == "multipass":
        memory = rng.uniform(0.005, 0.15)
    elif regime == "flexible":
        inflation = rng.uniform(60e3, 150e3)
    elif regime == "straight":
        alpha = 0.0
    return OperatingPoint(s, alpha, memory, inflation, lateral_slip=lateral)


REGIMES = ["combined", "straight", "braking", "locked", "sideways", "multipass", "flexible"]


def test_the_compiled_core_is_loaded():
    # the README's install (which builds the FMU with a C compiler) gets the compiled path, not the fallback
    assert native.LIBRARY is not None, "contact_kernel.c did not compile or load (see the RuntimeWarning)"
    assert SteadyTire(load_tire("contitrac_suv_p265_70r17"), load_soil("dry_sand_seed000"))._native is not None


def fields_of(state):
    """Every field's value as the repr of a float (exact, -0.0 kept), and which are bools. (The Python path passes
    a numpy scalar slip angle through as it came; the state calls give Python floats of the same value.)"""
    return [(f.name, repr(float(getattr(state, f.name))), isinstance(getattr(state, f.name), bool))
            for f in dataclasses.fields(state)]


@pytest.mark.parametrize("tire, soil", PAIRS)
def test_the_state_calls_build_the_contact_state_python_builds_bit_for_bit(tire, soil):
    # load_solve.c's state calls write ContactState's fields in C (contact_fields, ContactModel._state, _airborne);
    # the same kernel outputs built into a ContactState by the Python (height_call / load_solve_call, then
    # ContactModel._state) must give the same fields bit for bit, the same types, and the same messages
    fast, _ = models(tire, soil)
    python_built = SteadyTire(fast.tire, fast.soil)
    python_built._state_ctx = None  # what SteadyTire does where ContactState's fields differ from STATE_FIELDS
    assert fast._state_ctx is not None, "ContactState's fields differ from native.STATE_FIELDS: update load_solve.c"
    R = fast.tire.unloaded_radius
    rng = np.random.default_rng(zlib.crc32(f'{tire} {soil} state'.encode()))
    for regime in REGIMES:
        for _ in range(8):
            point = random_point(rng, regime)
            hub = float(rng.choice([rng.uniform(0.5 * R, 1.05 * R), rng.uniform(0.6 * R, 0.95 * R),
                                    rng.uniform(-0.8 * R, 0.5 * R)]))
            hint = float(rng.uniform(100.0, 2e4)) if rng.uniform() < 0.3 else None
            load = float(10.0 ** rng.uniform(1.5, math.log10(3.0 * fast.tire.carcass_load)))
            guess = float(rng.uniform(0.005, 0.3)) if rng.uniform() < 0.5 else None
            for pose in (lambda m: m.at_height(hub, point, load_hint=hint), lambda m: m.at_load(load, point, guess=guess)):
                try:
                    expected = fields_of(pose(python_built))
                except ValueError as exc:
                    with pytest.raises(ValueError) as raised:
                        pose(fast)
                    assert str(raised.value) == str(exc)
                    continue
                assert fields_of(pose(fast)) == expected, (tire, soil, regime, hub, load, guess, point)


def test_a_point_with_negative_zeros_gets_its_own_state_after_its_positive_twin():
    # 0.0 == -0.0: the per-point input cache must not answer (-0.0, -0.0) with the inputs of (0.0, 0.0); the signs
    # reach the state (slip angle, the lateral force's zero) as in the Python construction
    fast, _ = models("contitrac_suv_p265_70r17", "yolo_loam_seed000")
    python_built = SteadyTire(fast.tire, fast.soil)
    python_built._state_ctx = None
    for s, alpha in ((0.0, 0.0), (-0.0, -0.0), (0.3, 0.0), (0.3, -0.0), (-0.0, 0.2)):
        point = OperatingPoint(s, alpha)
        for pose in (lambda m: m.at_height(0.35, point), lambda m: m.at_load(4000.0, point)):
            got, expected = fields_of(pose(fast)), fields_of(pose(python_built))
            assert got == expected, (s, alpha)
            assert math.copysign(1.0, pose(fast).slip_angle) == math.copysign(1.0, alpha)


@pytest.mark.parametrize("tire, soil", PAIRS)
@pytest.mark.parametrize("regime", REGIMES)
def test_at_height_agrees_with_the_reference(tire, soil, regime):
    fast, reference = models(tire, soil)
    R = fast.tire.unloaded_radius
    rng = np.random.default_rng(zlib.crc32(f'{tire} {soil} {regime}'.encode()))
    for _ in range(25):
        point = random_point(rng, regime)
        # from airborne (above R) through rigid and flexible sinkage to the hub past the axle (D25)
        hub = float(rng.choice([rng.uniform(0.5 * R, 1.05 * R), rng.uniform(-0.8 * R, 0.5 * R)]))
        if regime == "flexible":
            hub = rng.uniform(0.6 * R, 0.95 * R)
        assert_same(fast.at_height(hub, point), reference.at_height(hub, point), (tire, soil, hub, point))


@pytest.mark.parametrize("tire, soil", PAIRS)
@pytest.mark.parametrize("regime", REGIMES)
def test_at_load_agrees_with_the_reference(tire, soil, regime):
    fast, reference = models(tire, soil)
    rng = np.random.default_rng(zlib.crc32(f'{tire} {soil} {regime} load'.encode()))
    carried = 0
    for _ in range(6):
        point = random_point(rng, regime)
        # up to three carcass loads, at most 100 kN: a rigid wheel's carcass load (1 MN) only says it does not deflect
        load = float(10.0 ** rng.uniform(1.5, math.log10(min(3.0 * fast.tire.carcass_load, 1e5))))
        guess = float(rng.uniform(0.005, 0.3)) if rng.uniform() < 0.5 else None
        try:
            expected = reference.at_load(load, point, guess=guess)
        except ValueError as exc:  # a load it cannot carry: the same message from the compiled path
            with pytest.raises(ValueError, match="cannot be carried|outside the allowed range") as raised:
                fast.at_load(load, point, guess=guess)
            assert str(raised.value) == str(exc)
            continue
        carried += 1
        assert_same(fast.at_load(load, point, guess=guess), expected, (tire, soil, load, guess, point))
    assert carried >= 1


def test_a_load_it_cannot_carry_is_named_as_by_the_reference():
    fast, reference = models("cmu_k10_smooth_wheel", "wong_snow_us")
    with pytest.raises(ValueError) as expected:
        reference.at_load(5e5, OperatingPoint(0.3))
    with pytest.raises(ValueError) as got:
        fast.at_load(5e5, OperatingPoint(0.3))
    assert str(got.value) == str(expected.value) and "cannot be carried" in str(got.value)


@pytest.mark.parametrize("pose", ["hub_height", "load"])
def test_the_batch_gives_the_single_point_numbers_and_messages(pose):
    fast, reference = models("contitrac_suv_p265_70r17", "yolo_loam_seed000")
    values = {"hub_height": np.array([0.2, 0.33, 0.45, -0.1]), "load": np.array([0.0, 3000.0, 9000.0, 2e6])}[pose]
    inputs = dict(slip_ratio=np.array([-1.0, -0.3, 0.0, 0.4, 1.0])[:, None],
                  slip_angle=np.array([0.0, 0.3, math.pi / 2, 2.0]), passes=np.array([1, 3])[:, None, None])
    out = steady_batch(fast, **{pose: values[:, None, None, None]}, **inputs)
    at = fast.at_load if pose == "load" else fast.at_height
    ref_at = reference.at_load if pose == "load" else reference.at_height
    grid = np.broadcast_arrays(values[:, None, None, None], inputs["slip_ratio"], inputs["slip_angle"],
                               inputs["passes"])
    assert (out["error"] != "").any() and (out["error"] == "").any()  # both kinds of point are in the grid
    for index in np.ndindex(grid[0].shape):
        x, s, alpha, passes = (float(g[index]) for g in grid)
        states, ref_states, error = [], [], ""
        try:
            for p in range(int(passes)):
                memory = max((c.sinkage for c in states), default=0.0)
                states.append(at(x, OperatingPoint(s, alpha, memory)))
                ref_memory = max((c.sinkage for c in ref_states), default=0.0)
                ref_states.append(ref_at(x, OperatingPoint(s, alpha, ref_memory)))
        except ValueError as exc:
            error = f"pass {p + 1}: {exc}" if p else str(exc)
        assert out["error"][index] == error
        if error:
            assert all(np.isnan(out[name][index]) for name in OUTPUTS)
            continue
        assert_same(states[-1], ref_states[-1], (pose, x, s, alpha, passes))
        for name in OUTPUTS:  # the batch is the compiled single-point API, bit for bit
            single = getattr(states[-1], name, None)
            if name == "drawbar_pull_ratio":
                single = states[-1].Fx / states[-1].Fz if states[-1].Fz > 0.0 else math.nan
            elif name == "lateral_force_ratio":
                single = states[-1].Fy / states[-1].Fz if states[-1].Fz > 0.0 else math.nan
            assert out[name][index] == float(single) or (math.isnan(single) and math.isnan(out[name][index])), name


def test_the_fmu_ships_the_compiled_core_and_never_compiles(fmu_path, tmp_path):
    # built for the packaged source by build_fmu.py; the FMU loads it from its (new every run) extraction folder
    with zipfile.ZipFile(fmu_path) as fmu:
        assert f"resources/offroad_tire/{native.library_name()}" in fmu.namelist()
    script = (f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
              "from fmu_driver import Instance\n"
              f"inst = Instance({str(fmu_path)!r}).initialise()\n"
              "inst.set(wheel__z=0.352, wheel__vx=2.0, wheel__omega=6.0)\nfor _ in range(5): inst.step(1e-3)\n"
              "print(inst.get('Fz')); inst.close()\n")
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path / "cache"))
    run = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert float(run.stdout.split()[-1]) > 0.0
    assert not (tmp_path / "cache").exists()  # no first-use compile: the shipped build was loaded
    assert "numpy integral" not in run.stderr


# The load solve (load_solve.c: the secant on log Fz against log depth, on the coarse rule and then the full one)
# against the solve it replaced, the secant on z and the bracket with Brent's method (still the fallback): the same
# root to that solve's own tolerance. It stops at the first full-rule depth with |Fz - load| <= 1e-6 load, so the
# outputs may differ by about 1e-6 relative; the new solve must balance the load as well.
SOLVE_RTOL = 2e-6


@pytest.mark.parametrize("tire, soil", PAIRS)
def test_the_two_level_solve_carries_the_load_itself_in_two_or_three_full_evaluations_where_rigid(tire, soil):
    # what the batch by load costs is the full-rule evaluations of load_solve.c's second phase (a coarse one is a
    # quarter of one): counted on the reference, which runs the same sequence; the solve must not give up to the
    # bracketed fallback (which gives right answers too, at four times the cost, so no other test would notice)
    _, reference = models(tire, soil)
    counts = {"coarse": 0, "full": 0, "negative": 0}
    for model, name in ((reference._coarse, "coarse"), (reference, "full")):
        def counted(*args, _solve=model.solve_height, _name=name, **kwargs):
            counts[_name] += 1
            state = _solve(*args, **kwargs)
            counts["negative"] += state.Fz <= 0.0
            return state
        model.solve_height = counted
    rng = np.random.default_rng(zlib.crc32(f'{tire} {soil} count'.encode()))
    R, surface = reference.tire.unloaded_radius, 0.0
    full, solved, tried = [], 0, 0
    for regime in ("combined", "straight", "braking", "flexible"):
        for _ in range(4):
            point = random_point(rng, regime)
            # the load the wheel carries at a sinkage of 10 to 40 % of its radius (a rigid wheel's carcass load, 1 MN,
            # says nothing of the loads it meets)
            load = reference.at_height(R * (1.0 - rng.uniform(0.1, 0.4)), point).Fz
            if not load > 0.0:  # a wheel that lifts at that height carries nothing (load 0 is solved by a pose)
                continue
            tried += 1
            counts.update(coarse=0, full=0, negative=0)
            state = reference._power_secant(point, load, surface, surface + 4.0 * R, None)
            if state is None:
                # it gives up only where it met a force that is not positive (a small wheel shallow in snow: the
                # shear's pull makes Fz negative near the surface); the bracketed solve takes those
                assert counts["negative"] > 0, (counts, load, point)
                continue
            solved += 1
            assert abs(state.Fz - load) <= 1e-6 * max(load, 1.0)  # the tolerance, absolute below 1 N
            assert counts["coarse"] <= 8, (counts, load, point)
            # a deflected carcass puts a kink (the flat's edge) inside the Gauss regions and another in Fz(z) (the
            # deflection's bound): the coarse rule's root is further off there, and the full rule's secant slower
            assert counts["full"] <= 3 or state.deflection > 0.0, (counts, load, point)
            full.append(counts["full"])
    assert tried >= 8 and solved >= tried - 2, f"the two-level solve gave up on {tried - solved} of {tried} points"
    assert np.mean(full) <= 3.5, full  # rigid points 2-3, deflected ones 3-5 (one 8 on clay)


@pytest.mark.parametrize("tire, soil", PAIRS)
@pytest.mark.parametrize("regime", REGIMES + ["deep"])
def test_the_load_solve_finds_the_root_of_the_bracketed_solve(tire, soil, regime):
    fast, bracketed = models(tire, soil)
    bracketed._power_secant = lambda *args: None  # the previous sequence: secant on z from a guess, brentq
    rng = np.random.default_rng(zlib.crc32(f'{tire} {soil} {regime} solve'.encode()))
    top = 3.0 * fast.tire.carcass_load
    carried = 0
    for _ in range(6):
        point = random_point(rng, "combined" if regime == "deep" else regime)
        # "deep": one to three times the carcass load, which sinks soft soils past the axle (D25)
        load = float(rng.uniform(1.0, 3.0) * top if regime == "deep" else 10.0 ** rng.uniform(1.5, math.log10(top)))
        guess = float(rng.uniform(0.005, 0.3)) if rng.uniform() < 0.5 else None
        try:
            expected = bracketed.at_load(load, point, guess=guess)
        except ValueError as exc:
            with pytest.raises(ValueError) as raised:
                fast.at_load(load, point, guess=guess)
            assert str(raised.value) == str(exc)
            continue
        carried += 1
        state = fast.at_load(load, point, guess=guess)
        assert abs(state.Fz - load) <= 1e-6 * load, (tire, soil, load, point)  # the load balance both solves end at
        R = expected.rolling_radius + expected.deflection
        force = max(abs(expected.Fz), abs(expected.Fx), abs(expected.Fy), 1.0)
        for name, floor in (("Fx", force), ("Fy", force), ("Fz", force), ("Mx", force * R), ("My", force * R),
                            ("Mz", force * R), ("sinkage", R), ("deflection", R), ("entry_angle", 1.0)):
            a, b = getattr(state, name), getattr(expected, name)
            assert abs(a - b) <= SOLVE_RTOL * max(abs(b), floor), (name, a, b, tire, soil, load, guess, point)
    assert carried >= 1 or regime == "deep"

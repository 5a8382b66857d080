"""The compiled deflection step (carcass_step.c) against the Python it replaces, bit for bit.

transient.py steps the two deflection states (carcass.py) in C where the compiled core loads, and keeps the Python
(``TransientTire._deflection_forces`` with ``_longitudinal``, ``_lateral`` and carcass.py's functions) as the
reference and the fallback. The C does the same operations in the same order, so every output must be the same
double: 0.0 and -0.0 differ here, and no tolerance is allowed.
"""

import math
import random
import struct
from types import SimpleNamespace

import pytest

from offroad_tire import load_soil, load_tire, native
from offroad_tire.models import make_tire_model
from offroad_tire.transient import TransientState, WheelInputs

pytestmark = pytest.mark.skipif(native.LIBRARY is None, reason="no compiled core on this machine")

PAIRS = [("contitrac_suv_p265_70r17", "dry_sand_seed000"), ("goodyear_rhd_315_80r22_5", "wong_lean_clay_22"),
         ("tire_5_00_16", "wong_snow_us"), ("cmu_k10_smooth_wheel", "cmu_sand_fitted")]


def bits(values) -> tuple:
    return tuple(struct.pack("d", float(v)) for v in values)


def pair(tire, soil, mode="kinematic"):
    """(compiled, Python) models of one tire on one soil."""
    compiled = make_tire_model("terramechanics", load_tire(tire), load_soil(soil), mode=mode)
    python = make_tire_model("terramechanics", load_tire(tire), load_soil(soil), mode=mode)
    python._carcass_io = None  # the reference path
    assert compiled._carcass_io is not None and compiled.deflection_state
    return compiled, python


def some(rng, scale):
    """A value of either sign spread over decades, or one of the edge values."""
    return rng.choice([0.0, -0.0, 1e-7, -1e-7, 1e-4, -1e-4, scale * 10 ** rng.uniform(-6, 0) * rng.choice([-1, 1])])


def random_state(rng):
    st = TransientState()
    st.carcass_force, st.lateral_force = some(rng, 5e3), some(rng, 5e3)
    st.carcass_lever = rng.choice([0.0, -0.0, rng.uniform(0.0, 0.8), rng.uniform(-0.2, 2.0)])
    st.bulldozing_force, st.bulldozing_Mz = some(rng, 500.0), some(rng, 50.0)
    return st


@pytest.mark.parametrize("tire,soil", PAIRS)
def test_deflection_forces_bit_identical_to_python_over_fuzzed_arguments(tire, soil):
    """Every regime the two states meet: rolling, creeping under v_N, at rest (the standstill damping), locked,
    sliding sideways, reversing, unloaded (Fz <= 0), the first step, a zero-length step."""
    compiled, _ = pair(tire, soil)
    rng = random.Random(f"{tire}/{soil}")
    io, call, ctx = compiled._carcass_io, compiled._carcass_call, compiled._carcass_ctx
    pack = struct.Struct(f"{native.CARCASS_INPUTS}d").pack_into
    unpack = struct.Struct(f"{native.CARCASS_OUTPUTS}d").unpack_from
    for _ in range(3000):
        st = random_state(rng)
        contact = SimpleNamespace(Fz=rng.choice([0.0, -10.0, rng.uniform(0.0, 2e4), 1e-3]),
                                  contact_length=rng.choice([0.0, rng.uniform(0.0, 0.5)]), Fx=some(rng, 5e3),
                                  My=some(rng, 2e3), rolling_radius=rng.uniform(0.2, 0.5), Mz=some(rng, 100.0))
        direction = rng.choice([1, -1])
        v_x, v_y, roll_x = some(rng, 10.0), some(rng, 3.0), some(rng, 10.0)
        kinematic, kinematic_y, slip, q_kin = some(rng, 5e3), some(rng, 5e3), some(rng, 1.0), some(rng, 2.0)
        Mx_contact, Fy_contact, bull_mz = some(rng, 500.0), some(rng, 5e3), some(rng, 50.0)
        dt, first = rng.choice([0.0, 1e-3, 1e-2, 1e-5]), rng.random() < 0.2
        args = (kinematic, kinematic_y, direction, slip, q_kin, v_x, v_y, roll_x, dt, first, Mx_contact, Fy_contact,
                bull_mz)
        # carcass_step.c's input order (its enum): the order transient.py packs
        pack(io, 0, st.carcass_force, st.lateral_force, st.carcass_lever, kinematic, kinematic_y,
             st.bulldozing_force, direction, slip, q_kin, v_x, v_y, roll_x, math.hypot(v_x, v_y), dt, first,
             contact.Fz, contact.contact_length, contact.Fx, contact.My, contact.rolling_radius, Mx_contact,
             Fy_contact, contact.Mz, bull_mz, st.bulldozing_Mz)
        assert call(ctx, io) == 0
        got = unpack(io, native.CARCASS_INPUTS * 8)
        reference_state = st.copy()
        Fx, Fy, Mx, My, Mz, moving = compiled._deflection_forces(reference_state, contact, *args)
        expected = (reference_state.carcass_force, reference_state.lateral_force, reference_state.carcass_lever,
                    Fx, My, Fy, Mx, Mz, moving)
        assert bits(got) == bits(expected), (args, got, expected)


def histories(rng, steps=400):
    """Random but physical input histories: speed changes, braking, locking, stops, reversing, steering."""
    for kind in ("brake_stop_reverse", "steer", "creep"):
        w = WheelInputs(z=0.352, inflation_pressure=241e3)
        for i in range(steps):
            t = i * 1e-3
            if kind == "brake_stop_reverse":
                w.vx = 2.0 * math.cos(2.0 * t) + rng.uniform(-0.01, 0.01)
                w.omega = w.vx / 0.37 * (1.0 - min(1.0, 3 * t) if t < 0.5 else 1.0) * 0.9
            elif kind == "steer":
                w.vx, w.vy, w.yaw = 3.0, 0.6 * math.sin(8 * t), 0.2 * math.sin(3 * t)
                w.omega = 3.0 / 0.37 * (1.0 + 0.2 * math.sin(5 * t))
            else:
                w.vx, w.vy = rng.choice([0.0, 1e-5, -1e-5, 3e-4]), rng.choice([0.0, 2e-5])
                w.omega = rng.choice([0.0, 1e-6, -1e-4, 1e-3])
            w.x += w.vx * 1e-3
            w.y += w.vy * 1e-3
            w.z = 0.352 + 0.003 * math.sin(7 * t)
            w.load = 4000.0 + 1000.0 * math.sin(4 * t)
            yield kind, i, w


@pytest.mark.parametrize("mode", ["kinematic", "load"])
@pytest.mark.parametrize("tire,soil", PAIRS[:2])
def test_steps_with_the_compiled_deflection_equal_the_python_steps(tire, soil, mode):
    """Whole steps through TransientTire.step: the packing in transient.py, the second solve at the kinematic slip,
    the state kept between steps, every ContactState field and the result, bit for bit."""
    rng = random.Random(f"{tire}/{soil}/{mode}")
    compiled = python = None
    for kind, i, w in histories(rng):
        if i == 0:
            compiled, python = pair(tire, soil, mode)
        a, b = compiled.step(w, 1e-3), python.step(w, 1e-3)
        got = bits(list(vars(a.state).values()) + [a.slip_ratio, a.slip_angle, a.rut_depth])
        expected = bits(list(vars(b.state).values()) + [b.slip_ratio, b.slip_angle, b.rut_depth])
        assert got == expected, (kind, i)
        assert vars(compiled.state) == vars(python.state), (kind, i)

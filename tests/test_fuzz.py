"""Property-based driving of the FMU with random but physically possible inputs over the documented ranges.

Whatever the integrator of a host produces (speeds through zero and reversing, any slip and slip angle, the
wheel lifted or pushed deep, the soil switched mid-run, steps from 1e-9 s to 20 ms), every doStep returns OK or
Discard (never Error or Fatal), no exception escapes, every output is finite, and the forces stay inside the
Mohr-Coulomb bound stated in `_force_bound`.
"""

import math

from fmpy.fmi2 import fmi2Discard, fmi2OK
from fmu_driver import Instance
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from offroad_tire import load_soil

R = 0.4
SOILS = [load_soil(name) for name in ("dry_sand_seed000", "yolo_loam_seed000", "wong_lete_sand", "wong_heavy_clay_25", "wong_snow_us")]
OUTPUTS = ["Fx", "Fy", "Fz", "Mx", "My", "Mz", "sinkage", "slip_ratio", "slip_angle", "entry_angle", "exit_angle",
           "contact_length", "tire_deflection", "rolling_radius", "rut_depth", "compaction_resistance",
           "bulldozing_force", "lateral_shear_force", "gross_traction"]


def _soil_inputs(soil):
    return {"soil__n": soil.n, "soil__k_c": soil.k_c, "soil__k_phi": soil.k_phi, "soil__k_c_reece": soil.k_c_reece,
            "soil__k_phi_reece": soil.k_phi_reece, "soil__cohesion": soil.cohesion,
            "soil__friction_angle": soil.friction_angle, "soil__K_x": soil.K_x, "soil__K_y": soil.K_y,
            "soil__unit_weight": soil.unit_weight, "soil__reece": soil.pressure_sinkage == "reece"}


def _force_bound(out, soil, width):
    """Largest horizontal force the soil can put on the wheel.

    Mohr-Coulomb: shear stress <= c + sigma tan(phi). The normal-stress resultant is at most Fz / cos(theta_f)
    (no element of the contact is steeper than the entry angle), and its horizontal part (compaction
    resistance) at most the same; over the wetted area A = contact length x width. Lateral bulldozing is a
    separate passive earth pressure on the sidewall and is added as reported.
    """
    normal = out["Fz"] / max(math.cos(min(abs(out["entry_angle"]), 1.5)), 0.07)
    area = out["contact_length"] * width
    return normal * (1.0 + math.tan(soil.friction_angle)) + soil.cohesion * area + abs(out["bulldozing_force"]) + 1.0


step = st.fixed_dictionaries({
    "dt": st.floats(-9.0, math.log10(0.02)).map(lambda e: 10.0 ** e),
    "speed": st.floats(-15.0, 15.0),
    "slip": st.floats(-1.0, 1.0),
    "alpha": st.floats(-math.pi / 2, math.pi / 2),
    "height": st.floats(0.06, 0.6),          # pushed 34 cm deep .. lifted 20 cm clear
    "yaw": st.floats(-math.pi, math.pi),
    "soil": st.sampled_from(range(len(SOILS))),
    "pressure": st.floats(60e3, 400e3),
    "load": st.floats(0.0, 20e3),
})


@settings(max_examples=60, deadline=None, phases=(Phase.explicit, Phase.reuse, Phase.generate, Phase.shrink), suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(steps=st.lists(step, min_size=3, max_size=25), mode=st.sampled_from(["kinematic", "load"]))
def test_random_inputs_never_break_the_fmu(fmu_path, steps, mode):
    inst = Instance(fmu_path, name="fuzz", parameters={"contact_mode": mode}).initialise()
    try:
        _drive(inst, steps)
    finally:
        inst.close()


def _drive(inst, steps):
    width = inst.get("tire.width")
    x = y = 0.0
    for s in steps:
        heading = s["speed"] * math.cos(s["alpha"])
        lateral = abs(s["speed"]) * math.sin(s["alpha"])
        vx = heading * math.cos(s["yaw"]) - lateral * math.sin(s["yaw"])
        vy = heading * math.sin(s["yaw"]) + lateral * math.cos(s["yaw"])
        # Wong slip in the direction of travel: omega R = V/(1-s) driving, V(1+s) braking
        travel = abs(heading)
        spin = travel / max(1.0 - s["slip"], 1e-3) if s["slip"] >= 0 else travel * (1.0 + s["slip"])
        omega = math.copysign(min(spin, 200.0), heading if heading else 1.0) / R
        x += vx * s["dt"]
        y += vy * s["dt"]
        soil = SOILS[s["soil"]]
        inst.set(wheel__x=x, wheel__y=y, wheel__z=s["height"], wheel__vx=vx, wheel__vy=vy, wheel__yaw=s["yaw"],
                 wheel__omega=omega, wheel__Fz=s["load"], tire__pressure=s["pressure"], **_soil_inputs(soil))
        status = inst.step(s["dt"])
        assert status in (fmi2OK, fmi2Discard), inst.messages[-3:]
        out = dict(zip(OUTPUTS, inst.get(*OUTPUTS)))
        assert all(math.isfinite(v) for v in out.values()), out
        if status == fmi2OK:
            # the soil pushes; only cohesive shear along the rim can pull, by at most c A (plus integral round-off)
            adhesion = soil.cohesion * out["contact_length"] * width
            assert out["Fz"] >= -adhesion - 1e-6
            bound = _force_bound(out, soil, width)
            assert abs(out["Fx"]) <= bound and abs(out["Fy"]) <= bound, (out, bound)

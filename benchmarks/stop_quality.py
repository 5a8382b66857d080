"""Quality of a hard stop with the 4x4 straight-braking host: lock-ups, Fx sign changes and chatter at rest.

Issue 14's acceptance: at most one lock-up per wheel per stop, no sign change of Fx at rest, no chatter. Measured
per run, the worst wheel:
  lockups   times a wheel goes from turning to locked (omega == 0) from brake start to the end of the hold
  flips     sign changes of Fx (|Fx| above 1 % of the wheel's load on either side) in the hold after the stop
  at_rest   the same, counted only over the samples at rest (|u| below STOP_SPEED): the rock-back excluded
  rms_dFx   RMS of dFx/dt (N/s) over the hold after the stop
  rollback  largest backward travel after the stop (mm), and the largest backward speed on the way (mm/s)
and the host's braking distance (m). The stop is the first time the forward speed falls below the host's
STOP_SPEED after brake start; the hold is the second after it (--hold).

    .venv/bin/python benchmarks/stop_quality.py --tire-dynamics deflection
    .venv/bin/python benchmarks/stop_quality.py --tire-dynamics fade --torque 2000 --dt 0.01
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from example_hosts import manoeuvres
from example_hosts.fmu import ModelDescription, ensure_fmu
from example_hosts.vehicle import WHEELS, Vehicle, load_vehicle


def run(m: manoeuvres.Manoeuvre, desc: ModelDescription, tire_dynamics: str) -> manoeuvres.Result:
    params = load_vehicle(m.vehicle)
    veh = Vehicle(params, desc, soil=m.soil, dt=m.dt, speed=m.speed,
                  model_parameters={**desc.model_parameters(m.model), "tire_dynamics": tire_dynamics})
    try:
        return manoeuvres._simulate(m, veh, None, 0.0)
    finally:
        veh.close()


def quality(result: manoeuvres.Result) -> dict:
    h, s = result.history, result.summary
    t_brake, hold = s["brake_start"], result.config["hold"]
    # the first standstill: forward speed below STOP_SPEED, also when it crosses zero within one step (at 10 ms
    # the host's own criterion, |u| < STOP_SPEED, may only hold after the rebound)
    braking = h["t"] >= t_brake
    first = int(np.argmax(braking & (h["u"] < manoeuvres.STOP_SPEED)))
    stop = h["t"][first]
    rest = (h["t"] > stop) & (h["t"] <= stop + hold)
    lockups, flips, at_rest, rms = [], [], [], []
    still = np.abs(h["u"][rest]) < manoeuvres.STOP_SPEED
    for w in WHEELS:
        locked = h[f"omega_{w}"][braking] == 0.0
        lockups.append(int(np.count_nonzero(locked[1:] & ~locked[:-1]) + int(locked[0])))
        fx = h[f"Fx_{w}"][rest]
        band = 0.01 * float(np.mean(h[f"Fz_{w}"][rest]))
        sign = np.sign(fx[np.abs(fx) > band])
        flips.append(int(np.count_nonzero(sign[1:] != sign[:-1])))
        sign = np.sign(fx[(np.abs(fx) > band) & still])
        at_rest.append(int(np.count_nonzero(sign[1:] != sign[:-1])))
        rms.append(float(np.sqrt(np.mean((np.diff(fx) / np.diff(h["t"][rest])) ** 2))) if fx.size > 1 else 0.0)
    path = h["path_s"][rest]
    stop_s = h["path_s"][first]
    return {"lockups": max(lockups), "lockups_per_wheel": lockups, "flips": max(flips), "flips_at_rest": max(at_rest),
            "rms_dFx": max(rms),
            "rollback_mm": float(max(0.0, stop_s - path.min()) * 1e3) if path.size else 0.0,
            "backspeed_mm_s": float(max(0.0, -h["u"][rest].min()) * 1e3) if path.size else 0.0,
            "braking_distance": s["braking_distance"], "hold": hold}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tire-dynamics", default="deflection", choices=("fade", "deflection"))
    p.add_argument("--torque", type=float, nargs="*", default=[2000.0, 6000.0], help="brake torque per wheel, N m")
    p.add_argument("--dt", type=float, nargs="*", default=[1e-3, 1e-2], help="communication steps, s")
    p.add_argument("--soil", default="dry_sand_seed000")
    p.add_argument("--hold", type=float, default=1.0, help="time kept after the stop, s")
    p.add_argument("--fmu", default=None, help="the FMU to drive (default: dist/OffroadTire.fmu)")
    args = p.parse_args(argv)
    desc = ModelDescription(ensure_fmu(args.fmu))
    try:
        print(f"tire_dynamics={args.tire_dynamics} soil={args.soil} hold={args.hold} s")
        print(f"{'torque':>7} {'dt':>6} {'lockups':>8} {'per wheel':>14} {'flips':>6} {'at rest':>8} "
              f"{'rms dFx/dt':>11} {'rollback':>9} {'back speed':>11} {'distance':>9}")
        for torque in args.torque:
            for dt in args.dt:
                m = replace(manoeuvres.Manoeuvre(soil=args.soil, torque=torque, dt=dt), hold=args.hold)
                r = run(m, desc, args.tire_dynamics)
                if not r.summary["stopped"]:
                    print(f"{torque:7.0f} {dt * 1e3:4.2f}ms  not stopped")
                    continue
                q = quality(r)
                print(f"{torque:7.0f} {dt * 1e3:4.2f}ms {q['lockups']:8d} {str(q['lockups_per_wheel']):>14} "
                      f"{q['flips']:6d} {q['flips_at_rest']:8d} {q['rms_dFx']:9.0f}N/s {q['rollback_mm']:7.2f}mm "
                      f"{q['backspeed_mm_s']:6.0f}mm/s {q['braking_distance']:8.3f}m")
    finally:
        desc.cleanup()


if __name__ == "__main__":
    main()

"""Straight-line braking on soft soil (seed 001 section 3.5): braking distance, stopping time and time histories.

    python -m example_hosts.straight_braking --soil dry_sand_seed000 --torque 800 --out out/straight
"""

from __future__ import annotations

import argparse
from pathlib import Path

from . import manoeuvres
from .cli import add_common, bounded, check_soil, check_vehicle, guarded, write_json
from .fmu import ensure_fmu
from .plots import manoeuvre_figure

DESCRIPTION = {"straight": "Straight-line braking on soft soil from cruise speed with four FMU tires (seed 001 3.5).",
               "curve": "Curve braking on a circle under a path controller with four FMU tires (seed 001 3.5)."}


def parser(kind: str = "straight", prog: str | None = None) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog or f"python -m example_hosts.{kind}_braking", description=DESCRIPTION[kind])
    p.add_argument("--torque", type=bounded(0.0, 10000.0, "N m"), default=800.0,
                   help="brake torque per wheel after the ramp, N m, 0-10000 (default: %(default)s)")
    p.add_argument("--settle", type=bounded(0.2, 60.0, "s"), default=1.0 if kind == "straight" else 4.0,
                   help="time at cruise speed before braking, s (default: %(default)s)")
    if kind == "curve":
        p.add_argument("--radius", type=bounded(3.0, 1000.0, "m"), default=10.0,
                       help="path radius (left turn), m (default: %(default)s, seed 001)")
    add_common(p, f"out/{kind}")
    return p


def manoeuvre(kind: str, args, p: argparse.ArgumentParser) -> manoeuvres.Manoeuvre:
    """The run the parsed options ask for, the FMU, soil and vehicle checked (also used by ``offroad-tire brake``)."""
    fmu = ensure_fmu(args.fmu)
    soil = check_soil(p, fmu, args.soil)
    check_vehicle(p, args.vehicle)
    return manoeuvres.Manoeuvre(kind=kind, soil=soil, torque=args.torque, ramp=args.ramp, speed=args.speed / 3.6,
                                dt=args.dt, settle=args.settle, t_max=args.t_max, model=args.model, fmu=str(fmu),
                                **({"radius": args.radius} if kind == "curve" else {}),
                                **({"vehicle": args.vehicle} if args.vehicle else {}))


def run_cli(kind: str, argv=None, prog: str | None = None) -> manoeuvres.Result:
    p = parser(kind, prog)
    args = p.parse_args(argv)
    m = manoeuvre(kind, args, p)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = manoeuvres.run(m)
    manoeuvres.write_csv(result, out / f"{kind}_braking.csv")
    write_json(out / f"{kind}_braking_summary.json", {"config": result.config, "summary": result.summary})
    manoeuvre_figure(result, out / f"{kind}_braking.png")
    s = result.summary
    if s["stopped"]:
        print(f"{kind} braking on {args.soil}, {args.torque:.0f} N m per wheel: braking distance "
              f"{s['braking_distance']:.3f} m, stopping time {s['stopping_time']:.3f} s "
              f"(from {s['speed_at_brake'] * 3.6:.2f} km/h)")
    else:
        print(f"{kind} braking on {args.soil}: not stopped after {args.t_max:.0f} s")
    if s["stopped"] and s["lateral_speed_at_end"] > manoeuvres.STOP_SPEED:
        print(f"WARNING: {result.config['hold']:.1f} s after stopping the vehicle still slides sideways at "
              f"{s['lateral_speed_at_end'] * 100:.1f} cm/s with the wheels braked (docs/hosts.md 'FMU findings')")
    if kind == "curve":
        print(f"path deviation: {s['path_deviation_at_brake'] * 100:.1f} cm at brake start, max "
              f"{s['max_path_deviation'] * 100:.1f} cm while braking")
    simulated = s["steps"] * m.dt
    print(f"wrote {out}/{kind}_braking.csv, .png, _summary.json  ({s['wall_time']:.1f} s wall for {simulated:.1f} s "
          f"simulated on four FMUs at {m.dt * 1e3:g} ms: {simulated / max(s['wall_time'], 1e-9):.1f} x real time)")
    return result


@guarded
def main(argv=None):
    run_cli("straight", argv)


if __name__ == "__main__":
    main()

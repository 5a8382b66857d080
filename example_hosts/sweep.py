"""Braking distance vs brake torque for a manoeuvre on several soils (seed 001 Fig. 8), one run per point.

    python -m example_hosts.sweep --manoeuvre straight --soils dry_sand_seed000,yolo_loam_seed000 \
        --out out/sweep_straight --figure docs/figures/braking_sweep_straight.png

Runs go to ``--jobs`` worker processes (each loads the FMU once). Writes braking_sweep_<manoeuvre>.csv, .json
and .png to the output folder (and the PNG to ``--figure`` if given).
"""

from __future__ import annotations

import argparse
import atexit
import csv
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np

from . import manoeuvres
from .cli import Progress, add_common, check_soil, check_vehicle, guarded, write_json
from .fmu import ModelDescription, ensure_fmu
from .plots import sweep_figure

_DESC: ModelDescription | None = None
FIELDS = ["soil", "torque", "braking_distance", "stopping_time", "speed_at_brake", "locked_time_fraction", "peak_deceleration", "max_sinkage", "max_path_deviation", "wall_time"]


def _init(fmu: str) -> None:
    global _DESC
    _DESC = ModelDescription(Path(fmu))
    atexit.register(_DESC.cleanup)


def _one(config: dict) -> dict:
    r = manoeuvres.run(manoeuvres.Manoeuvre(**config), desc=_DESC)
    s = r.summary
    return {"soil": config["soil"], "torque": config["torque"], "braking_distance": s["braking_distance"],
            "stopping_time": s["stopping_time"], "speed_at_brake": s["speed_at_brake"],
            "locked_time_fraction": s["locked_time_fraction"],
            "peak_deceleration": s["peak_deceleration"], "max_sinkage": s["max_sinkage"],
            "max_path_deviation": s.get("max_path_deviation", float("nan")), "wall_time": s["wall_time"]}


def torques(text: str) -> list[float]:
    try:
        if ":" in text:
            a, b, step = (float(v) for v in text.split(":"))
            values = list(np.arange(a, b + 0.5 * step, step)) if step > 0 else []
        else:
            values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is neither 'start:stop:step' nor a comma list") from None
    if not values or len(values) > 200 or any(not 0.0 <= v <= 10000.0 for v in values):
        raise argparse.ArgumentTypeError(f"{text}: 1-200 torques in the allowed range [0, 10000] N m")
    return values


def run_sweep(configs: list[dict], fmu: Path, jobs: int) -> list[dict]:
    """All runs, in worker processes. A worker that dies (the FMU's rare heap error at fmi2FreeInstance,
    docs/fmu.md Known limits) is reported and its unfinished runs are repeated once in a fresh pool."""
    progress = Progress(len(configs), "sweep")
    done: dict[int, dict] = {}
    for attempt in (1, 2):
        todo = [i for i in range(len(configs)) if i not in done]
        if not todo:
            break
        try:
            with ProcessPoolExecutor(max_workers=jobs, initializer=_init, initargs=(str(fmu),)) as pool:
                futures = {pool.submit(_one, configs[i]): i for i in todo}
                for future in as_completed(futures):
                    row = done[futures[future]] = future.result()
                    progress.update(f"{row['soil']} {row['torque']:.0f} N m: {row['braking_distance']:.3f} m")
        except BrokenProcessPool:
            print(f"WARNING: a worker process died (attempt {attempt}); "
                  f"{len(configs) - len(done)} runs left to repeat", file=sys.stderr, flush=True)
    if len(done) < len(configs):
        raise SystemExit("error: sweep incomplete: worker processes died twice")
    return [done[i] for i in range(len(configs))]


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m example_hosts.sweep",
                                description="Braking distance vs brake torque (seed 001 Fig. 8) on several soils.")
    p.add_argument("--manoeuvre", choices=("straight", "curve"), default="straight")
    p.add_argument("--soils", default="dry_sand_seed000,yolo_loam_seed000,wong_heavy_clay_25",
                   help="comma-separated soils (catalogue names or .toml paths) (default: %(default)s)")
    p.add_argument("--torques", type=torques, default="100:3000:200",
                   help="brake torques per wheel, N m: 'start:stop:step' or a comma list (default: %(default)s)")
    p.add_argument("--jobs", type=int, choices=range(1, 33), default=2, metavar="1..32",
                   help="worker processes (default: %(default)s)")
    p.add_argument("--figure", default=None,
                   help="also save the PNG here (e.g. docs/figures/braking_sweep_straight.png)")
    add_common(p, "out/sweep")
    p.set_defaults(soil=None)
    for action in p._actions:
        if action.dest == "soil":
            action.help = argparse.SUPPRESS
    return p


@guarded
def main(argv=None):
    p = parser()
    args = p.parse_args(argv)
    fmu = ensure_fmu(args.fmu)
    soils = [check_soil(p, fmu, s.strip()) for s in args.soils.split(",") if s.strip()]
    if not soils:
        p.error("argument --soils: no soil given")
    check = ModelDescription(fmu)
    try:  # reject a missing `model` parameter or a bad vehicle file before any run
        check.model_parameters(args.model)
    finally:
        check.cleanup()
    check_vehicle(p, args.vehicle)
    base = dict(kind=args.manoeuvre, ramp=args.ramp, speed=args.speed / 3.6, dt=args.dt, t_max=args.t_max,
                model=args.model, fmu=str(fmu), **({"vehicle": args.vehicle} if args.vehicle else {}))
    configs = [dict(base, soil=soil, torque=float(t)) for soil in soils for t in args.torques]
    rows = run_sweep(configs, fmu, args.jobs)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"braking_sweep_{args.manoeuvre}"
    with open(out / f"{stem}.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    write_json(out / f"{stem}.json", {"config": base, "rows": rows})
    sweep_figure(rows, args.manoeuvre, out / f"{stem}.png", ramp=args.ramp, speed_kmh=args.speed)
    print(f"wrote {out}/{stem}.csv, .json, .png")
    if args.figure:
        Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
        sweep_figure(rows, args.manoeuvre, Path(args.figure), ramp=args.ramp, speed_kmh=args.speed)
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()

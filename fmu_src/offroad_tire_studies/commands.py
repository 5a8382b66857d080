"""The study commands of ``offroad-tire``: map and sweep (check, compute on Dask, save, export, draw)."""

from __future__ import annotations

import shutil
from pathlib import Path

from example_hosts.cli import check_soil, soil_catalogue
from example_hosts.fmu import ModelDescription, ensure_fmu
from example_hosts.vehicle import DEFAULT_VEHICLE, load_vehicle

from . import execute, figures, store


def _check_out(p, out: Path) -> None:
    if out.exists() and not out.is_dir():
        p.error(f"argument --out: {out} is a file, not a folder")


def _client(args):
    if args.serial:
        return None
    return execute.open_client(args.scheduler, args.workers)


def _finish(ds, counts, out: Path, stem: str, write_csv: bool, first=()) -> Path:
    path = store.save(ds, out / f"{stem}.nc")
    written = [path]
    if write_csv:
        written.append(store.write_csv(ds, out / f"{stem}.csv", first))
    written += figures.draw(path, out)
    failed = int(ds["failed"].sum())
    print(f"{counts['total']} tasks: {counts['computed']} computed, {counts['reused']} reused from {out}/parts, "
          f"{counts['failed']} lost to dead workers; {failed} of {ds['failed'].size} points failed (variable "
          "'error' says why)")
    for p in written:
        print(f"wrote {p}")
    return path


def map_command(args, p, command_line) -> int:
    from .maps import map_spec, run_map  # the physics package is imported only for maps

    soils = [s.strip() for s in args.soils.split(",") if s.strip()]
    if not soils:
        p.error("argument --soils: no soil given")
    pose, values = ("hub_height", args.hub_heights) if args.hub_heights else ("load", args.loads)
    try:
        spec = map_spec(args.tire, soils, pose=pose, pose_values=values or [2000.0, 4000.0, 6000.0, 8000.0],
                        slip_ratios=args.slip_ratios, slip_angles=args.slip_angles,
                        inflation_pressures=args.inflation, passes=args.passes, chunk=args.chunk)
    except ValueError as exc:
        p.error(str(exc))
    out = Path(args.out)
    _check_out(p, out)
    client = _client(args)
    try:
        ds, counts = run_map(spec, out, client, fresh=args.fresh, command_line=command_line)
    finally:
        if client is not None:
            execute.close_client(client)
    _finish(ds, counts, out, "map", args.csv, ("soil",))
    return 0


def sweep_command(args, p, command_line) -> int:
    from .sweeps import run_sweep, sweep_spec

    fmu = ensure_fmu(args.fmu)
    soils = [s.strip() for s in args.soils.split(",") if s.strip()]
    if not soils:
        p.error("argument --soils: no soil given")
    for soil in soils:
        if soil.endswith(".toml") and not Path(soil).is_file():
            p.error(f"argument --soils: file {soil!r} does not exist")
        if not soil.endswith(".toml") and soil not in soil_catalogue(fmu):
            p.error(f"argument --soils: {soil!r} is not in the FMU's soil catalogue; allowed: "
                    f"{', '.join(soil_catalogue(fmu))} (or a path to a soil .toml file)")
    soils = [check_soil(p, fmu, soil) for soil in soils]  # a .toml path: checked, made absolute
    vehicles = [v.strip() for v in (args.vehicles or args.vehicle or str(DEFAULT_VEHICLE)).split(",") if v.strip()]
    if not vehicles:
        p.error("argument --vehicles: no vehicle given")
    for vehicle in vehicles:
        try:
            load_vehicle(vehicle)
        except ValueError as exc:
            p.error(f"argument --vehicles: {exc}")
    check = ModelDescription(fmu)
    try:  # a missing `model` parameter is refused before any run
        check.model_parameters(args.model)
    finally:
        check.cleanup()
    speeds = [v / 3.6 for v in (args.speeds or [args.speed])]
    spec, files = sweep_spec(args.manoeuvre, soils, args.torques, speeds, fmu=fmu,
                             vehicles=vehicles, ramp=args.ramp, dt=args.dt,
                             t_max=args.t_max, model=args.model, settle=args.settle)
    out = Path(args.out)
    _check_out(p, out)
    client = _client(args)
    try:
        ds, counts = run_sweep(spec, files, out, client, fresh=args.fresh, command_line=command_line)
    finally:
        if client is not None:
            execute.close_client(client)
    stem = f"braking_sweep_{args.manoeuvre}"
    _finish(ds, counts, out, stem, args.csv, ("vehicle", "soil", "torque"))
    if args.figure:
        Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(out / f"{stem}.png", args.figure)
        print(f"wrote {args.figure}")
    return 0

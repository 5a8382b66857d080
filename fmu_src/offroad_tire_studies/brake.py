"""``offroad-tire brake straight|curve``: one braking manoeuvre of the 4x4 on four FMU tires, saved as a Dataset.

The options, their checks and the run are the example host's (example_hosts.straight_braking); this module turns
the run into labelled data: dimensions ``time`` (s, every communication step) and ``wheel`` (fl fr rl rr), the
vehicle channels along time, the tire channels along time x wheel, the summary as scalar variables, all with
units, and the provenance (FMU build, soil file with its source, vehicle file, versions, command line). Written
as ``<kind>_braking.nc`` with a wide CSV (one row per step, one column per channel and wheel, units in the
header); the figure is drawn from the saved file. Like the hosts, this drives only the FMU.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import xarray as xr

from example_hosts import manoeuvres, straight_braking
from example_hosts.vehicle import WHEELS

from . import provenance, store

# history channel -> (unit, description); the host's names (example_hosts.manoeuvres.CHANNELS)
CHANNELS = {
    "x": ("m", "CG position, ground frame x"), "y": ("m", "CG position, ground frame y (+ left)"),
    "yaw": ("rad", "yaw angle"), "speed": ("m/s", "CG speed over ground"),
    "u": ("m/s", "forward velocity, body frame"), "v": ("m/s", "lateral velocity, body frame (+ left)"),
    "yaw_rate": ("rad/s", "yaw rate"), "ax": ("m/s^2", "forward acceleration of the CG, body frame"),
    "ay": ("m/s^2", "lateral acceleration of the CG, body frame"), "steer": ("rad", "front wheel steer angle"),
    "path_s": ("m", "distance travelled along the path"), "path_dev": ("m", "distance from the path (+ left)"),
    "brake_cmd": ("N m", "commanded brake torque per wheel"), "drive": ("N m", "drive torque per wheel"),
}
WHEEL_CHANNELS = {
    "omega": ("rad/s", "wheel spin rate"), "slip": ("1", "Wong slip ratio from the FMU (relaxed, < 0 braking)"),
    "slip_angle": ("rad", "slip angle from the FMU"), "sinkage": ("m", "tire sinkage"),
    "Fx": ("N", "longitudinal force on the wheel, wheel frame"), "Fy": ("N", "lateral force, wheel frame"),
    "Fz": ("N", "vertical force on the wheel"), "My": ("N m", "soil moment about the axle"),
    "hub_z": ("m", "wheel centre height"), "brake_torque": ("N m", "torque the brake applies (about wheel y)"),
    "rut_in": ("m", "rut depth fed to the FMU (terrain memory of the track)"),
    "passes_in": ("1", "passes fed to the FMU at the contact"), "pass_count": ("1", "pass number the FMU reports"),
}
SUMMARY_UNITS = {"brake_start": "s", "braking_distance": "m", "stopping_time": "s", "speed_at_brake": "m/s",
                 "creep_after_stop": "m", "lateral_speed_at_stop": "m/s", "lateral_speed_at_end": "m/s",
                 "lateral_creep_after_stop": "m", "peak_deceleration": "m/s^2", "locked_time_fraction": "1",
                 "max_sinkage": "m", "wall_time": "s", "path_deviation_at_brake": "m", "max_path_deviation": "m",
                 "final_path_deviation": "m", "yaw_rate_at_brake": "rad/s"}


def dataset(result: manoeuvres.Result, fmu: Path, command_line=None) -> xr.Dataset:
    h, s, c = result.history, result.summary, result.config
    data = {name: ("time", h[name], {"units": unit, "long_name": text}) for name, (unit, text) in CHANNELS.items()}
    for name, (unit, text) in WHEEL_CHANNELS.items():
        data[name] = (("time", "wheel"), np.column_stack([h[f"{name}_{w}"] for w in WHEELS]),
                      {"units": unit, "long_name": text})
    for key, value in s.items():
        if key in SUMMARY_UNITS:
            data[key] = ((), float(value), {"units": SUMMARY_UNITS[key], "long_name": f"summary: {key}"})
        elif isinstance(value, (bool, int, np.integer)):  # stopped, finite, steps, counts: flags and counts
            data[key] = ((), int(value), {"units": "1", "long_name": f"summary: {key}"})
    coords = {"time": ("time", h["t"], {"units": "s", "long_name": "simulated time"}), "wheel": list(WHEELS)}
    soil = provenance.fmu_soil_file(Path(fmu), c["soil"])
    vehicle = Path(c["vehicle"])
    attrs = {"title": f"{c['kind']} braking, 4x4 on four FMU tires", "study": "brake", "manoeuvre": c["kind"],
             "wheels_locked": " ".join(s["wheels_locked"]),
             **{f"config_{k}": "default" if v is None else v for k, v in c.items() if k not in ("fmu", "vehicle")},
             **{f"soil_{k}": v for k, v in soil.items()},
             **{f"vehicle_{k}": v for k, v in provenance.property_file(vehicle.read_bytes(), str(vehicle)).items()},
             **provenance.fmu_build(Path(fmu)), **provenance.common(command_line)}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def result_from(ds: xr.Dataset) -> manoeuvres.Result:
    """The host's Result of a saved run (its figure code draws it)."""
    history = {"t": ds["time"].values, **{name: ds[name].values for name in CHANNELS}}
    for name in WHEEL_CHANNELS:
        for k, w in enumerate(ds["wheel"].values):
            history[f"{name}_{w}"] = ds[name].values[:, k]
    summary = {name: ds[name].item() for name, v in ds.data_vars.items() if v.ndim == 0}
    summary["stopped"] = bool(summary["stopped"])
    config = {k[len("config_"):]: v for k, v in ds.attrs.items() if k.startswith("config_")}
    return manoeuvres.Result(config, summary, history)


def write_csv(ds: xr.Dataset, path: Path) -> Path:
    """One row per communication step: time, the vehicle channels, then each tire channel per wheel."""
    columns, header = [ds["time"].values], ["t (s)"]
    for name in CHANNELS:
        columns.append(ds[name].values)
        header.append(f"{name} ({ds[name].attrs['units']})")
    for name in WHEEL_CHANNELS:
        for k, w in enumerate(ds["wheel"].values):
            columns.append(ds[name].values[:, k])
            header.append(f"{name}_{w} ({ds[name].attrs['units']})")
    np.savetxt(path, np.column_stack(columns), delimiter=",", header=",".join(header), comments="", fmt="%.10g")
    return Path(path)


def brake_command(kind: str, argv: list[str], prog: str, command_line) -> int:
    from .figures import draw

    p = straight_braking.parser(kind, prog)
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = (f"examples:\n  {prog} --soil dry_sand_seed000 --torque 800 --out out/{kind}\n"
                f"  {prog} --soil yolo_loam_seed000 --torque 1500 --speed 10 --out out/{kind}_yolo\n"
                f"writes <out>/{kind}_braking.nc (dataset), .csv and .png; for braking distance over torque and "
                "soil see `sweep`")
    for action in p._actions:
        if action.dest == "out":
            action.help = f"output folder for the .nc, .csv and .png (default: out/{kind})"
    p.add_argument("--csv", action=argparse.BooleanOptionalAction, default=True,
                   help="also write the flat CSV table (default: yes)")
    args = p.parse_args(argv)
    m = straight_braking.manoeuvre(kind, args, p)
    fmu = Path(m.fmu)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"{kind} braking on {args.soil}, {args.torque:g} N m per wheel: running four FMU tires at "
          f"{args.dt * 1e3:g} ms ...", flush=True)
    result = manoeuvres.run(m)
    path = store.save(dataset(result, fmu, command_line), out / f"{kind}_braking.nc")
    written = [path] + ([write_csv(store.open_study(path), out / f"{kind}_braking.csv")] if args.csv else [])
    written += draw(path, out)
    s = result.summary
    if s["stopped"]:
        print(f"braking distance {s['braking_distance']:.3f} m, stopping time {s['stopping_time']:.3f} s "
              f"(from {s['speed_at_brake'] * 3.6:.2f} km/h)")
    else:
        print(f"not stopped after {args.t_max:g} s")
    if kind == "curve":
        print(f"path deviation: {s['path_deviation_at_brake'] * 100:.1f} cm at brake start, max "
              f"{s['max_path_deviation'] * 100:.1f} cm while braking")
    simulated = s["steps"] * m.dt
    print(f"{s['wall_time']:.1f} s wall for {simulated:.1f} s simulated: {simulated / max(s['wall_time'], 1e-9):.1f}"
          " x real time")
    for item in written:
        print(f"wrote {item}")
    return 0

"""``offroad-tire rig``: the single-wheel test rig through the FMU (load mode), saved as two Datasets.

The options, their checks and the sweep of one curve are the example host's (example_hosts.rig); this module
runs the curves with a tqdm bar and saves each family as labelled data over commanded slip ratio x slip angle:
``rig_longitudinal_<soil>.nc`` (the slip ratio grid at a few slip angles) and ``rig_lateral_<soil>.nc`` (the
slip angle grid at a few slip ratios), with units and provenance, a CSV each, and the figures drawn from the
saved files. Like the hosts, this drives only the FMU.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import xarray as xr
from tqdm import tqdm

from example_hosts import rig
from example_hosts.cli import check_soil
from example_hosts.fmu import ModelDescription, ensure_fmu

from . import provenance, store

# FMU output -> (dataset name, unit, description); the FMU's own slip outputs get a suffix, since the
# coordinates slip_ratio / slip_angle are the commanded values
OUTPUTS = {
    "Fx": ("Fx", "N", "longitudinal force on the wheel, W frame x"), "Fy": ("Fy", "N", "lateral force, W frame y"),
    "Fz": ("Fz", "N", "vertical force on the wheel"), "Mx": ("Mx", "N m", "overturning moment"),
    "My": ("My", "N m", "soil moment about the axle"), "Mz": ("Mz", "N m", "aligning moment"),
    "sinkage": ("sinkage", "m", "tire sinkage"),
    "slip_ratio": ("slip_ratio_fmu", "1", "Wong slip ratio the FMU reports (relaxed)"),
    "slip_angle": ("slip_angle_fmu", "rad", "slip angle the FMU reports (relaxed)"),
    "entry_angle": ("entry_angle", "rad", "entry angle theta_f"),
    "contact_length": ("contact_length", "m", "contact patch length"),
    "tire_deflection": ("tire_deflection", "m", "tire deflection"),
}
FAMILIES = ("longitudinal", "lateral")


def dataset(family: str, rows: list[dict], slip_ratios, slip_angles, fmu: Path, soil: str, settings: dict,
            command_line=None) -> xr.Dataset:
    """``rows`` in the order the rig ran them: one curve after the other (the curve coordinate outer)."""
    shape = (len(slip_angles), len(slip_ratios)) if family == "longitudinal" else (len(slip_ratios),
                                                                                   len(slip_angles))
    data = {}
    for output, (name, unit, text) in OUTPUTS.items():
        values = np.array([r[output] for r in rows], dtype=float).reshape(shape)
        data[name] = (("slip_ratio", "slip_angle"), values.T if family == "longitudinal" else values,
                      {"units": unit, "long_name": text})
    coords = {"slip_ratio": ("slip_ratio", np.array(slip_ratios, dtype=float),
                             {"units": "1", "long_name": "commanded Wong slip ratio (< 0 braking)"}),
              "slip_angle": ("slip_angle", np.radians(np.array(slip_angles, dtype=float)),
                             {"units": "rad", "long_name": "commanded slip angle"})}
    attrs = {"title": f"FMU single-wheel rig, {family} sweep", "study": "rig", "family": family,
             **{f"rig_{k}": v for k, v in settings.items()},
             **{f"soil_{k}": v for k, v in provenance.fmu_soil_file(fmu, soil).items()},
             **provenance.fmu_build(fmu), **provenance.common(command_line)}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def rows_from(ds: xr.Dataset) -> list[dict]:
    """The host's rows of a saved family (its figure code draws them), one curve after the other."""
    curves, along = ("slip_angle", "slip_ratio") if ds.attrs["family"] == "longitudinal" else ("slip_ratio",
                                                                                                 "slip_angle")
    rows = []
    for c in ds[curves].values:
        for x in ds[along].values:
            one = ds.sel({curves: c, along: x})
            rows.append({"slip_ratio_cmd": float(one.slip_ratio), "slip_angle_cmd": float(one.slip_angle),
                         **{k: float(one[k]) for k in ("Fx", "Fy", "Mz", "sinkage")}})
    return rows


def rig_command(argv: list[str], prog: str, command_line) -> int:
    from .figures import draw

    p = rig.parser(prog)
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = (f"examples:\n  {prog} --soil dry_sand_seed000 --load 6671 --out out/rig\n"
                f"  {prog} --soil yolo_loam_seed000 --slip-ratios -0.5:0.5:11 --at-angles 0,10 --out out/rig_yolo\n"
                "writes <out>/rig_longitudinal_<soil>.nc and rig_lateral_<soil>.nc (datasets), .csv and .png")
    for action in p._actions:
        if action.dest == "out":
            action.help = "output folder for the .nc, .csv and .png (default: out/rig)"
    p.add_argument("--csv", action=argparse.BooleanOptionalAction, default=True,
                   help="also write the flat CSV tables (default: yes)")
    args = p.parse_args(argv)
    fmu = ensure_fmu(args.fmu)
    soil = check_soil(p, fmu, args.soil)
    for name, values, low, high, unit in (("--slip-ratios", args.slip_ratios, -1.0, 1.0, ""),
                                          ("--at-ratios", args.at_ratios, -1.0, 1.0, ""),
                                          ("--slip-angles", args.slip_angles, -80.0, 80.0, "deg"),
                                          ("--at-angles", args.at_angles, -80.0, 80.0, "deg")):
        rig._check_range(p, name, values, low, high, unit)
    grids = {"longitudinal": (args.slip_ratios, args.at_angles), "lateral": (args.at_ratios, args.slip_angles)}
    jobs = [("longitudinal", [(s, math.radians(a)) for s in args.slip_ratios]) for a in args.at_angles]
    jobs += [("lateral", [(s, math.radians(a)) for a in args.slip_angles]) for s in args.at_ratios]
    rows = {family: [] for family in FAMILIES}
    desc = ModelDescription(fmu)
    try:
        kw = {"speed": args.speed / 3.6, "dt": args.dt, "settle": args.settle_distance,
              "parameters": desc.model_parameters(args.model)}
        for family, points in tqdm(jobs, desc="rig", unit="curve", disable=None):
            rows[family] += rig.sweep(desc, soil, args.load, points, **kw)
    finally:
        desc.cleanup()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    settings = {"load_N": args.load, "speed_m_s": args.speed / 3.6, "dt_s": args.dt,
                "settle_distance_m": args.settle_distance, "tire_model": args.model}
    written = []
    tag = Path(args.soil).stem
    for family in FAMILIES:
        ds = dataset(family, rows[family], *grids[family], fmu=fmu, soil=soil, settings=settings,
                     command_line=command_line)
        path = store.save(ds, out / f"rig_{family}_{tag}.nc")
        written.append(path)
        if args.csv:
            written.append(store.write_csv(ds, out / f"rig_{family}_{tag}.csv"))
        written += draw(path, out)
    for item in written:
        print(f"wrote {item}")
    return 0

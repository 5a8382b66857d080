"""Manoeuvre sweeps through the FMU: braking distance over vehicle x soil x speed x brake torque, one Dask task per
run.

The FMU (and the vehicle files, and any soil file given as a path) travels to the workers inside a worker plugin:
each worker writes the files to its own local directory once and extracts the FMU once (one ModelDescription per
worker process, reused by every run it gets), so no shared file system is assumed. Like example_hosts, this
module drives only the FMU and never imports the physics package.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr
from distributed import WorkerPlugin

from example_hosts import manoeuvres
from example_hosts.fmu import HostError, ModelDescription

from . import provenance
from .execute import StudyFolder, run_tasks

# summary key -> (unit, description) of the dataset variables
OUTPUTS = {
    "braking_distance": ("m", "distance from brake start to standstill (along the path for the curve)"),
    "stopping_time": ("s", "time from brake start to standstill"),
    "speed_at_brake": ("m/s", "forward speed at brake start"),
    "locked_time_fraction": ("1", "share of the braking time a wheel is locked (mean of 4)"),
    "peak_deceleration": ("m/s^2", "largest deceleration while braking"),
    "max_sinkage": ("m", "deepest tire sinkage of the run"),
    "max_path_deviation": ("m", "largest distance from the path while braking (curve only)"),
    "stopped": ("1", "1 if the vehicle stopped before t_max"),
    "wall_time": ("s", "wall time of the run on its worker"),
}
_FILES: dict[str, Path] = {}  # per worker process: files digest -> local folder
_DESCS: dict[str, ModelDescription] = {}  # per worker process: files digest -> the FMU, extracted once


def install_files(files: dict[str, bytes], digest: str, folder: Path) -> Path:
    """Write the shipped files under ``folder`` (once per process and digest) and remember where."""
    if digest not in _FILES:
        target = Path(folder) / f"offroad_tire_files_{digest[:16]}"
        target.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            (target / name).write_bytes(data)
        _FILES[digest] = target
    return _FILES[digest]


class ShipFiles(WorkerPlugin):
    """Carries the FMU and the other input files to every worker, including workers that join or restart."""

    def __init__(self, files: dict[str, bytes]):
        self.files = files
        self.digest = provenance.sha256(b"".join(k.encode() + v for k, v in sorted(files.items())))
        self.name = f"offroad-tire-files-{self.digest[:16]}"

    def setup(self, worker):
        install_files(self.files, self.digest, Path(worker.local_directory))

    def teardown(self, worker):
        desc = _DESCS.pop(self.digest, None)
        if desc is not None:
            desc.cleanup()


def run_one(config: dict, digest: str) -> dict:
    """One manoeuvre on this worker's copy of the FMU; a HostError is a failed point with its message."""
    folder = _FILES[digest]
    if digest not in _DESCS:
        _DESCS[digest] = ModelDescription(folder / "OffroadTire.fmu")
    local = dict(config, vehicle=str(folder / config["vehicle"]), fmu=None)
    if local["soil"].startswith("file:"):
        local["soil"] = str(folder / local["soil"][len("file:"):])
    try:
        s = manoeuvres.run(manoeuvres.Manoeuvre(**local), desc=_DESCS[digest]).summary
    except (HostError, ValueError) as exc:
        return _failed((config,), f"{type(exc).__name__}: {exc}")
    row = {key: float(s.get(key, np.nan)) for key in OUTPUTS}
    row["error"] = ""
    return row


def _failed(args: tuple, reason: str) -> dict:
    return {**{key: np.nan for key in OUTPUTS}, "error": f"not computed: {reason}"}


def sweep_spec(kind: str, soils: list[str], torques, speeds, *, fmu: Path, vehicles, ramp: float, dt: float,
               t_max: float, model: str, settle: float | None = None) -> tuple[dict, dict[str, bytes]]:
    """The study (JSON-able) and the files to ship; soils are FMU catalogue names or paths to .toml files,
    ``vehicles`` paths to vehicle .toml files (one point of the vehicle dimension each)."""
    fmu = Path(fmu).resolve()  # absolute: resumable from any folder
    vehicles = [Path(v).resolve() for v in vehicles]
    files = {"OffroadTire.fmu": fmu.read_bytes()}
    for v, vehicle in enumerate(vehicles):
        files[f"vehicle_{v}.toml"] = vehicle.read_bytes()
    soil_keys = []
    for soil in soils:
        if soil.endswith(".toml"):
            files[f"soil_{Path(soil).name}"] = Path(soil).read_bytes()
            soil_keys.append(f"file:soil_{Path(soil).name}")
        else:
            soil_keys.append(soil)
    spec = {"kind": "sweep", "manoeuvre": kind, "soils": list(soils), "soil_keys": soil_keys,
            "torque": [float(t) for t in torques], "speed": [float(v) for v in speeds], "ramp": ramp, "dt": dt,
            "t_max": t_max, "settle": settle, "model": model, "vehicles": [str(v) for v in vehicles],
            "fmu": str(fmu), "fmu_sha256": provenance.sha256(files["OffroadTire.fmu"]),
            "vehicle_sha256": [provenance.sha256(files[f"vehicle_{v}.toml"]) for v in range(len(vehicles))]}
    return spec, files


def tasks(spec: dict, digest: str) -> dict[str, tuple]:
    base = {k: spec[k] for k in ("ramp", "dt", "t_max", "settle", "model")}
    out = {}
    for v in range(len(spec["vehicles"])):
        for i, soil in enumerate(spec["soil_keys"]):
            for j, speed in enumerate(spec["speed"]):
                for k, torque in enumerate(spec["torque"]):
                    config = dict(base, kind=spec["manoeuvre"], soil=soil, speed=speed, torque=torque,
                                  vehicle=f"vehicle_{v}.toml")
                    out[f"vehicle{v:02d}-soil{i:03d}-speed{j:03d}-torque{k:04d}"] = (config, digest)
    return out


def run_sweep(spec: dict, files: dict[str, bytes], out: Path | str, client=None, *, fresh: bool = False,
              command_line=None, on_saved=None) -> tuple[xr.Dataset, dict]:
    """Compute (or resume) the sweep in folder ``out``; returns the dataset and the task counts."""
    folder = StudyFolder(out, spec, fresh=fresh)
    plugin = ShipFiles(files)
    if client is None:
        scratch = Path(tempfile.mkdtemp(prefix="offroad_sweep_"))
        install_files(files, plugin.digest, scratch)
    else:
        client.register_plugin(plugin)
    try:
        results, counts = run_tasks(client, run_one, tasks(spec, plugin.digest), folder, failed=_failed,
                                    label="sweep", on_saved=on_saved)
    finally:
        if client is None:
            plugin.teardown(None)
            _FILES.pop(plugin.digest, None)
            shutil.rmtree(scratch, ignore_errors=True)
        else:
            client.unregister_worker_plugin(plugin.name)
    return dataset(spec, results, command_line), counts


def dataset(spec: dict, results: dict, command_line=None) -> xr.Dataset:
    shape = (len(spec["vehicles"]), len(spec["soils"]), len(spec["speed"]), len(spec["torque"]))
    keys = sorted(results)  # vehicle, soil, speed, torque order: the keys are zero-padded indices
    dims = ("vehicle", "soil", "speed", "torque")
    ds = xr.Dataset()
    for name, (unit, text) in OUTPUTS.items():
        ds[name] = xr.DataArray(np.array([results[k][name] for k in keys], dtype=float).reshape(shape), dims=dims,
                                attrs={"units": unit, "long_name": text})
    errors = np.array([results[k]["error"] for k in keys], dtype=str).reshape(shape)
    ds["error"] = xr.DataArray(errors, dims=dims, attrs={"long_name": "why the run has no result ('' = run)"})
    ds["failed"] = xr.DataArray(errors != "", dims=dims, attrs={"long_name": "the run has no result (see error)"})
    fmu = Path(spec["fmu"])
    soil_info = [provenance.fmu_soil_file(fmu, s) for s in spec["soils"]]
    vehicle_info = [provenance.property_file(Path(v).read_bytes(), v) for v in spec["vehicles"]]
    names = [i["name"] for i in vehicle_info]
    if len(set(names)) < len(names):  # copies of one file with other values: their file names tell them apart
        names = [Path(v).stem for v in spec["vehicles"]]
    ds = ds.assign_coords(vehicle=names, soil=[Path(s).stem for s in spec["soils"]],
                          speed=("speed", np.array(spec["speed"]), {"units": "m/s", "long_name": "cruise speed"}),
                          torque=("torque", np.array(spec["torque"]),
                                  {"units": "N m", "long_name": "brake torque per wheel after the ramp"}))
    for key in ("file", "title", "source", "sha256"):
        ds.coords[f"soil_{key}"] = ("soil", [i[key] for i in soil_info])
        ds.coords[f"vehicle_{key}"] = ("vehicle", [i[key] for i in vehicle_info])
    ds.attrs = {"title": f"{spec['manoeuvre']} braking sweep, 4x4 on four FMU tires", "study": "sweep",
                "manoeuvre": spec["manoeuvre"], "tire_model": spec["model"], "ramp_s": spec["ramp"],
                "dt_s": spec["dt"], "t_max_s": spec["t_max"],
                "settle_s": "default" if spec["settle"] is None else spec["settle"],
                **provenance.fmu_build(fmu), **provenance.common(command_line)}
    return ds

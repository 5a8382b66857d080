"""Steady traction / mobility maps: one tire on several soils over a grid of operating points, as a Dataset.

Dimensions: soil, load (N; or hub_height, m), slip_ratio (1), slip_angle (rad), inflation_pressure (Pa), pass.
Each soil's grid (pass aside) is cut into chunks of ``chunk`` points in a fixed order; a chunk is one Dask task
computed with the batch API (offroad_tire.batch), and since a point depends on nothing but its own inputs the
dataset is the same, bit for bit, whatever the chunking, the worker count or the machine.

Task size: a Dask task costs a few ms of its own (scheduler and client round trips, measured 3-5 ms on the
loaded 2-core development machine) and one batch call about 1 ms, so a task must carry tens of ms of work for a
worker to come close to the in-process throughput: the default chunk (``auto_chunk``) is up to 8192 points in
the kinematic pose and 2048 in the load pose (about 50 ms each), fewer when a soil's grid is small, so that a
soil still gives 4 tasks to spread. It depends on the grid only (not on the worker count), so a study resumes
with any number of workers. A chunk's result is one float array and the few error messages, not one array per
output: fewer objects for Dask to serialize per task.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from offroad_tire.batch import OUTPUTS, steady_batch
from offroad_tire.catalogue import load_soil, load_tire, resolve
from offroad_tire.steady import SteadyTire

from . import provenance
from .execute import StudyFolder, run_tasks

POSES = {"load": ("N", "vertical load carried (load pose: the sinkage is solved)"),
         "hub_height": ("m", "wheel centre height above the undisturbed surface (kinematic pose)")}
COORDS = {"slip_ratio": ("1", "Wong slip ratio, < 0 braking"),
          "slip_angle": ("rad", "slip angle atan(v_y / v_x)"),
          "inflation_pressure": ("Pa", "tire inflation pressure"),
          "pass": ("1", "pass number: pass p meets the rut of passes 1 .. p-1 of the same wheel")}


# points per task at most, per pose: about 50 ms of batch work each on the development machine
CHUNK_POINTS = {"hub_height": 8192, "load": 2048}
TASKS_PER_SOIL = 4  # a small grid is still cut into this many tasks, so that more than one worker has work
FORMAT = 2  # of the saved parts: a folder from another format is a different study, never mixed


def auto_chunk(pose: str, points_per_soil: int, passes: int = 1) -> int:
    """Default grid points per task: CHUNK_POINTS[pose] evaluations (a grid point is one per pass), fewer for a
    small grid (TASKS_PER_SOIL tasks), at least 16."""
    return max(16, min(CHUNK_POINTS[pose] // passes, -(-points_per_soil // TASKS_PER_SOIL)))


def map_spec(tire: str, soils: list[str], *, pose: str, pose_values, slip_ratios, slip_angles,
             inflation_pressures=None, passes=(1,), chunk: int | None = None) -> dict:
    """What a map study is (JSON-able, saved as study.json); parameter files are named, checked and resolved."""
    if pose not in POSES:
        raise ValueError(f"pose = {pose!r}; allowed: {', '.join(POSES)}")
    if not soils:
        raise ValueError("soils: give at least one soil")
    tire_set = load_tire(tire)  # a bad file is refused here, before any cluster starts
    for soil in soils:
        load_soil(soil)
    p_i = [tire_set.inflation_pressure] if inflation_pressures is None else list(inflation_pressures)
    if chunk is None:
        chunk = auto_chunk(pose, len(pose_values) * len(slip_ratios) * len(slip_angles) * len(p_i), len(passes))
    return {"kind": "map", "format": FORMAT, "tire": str(resolve("tire", tire).resolve()),
            "soils": [str(resolve("soil", s).resolve()) for s in soils],  # absolute: resumable from any folder
            "pose": pose, "pose_values": [float(v) for v in pose_values],
            "slip_ratio": [float(v) for v in slip_ratios], "slip_angle": [float(v) for v in slip_angles],
            "inflation_pressure": [float(v) for v in p_i], "pass": [int(v) for v in passes], "chunk": int(chunk)}


def map_chunk(tire, soil, pose: str, pose_values, slip_ratio, slip_angle, inflation_pressure, passes) -> dict:
    """One chunk on a worker (the Tire and Soil sets, about 1.4 kB, travel with it): ``values`` (outputs, points,
    passes) in OUTPUTS order and ``errors`` {(point, pass): message} for the points that have no result."""
    model = SteadyTire(tire, soil)
    column = (slice(None), None)
    out = steady_batch(model, **{pose: pose_values[column]}, slip_ratio=slip_ratio[column],
                       slip_angle=slip_angle[column], inflation_pressure=inflation_pressure[column],
                       passes=np.asarray(passes)[None, :])
    error = out["error"]
    return {"values": np.stack([out[name] for name in OUTPUTS]).astype(float, copy=False),
            "errors": {index: str(error[index]) for index in zip(*np.nonzero(error != ""))}}


def _failed_chunk(args: tuple, reason: str) -> dict:
    shape = (len(args[3]), len(args[-1]))
    return {"values": np.full((len(OUTPUTS), *shape), np.nan),
            "errors": {index: f"not computed: {reason}" for index in np.ndindex(shape)}}


def _grid(spec: dict) -> list[np.ndarray]:
    axes = [np.array(spec[k], dtype=float) for k in ("pose_values", "slip_ratio", "slip_angle", "inflation_pressure")]
    return [a.ravel() for a in np.meshgrid(*axes, indexing="ij")]


def tasks(spec: dict) -> dict[str, tuple]:
    """Task key -> arguments of ``map_chunk``; keys are soil index and chunk index, fixed by the spec."""
    tire = load_tire(spec["tire"])
    grid = _grid(spec)
    out = {}
    for k, soil_file in enumerate(spec["soils"]):
        soil = load_soil(soil_file)
        for c, start in enumerate(range(0, len(grid[0]), spec["chunk"])):
            part = [g[start:start + spec["chunk"]] for g in grid]
            out[f"soil{k:03d}-chunk{c:05d}"] = (tire, soil, spec["pose"], *part, spec["pass"])
    return out


def run_map(spec: dict, out: Path | str, client=None, *, fresh: bool = False, command_line=None,
            on_saved=None) -> tuple[xr.Dataset, dict]:
    """Compute (or resume) the map study in folder ``out``; returns the dataset and the task counts."""
    folder = StudyFolder(out, spec, fresh=fresh)
    results, counts = run_tasks(client, map_chunk, tasks(spec), folder, failed=_failed_chunk, label="map",
                                on_saved=on_saved)
    return dataset(spec, results, command_line), counts


def dataset(spec: dict, results: dict, command_line=None) -> xr.Dataset:
    pose = spec["pose"]
    names = (pose, "slip_ratio", "slip_angle", "inflation_pressure", "pass")
    shape = tuple(len(spec[k]) for k in ("pose_values", "slip_ratio", "slip_angle", "inflation_pressure", "pass"))
    values, errors = [], []
    for k in range(len(spec["soils"])):
        keys = sorted(key for key in results if key.startswith(f"soil{k:03d}-"))  # chunk order: zero-padded
        values.append(np.concatenate([results[key]["values"] for key in keys], axis=1))
        error = np.full(values[-1].shape[1:], "", dtype=object)
        start = 0
        for key in keys:
            for (i, j), text in results[key]["errors"].items():
                error[start + i, j] = text
            start += results[key]["values"].shape[1]
        errors.append(error.astype(str))
    values = np.stack(values, axis=1).reshape((len(OUTPUTS), len(spec["soils"])) + shape)
    error = np.stack(errors).reshape((len(spec["soils"]),) + shape)
    dims = ("soil",) + names
    data = {name: (dims, values[n], {"units": unit, "long_name": text})
            for n, (name, (unit, text)) in enumerate(OUTPUTS.items())}
    data["error"] = (dims, error, {"long_name": "why the point has no result ('' = computed)"})
    data["failed"] = (dims, error != "", {"long_name": "the point has no result (see error)"})
    soil_info = [provenance.property_file(Path(f).read_bytes(), f) for f in spec["soils"]]
    coords = {"soil": ("soil", [i["name"] for i in soil_info])}
    for key in ("file", "title", "source", "sha256"):
        coords[f"soil_{key}"] = ("soil", [i[key] for i in soil_info])
    unit, text = POSES[pose]
    coords[pose] = (pose, np.array(spec["pose_values"]), {"units": unit, "long_name": text})
    for name, (unit, text) in COORDS.items():
        coords[name] = (name, np.array(spec[name], dtype=int if name == "pass" else float),
                        {"units": unit, "long_name": text})
    tire = provenance.property_file(Path(spec["tire"]).read_bytes(), spec["tire"])
    attrs = {"title": f"steady map: tire {tire['name']} on {len(soil_info)} soil(s)", "study": "map",
             "model": "offroad_tire.SteadyTire (terramechanics, seed 000) via offroad_tire.batch",
             "points_per_task": spec["chunk"],
             **{f"tire_{k}": v for k, v in tire.items()}, **provenance.common(command_line)}
    return xr.Dataset(data, coords=coords, attrs=attrs)

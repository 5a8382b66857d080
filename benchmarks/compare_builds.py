"""Bit-for-bit comparison of every Real output of two FMU builds over the same input histories.

    python benchmarks/compare_builds.py REFERENCE.fmu [CANDIDATE.fmu]   (candidate default: dist/OffroadTire.fmu)

An optimisation of the step must not change a single output bit. Each build runs in its own subprocess (two
pythonfmu FMUs in one process share one embedded interpreter and so one ``offroad_tire`` package), steps the
scenarios below (1 ms steps, 1600 each: steady rolling, braking to lock, a braked stop with spring-back,
cornering, load mode with braking, reversing over its own rut) and writes every Real output of every step.
Exit status 0 only if all outputs of all steps are identical, bit for bit (0.0 and -0.0 differ, NaN equals NaN).
"""

from __future__ import annotations

import argparse
import json
import math
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STEPS, DT, RADIUS = 1600, 1e-3, 0.37


def _ramp(t: float, t0: float, t1: float) -> float:
    return min(max((t - t0) / (t1 - t0), 0.0), 1.0)


def scenario_inputs(name: str, i: int, t: float) -> dict:
    """The inputs of step ``i`` at time ``t`` (positions integrated by the caller from the velocities)."""
    if name == "steady":
        return {"wheel.vx": 4.0, "wheel.omega": 4.0 * 1.1 / RADIUS, "wheel.z": 0.352}
    if name == "brake_lock":
        return {"wheel.vx": 3.0, "wheel.omega": 3.0 / RADIUS * (1.0 - _ramp(t, 0.2, 0.8)), "wheel.z": 0.352}
    if name == "stop_spring_back":
        # braked to rest within 0.9 s, the wheel stopped first; then the hub creeps back and settles
        v = 2.0 * (1.0 - _ramp(t, 0.0, 0.9))
        if t > 0.9:
            v = -0.02 * math.exp(-(t - 0.9) / 0.1) * math.sin(20.0 * (t - 0.9))
        omega = 2.0 / RADIUS * (1.0 - _ramp(t, 0.0, 0.7))
        return {"wheel.vx": v, "wheel.omega": omega, "wheel.z": 0.352}
    if name == "cornering":
        return {"wheel.vx": 5.0, "wheel.vy": 0.8 * math.sin(4.0 * t), "wheel.yaw": 0.1 * math.sin(2.0 * t),
                "wheel.omega": 5.0 / RADIUS, "wheel.z": 0.352 + 0.004 * math.sin(9.0 * t)}
    if name == "load":
        return {"wheel.vx": 3.0, "wheel.vy": 0.2, "wheel.omega": 3.0 / RADIUS * (1.0 - 0.6 * _ramp(t, 0.3, 1.2)),
                "wheel.Fz": 4000.0 + 1500.0 * math.sin(5.0 * t)}
    if name == "reversing":
        v = 1.0 - 2.0 * _ramp(t, 0.2, 1.2)
        return {"wheel.vx": v, "wheel.omega": v / RADIUS * 0.95, "wheel.z": 0.352}
    raise ValueError(f"scenario = {name!r} is unknown")


SCENARIOS = {"steady": "kinematic", "brake_lock": "kinematic", "stop_spring_back": "kinematic",
             "cornering": "kinematic", "load": "load", "reversing": "kinematic"}


def record(fmu: str) -> dict:
    """scenario -> list per step of the Real outputs (name order of the model description), as hex floats."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    out_refs = [vr[n] for n in outputs]
    folder = extract(fmu, tempfile.mkdtemp())
    result = {"outputs": outputs}
    for name, mode in SCENARIOS.items():
        slave = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=name)
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setString([vr["contact_mode"]], [mode])
        first = scenario_inputs(name, 0, 0.0)
        slave.setReal([vr[k] for k in first], list(first.values()))
        slave.exitInitializationMode()
        x = y = 0.0
        rows = [[v.hex() for v in slave.getReal(out_refs)]]
        for i in range(STEPS):
            t = i * DT
            inputs = scenario_inputs(name, i, t)
            inputs["wheel.x"], inputs["wheel.y"] = x, y
            slave.setReal([vr[k] for k in inputs], list(inputs.values()))
            slave.doStep(t, DT)  # fmpy raises on a status other than OK
            rows.append([v.hex() for v in slave.getReal(out_refs)])
            x += DT * inputs["wheel.vx"]  # ground-frame velocities
            y += DT * inputs.get("wheel.vy", 0.0)
        slave.terminate()
        slave.freeInstance()
        result[name] = rows
    return result


def run_build(fmu: Path, out: Path) -> None:
    subprocess.run([sys.executable, __file__, "--record", str(fmu), "--to", str(out)], check=True)


def compare(reference: dict, candidate: dict) -> list[str]:
    problems = []
    if reference["outputs"] != candidate["outputs"]:
        return [f"output lists differ: {reference['outputs']} / {candidate['outputs']}"]
    names = reference["outputs"]
    for scenario in SCENARIOS:
        ref, new = reference[scenario], candidate[scenario]
        for step, (a, b) in enumerate(zip(ref, new)):
            for name, u, v in zip(names, a, b):
                if u != v:
                    problems.append(f"{scenario} step {step} {name}: {float.fromhex(u)!r} -> {float.fromhex(v)!r}")
        if len(ref) != len(new):
            problems.append(f"{scenario}: {len(ref)} / {len(new)} steps")
    return problems


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reference", nargs="?", type=Path)
    parser.add_argument("candidate", nargs="?", type=Path, default=ROOT / "dist" / "OffroadTire.fmu")
    parser.add_argument("--record", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--to", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.record:
        args.to.write_text(json.dumps(record(str(args.record))))
        return
    if args.reference is None:
        parser.error("give the reference FMU")
    with tempfile.TemporaryDirectory() as tmp:
        data = []
        for k, fmu in enumerate((args.reference, args.candidate)):
            path = Path(tmp) / f"{k}.json"
            run_build(fmu, path)
            data.append(json.loads(path.read_text()))
    problems = compare(*data)
    values = sum(len(rows) * len(data[0]["outputs"]) for key, rows in data[0].items() if key != "outputs")
    if problems:
        print(f"{len(problems)} of {values} output values differ; first ones:")
        print("\n".join(problems[:20]))
        raise SystemExit(1)
    print(f"identical: {len(SCENARIOS)} scenarios x {STEPS + 1} steps x {len(data[0]['outputs'])} Real outputs "
          f"= {values} values, bit for bit")


if __name__ == "__main__":
    main()

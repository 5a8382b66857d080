"""CI regression of the exported FMU: short versions of both manoeuvres against references kept in the repo.

    python -m example_hosts.regression            # compare; exit 1 naming every channel out of tolerance
    python -m example_hosts.regression --update   # rerun and rewrite example_hosts/references/*.json

Each case stores its scalars (braking distance, stopping time, ...) and a few time-history channels sampled
every SAMPLE s. Tolerances (TOLERANCES, absolute, in the channel's unit) and why they are what they are:
docs/hosts.md "Regression". In short: the co-simulation is deterministic (fixed step, FMU bit-identical on
repeat), so a rerun on the same machine reproduces the references exactly (measured: all differences 0); the
tolerances absorb floating-point differences between machines and library builds, measured by perturbing the
start speed by 1e-9 (relative): forces move by <= 2e-4 N, distances by 4e-9 m, i.e. 1e-5 of the tolerances or
less. Changes that matter exceed them (docs/hosts.md gives the current figures): 1 % on the sand's k'_phi moves
Fx_fl by about 200 N; a brake ramp of 0.21 s instead of 0.2 s moves forces by 0.2-2.4 kN.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from . import manoeuvres
from .cli import guarded
from .fmu import ModelDescription, ensure_fmu

REFERENCES = Path(__file__).resolve().parent / "references"
SAMPLE = 0.02  # s between stored samples of the time histories
CASES = {
    # short versions: 0.5 s / 1.5 s settle (the full hosts use 1 s / 4 s), same physics and step
    "straight_sand": {"kind": "straight", "soil": "dry_sand_seed000", "torque": 800.0, "settle": 0.5, "hold": 0.1},
    "straight_loam": {"kind": "straight", "soil": "yolo_loam_seed000", "torque": 1500.0, "settle": 0.5, "hold": 0.1},
    "curve_sand": {"kind": "curve", "soil": "dry_sand_seed000", "torque": 800.0, "settle": 1.5, "hold": 0.1},
}
SCALARS = ("braking_distance", "stopping_time", "speed_at_brake", "max_sinkage", "max_path_deviation")
CHANNELS = ("speed", "yaw_rate", "path_dev", "Fx_fl", "Fx_rl", "Fz_fl", "Fz_rl", "Fy_fl", "sinkage_fl",
            "sinkage_rl", "slip_fl", "slip_rl", "omega_rl")
# absolute tolerances; see the module docstring and docs/hosts.md "Regression"
TOLERANCES = {
    "braking_distance": 0.005, "stopping_time": 0.0025, "speed_at_brake": 0.002, "max_sinkage": 5e-4,
    "max_path_deviation": 0.005, "speed": 0.01, "yaw_rate": 0.005, "path_dev": 0.005, "Fx_fl": 50.0,
    "Fx_rl": 50.0, "Fz_fl": 50.0, "Fz_rl": 50.0, "Fy_fl": 50.0, "sinkage_fl": 5e-4, "sinkage_rl": 5e-4,
    "slip_fl": 0.01, "slip_rl": 0.01, "omega_rl": 0.1,
}
UNITS = {"braking_distance": "m", "stopping_time": "s", "speed_at_brake": "m/s", "max_sinkage": "m",
         "max_path_deviation": "m", "speed": "m/s", "yaw_rate": "rad/s", "path_dev": "m", "omega_rl": "rad/s"}


def unit(name: str) -> str:
    return UNITS.get(name, "N" if name.startswith("F") else "m" if name.startswith("sinkage") else "1")


def run_case(name: str, desc: ModelDescription | None = None, **overrides) -> dict:
    result = manoeuvres.run(manoeuvres.Manoeuvre(**{**CASES[name], **overrides}), desc=desc)
    h, s = result.history, result.summary
    t = np.arange(0.0, h["t"][-1] + 1e-9, SAMPLE)
    return {"case": name, "config": CASES[name],
            "scalars": {k: s.get(k, float("nan")) for k in SCALARS},
            "t": t.tolist(), "channels": {c: np.interp(t, h["t"], h[c]).tolist() for c in CHANNELS}}


def compare(reference: dict, current: dict) -> list[tuple[str, float, float, str]]:
    """(check, difference, tolerance, where) for every scalar and channel; NaN on both sides is equal."""
    checks = []
    for key in SCALARS:
        a, b = reference["scalars"][key], current["scalars"][key]
        diff = 0.0 if (np.isnan(a) and np.isnan(b)) else abs(b - a)
        checks.append((key, float("inf") if np.isnan(diff) else diff, TOLERANCES[key], ""))
    # channels over the common time span (a different stopping time is caught by the scalars)
    n = min(len(reference["t"]), len(current["t"]))
    for key in CHANNELS:
        a, b = np.asarray(reference["channels"][key][:n]), np.asarray(current["channels"][key][:n])
        diff = np.abs(b - a)
        diff[~np.isfinite(diff)] = np.inf
        k = int(np.argmax(diff))
        checks.append((key, float(diff[k]), TOLERANCES[key], f"at t = {reference['t'][k]:.2f} s"))
    return checks


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m example_hosts.regression",
                                description="Short braking manoeuvres through the FMU against stored references.")
    p.add_argument("--update", action="store_true", help="rerun and rewrite the references (after an intended change)")
    p.add_argument("--cases", default=",".join(CASES), help="comma-separated subset (default: all)")
    p.add_argument("--references", default=str(REFERENCES), help="folder of the reference JSON files")
    p.add_argument("--fmu", default=None, help="FMU to check (default: dist/OffroadTire.fmu, built if missing)")
    return p


@guarded
def main(argv=None):
    p = parser()
    args = p.parse_args(argv)
    names = [n.strip() for n in args.cases.split(",") if n.strip()]
    unknown = [n for n in names if n not in CASES]
    if unknown or not names:
        p.error(f"argument --cases: {unknown or args.cases!r} not known; allowed: {', '.join(CASES)}")
    folder = Path(args.references)
    desc = ModelDescription(ensure_fmu(args.fmu))
    failures, start = [], time.perf_counter()
    try:
        for name in names:
            current = run_case(name, desc, fmu=str(desc.path))
            path = folder / f"{name}.json"
            if args.update:
                folder.mkdir(parents=True, exist_ok=True)
                path.write_text(json.dumps(current, indent=1) + "\n")
                s = current["scalars"]
                print(f"updated {path}: braking distance {s['braking_distance']:.4f} m, "
                      f"stopping time {s['stopping_time']:.3f} s")
                continue
            if not path.exists():
                failures.append(f"{name}: no reference {path} (run with --update to create it)")
                continue
            reference = json.loads(path.read_text())
            if reference["config"] != CASES[name]:
                failures.append(f"{name}: the reference was made with another case definition; rerun --update")
                continue
            for key, diff, tol, where in compare(reference, current):
                ok = diff <= tol
                print(f"  {'ok  ' if ok else 'FAIL'} {name:14s} {key:18s} |diff| = {diff:10.4g} {unit(key):5s} "
                      f"(tolerance {tol:g}) {where}")
                if not ok:
                    failures.append(f"{name}: {key} differs by {diff:.4g} {unit(key)} {where} "
                                    f"(tolerance {tol:g} {unit(key)})")
    finally:
        desc.cleanup()
    print(f"regression: {len(names)} cases in {time.perf_counter() - start:.1f} s")
    if failures:
        print("REGRESSION FAILED:\n  " + "\n  ".join(failures) + "\nIf the change is intended, regenerate the "
              "references with: python -m example_hosts.regression --update", file=sys.stderr)
        raise SystemExit(1)
    if not args.update:
        print("regression: all channels within tolerance")


if __name__ == "__main__":
    main()

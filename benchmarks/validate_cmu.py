"""Validate the built FMU against the CMU smooth-wheel trials (Pavlov & Johnson, robomechanics/3d-terramechanics).

Reads ../shared/validation/cmu_smooth_wheel/trials.csv in place (says so and exits if it is absent). For each trial
the built FMU (dist/OffroadTire.fmu) runs in load mode with the trial's wheel.vx, wheel.vy, wheel.omega and wheel.Fz,
wheel.z = 0, wheel.yaw = 0, and is stepped until Fx and Fy are steady (the largest change over the last second of
the run is printed; the relaxation and bulldozing lengths are set to 10 mm, which changes how soon, not where, the
run settles). `low_speed` is set to its minimum, 1e-4 m/s: its default (0.05 m/s) is above this rig's
10 mm/s carriage speed (it only matters with `tire_dynamics = "fade"`, where it fades the forces).

Prints the normalised force error NFE = sqrt(mean |F_pred - F_meas|^2) / sqrt(mean |F_meas|^2) for Fx, Fy and the
vector, per slip angle and per slip, the sinkage trend, and draws measured against predicted under docs/figures/.

    .venv/bin/python build_scripts/build_fmu.py
    .venv/bin/python benchmarks/validate_cmu.py [--soil cmu_sand_fitted] [--fmu dist/OffroadTire.fmu] [--no-plot]
"""

from __future__ import annotations

import argparse
import csv
import math
import pathlib
import shutil
import sys
import tempfile
from collections import defaultdict

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "validation" / "cmu_smooth_wheel" / "trials.csv"
TIRE = "cmu_k10_smooth_wheel"
LOW_SPEED = 1e-4  # the smallest allowed low_speed (see the module docstring)
# The lags only decide how soon the steady state is reached, not the state: a rigid smooth wheel has no carcass to
# wind up, so its relaxation and bulldozing lengths are those of the soil, of the order of its shear modulus K
RIG_LENGTH = 0.01  # m: tire.relaxation_length_x, tire.relaxation_length_y, tire.bulldozing_length
ZERO_FORCE = 1e-6  # N: a predicted force below this has no sign (the sign check)
DT, DURATION = 0.1, 150.0  # s: the deflection states (default) follow the soil shear: at 90 deg a locked wheel
# sliding sideways at 10 mm/s settles to 1e-4 N within about 120 s (1.2 m of travel)


def read_trials(path: pathlib.Path) -> list[dict]:
    if not path.exists():
        sys.exit(f"{path} not found: this benchmark needs the CMU smooth-wheel data "
                 "(../shared/validation/cmu_smooth_wheel/trials.csv next to the project)")
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


class Fmu:
    """The built FMU, extracted once; one instance per trial."""

    def __init__(self, path: pathlib.Path):
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.dir = extract(str(path), tempfile.mkdtemp())

    def run(self, soil: str, trial: dict, dt: float = DT, duration: float = DURATION) -> dict:
        fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                        modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="wheel")
        fmu.instantiate()
        try:
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.setString([self.vr["contact_mode"], self.vr["soil_file"], self.vr["tire_file"]], ["load", soil, TIRE])
            names = ["low_speed", "tire.relaxation_length_x", "tire.relaxation_length_y", "tire.bulldozing_length",
                     "wheel.vx", "wheel.vy", "wheel.omega", "wheel.Fz", "wheel.z", "wheel.yaw"]
            values = [LOW_SPEED, RIG_LENGTH, RIG_LENGTH, RIG_LENGTH,
                      trial["v_x_m_s"], trial["v_y_m_s"], trial["omega_rad_s"], trial["Fz_N"], 0.0, 0.0]
            fmu.setReal([self.vr[n] for n in names], values)
            fmu.exitInitializationMode()
            out = ["Fx", "Fy", "Fz", "sinkage", "bulldozing_force", "lateral_shear_force"]
            refs = [self.vr[n] for n in out]
            history = []
            t = 0.0
            while t < duration - 1e-9:
                fmu.doStep(t, dt)
                t += dt
                history.append(fmu.getReal(refs))
            last = np.array(history[-max(2, int(round(1.0 / dt))):])
            result = dict(zip(out, history[-1]))
            result["unsteady"] = float(np.max(np.ptp(last[:, :2], axis=0)))  # N over the last second
            return result
        finally:
            try:
                fmu.terminate()
            finally:
                fmu.freeInstance()

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)


def nfe(measured: np.ndarray, predicted: np.ndarray) -> float:
    measured, predicted = np.atleast_2d(measured.T).T, np.atleast_2d(predicted.T).T
    return math.sqrt(np.mean(np.sum((predicted - measured) ** 2, axis=1)) / np.mean(np.sum(measured**2, axis=1)))


def slip_class(trial: dict) -> float:
    return round(trial["slip_travel"], 1) + 0.0


def report(trials, results) -> dict:
    meas = np.array([(t["Fx_N"], t["Fy_N"]) for t in trials])
    pred = np.array([(r["Fx"], r["Fy"]) for r in results])

    def line(label, sel):
        m, p = meas[sel], pred[sel]
        return (f"{label:<14} {int(np.sum(sel)):>4} {nfe(m[:, 0], p[:, 0]):>7.3f} {nfe(m[:, 1], p[:, 1]):>7.3f} "
                f"{nfe(m, p):>7.3f}")

    beta = np.array([t["beta_deg"] for t in trials])
    slip = np.array([slip_class(t) for t in trials])
    print(f"{'set':<14} {'n':>4} {'NFE Fx':>7} {'NFE Fy':>7} {'vector':>7}")
    print(line("all", np.ones(len(trials), bool)))
    for b in sorted(set(beta)):
        print(line(f"beta {b:g} deg", beta == b))
    for s in sorted(set(slip)):
        print(line(f"slip {s:+.1f}", slip == s))
    # sign check where the measured force exceeds 1 N; a prediction that is zero to rounding (the faded Fx of the
    # locked wheel at 90 deg is 1e-13 N) has no sign and counts as wrong
    wrong = [(t, c, r[c]) for t, r in zip(trials, results) for c in ("Fx", "Fy")
             if abs(t[f"{c}_N"]) > 1.0 and (abs(r[c]) < ZERO_FORCE or t[f"{c}_N"] * r[c] < 0.0)]
    # at zero slip angle the model's Fy is 0 by symmetry; a measured |Fy| > 1 N there is the rig's, not a slip's
    symmetric = [w for w in wrong if w[1] == "Fy" and w[0]["beta_deg"] == 0.0]
    others = [w for w in wrong if w not in symmetric]
    print(f"wrong sign where |F_meas| > 1 N: {len(others)}; and {len(symmetric)} Fy at beta 0, where the model's Fy "
          "is 0 by symmetry")
    for t, c, predicted in others:
        print(f"  trial {int(t['trial']):>3} {c} beta {t['beta_deg']:>4g} deg slip {t['slip_travel']:+.2f}: measured "
              f"{t[f'{c}_N']:+7.2f} N, FMU {predicted:+7.2f} N")
    print(f"largest change of Fx, Fy over the last second (or two steps) of a run: "
          f"{max(r['unsteady'] for r in results):.2e} N")
    print("sinkage trend (mean per slip angle, mm): measured (source, includes its offset) / predicted")
    for b in sorted(set(beta)):
        sel = beta == b
        print(f"  beta {b:>4g} deg: {np.mean([t['sinkage_mm'] for t, k in zip(trials, sel) if k]):6.1f} / "
              f"{1e3 * np.mean([r['sinkage'] for r, k in zip(results, sel) if k]):6.1f}")
    return {"vector": nfe(meas, pred)}


def plot(trials, results, soil: str, folder: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = defaultdict(list)
    for t, r in zip(trials, results):
        groups[t["beta_deg"]].append((t["slip_travel"], t["Fx_N"], t["Fy_N"], r["Fx"], r["Fy"]))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (b, rows) in enumerate(sorted(groups.items())):
        rows = np.array(sorted(rows))
        for ax, mi, pi in ((axes[0], 1, 3), (axes[1], 2, 4)):
            ax.plot(rows[:, 0], rows[:, mi], "o", color=colours[k], ms=4, label=f"measured {b:g} deg")
            ax.plot(rows[:, 0], rows[:, pi], "-", color=colours[k], label=f"FMU {b:g} deg")
    for ax, name in zip(axes, ("Fx (N)", "Fy (N)")):
        ax.set_xlabel("slip (source's travel slip)")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7, ncol=2)
    fig.suptitle(f"CMU smooth wheel in sand: measured vs the FMU in load mode, soil {soil}")
    fig.tight_layout()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"cmu_validation_{soil}.png"
    fig.savefig(path, dpi=110)
    print(f"figure: {path.relative_to(ROOT)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--soil", default="cmu_sand_fitted")
    parser.add_argument("--fmu", default=str(ROOT / "dist" / "OffroadTire.fmu"))
    parser.add_argument("--data", default=str(DATA))
    parser.add_argument("--no-plot", action="store_true")
    parser.add_argument("--dt", type=float, default=DT, help="communication step (s)")
    parser.add_argument("--duration", type=float, default=DURATION, help="simulated time per trial (s)")
    args = parser.parse_args()
    trials = read_trials(pathlib.Path(args.data))
    if not pathlib.Path(args.fmu).exists():
        sys.exit(f"{args.fmu} not found: build it first (.venv/bin/python build_scripts/build_fmu.py)")
    fmu = Fmu(pathlib.Path(args.fmu))
    results, refused = [], []
    try:
        for t in trials:
            try:
                results.append(fmu.run(args.soil, t, args.dt, args.duration))
            except Exception as exc:  # a refused trial is a failure of the model: count and name it
                refused.append((int(t["trial"]), str(exc)))
                results.append({"Fx": math.nan, "Fy": math.nan, "sinkage": math.nan, "unsteady": math.nan})
    finally:
        fmu.close()
    print(f"soil {args.soil}, tire {TIRE}, {len(trials)} trials, FMU {args.fmu}, low_speed {LOW_SPEED:g} m/s")
    print(f"refused: {len(refused)}" + (f" {refused[:5]}" if refused else ""))
    kept = [(t, r) for t, r in zip(trials, results) if math.isfinite(r["Fx"])]
    report([t for t, _ in kept], [r for _, r in kept])
    if not args.no_plot:
        plot([t for t, _ in kept], [r for _, r in kept], args.soil, ROOT / "docs" / "figures")


if __name__ == "__main__":
    main()

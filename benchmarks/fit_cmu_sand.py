"""Fit the soil parameters of `cmu_sand_fitted` to the CMU smooth-wheel development trials.

Reads ../shared/validation/cmu_smooth_wheel/trials.csv in place (says so and exits if it is absent). Only soil
parameters are fitted, within physically plausible bounds for a dry sand (friction angle 27-40 deg, cohesion
0-1.5 kPa, shear modulus 5-40 mm); the wheel is the catalogue's `cmu_k10_smooth_wheel`. No parameter depends on the
slip angle or on the trial. The model is the steady state the FMU settles to in load mode (validate_cmu.py checks
that through the built FMU): the same slip, lateral slip and load as transient.TransientTire takes from the trial.

    .venv/bin/python benchmarks/fit_cmu_sand.py          # prints the fitted values (TOML lines) and the NFE
    .venv/bin/python benchmarks/fit_cmu_sand.py --fit-betas 0,60   # split check: fit on some slip angles,
                                                                   # score the others
"""

from __future__ import annotations

import argparse
import csv
import math
import pathlib
import sys

import numpy as np
from scipy.optimize import least_squares

from offroad_tire.catalogue import load_soil, load_tire
from offroad_tire.steady import OperatingPoint, SteadyTire

DATA = pathlib.Path(__file__).resolve().parents[1] / ".." / "shared" / "validation" / "cmu_smooth_wheel" / "trials.csv"
LOW_SPEED = 1e-4  # the FMU's low_speed as validate_cmu.py sets it

# name, unit of the TOML line, scale to SI, lower, upper (physically plausible for a dry sand: Wong's sands have
# n 0.8-1.6 and k_phi up to a few 1e3 kN/m^(n+2); friction 27-40 deg, apparent cohesion at most 1.5 kPa)
FITTED = [
    ("k_phi", "kN/m^(n+2)", 1e3, 500.0, 2e4),
    ("n", "1", 1.0, 0.8, 1.6),
    ("n_1", "1", 1.0, 0.0, 1.5),
    ("n_2", "1", 1.0, 0.0, 1.5),
    ("n_3", "1", 1.0, 0.0, 1.5),
    ("cohesion", "kPa", 1e3, 0.0, 1.5),
    ("friction_angle", "deg", math.pi / 180.0, 27.0, 40.0),
    ("K_x", "mm", 1e-3, 5.0, 40.0),
    ("exit_ratio_0", "1", 1.0, 0.0, 0.8),
    ("exit_ratio_1", "1", 1.0, -1.0, 1.0),
    ("lateral_sweep", "1", 1.0, 0.2, 30.0),
    ("c_0", "1", 1.0, 0.1, 0.6),
    ("c_1", "1", 1.0, 0.0, 0.5),
]
# The measured sinkage includes the rig's start offset (README of the data): only its trend is fitted, as the
# deviation of each trial from the mean over all trials, weighted below the forces
SINKAGE_WEIGHT = 1.0


def read_trials(path: pathlib.Path = DATA) -> list[dict]:
    if not path.exists():
        sys.exit(f"{path} not found: the CMU smooth-wheel data (../shared/validation/cmu_smooth_wheel) is needed")
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def operating_point(trial: dict, radius: float) -> OperatingPoint:
    """The steady operating point transient.TransientTire reaches for this trial's wheel inputs."""
    v_x, v_y, roll = trial["v_x_m_s"], trial["v_y_m_s"], trial["omega_rad_s"] * radius
    slip = max(-1.0, min(1.0, (roll - v_x) / max(abs(roll), v_x, LOW_SPEED)))
    tan_a = max(-1e3, min(1e3, v_y / max(v_x, LOW_SPEED)))
    lateral = tan_a * max(v_x, LOW_SPEED) / max(v_x, roll, LOW_SPEED)
    return OperatingPoint(slip, math.atan(tan_a), sinkage_slip=slip, lateral_slip=lateral)


def low_speed_fade(trial: dict, radius: float) -> tuple[float, float]:
    """The share of the steady (Fx, Fy) the FMU returns for this trial (transient.TransientTire, docs/fmu.md
    "Behaviour over time"): with `tire_dynamics = "fade"` Fx fades with the longitudinal motion max(v_x, omega R),
    Fy with any motion; the default deflection states weight the steady forces by the same motions (checked
    through the FMU by tests/test_measured_wheel.py). It is 1 on this rig except for the locked wheel at 90 deg
    (v_x = 0, omega = 0), whose Fx the FMU returns as 0: without it the fit took
    the steady core's -16 N there (the compaction resistance of the slip 0 / low_speed = 0 that a wheel with no
    longitudinal motion is posed at), which the FMU never returns."""
    v_x, v_y, roll = trial["v_x_m_s"], trial["v_y_m_s"], abs(trial["omega_rad_s"] * radius)
    return min(1.0, max(v_x, roll) / LOW_SPEED), min(1.0, max(v_x, roll, abs(v_y)) / LOW_SPEED)


def predict(soil, trials, tire=None) -> np.ndarray:
    """(Fx, Fy, sinkage) per trial, as the FMU in load mode settles to them (validate_cmu.py measures the FMU)."""
    tire = tire or load_tire("cmu_k10_smooth_wheel")
    model = SteadyTire(tire, soil)
    out = []
    for t in trials:
        try:
            st = model.at_load(t["Fz_N"], operating_point(t, tire.unloaded_radius))
            fade_x, fade_y = low_speed_fade(t, tire.unloaded_radius)
            out.append((st.Fx * fade_x, st.Fy * fade_y, st.sinkage))
        except ValueError:
            out.append((math.nan, math.nan, math.nan))
    return np.array(out)


def nfe(measured: np.ndarray, predicted: np.ndarray) -> float:
    """sqrt(mean |F_pred - F_meas|^2) / sqrt(mean |F_meas|^2) over the rows (vectors: the columns summed)."""
    measured, predicted = np.atleast_2d(measured.T).T, np.atleast_2d(predicted.T).T
    return math.sqrt(np.mean(np.sum((predicted - measured) ** 2, axis=1)) / np.mean(np.sum(measured**2, axis=1)))


def soil_with(base, x):
    values = {name: value * scale for (name, _, scale, _, _), value in zip(FITTED, x)}
    values["K_y"] = values["K_x"]
    values["n_0"] = values["n"]
    return base.replace(**values)


def main() -> None:
    parser = argparse.ArgumentParser(description="fit cmu_sand_fitted's soil parameters")
    parser.add_argument("--fit-betas", default="", help="comma-separated slip angles (deg) to fit; default all")
    parser.add_argument("--keep", default="", help="comma-separated parameters kept at cmu_sand_pavlov2022's values")
    args = parser.parse_args()
    global FITTED
    FITTED = [f for f in FITTED if f[0] not in set(args.keep.split(","))]
    everything = read_trials()
    betas = {float(b) for b in args.fit_betas.split(",") if b}
    trials = [t for t in everything if not betas or t["beta_deg"] in betas]
    held = [t for t in everything if betas and t["beta_deg"] not in betas]
    measured = np.array([(t["Fx_N"], t["Fy_N"]) for t in trials])
    base = load_soil("cmu_sand_pavlov2022")
    scale = math.sqrt(np.mean(np.sum(measured**2, axis=1)))

    sinkage = np.array([t["sinkage_mm"] * 1e-3 for t in trials])
    sinkage_trend = sinkage - sinkage.mean()
    sinkage_scale = math.sqrt(np.mean(sinkage_trend**2))

    def residual(x):
        pred = predict(soil_with(base, x), trials)
        r = np.nan_to_num((pred[:, :2] - measured) / scale, nan=10.0).ravel()
        z = pred[:, 2] - np.nanmean(pred[:, 2])
        rz = SINKAGE_WEIGHT * np.nan_to_num((z - sinkage_trend) / sinkage_scale, nan=10.0)
        return np.concatenate([r, rz])

    x0 = np.array([getattr(base, name) / s for name, _, s, _, _ in FITTED])
    x0 = np.clip(x0, [lo for *_, lo, _ in FITTED], [hi for *_, hi in FITTED])
    x0[0] = min(max(x0[0], 500.0), 1e5)
    fit = least_squares(residual, x0, bounds=([f[3] for f in FITTED], [f[4] for f in FITTED]),
                        x_scale="jac", diff_step=1e-3, max_nfev=200)
    soil = soil_with(base, fit.x)
    pred = predict(soil, trials)
    print(f"vector NFE {nfe(measured, pred[:, :2]):.3f} (Fx {nfe(measured[:, 0], pred[:, 0]):.3f}, "
          f"Fy {nfe(measured[:, 1], pred[:, 1]):.3f}) on {len(trials)} development trials; sinkage trend "
          f"rms error {1e3 * math.sqrt(np.mean((pred[:, 2] - pred[:, 2].mean() - sinkage_trend) ** 2)):.1f} mm")
    if held:
        m_held = np.array([(t["Fx_N"], t["Fy_N"]) for t in held])
        p_held = predict(soil, held)[:, :2]
        print(f"held-out slip angles: vector NFE {nfe(m_held, p_held):.3f} on {len(held)} trials")
    for (name, unit, s, _, _), value in zip(FITTED, fit.x):
        print(f'{name:<14} = {{ value = {value:.4g}, unit = "{unit}" }}')


if __name__ == "__main__":
    main()

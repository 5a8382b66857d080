"""PNG figures of the hosts (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .vehicle import WHEELS

WHEEL_STYLE = {"fl": ("C0", "-"), "fr": ("C1", "--"), "rl": ("C2", "-"), "rr": ("C3", "--")}
SIGNS = "ISO 8855, forces of the ground on the wheel in the wheel frame; Wong slip, < 0 braking"


def _per_wheel(ax, h, name, scale=1.0, t0=0.0):
    for w in WHEELS:
        color, style = WHEEL_STYLE[w]
        ax.plot(h["t"] - t0, h[f"{name}_{w}"] * scale, color=color, linestyle=style, label=w.upper(), lw=1.1)


def _mark_brake(axes, t_brake, t_stop):
    for ax in axes:
        ax.axvline(0.0, color="0.5", lw=0.8, ls=":")
        if t_stop is not None:
            ax.axvline(t_stop, color="k", lw=0.8, ls=":")
        ax.grid(alpha=0.3)


def manoeuvre_figure(result, path: Path) -> None:
    """Time histories of one run; time is counted from brake start (dotted lines: brake start, standstill)."""
    h, s, c = result.history, result.summary, result.config
    t_brake = s["brake_start"]
    t_stop = s["stopping_time"] if s["stopped"] else None
    curve = c["kind"] == "curve"
    fig, axes = plt.subplots(3, 3 if curve else 2, figsize=(15 if curve else 11, 10))
    axes = axes.ravel()
    t = h["t"] - t_brake
    ax = axes[0]
    ax.plot(t, h["speed"] * 3.6, "k", label="speed (km/h)")
    ax.set_ylabel("speed (km/h)")
    ax2 = ax.twinx()
    ax2.plot(t, h["brake_cmd"], "C3", lw=1, label="brake torque per wheel")
    ax2.set_ylabel("brake torque per wheel (N m)", color="C3")
    ax.set_title("speed and brake torque")
    panels = [("slip", 1.0, "wheel slip ratio (relaxed, FMU)"), ("sinkage", 100.0, "sinkage (cm)"),
              ("Fx", 1e-3, "Fx (kN)"), ("Fz", 1e-3, "Fz (kN)")]
    if curve:
        panels += [("Fy", 1e-3, "Fy (kN)")]
    for ax, (name, scale, label) in zip(axes[1:], panels):
        _per_wheel(ax, h, name, scale, t_brake)
        ax.set_title(label)
    axes[1].legend(fontsize=8, ncol=2)
    ax = axes[len(panels) + 1]
    ax.plot(t, h["path_s"] - np.interp(t_brake, h["t"], h["path_s"]), "k")
    ax.set_title("distance from brake start (m)" + (" along the path" if curve else ""))
    used = len(panels) + 2
    if curve:
        ax = axes[used]
        ax.plot(t, np.degrees(h["yaw_rate"]), "k", label="yaw rate (deg/s)")
        ax.plot(t, h["path_dev"] * 100, "C3", label="path deviation (cm, + inside)")
        ax.plot(t, np.degrees(h["steer"]), "C0", label="steer (deg)")
        ax.set_title("yaw rate, path deviation, steer")
        ax.legend(fontsize=8)
        used += 1
    _mark_brake(axes[:used], t_brake, t_stop)
    for ax in axes[:used]:
        ax.set_xlabel("time from brake start (s)")
    for ax in axes[used:]:
        ax.axis("off")
    title = (f"{c['kind']} braking, soil {c['soil']}, {c['torque']:.0f} N m per wheel (ramp {c['ramp']} s), "
             f"from {s['speed_at_brake'] * 3.6:.1f} km/h: ")
    title += (f"distance {s['braking_distance']:.2f} m, time {s['stopping_time']:.2f} s" if s["stopped"]
              else "did not stop")
    fig.suptitle(title + "\n" + SIGNS, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def sweep_figure(rows: list[dict], kind: str, path: Path, ramp: float = 0.2, speed_kmh: float = 15.0) -> None:
    """Braking distance, stopping time and locked-wheel share vs brake torque, one line per soil."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    soils = list(dict.fromkeys(r["soil"] for r in rows))
    for k, soil in enumerate(soils):
        sel = sorted((r for r in rows if r["soil"] == soil), key=lambda r: r["torque"])
        tq = [r["torque"] for r in sel]
        for ax, key in zip(axes, ("braking_distance", "stopping_time", "locked_time_fraction")):
            ax.plot(tq, [r[key] for r in sel], "o-", ms=4, color=f"C{k}", label=Path(soil).stem)
    labels = ["braking distance (m)" + (" along the path" if kind == "curve" else ""), "stopping time (s)",
              "share of the braking time a wheel is locked (mean of 4)"]
    for ax, label in zip(axes, labels):
        ax.set_xlabel("brake torque per wheel (N m)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.set_ylim(bottom=0)
    axes[0].legend(fontsize=9)
    what = "on the 10 m circle" if kind == "curve" else "straight line"
    fig.suptitle(f"{kind} braking ({what}) from {speed_kmh:g} km/h, brake torque ramped over {ramp:g} s, 4x4 on four FMU "
                 f"tires: braking distance vs brake torque (cf. seed 001 Fig. 8)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)

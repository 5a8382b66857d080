"""Figures drawn from a saved study file (never from the computation in memory), so any saved study can be
redrawn: traction envelopes and DP/W, Fy/W against slip per soil for maps; braking distance against torque and
soil for sweeps; time histories of one braking run (the host's figure, example_hosts.plots); the rig's curves
(the host's figure, example_hosts.rig)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .store import open_study  # noqa: E402

CONVENTION = "ISO wheel frame (x fwd, y left, z up), forces on the wheel; Wong slip s < 0 braking; F_y opposes alpha"


def draw(path: Path | str, out: Path | str | None = None) -> list[Path]:
    """All figures of the study saved at ``path``, as PNG next to it (or in ``out``)."""
    try:
        ds = open_study(path)
    except (ValueError, TypeError, OSError) as exc:  # not netCDF, truncated, unreadable
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(f"{path}: not a study file written by offroad-tire (netCDF3): {first}") from None
    out = Path(out) if out else Path(path).parent
    out.mkdir(parents=True, exist_ok=True)
    if ds.attrs.get("study") == "map":
        return [map_envelopes(ds, out / "map_envelopes.png"), map_ratios(ds, out / "map_ratios.png")]
    if ds.attrs.get("study") == "sweep":
        return [sweep_distance(ds, out / f"braking_sweep_{ds.attrs['manoeuvre']}.png")]
    if ds.attrs.get("study") == "brake":
        return [brake_histories(ds, out / f"{ds.attrs['manoeuvre']}_braking.png")]
    if ds.attrs.get("study") == "rig":
        return [rig_curves(ds, out / f"{Path(path).stem}.png")]
    raise ValueError(f"{path}: attribute study = {ds.attrs.get('study')!r}; expected 'map', 'sweep', 'brake' or "
                     "'rig'")


def brake_histories(ds, path: Path) -> Path:
    from example_hosts.plots import manoeuvre_figure

    from .brake import result_from
    manoeuvre_figure(result_from(ds), path)
    return path


def rig_curves(ds, path: Path) -> Path:
    from example_hosts.rig import _figure

    from .rig_cmd import rows_from
    a = ds.attrs
    title = (f"FMU test rig (load mode), soil {Path(a['soil_file']).stem}, F_z = {a['rig_load_N']:.0f} N, "
             f"{a['rig_speed_m_s'] * 3.6:.0f} km/h")
    deg = np.degrees(1.0)
    if a["family"] == "longitudinal":
        _figure(rows_from(ds), "slip_ratio_cmd", "slip_angle_cmd",
                [("Fx", "F_x (kN)", 1e-3), ("Fy", "F_y (kN)", 1e-3), ("sinkage", "sinkage (cm)", 100.0)],
                path, title, curve_label=lambda v: f"alpha = {v * deg:.0f} deg")
    else:
        _figure(rows_from(ds), "slip_angle_cmd", "slip_ratio_cmd",
                [("Fy", "F_y (kN)", 1e-3), ("Mz", "M_z (N m)", 1.0), ("sinkage", "sinkage (cm)", 100.0)],
                path, title, x_scale=deg, curve_label=lambda v: f"s = {v:+.2f}")
    return path


def _first(ds, pose: str):
    """Inflation and pass at their first value (the figures show the load/slip plane)."""
    return ds.isel(inflation_pressure=0, **{"pass": 0}), pose


def _pose(ds) -> str:
    return "load" if "load" in ds.dims else "hub_height"


def _pose_label(pose: str, value: float) -> str:
    return f"{value / 1e3:.1f} kN" if pose == "load" else f"h = {value * 100:.1f} cm"


def map_envelopes(ds, path: Path) -> Path:
    """Fx against Fy over all slip ratios and slip angles, per soil, one colour per load: the traction envelope."""
    pose = _pose(ds)
    sel = ds.isel(inflation_pressure=0, **{"pass": 0})
    soils = list(sel.soil.values)
    fig, axes = plt.subplots(1, len(soils), figsize=(5.2 * len(soils), 4.8), squeeze=False)
    for ax, soil in zip(axes[0], soils):
        for k, value in enumerate(sel[pose].values):
            one = sel.sel(soil=soil).sel({pose: value})
            for j in range(one.sizes["slip_angle"]):  # lines of constant slip angle, slip ratio along each
                line = one.isel(slip_angle=j)
                ax.plot(line.Fx / 1e3, line.Fy / 1e3, "-", color=f"C{k}", lw=1.0,
                        label=_pose_label(pose, value) if j == 0 else None)
        ax.set_title(str(soil), fontsize=10)
        ax.set_xlabel("F_x drawbar pull (kN)")
        ax.set_ylabel("F_y lateral force (kN)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"traction envelopes, tire {ds.attrs.get('tire_name', '')}: lines of constant slip angle "
                 f"over slip ratio\n{CONVENTION}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def map_ratios(ds, path: Path) -> Path:
    """DP/W against slip ratio (smallest |slip angle|) and Fy/W against slip angle (slip ratio nearest 0)."""
    pose = _pose(ds)
    sel = ds.isel(inflation_pressure=0, **{"pass": 0})
    soils = list(sel.soil.values)
    a0 = int(np.argmin(np.abs(sel.slip_angle.values)))
    s0 = int(np.argmin(np.abs(sel.slip_ratio.values)))
    fig, axes = plt.subplots(2, len(soils), figsize=(5.2 * len(soils), 8.0), squeeze=False)
    for col, soil in enumerate(soils):
        for k, value in enumerate(sel[pose].values):
            one = sel.sel(soil=soil).sel({pose: value})
            lon, lat = one.isel(slip_angle=a0), one.isel(slip_ratio=s0)
            axes[0, col].plot(lon.slip_ratio, lon.drawbar_pull_ratio, "o-", ms=3, color=f"C{k}",
                              label=_pose_label(pose, value))
            axes[1, col].plot(np.degrees(lat.slip_angle), lat.lateral_force_ratio, "o-", ms=3, color=f"C{k}",
                              label=_pose_label(pose, value))
        axes[0, col].set_title(f"{soil}: DP/W at alpha = {np.degrees(sel.slip_angle.values[a0]):.0f} deg",
                               fontsize=10)
        axes[1, col].set_title(f"{soil}: F_y/W at s = {sel.slip_ratio.values[s0]:+.2f}", fontsize=10)
        axes[0, col].set_xlabel("slip ratio s (Wong)")
        axes[1, col].set_xlabel("slip angle alpha (deg)")
        axes[0, col].set_ylabel("DP/W = F_x / F_z")
        axes[1, col].set_ylabel("F_y / F_z")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.suptitle(f"drawbar pull and lateral force ratios, tire {ds.attrs.get('tire_name', '')}\n{CONVENTION}",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def sweep_distance(ds, path: Path) -> Path:
    """Braking distance, stopping time and locked share against brake torque, one line per vehicle, soil and
    speed."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    keys = (("braking_distance", "braking distance (m)" + (" along the path" if ds.attrs["manoeuvre"] == "curve"
                                                          else "")),
            ("stopping_time", "stopping time (s)"),
            ("locked_time_fraction", "share of the braking time a wheel is locked (mean of 4)"))
    k = 0
    for vehicle in ds.vehicle.values:
        for soil in ds.soil.values:
            for speed in ds.speed.values:
                one = ds.sel(vehicle=vehicle, soil=soil, speed=speed)
                label = (f"{vehicle}, " if ds.sizes["vehicle"] > 1 else "") + f"{soil}" + (
                    f", {speed * 3.6:.0f} km/h" if ds.sizes["speed"] > 1 else "")
                for ax, (key, _) in zip(axes, keys):
                    ax.plot(one.torque, one[key], "o-", ms=4, color=f"C{k % 10}", label=label)
                k += 1
    for ax, (_, label) in zip(axes, keys):
        ax.set_xlabel("brake torque per wheel (N m)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.set_ylim(bottom=0)
    axes[0].legend(fontsize=9)
    speeds = ", ".join(f"{v * 3.6:g}" for v in ds.speed.values)
    fig.suptitle(f"{ds.attrs['manoeuvre']} braking from {speeds} km/h, torque ramped over {ds.attrs['ramp_s']:g} s, "
                 "4x4 on four FMU tires: braking distance vs brake torque (cf. seed 001 Fig. 8)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path

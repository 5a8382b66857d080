"""The two braking manoeuvres of seed 001 section 3.5 (reference section 11.5), run as a lockstep co-simulation.

Both start at the cruise speed (15 km/h, seed 001 / reference 11.1) with a speed controller driving all four
wheels while the vehicle settles on the soil (straight, or on the 10 m circle under the path controller). At
``brake_start`` the drive torque is released and the brake torque, equal on the four wheels, ramps linearly
from 0 to ``torque`` over ``ramp`` seconds; the run ends ``hold`` seconds after standstill (to show the brake
holds the vehicle). Standstill: forward speed and wheel rolling speeds below ``STOP_SPEED``.

Approach ``"tow"`` (the default for the sand magic formula): the speed controller's force pulls the body
through the CG, as seed 001's FE runs prescribe the wheel-centre velocity, and the wheels roll free, or are driven
at a set slip (``drive_slip``; in the sand_mf curve the slip of least net resistance, SAND_MF_DRIVE_SLIP). Seed 001's
fitted motion resistance exceeds its gross traction at every slip (decision D13, docs/models.md), so a vehicle
on ``sand_mf`` cannot hold 15 km/h under its own drive torque; the tow is released over ``ramp`` as the brake
torque builds up, like the drive torque.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .fmu import DEFAULT_MODEL, ModelDescription, ensure_fmu
from .vehicle import DEFAULT_VEHICLE, OUTPUTS, WHEELS, Vehicle, load_vehicle

# Standstill: forward speed and every wheel's rolling speed below STOP_SPEED. With the FMU's default tire dynamics
# (deflection states) the tires hold their forces to rest and give the stop's carcass deflection back afterwards
# (a slow roll-back, docs/fmu.md); with tire_dynamics = "fade" the forces fade below low_speed (0.05 m/s) and the
# speed decays exponentially (time constant m low_speed / F, about 15 ms). 0.01 m/s ends either within a few steps. Sideways sliding is not part of the criterion: a skid
# in progress when forward motion ends is physical; it is reported (lateral_speed_at_stop, _at_end) instead.
STOP_SPEED = 0.01
# Towed sand_mf: the wheels are driven at the slip of least net resistance (seed 001's fits give the best net pull at
# SAE slip 0.30-0.45, Wong 0.23-0.31, at 6-8 kN), as a driver would; free-rolling wheels carry the full R_x = 0.7 F_z
# along the steered front wheels, which pushes the car out of the 10 m circle (docs/models.md).
SAND_MF_DRIVE_SLIP = 0.25
SPEED_GAINS = (4.0, 4.0)  # 1/s, 1/s^2: speed PI (as an acceleration demand), critically damped at 2 rad/s


@dataclass
class Manoeuvre:
    kind: str = "straight"  # "straight" or "curve"
    soil: str = "dry_sand_seed000"
    torque: float = 800.0  # N m, brake torque per wheel after the ramp
    ramp: float = 0.2  # s, brake torque build-up (and drive torque release)
    speed: float = 15.0 / 3.6  # m/s, cruise speed at brake start
    dt: float = 1e-3  # s, communication step
    settle: float | None = None  # s before braking; None: 1 s straight, 4 s curve
    radius: float = 10.0  # m, curve radius (left turn)
    t_max: float = 30.0  # s, give up if not stopped by then
    hold: float = 0.3  # s kept after standstill
    model: str = DEFAULT_MODEL
    vehicle: str = str(DEFAULT_VEHICLE)
    fmu: str | None = None
    approach: str | None = None  # "drive" or "tow"; None: "tow" for sand_mf (D13), "drive" otherwise
    drive_slip: float | None = None  # towed: Wong slip the wheels are driven at (0: free rolling; None: slip_target)

    @property
    def towed(self) -> bool:
        approach = self.approach or ("tow" if self.model == "sand_mf" else "drive")
        if approach not in ("drive", "tow"):
            raise ValueError(f"approach = {approach!r}; allowed: 'drive', 'tow'")
        return approach == "tow"

    @property
    def slip_target(self) -> float:
        """Wong slip the towed approach drives the wheels at: ``drive_slip``, or SAND_MF_DRIVE_SLIP in the sand_mf
        curve (the steered wheels need it); else 0, free rolling."""
        if self.drive_slip is not None:
            return self.drive_slip
        return SAND_MF_DRIVE_SLIP if self.model == "sand_mf" and self.kind == "curve" else 0.0

    @property
    def brake_start(self) -> float:
        if self.settle is not None:
            return self.settle
        return 1.0 if self.kind == "straight" else 4.0


@dataclass
class Result:
    config: dict
    summary: dict
    history: dict = field(repr=False)


class PathController:
    """Steering for a circle of radius R about (0, R), a left turn from the origin heading +x: kinematic
    feed-forward atan(L/R), a Stanley-type heading and front-axle cross-track law, yaw-rate damping against the
    reference u/R, and an integral of the CG's cross-track error that takes out the steady offset the tires'
    slip angles leave on soft soil. Gains tuned by hand on dry sand and Yolo loam (docs/hosts.md)."""

    K_HEAD, K_CROSS, K_INT, K_YAW, SOFT_SPEED = 1.0, 4.0, 0.5, 0.7, 1.0  # 1, 1/s, rad/(m s), s, m/s
    HOLD_SPEED = 1.0  # m/s: below it the steering is held, since a stopping vehicle cannot correct its path

    def __init__(self, radius: float, wheelbase: float, front: float):
        self.R, self.L, self.a = radius, wheelbase, front
        self.integral = 0.0
        self.last: float | None = None

    def geometry(self, x: float, y: float) -> tuple[float, float]:
        """(arc angle travelled from the start, cross-track error: positive inside / left of the path)."""
        dx, dy = x, y - self.R
        return math.atan2(dx, -dy), self.R - math.hypot(dx, dy)

    def command(self, veh: Vehicle, dt: float) -> float:
        if self.last is not None and veh.u < self.HOLD_SPEED:
            return self.last
        self.last = self._command(veh, dt)
        return self.last

    def _command(self, veh: Vehicle, dt: float) -> float:
        c, s = math.cos(veh.yaw), math.sin(veh.yaw)
        angle_f, err_f = self.geometry(veh.X + self.a * c, veh.Y + self.a * s)
        _, err = self.geometry(veh.X, veh.Y)
        self.integral += err * dt
        heading_err = math.remainder(angle_f - veh.yaw, 2 * math.pi)  # path tangent heading = arc angle
        return (math.atan(self.L / self.R) + self.K_HEAD * heading_err - self.K_INT * self.integral
                - math.atan(self.K_CROSS * err_f / (veh.u + self.SOFT_SPEED)) - self.K_YAW * (veh.r - veh.u / self.R))


CHANNELS = ["t", "x", "y", "yaw", "speed", "u", "v", "yaw_rate", "ax", "ay", "steer", "path_s", "path_dev",
            "brake_cmd", "drive"]
WHEEL_CHANNELS = ["omega", "slip", "slip_angle", "sinkage", "Fx", "Fy", "Fz", "My", "hub_z", "brake_torque",
                  "rut_in", "passes_in", "pass_count"]


def columns() -> list[str]:
    return CHANNELS + [f"{name}_{w}" for w in WHEELS for name in WHEEL_CHANNELS]


def run(m: Manoeuvre, desc: ModelDescription | None = None) -> Result:
    """Run one manoeuvre; ``desc`` lets a sweep reuse one extracted FMU."""
    if m.kind not in ("straight", "curve"):
        raise ValueError(f"kind = {m.kind!r}; allowed: 'straight', 'curve'")
    own = desc is None
    desc = desc or ModelDescription(ensure_fmu(m.fmu))
    params = load_vehicle(m.vehicle)
    curve = m.kind == "curve"
    ctrl = PathController(m.radius, params.wheelbase, params.cg_to_front_axle) if curve else None
    steer0 = math.atan(params.wheelbase / m.radius) if curve else 0.0
    wall = time.perf_counter()
    veh = Vehicle(params, desc, soil=m.soil, model_parameters=desc.model_parameters(m.model), dt=m.dt,
                  speed=m.speed, yaw_rate=m.speed / m.radius if curve else 0.0, steer=steer0)
    try:
        return _simulate(m, veh, ctrl, wall)
    finally:
        veh.close()
        if own:
            desc.cleanup()


def _simulate(m: Manoeuvre, veh: Vehicle, ctrl, wall: float) -> Result:
    p, dt, R = veh.p, m.dt, veh.radius
    t_brake = m.brake_start
    kp, ki = SPEED_GAINS
    # the speed integrator starts at the drive torque that holds the initial slip against the initial forces
    fx0, my0 = (sum(out[OUTPUTS.index(n)] for out in veh.out) for n in ("Fx", "My"))
    towed = m.towed
    integral = -(fx0 if towed else fx0 + my0 / R) / p.mass / ki
    tow = tow_at_brake = 0.0
    rows, steps = [], 0
    stop_time = stop_s = brake_s = None
    drive = drive_at_brake = [0.0] * 4
    turns = 0.0
    last_angle = 0.0
    n_max = round(m.t_max / dt)
    while steps < n_max:
        t = veh.time
        angle, dev = ctrl.geometry(veh.X, veh.Y) if ctrl else (0.0, veh.Y)  # deviation: + to the left
        if ctrl:  # unwrap the arc angle so the path distance keeps growing past half a circle
            turns += math.remainder(angle - last_angle, 2 * math.pi)
            last_angle = angle
        path_s = m.radius * turns if ctrl else veh.X
        if t < t_brake:
            err = m.speed - veh.u
            integral += err * dt
            force = p.mass * (kp * err + ki * integral)
            if towed:
                drive = _slip_drive(veh, drive, m.slip_target, dt)
                tow = force - sum(drive) / R  # the drive's own traction, so that the speed loop need not unwind it
            else:
                drive = [force * R / 4] * 4
            brake_cmd = 0.0
            drive_at_brake, tow_at_brake = drive, tow
        else:
            if brake_s is None:
                brake_s = path_s
            ramp = min(1.0, (t - t_brake) / m.ramp) if m.ramp > 0 else 1.0
            drive, brake_cmd = [d * (1.0 - ramp) for d in drive_at_brake], m.torque * ramp
            tow = tow_at_brake * (1.0 - ramp)
        # state at t with the FMU outputs of the step that ended at t (the initial equilibrium at t = 0)
        rows.append(_row(veh, t, path_s, dev, brake_cmd, sum(drive) / 4))
        if (stop_time is None and t >= t_brake and abs(veh.u) < STOP_SPEED
                and max(abs(w) for w in veh.omega) * R < STOP_SPEED):
            stop_time, stop_s = t, path_s
        if stop_time is not None and t >= stop_time + m.hold:
            break
        steer = ctrl.command(veh, dt) if ctrl else 0.0
        veh.step([brake_cmd] * 4, drive, steer, tow)
        steps += 1
    hist = {name: np.array(col) for name, col in zip(columns(), zip(*rows))}
    summary = _summary(m, hist, stop_time, stop_s, brake_s, time.perf_counter() - wall, steps)
    # how many FMU instances warned that an empirical fit (sand_mf) was evaluated outside its range and clamped
    # (each warns once; counted over all loggers, since the messages of the instances in one process can reach
    # another instance's logger)
    summary["fit_out_of_range"] = sum(text.count("outside the fitted") for tire in veh.tires
                                      for text in tire.texts())
    return Result(asdict(m), summary, hist)


SLIP_GAIN = 2e4  # N m per unit slip per s: integral drive-slip control, slow against the wheel spin dynamics


def _slip_drive(veh: Vehicle, drive: list[float], target: float, dt: float) -> list[float]:
    """Drive torques that hold every wheel at the Wong slip ``target`` (integral control on the FMU's
    slip_ratio output); none (free rolling) when ``target`` is 0."""
    if target == 0.0:
        return [0.0] * 4
    k = OUTPUTS.index("slip_ratio")
    return [max(d + SLIP_GAIN * (target - out[k]) * dt, 0.0) for d, out in zip(drive, veh.out)]


def _row(veh: Vehicle, t, path_s, dev, brake_cmd, drive) -> list:
    row = [t, veh.X, veh.Y, veh.yaw, veh.speed, veh.u, veh.v, veh.r, veh.ax, veh.ay, veh.steer, path_s, dev,
           brake_cmd, drive]
    o = {name: OUTPUTS.index(name) for name in ("Fx", "Fy", "Fz", "My", "sinkage", "slip_ratio", "slip_angle")}
    for i in range(4):
        out = veh.out[i]
        row += [veh.omega[i], out[o["slip_ratio"]], out[o["slip_angle"]], out[o["sinkage"]], out[o["Fx"]],
                out[o["Fy"]], out[o["Fz"]], out[o["My"]], veh.hub[i], veh.brake_torque[i], veh.rut_in[i],
                veh.passes_fed[i], veh.pass_count[i]]
    return row


def _summary(m: Manoeuvre, h: dict, stop_time, stop_s, brake_s, wall: float, steps: int) -> dict:
    t_brake = m.brake_start
    braking = h["t"] >= t_brake
    stopped = stop_time is not None
    moving = braking & (h["t"] < (stop_time if stopped else np.inf))
    out = {
        "stopped": stopped,
        "brake_start": t_brake,  # s
        "braking_distance": float(stop_s - brake_s) if stopped else float("nan"),  # m, along the path
        "stopping_time": float(stop_time - t_brake) if stopped else float("nan"),  # s, from brake start
        "speed_at_brake": float(np.interp(t_brake, h["t"], h["speed"])),
        "creep_after_stop": float(h["path_s"][-1] - stop_s) if stopped else float("nan"),  # m, during hold
        # sideways sliding left at standstill (m/s, m during hold): should be zero, see STOP_SPEED
        "lateral_speed_at_stop": float(abs(np.interp(stop_time, h["t"], h["v"]))) if stopped else float("nan"),
        # still sliding sideways at the end of the hold (a skid in progress when forward motion ends is physical)
        "lateral_speed_at_end": float(abs(h["v"][-1])) if stopped else float("nan"),
        "lateral_creep_after_stop": float(np.hypot(h["x"][-1] - np.interp(stop_time, h["t"], h["x"]),
                                                   h["y"][-1] - np.interp(stop_time, h["t"], h["y"])))
        if stopped else float("nan"),
        "peak_deceleration": float(-h["ax"][braking].min()) if braking.any() else float("nan"),
        "all_wheels_braked": bool(all((h[f"brake_torque_{w}"][braking] < 0).any() for w in WHEELS)),
        "wheels_locked": [w for w in WHEELS if (h[f"omega_{w}"][braking] == 0.0).any()],
        # share of the braking time (brake start to standstill) the wheels spend locked, mean of the four
        "locked_time_fraction": float(np.mean([(h[f"omega_{w}"][moving] == 0.0).mean() for w in WHEELS]))
        if moving.any() else float("nan"),
        "max_rear_passes": int(max(h[f"pass_count_{w}"].max() for w in ("rl", "rr"))),
        "max_sinkage": float(max(h[f"sinkage_{w}"].max() for w in WHEELS)),
        "finite": bool(all(np.isfinite(v).all() for v in h.values())),
        "wall_time": wall, "steps": steps,
    }
    if m.kind == "curve":
        dev = h["path_dev"]
        out["path_deviation_at_brake"] = float(np.interp(t_brake, h["t"], dev))
        out["max_path_deviation"] = float(np.abs(dev[braking]).max()) if braking.any() else float("nan")
        out["final_path_deviation"] = float(dev[-1])
        out["yaw_rate_at_brake"] = float(np.interp(t_brake, h["t"], h["yaw_rate"]))
    return out


def write_csv(result: Result, path: Path, every: int = 10) -> None:
    """Time histories, every ``every``-th communication step plus the last one."""
    h = result.history
    idx = np.unique(np.r_[np.arange(0, len(h["t"]), every), len(h["t"]) - 1])
    data = np.column_stack([h[c][idx] for c in columns()])
    np.savetxt(path, data, delimiter=",", header=",".join(columns()), comments="", fmt="%.9g")

"""Four-wheel vehicle for the braking hosts, with one OffroadTire FMU instance per wheel (kinematic mode).

Model (docs/hosts.md "Vehicle model"): a planar rigid body (x, y, yaw) in the ISO 8855 ground frame; a sprung
body with heave, pitch and roll on four vertical-slider corners (spring, damper, anti-roll bar per axle), so the
wheel loads follow braking and cornering through the suspension rather than a load-transfer formula; a hub with
one vertical degree of freedom per corner, whose height is the FMU input wheel.z and finds the depth that carries
its load (in kinematic mode the FMU returns Fz from that height, docs/fmu.md); four spinning wheels with brake
and drive torque; front steering with Ackermann geometry. Small body angles. Integration: semi-implicit
(symplectic) Euler with the FMU forces of the step, the usual explicit co-simulation coupling.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

from .fmu import HostError, ModelDescription, TireInstance
from .track import TrackMemory

G = 9.81
WHEELS = ("fl", "fr", "rl", "rr")
DEFAULT_VEHICLE = Path(__file__).resolve().parent / "data" / "suv_4x4.toml"

# allowed ranges of the vehicle file (SI); a value outside them is a typing error in the file, not a vehicle
PARAMETER_RANGES = {
    "mass": (300.0, 30000.0), "unsprung_mass": (5.0, 500.0), "yaw_inertia": (50.0, 1e5),
    "pitch_inertia": (50.0, 1e5), "roll_inertia": (20.0, 5e4), "wheel_inertia": (0.1, 50.0),
    "cg_to_front_axle": (0.2, 4.0), "cg_to_rear_axle": (0.2, 4.0), "cg_height": (0.2, 3.0),
    "track_front": (0.5, 3.0), "track_rear": (0.5, 3.0), "spring_front": (1e3, 1e6), "spring_rear": (1e3, 1e6),
    "damper_front": (10.0, 1e5), "damper_rear": (10.0, 1e5), "arb_front": (0.0, 1e6), "arb_rear": (0.0, 1e6),
    "max_steer": (0.05, 1.0), "steer_rate": (0.01, 10.0),
}


@dataclass(frozen=True)
class VehicleParams:
    name: str
    tire_file: str
    mass: float
    unsprung_mass: float
    yaw_inertia: float
    pitch_inertia: float
    roll_inertia: float
    wheel_inertia: float
    cg_to_front_axle: float
    cg_to_rear_axle: float
    cg_height: float
    track_front: float
    track_rear: float
    spring_front: float
    spring_rear: float
    damper_front: float
    damper_rear: float
    arb_front: float
    arb_rear: float
    max_steer: float
    steer_rate: float
    ackermann: bool

    @property
    def wheelbase(self) -> float:
        return self.cg_to_front_axle + self.cg_to_rear_axle


def load_vehicle(path: Path | str = DEFAULT_VEHICLE) -> VehicleParams:
    """Read a vehicle TOML file (example_hosts/data/suv_4x4.toml documents the keys)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"vehicle file {path}: {exc}") from None
    flat = {"name": data.get("name", path.stem)}
    for section in ("tire", "mass", "geometry", "suspension", "steering"):
        flat.update(data.get(section, {}))
    names = {f.name for f in fields(VehicleParams)}
    missing, unknown = names - set(flat), set(flat) - names
    if missing or unknown:
        raise ValueError(f"vehicle file {path}: missing keys {sorted(missing)}, unknown keys {sorted(unknown)}")
    for key, (low, high) in PARAMETER_RANGES.items():
        value = flat[key]
        if not isinstance(value, (int, float)) or not low <= value <= high:
            raise ValueError(f"vehicle file {path}: {key} = {value!r} outside the allowed range [{low:g}, {high:g}]")
        flat[key] = float(value)
    if 4 * flat["unsprung_mass"] >= flat["mass"]:
        raise ValueError(f"vehicle file {path}: 4 x unsprung_mass must be below mass")
    return VehicleParams(**flat)


INPUTS = ("wheel.x", "wheel.y", "wheel.z", "wheel.vx", "wheel.vy", "wheel.vz", "wheel.yaw", "wheel.omega",
          "terrain.rut_depth")
OUTPUTS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz", "sinkage", "slip_ratio", "slip_angle", "rut_depth")


class Vehicle:
    """State, FMU instances and one lockstep communication step of the four-wheel vehicle."""

    def __init__(self, params: VehicleParams, desc: ModelDescription, *, soil: str, model_parameters: dict,
                 dt: float, speed: float, x: float = 0.0, y: float = 0.0, yaw: float = 0.0,
                 yaw_rate: float = 0.0, steer: float = 0.0):
        p = self.p = params
        self.dt = dt
        a, b = p.cg_to_front_axle, p.cg_to_rear_axle
        self.pos = [(a, p.track_front / 2), (a, -p.track_front / 2), (-b, p.track_rear / 2), (-b, -p.track_rear / 2)]
        self.spring = [p.spring_front] * 2 + [p.spring_rear] * 2
        self.damper = [p.damper_front] * 2 + [p.damper_rear] * 2
        # anti-roll bar as a linear spring on the left-right compression difference: roll moment K_arb * phi
        self.arb = [p.arb_front / p.track_front ** 2, p.arb_rear / p.track_rear ** 2]
        self.sprung_mass = p.mass - 4 * p.unsprung_mass
        static_axle = [p.mass * G * b / p.wheelbase, p.mass * G * a / p.wheelbase]
        self.static_load = [static_axle[0] / 2] * 2 + [static_axle[1] / 2] * 2
        self.preload = [n - p.unsprung_mass * G for n in self.static_load]  # spring force at the static height

        self.in_refs, self.out_refs = desc.refs(INPUTS), desc.refs(OUTPUTS)
        self.passes_in, self.passes_out = desc.refs(["terrain.passes"]), desc.refs(["pass_count"])
        parameters = {"contact_mode": "kinematic", "soil_file": soil, "tire_file": p.tire_file, **model_parameters}
        self.tires: list[TireInstance] = []
        try:
            for name in WHEELS:
                self.tires.append(TireInstance(desc, name, parameters))
        except Exception:
            self.close()
            raise
        self.radius = self.tires[0].get_reals(desc.refs(["tire.radius"]))[0]
        # a rear wheel whose centre is within half a tire width of a front track runs in that rut
        self.track = TrackMemory(reach=0.5 * self.tires[0].get_reals(desc.refs(["tire.width"]))[0])

        # planar state (ground frame X, Y, yaw; body-frame velocities u, v and yaw rate r)
        self.X, self.Y, self.yaw = x, y, yaw
        self.u, self.v, self.r = speed, 0.0, yaw_rate
        self.steer = steer
        self.zb = self.theta = self.phi = 0.0  # sprung body heave, pitch (nose down +), roll (right side down +)
        self.zb_d = self.theta_d = self.phi_d = 0.0
        self.omega = [speed / self.radius] * 4
        self.brake_torque = [0.0] * 4  # signed torque the brake applies to each wheel (N m, about wheel y)
        self.rut_in, self.passes_fed = [0.0] * 4, [0] * 4
        self._passes_set = [None] * 4  # the terrain.passes each FMU has: set once, then on change only
        self.out = [[0.0] * len(OUTPUTS) for _ in range(4)]
        self.pass_count = [0] * 4
        self.ax = self.ay = 0.0
        self.time = 0.0
        self.hub, self.hub_d = [self.radius] * 4, [0.0] * 4
        try:
            self.hub0 = [self._static_height(i) for i in range(4)]
        except Exception:
            self.close()
            raise
        self.hub = list(self.hub0)
        self.hub_height = sum(self.hub0) / 4  # lever arm of the horizontal link forces

    # --- geometry -------------------------------------------------------------------------------
    def wheel_steer(self) -> list[float]:
        d, p = self.steer, self.p
        if not p.ackermann or abs(d) < 1e-9:
            return [d, d, 0.0, 0.0]
        t, L = math.tan(d), p.wheelbase
        half = p.track_front / 2  # left wheel is the inner one of a left turn (d > 0)
        return [math.atan(L * t / (L - half * t)), math.atan(L * t / (L + half * t)), 0.0, 0.0]

    def wheel_inputs(self, i: int, delta: float) -> list[float]:
        xi, yi = self.pos[i]
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        vxb, vyb = self.u - self.r * yi, self.v + self.r * xi
        return [self.X + xi * c - yi * s, self.Y + xi * s + yi * c, self.hub[i], vxb * c - vyb * s,
                vxb * s + vyb * c, self.hub_d[i], self.yaw + delta, self.omega[i], self.rut_in[i]]

    def wheel_positions(self) -> list[tuple[float, float]]:
        """Ground-frame (x, y) of the four wheel centres: wheel_inputs' first two, the same arithmetic."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return [(self.X + xi * c - yi * s, self.Y + xi * s + yi * c) for xi, yi in self.pos]

    def _static_height(self, i: int) -> float:
        """Hub height at which wheel i carries its static load at the start speed (bisection on FMU trials,
        each restored from a saved FMU state so the search leaves no trace in the tire's memory)."""
        tire, inputs = self.tires[i], self.wheel_inputs(i, self.wheel_steer()[i])
        saved = tire.fmu.getFMUstate()
        fz_ref = self.out_refs[OUTPUTS.index("Fz")]

        def load_at(z: float) -> float:
            tire.fmu.setFMUstate(saved)
            inputs[2] = z
            tire.set_reals(self.in_refs, inputs)
            tire.fmu.doStep(0.0, 1e-12)
            return tire.get_reals([fz_ref])[0]

        low, high = self.radius - 0.35, self.radius  # Fz falls with hub height
        if load_at(low) < self.static_load[i]:
            raise HostError(f"wheel {WHEELS[i]}: the soil does not carry {self.static_load[i]:.0f} N even with "
                               f"the hub {0.35:.2f} m below the unloaded radius")
        for _ in range(50):
            mid = 0.5 * (low + high)
            if load_at(mid) > self.static_load[i]:
                low = mid
            else:
                high = mid
        load_at(0.5 * (low + high))
        self.out[i] = tire.get_reals(self.out_refs)  # the initial outputs the controllers start from
        tire.fmu.setFMUstate(saved)
        tire.fmu.freeFMUstate(saved)
        return 0.5 * (low + high)

    # --- one communication step -----------------------------------------------------------------
    def step(self, brake: list[float], drive: list[float], steer_cmd: float, tow: float = 0.0) -> None:
        """Set inputs, doStep every FMU, read forces, advance the vehicle by dt. ``brake`` are brake torque
        magnitudes (N m, >= 0), ``drive`` signed drive torques (N m), per wheel in WHEELS order; ``tow`` a force
        (N) along the body x axis through the CG (a tow or prescribed-speed rig, manoeuvres.py)."""
        dt = self.dt
        deltas = self.wheel_steer()
        for i, tire in enumerate(self.tires):
            tire.set_reals(self.in_refs, self.wheel_inputs(i, deltas[i]))
            if self.passes_fed[i] != self._passes_set[i]:  # changes only where a rear wheel meets a new rut
                tire.set_integers(self.passes_in, [self.passes_fed[i]])
                self._passes_set[i] = self.passes_fed[i]
        for tire in self.tires:
            tire.step(dt)
        for i, tire in enumerate(self.tires):
            self.out[i] = tire.get_reals(self.out_refs)
            self.pass_count[i] = tire.get_integers(self.passes_out)[0]
        self._advance(brake, drive, steer_cmd, deltas, tow)
        self._multipass()
        self.time += dt

    def _advance(self, brake, drive, steer_cmd, deltas, tow=0.0) -> None:
        p, dt = self.p, self.dt
        mu = p.unsprung_mass
        fxb, fyb, mz_sum = [0.0] * 4, [0.0] * 4, 0.0
        pitch_torque = roll_torque = 0.0
        for i, (Fx, Fy, _Fz, Mx, My, Mz, *_rest) in enumerate(self.out):
            c, s = math.cos(deltas[i]), math.sin(deltas[i])
            fxb[i], fyb[i] = Fx * c - Fy * s, Fx * s + Fy * c
            xi, yi = self.pos[i]
            mz_sum += xi * fyb[i] - yi * fxb[i] + Mz
            self._spin(i, My, drive[i], brake[i])
            # the bearing passes Mx to the upright; brake and drive torques react on the body (no anti-dive)
            roll_torque += Mx * c
            pitch_torque += Mx * s - (self.brake_torque[i] + drive[i]) * c
        self.ax, self.ay = (sum(fxb) + tow) / p.mass, sum(fyb) / p.mass  # body-frame CG accelerations
        # suspension: compression positive when the hub rises relative to the body corner
        comp, comp_d, corner = [0.0] * 4, [0.0] * 4, [0.0] * 4
        for i, (xi, yi) in enumerate(self.pos):
            comp[i] = (self.hub[i] - self.hub0[i]) - (self.zb - xi * self.theta + yi * self.phi)
            comp_d[i] = self.hub_d[i] - (self.zb_d - xi * self.theta_d + yi * self.phi_d)
            corner[i] = self.preload[i] + self.spring[i] * comp[i] + self.damper[i] * comp_d[i]
        for axle in (0, 1):
            f = self.arb[axle] * (comp[2 * axle] - comp[2 * axle + 1])
            corner[2 * axle] += f
            corner[2 * axle + 1] -= f
        lever = p.cg_height - self.hub_height
        heave = sum(corner) - self.sprung_mass * G
        pitch = pitch_torque + sum(-xi * f for (xi, _), f in zip(self.pos, corner))
        roll = roll_torque + sum(yi * f for (_, yi), f in zip(self.pos, corner))
        pitch -= lever * sum(f - mu * self.ax for f in fxb)
        roll += lever * sum(f - mu * self.ay for f in fyb)
        for i in range(4):
            self.hub_d[i] += dt * (self.out[i][2] - corner[i] - mu * G) / mu
            self.hub[i] += dt * self.hub_d[i]
        self.zb_d += dt * heave / self.sprung_mass
        self.theta_d += dt * pitch / p.pitch_inertia
        self.phi_d += dt * roll / p.roll_inertia
        self.zb += dt * self.zb_d
        self.theta += dt * self.theta_d
        self.phi += dt * self.phi_d
        # planar motion
        self.u += dt * (self.ax + self.v * self.r)
        self.v += dt * (self.ay - self.u * self.r)
        self.r += dt * mz_sum / p.yaw_inertia
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        self.X += dt * (self.u * c - self.v * s)
        self.Y += dt * (self.u * s + self.v * c)
        self.yaw += dt * self.r
        # steering actuator: rate and angle limits
        step = max(-p.steer_rate * dt, min(p.steer_rate * dt, steer_cmd - self.steer))
        self.steer = max(-p.max_steer, min(p.max_steer, self.steer + step))

    def _spin(self, i: int, My: float, drive: float, brake: float) -> None:
        """I domega/dt = My + T_drive - T_brake sign(omega) (docs/fmu.md signs), with a stiction clamp: a brake
        that can hold the wheel holds it at omega = 0 and never turns it backwards."""
        inertia, dt, w = self.p.wheel_inertia, self.dt, self.omega[i]
        free = My + drive
        if w == 0.0:
            if abs(free) <= brake:
                self.brake_torque[i], self.omega[i] = -free, 0.0
                return
            tb = -math.copysign(brake, free)
        else:
            tb = -math.copysign(brake, w)
        new = w + dt * (free + tb) / inertia
        if w != 0.0 and new * w <= 0.0:  # the brake stops the wheel within this step: it stays at rest
            self.brake_torque[i] = max(-brake, min(brake, -free - inertia * w / dt))
            self.omega[i] = 0.0
            return
        self.brake_torque[i], self.omega[i] = tb, new

    def _multipass(self) -> None:
        """Front wheels write their rut and pass count where their hubs are; a rear wheel whose centre lies
        inside a front track reads them for the ground it now crosses (docs/hosts.md "Multi-pass")."""
        rut = OUTPUTS.index("rut_depth")
        where = self.wheel_positions()
        for i in (0, 1):
            self.track.record(*where[i], self.out[i][rut], self.pass_count[i], wheel=i)
        for i in (2, 3):
            self.rut_in[i], self.passes_fed[i] = self.track.lookup(*where[i])

    # --- reporting --------------------------------------------------------------------------------
    @property
    def speed(self) -> float:
        return math.hypot(self.u, self.v)

    def close(self) -> None:
        for tire in self.tires:
            tire.close()
        self.tires = []


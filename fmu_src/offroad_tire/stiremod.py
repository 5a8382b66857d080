"""STIREMOD (Allen, Rosenthal & Chrstos, SAE 970559 = seed 002; reference section 10): composite-slip tire model
for paved and off-road surfaces, with its force lags and surface switching.

The equations are STIREMOD's own, in its imperial units (lb, ft, in, psi); parameter sets are SI in memory
(``data/stiremods/*.toml``, any unit the file states) and are converted at this module's boundary. Decisions
of reference section 14 D12, settled here and documented in docs/models.md:

* slip S is the magnitude of the Wong slip (braking: S = 1 - omega R / V, STIREMOD's own definition with the
  locked wheel at S = 1; driving: S = 1 - V / (omega R), spinning in place at S = 1); S / (1 - S) in the
  composite slip, S in the direction terms (ref. 10.1, as in the public code); the sign comes from the slip
  velocity, so the force always opposes it (seed 002);
* C5 replaces the 4/pi initial slope of the saturation function (default 4/pi, the code's behaviour);
* the hard-braking stiffness term is + K_x |F_x,est| inside the cornering-stiffness bracket (default K_x = 0);
* camber: Y_gamma = A3 Fz - (A3/A4) Fz^2 (lb/rad) saturated by (1 - K_gamma f(sigma)) (ref. 10.2);
* aligning moment: Mz = K_M tan(alpha) / (1 + G1 sigma^2) * (1 + G2 Fx/Fz), K_M = t0 times the surface's
  initial cornering stiffness, with the trail t0 = -K1 C_alpha (K1 in ft/lb; 19 mm for the P185/70R13 at its
  rated load);
* Metz off-road saturation (ref. 10.4): F = A (1 - exp(-B alpha)) in composite slip is 1 - exp(-k sigma),
  k = B / DsDa. The STIREMOD form scales with k (C5 = k, C4 = c4 k, C3 = c3 k^2, C2 = c2 k^2, C1 = c1 k^3), so
  one set c1..c4 serves every k (``metz_coefficients``). Seed 002's route, series matching of the exponential
  (its eq. 18), gives through x^5 c = (1/60, 1/10, 0.15, 0.6); that curve is exact near zero but falls 4 % after
  x = 5, which would make the plowing force drop with slip angle. Used instead: the minimax fit of the form to
  1 - e^-x over x = 0..1e6 with f increasing and below 1, c = (0.16653, 0.20338, 0.22008, 0.78186), error
  below 0.4 %. The Metz law B = C + D (Fz/FZT)^m (1/deg) is the "+" form of ref. 10.4;
* directional test-surface friction (seed 002 nomenclature "mu_0x, mu_0y ... directional skid number of the
  pavement"): ``mu_0`` is mu_0x and ``mu_0_y`` mu_0y (0: the same), each normalising its own slip in the
  composite slip, sigma = pi a_p^2 / (8 Fz) sqrt((K_s tan a / mu_0y)^2 + (K_c S/(1-S) / mu_0x)^2), so that on
  the identification surface (mu_p = mu_0 in each direction) the small-slip stiffnesses are C_alpha and CS/FZ Fz;
  the peaks mu_px, mu_py (B-laws) and their slide transitions K_mu_x, K_mu_y were separate already;
* soil shear build-up over distance (seed 002 "high slip coefficient of friction", ref. 10.3): the soil
  shear stress develops as tau = tau_max (1 - exp(-ds / X_c)) over the shear displacement, which seed 002 takes
  as the distance U T_s the tire moves per frame, so T_c = X_c / U. Since F_c / F_z = tau / p, the longitudinal
  force follows its steady value through a first-order lag in travelled distance with X_c (exact for any step;
  X_c = 0: none). The lateral build-up of plowing forces is seed 002's K_TL lag (above);
* soft-soil rolling resistance: seed 002 names it ("a force required to roll the tire forward ... typically a
  function of normal load") without a law, so R = f_rr F_z against the travel, f_rr = ``rolling_resistance``
  (0 on pavement). DeLeys and Brinkman's growth with the projected tire/soil interface (quoted by seed 002)
  needs the sinkage and patch geometry in soil, which STIREMOD does not have: not modelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from .carcass import numeric_slip_stiffness
from .catalogue import convert_parameters, read_property_file, register_kind, resolve
from .empirical import EmpiricalTire, Kinematics
from .parameters import Soil, Spec, Tire, fill_parameters
from .specs import check_choice, check_finite, check_value
from .tire_model import ModelSettings, TransientResult, WheelInputs, register_model, relaxed

LBF, FT, IN, PSI = 4.4482216152605, 0.3048, 0.0254, 6894.757293168
SATURATIONS = ("sti", "metz")
METZ_UNIT = (0.16653, 0.20338, 0.22008, 0.78186)  # c1..c4 for k = 1, minimax fit to 1 - exp(-x)

STIREMOD_SPECS: dict[str, Spec] = {
    "tread_width": Spec("m", 0.02, 2.0, "tire contact patch width T_w"),
    "pressure": Spec("Pa", 1e4, 2e6, "tire pressure T_p of the identification"),
    "rated_load": Spec("N", 100.0, 1e6, "rated (design) tire load F_ZT"),
    "A0": Spec("N/rad", -1e8, 1e8, "Calspan cornering stiffness polynomial A0"),
    "A1": Spec("1/rad", -1e4, 1e4, "Calspan cornering stiffness polynomial A1"),
    "A2": Spec("N", -1e8, 1e8, "Calspan cornering stiffness polynomial A2 (not 0)"),
    "A3": Spec("1/rad", -1e4, 1e4, "Calspan camber stiffness polynomial A3", 0.0),
    "A4": Spec("N", -1e8, 1e8, "Calspan camber stiffness polynomial A4 (not 0)", 1e6),
    "CS_FZ": Spec("1", 0.0, 1e3, "Calspan longitudinal stiffness coefficient CS/FZ"),
    "K_a": Spec("1", -5.0, 5.0, "patch length dependence on longitudinal force K_a", 0.0),
    "K_1": Spec("m/N", -1e-2, 0.0, "aligning torque coefficient K1 (trail = -K1 C_alpha)", 0.0),
    "G_1": Spec("1", 0.0, 1e3, "aligning moment fall-off with composite slip G1", 0.0),
    "G_2": Spec("1", -10.0, 10.0, "aligning moment dependence on Fx/Fz G2", 0.0),
    "K_x": Spec("1/rad", 0.0, 1e3, "cornering stiffness growth with |Fx,est| K_x", 0.0),
    "K_gamma": Spec("1", 0.0, 1.0, "camber force fall-off at high slip K_gamma", 1.0),
    "mu_0": Spec("1", 0.05, 2.0, "friction of the identification surface mu_0"),
    "B4_x": Spec("1", 0.01, 3.0, "peak longitudinal friction, constant term B4x"),
    "B3_x": Spec("1/N", -1e-2, 1e-2, "peak longitudinal friction, load term B3x", 0.0),
    "B1_x": Spec("1/N^2", -1e-5, 1e-5, "peak longitudinal friction, load^2 term B1x", 0.0),
    "B4_y": Spec("1", 0.01, 3.0, "peak lateral friction, constant term B4y"),
    "B3_y": Spec("1/N", -1e-2, 1e-2, "peak lateral friction, load term B3y", 0.0),
    "B1_y": Spec("1/N^2", -1e-5, 1e-5, "peak lateral friction, load^2 term B1y", 0.0),
    "skid_ratio": Spec("1", 0.01, 5.0, "skid number ratio SN_0 / SN_T of simulated to test surface", 1.0),
    "K_mu_x": Spec("1", -10.0, 1.0, "limit-slip change of longitudinal friction (negative: plowing)", 0.0),
    "K_mu_y": Spec("1", -10.0, 1.0, "limit-slip change of lateral friction (negative: plowing)", 0.0),
    "C_1": Spec("1", 0.0, 1e4, "saturation function coefficient C1 (sti form)", 0.0),
    "C_2": Spec("1", 0.0, 1e4, "saturation function coefficient C2 (sti form)", 0.0),
    "C_3": Spec("1", 0.0, 1e4, "saturation function coefficient C3 (sti form)", 0.0),
    "C_4": Spec("1", 0.0, 1e4, "saturation function coefficient C4 (sti form)", 0.0),
    "C_5": Spec("1", 0.01, 100.0, "saturation function initial slope C5 (sti form)", 4.0 / math.pi),
    "metz_C": Spec("1/rad", 0.0, 1e3, "Metz B law constant C (metz form)", 0.0),
    "metz_D": Spec("1/rad", 0.0, 1e3, "Metz B law coefficient D (metz form)", 0.0),
    "metz_m": Spec("1", -5.0, 5.0, "Metz B law exponent m (metz form)", 1.0),
    "longlag": Spec("s", 1e-3, 5.0, "longitudinal slip time constant LONGLAG", 0.25),
    "K_TL": Spec("m", 1e-3, 50.0, "lateral force lag characteristic distance K_TL"),
    "mu_0_y": Spec("1", 0.0, 2.0, "lateral friction of the identification surface mu_0y (0: mu_0 is both)", 0.0),
    "X_c": Spec("m", 0.0, 50.0, "characteristic soil compaction distance X_c of the shear build-up (0: none)", 0.0),
    "rolling_resistance": Spec("1", 0.0, 1.0, "soft-soil rolling resistance over the normal load", 0.0),
}
register_kind("stiremod", {"saturation"})  # data/stiremods/*.toml


@dataclass(frozen=True)
class StiremodSet:
    """One STIREMOD parameter set (tire on a surface) in SI. Build it with ``StiremodSet.create``."""

    name: str
    saturation: str
    values: dict = field(hash=False, compare=False)
    source: str = ""

    @classmethod
    def create(cls, name: str, saturation: str, values: dict, *, source: str = "",
               owner: str | None = None) -> StiremodSet:
        owner = owner or f"stiremod set '{name}'"
        check_choice("saturation", saturation, SATURATIONS, owner)
        v = fill_parameters(owner, STIREMOD_SPECS, values)
        for key in ("A2", "A4"):
            if v[key] == 0.0:
                raise ValueError(f"{owner}: {key} = 0 N is not allowed (it divides the stiffness polynomial)")
        if saturation == "metz" and v["metz_C"] + v["metz_D"] <= 0.0:
            raise ValueError(f"{owner}: metz form needs metz_C + metz_D > 0 1/rad, got {v['metz_C'] + v['metz_D']!r}")
        return cls(name, saturation, v, source)

    def __getattr__(self, key):
        try:
            return self.__dict__["values"][key]
        except KeyError:
            raise AttributeError(key) from None

    def replace(self, **changes) -> StiremodSet:
        for key, value in changes.items():
            if key not in STIREMOD_SPECS:
                raise ValueError(f"stiremod set '{self.name}': unknown parameter {key!r}")
            check_value(key, value, STIREMOD_SPECS[key], f"stiremod set '{self.name}'")
        return StiremodSet.create(self.name, self.saturation, {**self.values, **changes}, source=self.source)


def load_stiremod(name_or_path: str | Path) -> StiremodSet:
    """Load a STIREMOD set: a catalogue name (``data/stiremods``) or a path to a .toml file."""
    path = resolve("stiremod", name_or_path)
    doc = read_property_file("stiremod", path)
    values = convert_parameters(path, doc["parameters"], STIREMOD_SPECS)
    return StiremodSet.create(doc["name"], doc.get("saturation", "sti"), values, source=doc["source"],
                              owner=str(path))


def metz_coefficients(k: float) -> tuple[float, float, float, float, float]:
    """C1..C5 that make f(sigma) follow 1 - exp(-k sigma) (ref. 10.4; derivation in the module docstring)."""
    c1, c2, c3, c4 = METZ_UNIT
    return c1 * k ** 3, c2 * k * k, c3 * k * k, c4 * k, k


def saturation(sigma: float, C1: float, C2: float, C3: float, C4: float, C5: float) -> float:
    """Force saturation function of ref. 10.1 with C5 as the initial slope (D12)."""
    return (C1 * sigma ** 3 + C2 * sigma ** 2 + C5 * sigma) / (C1 * sigma ** 3 + C3 * sigma ** 2 + C4 * sigma + 1.0)


@dataclass
class SteadyForces:
    Fx: float  # N, along the slip-velocity opposing direction (travel frame)
    Fy: float  # N (travel frame, ISO: y left)
    Mz: float  # N m
    patch_length: float  # a_p (m)


def steady_forces(p: StiremodSet, Fz: float, slip: float, tan_alpha: float, camber: float = 0.0,
                  fx_estimate: float = 0.0) -> SteadyForces:
    """STIREMOD forces (SI in and out) at Wong ``slip`` (sign = driving), ``tan_alpha`` (ISO) and ``camber``."""
    check_finite(Fz=Fz, slip=slip, tan_alpha=tan_alpha, camber=camber, fx_estimate=fx_estimate)
    if Fz <= 0.0:
        return SteadyForces(0.0, 0.0, 0.0, 0.0)
    fz = Fz / LBF
    fzt, tw, tp = p.rated_load / LBF, p.tread_width / IN, p.pressure / PSI
    fx_est = fx_estimate / LBF
    # static and loaded patch length (ref. 10.1; seed 002 eq. 3), ft
    a_po = 0.0768 * math.sqrt(fz * fzt) / (tw * (tp + 5.0))
    a_p = a_po * max(1.0 - p.K_a * fx_est / fz, 0.1)
    # Calspan cornering stiffness (lb/rad) with the hard-braking term (D12), and the stiffness coefficients
    A0, A1, A2 = p.A0 / LBF, p.A1, p.A2 / LBF
    c_alpha = max(A0 + A1 * fz - (A1 / A2) * fz * fz + p.K_x * abs(fx_est), 1e-3 * fz)
    K_s = 2.0 * c_alpha / a_po ** 2
    K_c = 2.0 * fz * p.CS_FZ / a_po ** 2
    S = min(abs(slip), 1.0 - 1e-9)
    ta = abs(tan_alpha)
    lam = math.sqrt(ta * ta / (1.0 + ta * ta) + S * S / (1.0 + ta * ta))  # sqrt(sin^2 a + S^2 cos^2 a)
    mu0, mu0_y = p.mu_0, p.mu_0_y or p.mu_0  # directional friction of the test surface, mu_0x and mu_0y
    sigma = math.pi * a_p ** 2 / (8.0 * fz) * math.hypot(K_s * ta / mu0_y, K_c * S / (1.0 - S) / mu0)
    # peak friction vs load (ref. 10.2, Calspan convention) and the peak-to-slide transition (ref. 10.1)
    mu_px = (p.B4_x + p.B3_x * Fz + p.B1_x * Fz * Fz) * p.skid_ratio
    mu_py = (p.B4_y + p.B3_y * Fz + p.B1_y * Fz * Fz) * p.skid_ratio
    mu_x = max(mu_px * (1.0 - p.K_mu_x * lam), 0.0)
    mu_y = max(mu_py * (1.0 - p.K_mu_y * lam), 0.0)
    if p.saturation == "metz":
        ds_da = math.pi * a_p ** 2 * K_s / (8.0 * mu0_y * fz)  # d sigma / d tan(alpha) (ref. 10.4)
        B = p.metz_C + p.metz_D * (fz / fzt) ** p.metz_m  # 1/rad
        coeffs = metz_coefficients(B / ds_da)
    else:
        coeffs = (p.C_1, p.C_2, p.C_3, p.C_4, p.C_5)
    f = saturation(sigma, *coeffs)
    Kc_t = K_c + (K_s - K_c) * lam  # longitudinal-to-lateral stiffness transition (ref. 10.1)
    den = math.hypot(K_s * ta, Kc_t * S)
    if den > 0.0:
        fx = mu_x * fz * f * Kc_t * S / den
        fy = mu_y * fz * f * K_s * ta / den
    else:
        fx = fy = 0.0
    fx = math.copysign(fx, slip)  # opposes the longitudinal slip velocity (V_x - omega R)
    fy = -math.copysign(fy, tan_alpha)  # opposes the lateral slip velocity v_y
    # camber thrust towards the side the wheel top leans to (ISO gamma > 0: top to -y), ref. 10.2
    y_gamma = p.A3 * fz - (p.A3 / (p.A4 / LBF)) * fz * fz
    fy -= y_gamma * (1.0 - p.K_gamma * f) * camber * (mu_py / mu0_y)
    # aligning moment, ft lb: pneumatic trail t0 = -K1 C_alpha (D12 reading) times the cornering stiffness
    # this surface actually gives, mu_py Fz C5 DsDa (= C_alpha on the identification surface)
    k1 = p.K_1 * LBF / FT  # ft/lb
    c_surface = mu_py * fz * coeffs[4] * math.pi * a_p ** 2 * K_s / (8.0 * mu0_y * fz)
    K_M = -k1 * c_alpha * c_surface
    mz = K_M * max(min(tan_alpha, 1e3), -1e3) / (1.0 + p.G_1 * sigma * sigma) * (1.0 + p.G_2 * fx / fz)
    return SteadyForces(fx * LBF, fy * LBF, mz * LBF * FT, a_p * FT)


@dataclass
class StiremodState:
    slip: float = 0.0  # Wong slip after the LONGLAG first-order lag
    fy: tuple[float, float] = (0.0, 0.0)  # the two lateral force lag stages (N, travel frame)
    mz: tuple[float, float] = (0.0, 0.0)  # the same lags on the aligning moment (N m)
    fx_estimate: float = 0.0  # last longitudinal force, STIREMOD's FXest (N)
    mix: list = field(default_factory=list)  # [[surface key, weight], ...], weights sum to 1
    initialised: bool = False
    fx_soil: float = 0.0  # longitudinal force after the soil shear build-up over X_c (N, travel frame)
    carcass_force: float = 0.0  # spring force of the longitudinal deflection state, W frame (N): carcass.py
    lateral_force: float = 0.0  # spring force of the lateral deflection state, W frame (N): carcass.py

    def copy(self) -> StiremodState:
        return StiremodState(self.slip, self.fy, self.mz, self.fx_estimate, [list(m) for m in self.mix],
                             self.initialised, self.fx_soil, self.carcass_force, self.lateral_force)


def _double_lag(stages: tuple[float, float], target: float, x: float) -> tuple[float, float]:
    """Two equal first-order lags in series, input held over the step, solved exactly (x = distance / K_TL)."""
    a = math.exp(-x)
    e1, e2 = stages[0] - target, stages[1] - target
    return target + e1 * a, target + (e2 + e1 * x) * a


@register_model
class StiremodTire(EmpiricalTire):
    """STIREMOD with its dynamics (ref. 10.3): LONGLAG on the slip ratio, two first-order lags of
    characteristic distance K_TL on the lateral force, and surface switching (``set_surface``).

    A surface change blends the forces of the old and new sets over the rolled distance of one static patch
    length a_po (the patch crossing the boundary), an exponential mixture in rolled distance, so the forces
    stay continuous through any number of changes; the lateral lags smooth further.
    """

    name = "stiremod"
    used_inputs = EmpiricalTire.used_inputs | {"camber"}
    uses_surface = True

    def __init__(self, tire: Tire, soil: Soil | None = None, *, surface: str | StiremodSet = "sti_p185_70r13_paved",
                 mode: str = "kinematic", low_speed: float = 0.05, vertical_stiffness: float | None = None):
        super().__init__(tire, soil, mode=mode, low_speed=low_speed, vertical_stiffness=vertical_stiffness)
        self.sets: dict[str, StiremodSet] = {}  # set name -> set; states name the sets, never their files
        self._loaded: dict[str, str] = {}  # catalogue name or path given -> set name
        self.state = StiremodState()
        self.surface = self._register(surface)
        self.state.mix = [[self.surface, 1.0]]

    @classmethod
    def from_settings(cls, tire: Tire, soil: Soil, settings: ModelSettings) -> StiremodTire:
        return cls(tire, soil, surface=settings.surface or "sti_p185_70r13_paved", mode=settings.mode,
                   low_speed=settings.low_speed, vertical_stiffness=settings.vertical_stiffness)

    def _register(self, surface: str | StiremodSet) -> str:
        """The name of ``surface`` (a set, or a catalogue name or path, loaded once), known from now on."""
        if isinstance(surface, StiremodSet):
            self.sets[surface.name] = surface
            return surface.name
        key = str(surface)
        if key not in self._loaded:
            p = load_stiremod(key)
            known = self.sets.get(p.name)
            if known is not None and (known.saturation, known.values) != (p.saturation, p.values):
                raise ValueError(f"stiremod set {key!r} is named {p.name!r} like another set with other parameters; "
                                 "give each set its own name")
            self.sets[p.name] = known or p
            self._loaded[key] = p.name
        return self._loaded[key]

    def set_surface(self, surface: str | StiremodSet) -> None:
        """The set the tire rolls onto from now on (blended in over one patch length of travel)."""
        self.surface = self._register(surface)

    def _advance(self, st: StiremodState, w: WheelInputs, dt: float, commit: bool) -> TransientResult:
        R = self.tire.unloaded_radius
        k: Kinematics = self._kinematics(w, dt, R)
        # the patch moves over the ground by rolling and by side slip; v_min lets the lags settle at rest
        travel = (max(math.hypot(k.v_x, k.v_y), abs(k.roll)) + self.standstill_speed) * dt
        target = self.sets[self.surface]
        if not st.initialised:
            st.mix, st.slip = [[self.surface, 1.0]], k.slip
        else:
            # surface mixture: the new set gains weight over one static patch length of rolled distance
            if st.mix[-1][0] != self.surface or len(st.mix) > 1:
                a_po = max(steady_forces(target, max(k.Fz, 1.0), 0.0, 0.0).patch_length, 0.05)
                keep = math.exp(-travel / a_po)
                mix = [[key, wt * keep] for key, wt in st.mix if key != self.surface]
                own = sum(wt for key, wt in st.mix if key == self.surface) * keep + (1.0 - keep)
                mix = [m for m in mix if m[1] > 1e-9] + [[self.surface, own]]
                total = sum(m[1] for m in mix)
                st.mix = [[key, wt / total] for key, wt in mix]
            tau = sum(self.sets[key].longlag * wt for key, wt in st.mix)
            st.slip = relaxed(st.slip, k.slip, dt, tau)  # LONGLAG (seed 002, Bernard)
        camber = k.direction * w.camber  # the turned frame of travel mirrors the inclination
        fx = fy = mz = patch = k_tl = x_c = rolling = 0.0
        for key, wt in st.mix:
            p = self.sets[key]
            forces = steady_forces(p, k.Fz, st.slip, k.tan_alpha, camber, st.fx_estimate)
            fx += wt * forces.Fx
            fy += wt * forces.Fy
            mz += wt * forces.Mz
            patch += wt * forces.patch_length
            k_tl += wt * p.K_TL
            x_c += wt * p.X_c
            rolling += wt * p.rolling_resistance
        first = not st.initialised
        if first:
            st.fy, st.mz, st.fx_soil, st.initialised = (fy, fy), (mz, mz), fx, dt > 0.0
        else:
            x = travel / k_tl  # tau = K_TL / U as a distance lag (seed 002, VDANL)
            st.fy = _double_lag(st.fy, fy, x)
            st.mz = _double_lag(st.mz, mz, x)
            # soil shear build-up tau_max (1 - exp(-ds / X_c)), T_c = X_c / U (seed 002; module docstring)
            st.fx_soil = fx + (st.fx_soil - fx) * math.exp(-travel / x_c) if x_c > 0.0 else fx
        st.fx_estimate = st.fx_soil
        longitudinal = lateral_force = None
        if self.deflection_state:  # the shared deflection state; its slip stiffness from the current set
            stiffness = numeric_slip_stiffness(
                lambda slip: steady_forces(target, k.Fz, slip, k.tan_alpha, camber, st.fx_estimate).Fx)
            st.carcass_force, Fx, kinematic = self._deflection(st.carcass_force, k, st.fx_soil - rolling * k.Fz,
                                                               stiffness, dt, first)
            longitudinal = (Fx, kinematic)
            # the lateral state: seed 002's K_TL lag is STIREMOD's identified lateral relaxation (carcass included),
            # so from low_speed up Fy is the K_TL-lagged force as with the fade; below it Fy goes over to the state,
            # which holds a parked wheel (the K_TL lag in rolled distance freezes at rest, so the state's target
            # goes over to the side force at the kinematic slip angle there)
            moving = min(1.0, max(k.v_x, abs(k.roll)) / self.low_speed)
            st.lateral_force, held = self._lateral_deflection(
                st.lateral_force, k, moving * st.fy[1] + (1.0 - moving) * fy,
                lambda tan_alpha: steady_forces(target, k.Fz, st.slip, tan_alpha, camber, st.fx_estimate).Fy, dt, first)
            lateral_force = moving * k.direction * st.fy[1] + (1.0 - moving) * held
        return self._result(w, k, st.slip, gross=st.fx_soil, resistance=rolling * k.Fz, lateral=st.fy[1],
                            lateral_resistance=0.0, Mz=st.mz[1], contact_length=patch, longitudinal=longitudinal,
                            lateral_force=lateral_force)

    # --- state as data ------------------------------------------------------------------------
    def to_data(self) -> dict:
        """The state with the parameter sets it blends, by value: it restores into any instance, wherever that
        instance found its files (an FMU's extraction folder is gone once the instance is freed)."""
        st = self.state
        used = {self.surface, *(key for key, _ in st.mix)}
        return {"state": [st.slip, list(st.fy), list(st.mz), st.fx_estimate, st.initialised, st.fx_soil,
                          st.carcass_force, st.lateral_force],
                "mix": [list(m) for m in st.mix], "surface": self.surface,
                "sets": {key: {"saturation": p.saturation, "values": dict(p.values), "source": p.source}
                         for key, p in self.sets.items() if key in used}}

    def from_data(self, data: dict) -> None:
        s = data["state"]
        if not isinstance(data.get("sets"), dict):
            raise ValueError("stiremod state without its parameter sets (saved by an older version)")
        sets = {str(key): StiremodSet.create(str(key), str(d["saturation"]), dict(d["values"]), source=str(d["source"]))
                for key, d in data["sets"].items()}
        mix = [[str(key), float(wt)] for key, wt in data["mix"]]
        surface = str(data["surface"])
        missing = sorted({surface, *(key for key, _ in mix)} - set(sets))
        if missing:
            raise ValueError(f"stiremod state names set(s) {', '.join(missing)} it does not carry")
        state = StiremodState(float(s[0]), (float(s[1][0]), float(s[1][1])), (float(s[2][0]), float(s[2][1])),
                              float(s[3]), mix, bool(s[4]), float(s[5]) if len(s) > 5 else float(s[3]),
                              float(s[6]) if len(s) > 6 else 0.0, float(s[7]) if len(s) > 7 else 0.0)
        self.sets.update(sets)
        self.surface, self.state = surface, state

"""Soil and tire parameter sets: every parameter has a name, an SI unit, a physical range and a meaning.

The values themselves live in property files (``data/soils/*.toml``, ``data/tires/*.toml``); this
module only says what a valid set is. ``Soil`` and ``Tire`` hold SI values and are immutable, so
one set can be shared by many evaluations (and FMU instances) without copying.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .soil_laws import BEKKER, REECE, soil_law
from .specs import INFLATION_PRESSURE, Spec, check_choice, check_value

__all__ = ["SLIP_SINKAGE_FORMS", "SOIL_SPECS", "TIRE_SPECS", "Soil", "Spec", "Tire", "fill_parameters",
           "law_only_specs"]

DEG = math.pi / 180.0

SOIL_SPECS: dict[str, Spec] = {
    # pressure-sinkage: the law Soil.pressure_sinkage names (soil_laws.py) owns its moduli' specs
    "n": Spec("1", 0.05, 4.0, "pressure-sinkage exponent (static)"),
    "k_c": BEKKER.specs["k_c"],
    "k_phi": BEKKER.specs["k_phi"],
    "k_c_reece": REECE.specs["k_c_reece"],
    "k_phi_reece": REECE.specs["k_phi_reece"],
    "cohesion": Spec("Pa", 0.0, 1e6, "Mohr-Coulomb cohesion c"),
    "friction_angle": Spec("rad", 0.0, 70 * DEG, "Mohr-Coulomb angle of internal friction phi"),
    "K_x": Spec("m", 1e-5, 0.5, "Janosi-Hanamoto shear deformation modulus, longitudinal"),
    "K_y": Spec("m", 1e-5, 0.5, "Janosi-Hanamoto shear deformation modulus, lateral"),
    "unit_weight": Spec("N/m^3", 100.0, 3e4, "soil unit weight gamma_s (density times g)"),
    # unloading / reloading line of the soil memory (Wong repetitive loading, reference 2.4)
    "k_0": Spec("N/m^3", 0.0, 1e12, "unloading modulus constant k_0"),
    "A_u": Spec("N/m^4", 0.0, 1e14, "unloading modulus slope A_u"),
    # slip-sinkage (seed 000 Table 3, reference 6): n(s) = n + n_1 |s|  (D6 reading b)
    "n_0": Spec("1", 0.05, 4.0, "slip-sinkage exponent at zero slip (seed 000 n0; used by the D6 'replace' reading)", 0.8),
    "n_1": Spec("1", 0.0, 3.0, "slip-sinkage exponent growth per unit |slip|", 0.6),
    # angle of maximum normal stress (seed 000 Table 3, eq. 2.5; reference 4.2)
    "c_0": Spec("1", 0.0, 1.0, "theta_m / theta_f at zero slip, rigid wheel", 0.4),
    "c_1": Spec("1", -1.0, 1.0, "theta_m / theta_f growth per unit |slip|, rigid wheel", 0.2),
    "c_0f": Spec("1", 0.0, 1.0, "theta_m / theta_f load term, flexible tire (seed 000 eq. 2.5)", 0.2),
    "c_1f": Spec("1", -1.0, 1.0, "theta_m / theta_f slip term, flexible tire (seed 000 eq. 2.5)", 0.05),
    # multi-pass coefficients of seed 000 Table 3; functional form unknown (D7), recorded only
    "k_1": Spec("1", -10.0, 10.0, "seed 000 multi-pass coefficient k1 (recorded, not used: D7)", 0.1178),
    "k_2": Spec("1", -10.0, 10.0, "seed 000 multi-pass coefficient k2 (recorded, not used: D7)", 0.1672),
    "k_3": Spec("1", -10.0, 10.0, "seed 000 multi-pass coefficient k3 (recorded, not used: D7)", 0.0348),
    "exit_angle": Spec("rad", 0.0, 30 * DEG, "rear (exit) contact angle magnitude, Chan 2008 p. 82 (D16)", 5 * DEG),
    # issue 13: braking branch of the slip-sinkage law (Pavlov & Johnson, reference 6) and the exit angle as a
    # function of slip (Ding et al., reference 3.1): theta_r = exit_angle + max(0, e_0 + e_1 |s|) theta_f (D24)
    "n_2": Spec("1", -1.0, 3.0, "slip-sinkage exponent growth per unit sliding slip (braking, lateral slide); "
                "-1: same as n_1", -1.0),
    "exit_ratio_0": Spec("1", 0.0, 1.0, "exit-angle ratio theta_r / theta_f at zero slip (Ding et al.), added to "
                         "exit_angle", 0.0),
    "exit_ratio_1": Spec("1", -2.0, 2.0, "exit-angle ratio growth per unit |slip|", 0.0),
    "n_3": Spec("1", -1.0, 3.0, "slip-sinkage exponent growth with the lateral share of the travel |v_y|/V (D24); "
                "-1: same as n_2", -1.0),
    "lateral_sweep": Spec("1", 0.0, 100.0, "lateral slip-sinkage scale: wheel widths slid sideways per radius travelled "
                          "for 63 % of n_3; 0: the lateral share |v_y|/V instead", 0.0),
}

SLIP_SINKAGE_FORMS = ("added", "replace")

TIRE_SPECS: dict[str, Spec] = {
    "unloaded_radius": Spec("m", 0.05, 3.0, "unloaded outer radius R_u"),
    "width": Spec("m", 0.02, 2.0, "section / contact width b"),
    "section_height": Spec("m", 0.01, 1.5, "section height H (Rotta cross-section)"),
    "inflation_pressure": Spec("Pa", INFLATION_PRESSURE.low, INFLATION_PRESSURE.high,
                               "inflation pressure p_i (start value of the FMU input)"),
    "nominal_pressure": Spec("Pa", 1e4, 2e6, "nominal inflation pressure p_i0 (seed 000 eq. 2.5)"),
    "carcass_pressure": Spec("Pa", 0.0, 1e6, "carcass stiffness pressure p_c: limit ground pressure is p_i + p_c"),
    "carcass_load": Spec("N", 1.0, 1e6, "F_z0, load at which the carcass stiffness is exceeded (seed 000 eq. 2.5)"),
    "deflection_ratio": Spec("1", 0.0, 0.5, "seed 000 Table 2 f: nominal deflection / R_u (D3)"),
    "shape_beta": Spec("1", 0.0, 100.0, "seed 000 Table 2 b: deflection decay rate beta of eq. 2.4 (D3)"),
    "shape_zeta": Spec("1", 0.0, 10.0, "seed 000 Table 2 d: deflection asymmetry zeta of eq. 2.4 (D3)"),
    "rated_load": Spec("N", 1.0, 1e6, "rated (design) load"),
    "relaxation_length_x": Spec("m", 1e-3, 5.0, "longitudinal relaxation length", 0.1),
    "relaxation_length_y": Spec("m", 1e-3, 5.0, "lateral relaxation length", 0.3),
    "bulldozing_length": Spec("m", 1e-3, 20.0, "travel over which lateral bulldozing builds up (seed 002 X_c)", 0.6),
    "lateral_compliance": Spec("m/N", 0.0, 1e-3, "lateral carcass compliance C_l, f_s = C_l F_y (seed 004, ref. 9.2); "
                               "0: laterally rigid", 0.0),
    # issue 14: the longitudinal deflection state (carcass.py); defaults are SUV-size estimates
    "longitudinal_stiffness": Spec("N/m", 1e3, 1e8, "longitudinal carcass stiffness c_x (TMeasy first-order dynamics)",
                                   350e3),
    "longitudinal_damping": Spec("N.s/m", 0.0, 1e6, "longitudinal carcass damping d_x (TMeasy first-order dynamics)",
                                 4000.0),
    # issue 14: the lateral deflection state (carcass.py); defaults are SUV-size estimates
    "lateral_stiffness": Spec("N/m", 1e3, 1e8, "lateral carcass stiffness c_y (TMeasy first-order dynamics)", 170e3),
    "lateral_damping": Spec("N.s/m", 0.0, 1e6, "lateral carcass damping d_y (TMeasy first-order dynamics)", 4000.0),
}


def fill_parameters(owner: str, specs: dict[str, Spec], values: dict[str, float]) -> dict[str, float]:
    unknown = sorted(set(values) - set(specs))
    if unknown:
        raise ValueError(f"{owner}: unknown parameter(s) {', '.join(unknown)}; known: {', '.join(specs)}")
    out = {}
    for name, spec in specs.items():
        if name in values:
            value = values[name]
        elif spec.default is not None:
            value = spec.default
        else:
            raise ValueError(f"{owner}: missing required parameter {name} ({spec.unit}, {spec.description})")
        check_value(name, value, spec, owner)
        out[name] = float(value)
    return out


@dataclass(frozen=True)
class Soil:
    """A soil in SI units. Build it with ``Soil.create`` so that it is validated."""

    name: str
    pressure_sinkage: str  # the name of a law in soil_laws.SOIL_LAWS
    slip_sinkage: str  # D6: "added" (n + n_1|s|) or "replace" (n_0 + n_1|s|)
    n: float
    k_c: float
    k_phi: float
    k_c_reece: float
    k_phi_reece: float
    cohesion: float
    friction_angle: float
    K_x: float
    K_y: float
    unit_weight: float
    k_0: float
    A_u: float
    n_0: float
    n_1: float
    c_0: float
    c_1: float
    c_0f: float
    c_1f: float
    k_1: float
    k_2: float
    k_3: float
    exit_angle: float
    source: str = ""
    law_parameters: tuple[tuple[str, float], ...] = ()  # (name, SI value) of a registered law's own parameters
    n_2: float = -1.0
    exit_ratio_0: float = 0.0
    exit_ratio_1: float = 0.0
    n_3: float = -1.0
    lateral_sweep: float = 0.0

    @classmethod
    def create(cls, name: str, pressure_sinkage: str, values: dict[str, float], *,
               slip_sinkage: str = "added", source: str = "", owner: str | None = None) -> "Soil":
        owner = owner or f"soil '{name}'"
        law = soil_law(pressure_sinkage, owner)
        check_choice("slip_sinkage", slip_sinkage, SLIP_SINKAGE_FORMS, owner)
        own = law_only_specs(law)
        v = fill_parameters(owner, {**SOIL_SPECS, **own}, values)
        extra = tuple((key, v.pop(key)) for key in own)
        soil = cls(name=name, pressure_sinkage=pressure_sinkage, slip_sinkage=slip_sinkage, source=source,
                   law_parameters=extra, **v)
        soil.check_consistency(owner)
        return soil

    @property
    def law(self):
        """The pressure-sinkage law object (soil_laws.SOIL_LAWS[pressure_sinkage])."""
        return soil_law(self.pressure_sinkage, f"soil '{self.name}'")

    def value(self, name: str) -> float:
        """A soil parameter by name: a field, or one of the law's own ``law_parameters``."""
        for key, value in self.law_parameters:
            if key == name:
                return value
        return getattr(self, name)

    def check_consistency(self, owner: str) -> None:
        """Cross-parameter checks that single ranges cannot express (the law's own)."""
        self.law.check(self, owner)

    def replace(self, **changes) -> "Soil":
        """A validated copy with some SI values changed (used when a host changes the soil mid-run)."""
        owner = f"soil '{self.name}'"
        law = soil_law(changes.get("pressure_sinkage", self.pressure_sinkage), owner)
        own = law_only_specs(law)
        extra = dict(self.law_parameters)
        extra.update({key: changes.pop(key) for key in list(changes) if key in own})
        missing = sorted(set(own) - set(extra))
        if missing:
            raise ValueError(f"{owner}: pressure_sinkage law {law.name!r} needs {', '.join(missing)}")
        new = dataclasses.replace(self, law_parameters=tuple((key, extra[key]) for key in own), **changes)
        for name, spec in {**SOIL_SPECS, **own}.items():
            check_value(name, new.value(name), spec, owner)
        new.check_consistency(owner)
        return new


def law_only_specs(law) -> dict[str, Spec]:
    """The specs of ``law``'s parameters that are not ``Soil`` fields (kept in ``Soil.law_parameters``)."""
    return {key: spec for key, spec in law.specs.items() if key not in SOIL_SPECS}


@dataclass(frozen=True)
class Tire:
    """A tire in SI units. Build it with ``Tire.create`` so that it is validated."""

    name: str
    unloaded_radius: float
    width: float
    section_height: float
    inflation_pressure: float
    nominal_pressure: float
    carcass_pressure: float
    carcass_load: float
    deflection_ratio: float
    shape_beta: float
    shape_zeta: float
    rated_load: float
    relaxation_length_x: float
    relaxation_length_y: float
    bulldozing_length: float
    lateral_compliance: float
    source: str = ""
    longitudinal_stiffness: float = 350e3
    longitudinal_damping: float = 4000.0
    lateral_stiffness: float = 170e3
    lateral_damping: float = 4000.0

    @classmethod
    def create(cls, name: str, values: dict[str, float], *, source: str = "", owner: str | None = None) -> "Tire":
        owner = owner or f"tire '{name}'"
        v = fill_parameters(owner, TIRE_SPECS, values)
        tire = cls(name=name, source=source, **v)
        tire.check_consistency(owner)
        return tire

    def check_consistency(self, owner: str) -> None:
        if self.section_height >= self.unloaded_radius:
            raise ValueError(
                f"{owner}: section_height = {self.section_height!r} m must be below "
                f"unloaded_radius = {self.unloaded_radius!r} m"
            )

    def replace(self, **changes) -> "Tire":
        new = dataclasses.replace(self, **changes)
        for name, spec in TIRE_SPECS.items():
            check_value(name, getattr(new, name), spec, f"tire '{self.name}'")
        new.check_consistency(f"tire '{self.name}'")
        return new

"""Property-file catalogue: every packaged soil and tire loads and validates; the loader converts
to SI; bad files are rejected with a message that names the file, the key and the value."""

from __future__ import annotations

import math
import tomllib

import pytest

from offroad_tire.catalogue import catalogue_dir, list_catalogue, load_soil, load_tire
from offroad_tire.parameters import SOIL_SPECS, TIRE_SPECS, Soil, Tire
from offroad_tire.units import STANDARD_GRAVITY, UNITS

SOILS = list_catalogue("soil")
TIRES = list_catalogue("tire")
DEG = UNITS["rad"]["deg"]


# --------------------------------------------------------------------------- packaged files

def test_catalogue_is_populated():
    assert len(SOILS) >= 26  # 21 Wong rows + seed 003 + Toyoura + lunar + HIT-LSS1 + MarsSim
    assert len(TIRES) >= 4
    for name in ("wong_dry_sand", "wong_lete_sand", "wong_snow_us", "upland_sandy_loam_seed003",
                 "toyoura_sand", "lunar_soil_ding2015", "hit_lss1", "marssim_sand"):
        assert name in SOILS
    for name in ("contitrac_suv_p265_70r17", "goodyear_wrangler_ht_235_75r15",
                 "goodyear_rhd_315_80r22_5", "tire_5_00_16"):
        assert name in TIRES


@pytest.mark.parametrize("name", SOILS)
def test_packaged_soil_loads_and_validates(name):
    soil = load_soil(name)
    assert isinstance(soil, Soil)
    assert soil.name == name  # file stem == name key
    assert soil.source.strip()
    assert soil.pressure_sinkage in ("bekker", "reece")
    for key, spec in SOIL_SPECS.items():
        value = getattr(soil, key)
        assert isinstance(value, float)
        assert spec.low <= value <= spec.high, key
    if soil.pressure_sinkage == "bekker":
        assert soil.k_phi > 0.0
    else:
        assert soil.k_phi_reece > 0.0
    # re-validating the loaded SI set through the public constructor must not raise
    values = {key: getattr(soil, key) for key in SOIL_SPECS}
    Soil.create(soil.name, soil.pressure_sinkage, values, slip_sinkage=soil.slip_sinkage, source=soil.source)


@pytest.mark.parametrize("name", TIRES)
def test_packaged_tire_loads_and_validates(name):
    tire = load_tire(name)
    assert isinstance(tire, Tire)
    assert tire.name == name
    assert tire.source.strip()
    for key, spec in TIRE_SPECS.items():
        value = getattr(tire, key)
        assert isinstance(value, float)
        assert spec.low <= value <= spec.high, key
    assert tire.section_height < tire.unloaded_radius
    assert tire.inflation_pressure <= tire.nominal_pressure
    values = {key: getattr(tire, key) for key in TIRE_SPECS}
    Tire.create(tire.name, values, source=tire.source)


@pytest.mark.parametrize("name", TIRES)
def test_packaged_tire_gives_every_required_key_explicitly(name):
    """Required tire keys must be in the file itself; only the relaxation / bulldozing lengths may default."""
    with open(catalogue_dir("tire") / f"{name}.toml", "rb") as f:
        doc = tomllib.load(f)
    required = {key for key, spec in TIRE_SPECS.items() if spec.default is None}
    assert required <= set(doc["parameters"])
    assert not {"relaxation_length_x", "relaxation_length_y", "bulldozing_length"} & set(doc["parameters"])


@pytest.mark.parametrize("name", [s for s in SOILS if s.startswith("wong_")])
def test_wong_soil_estimates_are_marked(name):
    """Wong prints no K, density or unloading line: each must carry an 'estimate' note."""
    with open(catalogue_dir("soil") / f"{name}.toml", "rb") as f:
        doc = tomllib.load(f)
    for key in ("K_x", "K_y", "density", "k_0", "A_u"):
        assert key in doc["parameters"], key
        assert "estimate" in doc["notes"][key].lower(), key
    # seed-000 slip-sinkage / theta_m / multi-pass defaults apply
    for key in ("n_0", "n_1", "c_0", "c_1", "c_0f", "c_1f", "k_1", "k_2", "k_3", "exit_angle"):
        assert key not in doc["parameters"], key


# --------------------------------------------------------------------------- SI conversion spot checks

def test_wong_dry_sand_is_converted_to_si():
    soil = load_soil("wong_dry_sand")
    assert soil.n == 1.1
    assert soil.k_c == pytest.approx(0.99e3, rel=1e-12)           # kN/m^(n+1) -> N/m^(n+1)
    assert soil.k_phi == pytest.approx(1528.43e3, rel=1e-12)      # kN/m^(n+2) -> N/m^(n+2)
    assert soil.cohesion == pytest.approx(1040.0, rel=1e-12)      # kPa -> Pa
    assert soil.friction_angle == pytest.approx(math.radians(28.0), rel=1e-12)
    assert soil.unit_weight == pytest.approx(1600.0 * 9.80665, rel=1e-12)
    assert soil.A_u == pytest.approx(503e6, rel=1e-12)            # MN/m^4 -> N/m^4
    assert soil.k_0 == 0.0
    # omitted keys take the seed-000 defaults
    assert soil.n_1 == SOIL_SPECS["n_1"].default
    assert soil.c_0 == SOIL_SPECS["c_0"].default
    assert soil.exit_angle == pytest.approx(5 * DEG)


def test_other_soil_conversions():
    seed003 = load_soil("upland_sandy_loam_seed003")
    wong = load_soil("wong_upland_sandy_loam")
    assert seed003.unit_weight == pytest.approx(1400.0 * STANDARD_GRAVITY, rel=1e-12)  # 1.40 g/cm^3
    for key in ("n", "k_c", "k_phi", "cohesion", "friction_angle"):
        assert getattr(seed003, key) == getattr(wong, key), key
    assert wong.k_c == pytest.approx(74.6e3) and wong.k_phi == pytest.approx(2080e3)
    assert wong.k_0 == pytest.approx(120e6) and wong.A_u == pytest.approx(2.3e9)       # kN/m^3, kN/m^4

    toyoura = load_soil("toyoura_sand")
    assert (toyoura.K_x, toyoura.K_y) == (0.036, 0.013)
    assert toyoura.k_c == 1.37e3 and toyoura.k_phi == 8.14e5

    lunar = load_soil("lunar_soil_ding2015")
    assert lunar.K_x == pytest.approx(0.018, rel=1e-12)  # mm -> m

    mars = load_soil("marssim_sand")
    assert (mars.n_0, mars.n_1) == (0.92, 0.5)

    snow = load_soil("wong_snow_us")
    assert snow.n == 1.6 and snow.K_x == 0.04
    assert snow.unit_weight < 500.0 * STANDARD_GRAVITY


def test_tire_conversions():
    conti = load_tire("contitrac_suv_p265_70r17")
    assert conti.unloaded_radius == 0.4 and conti.width == 0.264
    assert conti.section_height == pytest.approx(0.265 * 0.70, rel=1e-12)
    assert conti.inflation_pressure == pytest.approx(241e3) and conti.nominal_pressure == pytest.approx(241e3)
    assert (conti.deflection_ratio, conti.shape_beta, conti.shape_zeta) == (0.0854, 6.368, 0.023)
    assert conti.carcass_load == 7000.0

    rhd = load_tire("goodyear_rhd_315_80r22_5")
    assert rhd.unloaded_radius == pytest.approx(22.5 * 0.0254 / 2 + 0.252, rel=1e-12)
    assert rhd.nominal_pressure == pytest.approx(896e3) and rhd.inflation_pressure == pytest.approx(379e3)

    wrangler = load_tire("goodyear_wrangler_ht_235_75r15")
    assert wrangler.unloaded_radius == 0.3565
    assert wrangler.width == pytest.approx(0.235, rel=1e-12)       # mm -> m
    assert wrangler.inflation_pressure == pytest.approx(200e3)

    small = load_tire("tire_5_00_16")
    assert small.width == pytest.approx(5.00 * 0.0254, rel=1e-12)  # in -> m
    assert small.unloaded_radius == pytest.approx(13.0 * 0.0254, rel=1e-12)
    assert small.rated_load == pytest.approx(1168 * 4.4482216152605, rel=1e-12)  # lbf -> N


# --------------------------------------------------------------------------- bad files

GOOD_SOIL = {
    "n": '{ value = 1.1, unit = "1" }',
    "k_c": '{ value = 0.99, unit = "kN/m^(n+1)" }',
    "k_phi": '{ value = 1528.43, unit = "kN/m^(n+2)" }',
    "cohesion": '{ value = 1.04, unit = "kPa" }',
    "friction_angle": '{ value = 28, unit = "deg" }',
    "K_x": '{ value = 0.025, unit = "m" }',
    "K_y": '{ value = 0.025, unit = "m" }',
    "density": '{ value = 1600, unit = "kg/m^3" }',
    "k_0": '{ value = 0, unit = "N/m^3" }',
    "A_u": '{ value = 503, unit = "MN/m^4" }',
}

GOOD_TIRE = {
    "unloaded_radius": '{ value = 0.4, unit = "m" }',
    "width": '{ value = 0.264, unit = "m" }',
    "section_height": '{ value = 185.5, unit = "mm" }',
    "inflation_pressure": '{ value = 241, unit = "kPa" }',
    "nominal_pressure": '{ value = 241, unit = "kPa" }',
    "carcass_pressure": '{ value = 36, unit = "kPa" }',
    "carcass_load": '{ value = 7000, unit = "N" }',
    "deflection_ratio": '{ value = 0.0854, unit = "1" }',
    "shape_beta": '{ value = 6.368, unit = "1" }',
    "shape_zeta": '{ value = 0.023, unit = "1" }',
    "rated_load": '{ value = 11278, unit = "N" }',
}


def _write(tmp_path, stem, kind, params, header_extra="", name=None):
    lines = [f'kind = "{kind}"', f'name = "{name or stem}"', 'source = "test"']
    if kind == "soil":
        lines.append('pressure_sinkage = "bekker"')
    lines.append(header_extra)
    lines.append("[parameters]")
    lines += [f"{key} = {entry}" for key, entry in params.items()]
    path = tmp_path / f"{stem}.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _soil(tmp_path, stem="bad", header_extra="", **changes):
    params = dict(GOOD_SOIL)
    for key, entry in changes.items():
        if entry is None:
            params.pop(key, None)
        else:
            params[key] = entry
    return _write(tmp_path, stem, "soil", params, header_extra)


def _tire(tmp_path, stem="bad", **changes):
    params = dict(GOOD_TIRE)
    for key, entry in changes.items():
        if entry is None:
            params.pop(key, None)
        else:
            params[key] = entry
    return _write(tmp_path, stem, "tire", params)


def _message(loader, path) -> str:
    with pytest.raises(ValueError) as info:
        loader(path)
    return str(info.value)


def test_helpers_write_valid_files(tmp_path):
    """The bad-file tests below differ from these valid files in one point only."""
    soil = load_soil(_soil(tmp_path, stem="good_soil"))
    assert soil.k_phi == pytest.approx(1528.43e3)
    tire = load_tire(_tire(tmp_path, stem="good_tire"))
    assert tire.section_height == pytest.approx(0.1855)


def test_unknown_top_level_key(tmp_path):
    path = _soil(tmp_path, header_extra='colour = "brown"')
    msg = _message(load_soil, path)
    assert str(path) in msg and "colour" in msg and "unknown key" in msg


def test_unknown_parameter(tmp_path):
    path = _soil(tmp_path, k_gamma='{ value = 3, unit = "1" }')
    msg = _message(load_soil, path)
    assert str(path) in msg and "k_gamma" in msg and "unknown parameter" in msg


def test_missing_required_parameter(tmp_path):
    path = _soil(tmp_path, cohesion=None)
    msg = _message(load_soil, path)
    assert str(path) in msg and "cohesion" in msg and "missing required parameter" in msg


def test_missing_required_tire_parameter(tmp_path):
    path = _tire(tmp_path, carcass_pressure=None)
    msg = _message(load_tire, path)
    assert str(path) in msg and "carcass_pressure" in msg and "missing required parameter" in msg


def test_wrong_unit_for_key(tmp_path):
    path = _soil(tmp_path, cohesion='{ value = 1.04, unit = "m" }')
    msg = _message(load_soil, path)
    assert str(path) in msg and "cohesion" in msg and "'m'" in msg
    assert "kPa" in msg  # the allowed units are listed


def test_wrong_unit_for_tire_key(tmp_path):
    path = _tire(tmp_path, width='{ value = 0.264, unit = "kPa" }')
    msg = _message(load_tire, path)
    assert str(path) in msg and "width" in msg and "'kPa'" in msg


def test_friction_angle_out_of_range(tmp_path):
    path = _soil(tmp_path, friction_angle='{ value = 95, unit = "deg" }')
    msg = _message(load_soil, path)
    # the loader reports the value after conversion to SI (rad)
    assert str(path) in msg and "friction_angle" in msg and repr(95.0 * DEG) in msg
    assert "outside the allowed range" in msg


def test_exponent_zero_out_of_range(tmp_path):
    path = _soil(tmp_path, n='{ value = 0, unit = "1" }')
    msg = _message(load_soil, path)
    assert str(path) in msg and "n = 0.0" in msg and "outside the allowed range" in msg


def test_smallest_allowed_exponent_is_accepted(tmp_path):
    assert load_soil(_soil(tmp_path, n='{ value = 0.05, unit = "1" }')).n == 0.05


def test_tire_section_height_not_below_radius(tmp_path):
    path = _tire(tmp_path, section_height='{ value = 0.5, unit = "m" }')
    msg = _message(load_tire, path)
    assert str(path) in msg and "section_height" in msg and "0.5" in msg


def test_value_not_a_number(tmp_path):
    path = _soil(tmp_path, cohesion='{ value = "1.04", unit = "kPa" }')
    msg = _message(load_soil, path)
    assert str(path) in msg and "cohesion" in msg and "'1.04'" in msg


def test_malformed_toml(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text('kind = "soil"\nname = "broken"\n[parameters\nn = { value = 1.1, unit = "1" }\n')
    msg = _message(load_soil, path)
    assert str(path) in msg and "malformed TOML" in msg


def test_missing_file(tmp_path):
    path = tmp_path / "does_not_exist.toml"
    msg = _message(load_soil, path)
    assert str(path) in msg and "not found" in msg


def test_unknown_catalogue_name():
    msg = _message(load_tire, "no_such_tire")
    assert "no_such_tire" in msg and "contitrac_suv_p265_70r17" in msg  # the known names are listed


def test_wrong_kind(tmp_path):
    path = _write(tmp_path, "actually_a_tire", "tire", GOOD_TIRE)
    msg = _message(load_soil, path)
    assert str(path) in msg and "kind" in msg and "'tire'" in msg and "'soil'" in msg


def test_density_and_unit_weight_both_given(tmp_path):
    path = _soil(tmp_path, unit_weight='{ value = 15.7, unit = "kN/m^3" }')
    msg = _message(load_soil, path)
    assert str(path) in msg and "density" in msg and "unit_weight" in msg


def test_unknown_pressure_sinkage_form(tmp_path):
    path = _write(tmp_path, "bad_form", "soil", GOOD_SOIL).read_text().replace('"bekker"', '"janosi"')
    file = tmp_path / "bad_form.toml"
    file.write_text(path)
    msg = _message(load_soil, file)
    assert str(file) in msg and "pressure_sinkage" in msg and "'janosi'" in msg



def test_name_must_equal_file_stem(tmp_path):
    path = _write(tmp_path, "stem_a", "soil", GOOD_SOIL, name="stem_b")
    msg = _message(load_soil, path)
    assert str(path) in msg and "stem_b" in msg

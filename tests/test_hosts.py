"""The fmpy hosts in example_hosts/: argument checks, a short straight braking run, the rig against the physics core,
the regression comparison. The hosts drive only the built FMU; these tests may import offroad_tire for reference
values (the hosts must not)."""

import ast
import copy
import math
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from offroad_tire import load_tire

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from example_hosts import manoeuvres, regression, rig, straight_braking, sweep
from example_hosts.fmu import HostError, ModelDescription
from example_hosts.track import TrackMemory
from example_hosts.vehicle import WHEELS, Vehicle, load_vehicle


@pytest.fixture(scope="module")
def desc(fmu_path):
    d = ModelDescription(fmu_path)
    yield d
    d.cleanup()


def _error(capsys, main, argv) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    return capsys.readouterr().err


def test_hosts_never_import_the_physics_package():
    for path in (ROOT / "example_hosts").glob("*.py"):
        tree = ast.parse(path.read_text())
        names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
        names += [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
        assert not any(n.split(".")[0] in ("offroad_tire", "tests", "fmu_driver") for n in names), path


@pytest.mark.parametrize("argv, words", [
    (["--torque", "-5"], ["--torque", "-5", "[0, 10000] N m"]),
    (["--torque", "nan"], ["--torque", "nan"]),
    (["--dt", "0.5"], ["--dt", "0.5", "[0.0001, 0.01] s"]),
    (["--speed", "200"], ["--speed", "200", "[1, 60] km/h"]),
    (["--model", "magic"], ["--model", "magic", "terramechanics"]),
])
def test_bad_arguments_are_rejected_with_name_value_and_range(capsys, argv, words):
    err = _error(capsys, straight_braking.main, argv)
    assert all(w in err for w in words), err


def test_unknown_soil_lists_the_catalogue(capsys, fmu_path, tmp_path):
    err = _error(capsys, straight_braking.main, ["--soil", "moon_cheese", "--fmu", str(fmu_path),
                                                 "--out", str(tmp_path)])
    assert "--soil" in err and "moon_cheese" in err and "yolo_loam_seed000" in err


def test_rig_and_sweep_reject_out_of_range_grids(capsys):
    assert "--slip-ratios" in _error(capsys, rig.main, ["--slip-ratios", "-2:1:3"])
    assert "[1, 500]" in _error(capsys, rig.main, ["--slip-ratios", "0:1:0"])
    assert "--torques" in _error(capsys, sweep.main, ["--torques", "0:20000:1000"])


def test_model_option_follows_the_fmu(desc):
    from offroad_tire.models import MODELS  # the registry, for reference: the host reads the FMU's own list
    assert desc.tire_models() == tuple(MODELS)
    assert desc.model_parameters("stiremod") == {"tire_model": "stiremod"}  # set for every choice
    assert desc.model_parameters("terramechanics") == {"tire_model": "terramechanics"}
    with pytest.raises(HostError, match="--model 'bogus': allowed values are terramechanics, stiremod, sand_mf"):
        desc.model_parameters("bogus")
    old = object.__new__(ModelDescription)  # an FMU built before the parameter existed
    old.vr, old.path = {"Fx": 1}, Path("dist/OffroadTire.fmu")
    old.md = SimpleNamespace(modelVariables=[])
    assert old.model_parameters("terramechanics") == {}  # the default is not set
    with pytest.raises(HostError, match="--model sand_mf: .* has no String parameter 'model'"):
        old.model_parameters("sand_mf")


def test_vehicle_file_is_complete_and_checked(tmp_path):
    p = load_vehicle()
    assert p.tire_file == "contitrac_suv_p265_70r17" and p.wheelbase == pytest.approx(2.8)
    bad = tmp_path / "bad.toml"
    bad.write_text((ROOT / "example_hosts/data/suv_4x4.toml").read_text().replace("mass          = 2100.0",
                                                                                   "mass          = -1.0"))
    with pytest.raises(ValueError, match="mass = -1.0 outside"):
        load_vehicle(bad)


def test_stiction_clamp_holds_the_wheel_and_never_reverses_it():
    veh = object.__new__(Vehicle)  # only the spin equation, no FMU
    veh.p, veh.dt = load_vehicle(), 1e-3
    veh.omega, veh.brake_torque = [0.1, 0.0, 0.0, 0.0], [0.0] * 4
    veh._spin(0, My=400.0, drive=0.0, brake=800.0)  # would cross zero within the step: stops at 0
    assert veh.omega[0] == 0.0 and -800.0 <= veh.brake_torque[0] < 0.0
    for _ in range(100):  # the ground moment is smaller than the brake: stays held
        veh._spin(0, My=700.0, drive=0.0, brake=800.0)
        assert veh.omega[0] == 0.0 and veh.brake_torque[0] == -700.0
    veh._spin(0, My=900.0, drive=0.0, brake=800.0)  # a larger moment turns it forward against the brake
    assert veh.omega[0] == pytest.approx(1e-3 * 100.0 / veh.p.wheel_inertia)


def test_track_memory_feeds_rear_wheels_only_inside_the_front_track():
    track = TrackMemory(reach=0.132)
    for k in range(200):
        track.record(0.01 * k, 0.8, 0.05 + 1e-4 * k, 1, wheel=0)
    assert track.lookup(1.0, 0.8)[1] == 1 and track.lookup(1.0, 0.8)[0] == pytest.approx(0.06, abs=3e-4)
    assert track.lookup(1.0, 0.9) != (0.0, 0)  # 10 cm off the centreline: still in the rut
    assert track.lookup(1.0, 0.6) == (0.0, 0)  # 20 cm off: virgin ground
    assert track.lookup(5.0, 0.8) == (0.0, 0)  # beyond the end of the track


def test_track_lookup_finds_the_nearest_stored_point_within_reach():
    # lookup visits only the cells the circle of reach overlaps: it must still find the nearest of all the stored
    # points (a full scan), including one exactly at reach from the query and queries on cell boundaries
    rng = np.random.default_rng(16)
    track = TrackMemory(reach=0.132)
    for k in range(3000):  # two front tracks weaving across cell boundaries (cell 0.25 m)
        x = 0.004 * k
        for wheel, y in ((0, 0.75 + 0.1 * math.sin(x)), (1, -0.75 + 0.1 * math.cos(x))):
            track.record(x, y, float(rng.uniform(0.0, 0.05)), int(rng.integers(1, 3)), wheel=wheel)
    points = [p for cell in track.grid.values() for p in cell]
    queries = [(float(rng.uniform(-0.2, 12.2)), float(rng.choice([0.75, -0.75]) + rng.uniform(-0.3, 0.3)))
               for _ in range(3000)]
    queries += [(px + 0.132, py) for px, py, _, _ in points[::50]] + [(0.25 * k, 0.75) for k in range(48)]
    for x, y in queries:
        near = [(math.hypot(px - x, py - y), (depth, count)) for px, py, depth, count in points]
        inside = [n for n in near if n[0] <= 0.132]
        expected = min(inside, key=lambda n: n[0])[1] if inside else (0.0, 0)
        assert track.lookup(x, y) == expected, (x, y)


@pytest.fixture(scope="module")
def short_stop(desc):
    return manoeuvres.run(manoeuvres.Manoeuvre(torque=1500.0, settle=0.8, hold=0.2), desc=desc)


def test_short_straight_braking_stops_with_sensible_outputs(short_stop):
    s, h = short_stop.summary, short_stop.history
    assert s["stopped"] and s["finite"]
    assert 0.5 < s["braking_distance"] < 4.0 and 0.2 < s["stopping_time"] < 2.0
    assert s["speed_at_brake"] == pytest.approx(15 / 3.6, rel=0.02)
    assert s["all_wheels_braked"]
    # the brakes hold the vehicle at rest: it never creeps on forwards, and it rocks back by no more than the
    # carcass spring-back of the largest stop force, |Fx| / c_x (the deflection state, issue 14; 15 mm of 19 mm
    # here; it was 0 with the low-speed fade, whose forces vanished at rest)
    stop = int(np.argmin(np.abs(h["t"] - (s["brake_start"] + s["stopping_time"]))))
    stored = max(abs(h[f"Fx_{w}"][stop]) for w in WHEELS) / load_tire("contitrac_suv_p265_70r17").longitudinal_stiffness
    assert -stored < s["creep_after_stop"] <= 1e-4
    assert np.all(np.diff(h["path_s"][stop + 1:]) <= 1e-6)  # back once, no rocking forwards again
    braking = h["t"] >= s["brake_start"]
    for w in WHEELS:
        assert (h[f"omega_{w}"] >= 0.0).all()  # no wheel ever spins backwards
        assert (h[f"Fx_{w}"][braking] < 0.0).any() and (h[f"Fz_{w}"] > 0.0).all()
    # the rear wheels run in the front ruts: second pass, with the front rut depth fed in
    for w in ("rl", "rr"):
        assert h[f"pass_count_{w}"].max() >= 2 and h[f"rut_in_{w}"].max() > 0.01
    assert h["pass_count_fl"].max() == 1
    # load transfer: braking loads the front axle and unloads the rear
    late = braking & (h["t"] < s["brake_start"] + s["stopping_time"])
    assert np.mean(h["Fz_fl"][late]) > 1.2 * np.mean(h["Fz_rl"][late])
    assert np.allclose(h["y"], 0.0, atol=1e-9)  # left-right symmetric: straight


def test_short_straight_braking_writes_csv_json_png(tmp_path, fmu_path):
    straight_braking.main(["--torque", "1500", "--settle", "0.3", "--fmu", str(fmu_path), "--out", str(tmp_path)])
    for name in ("straight_braking.csv", "straight_braking.png", "straight_braking_summary.json"):
        assert (tmp_path / name).stat().st_size > 500
    header = (tmp_path / "straight_braking.csv").read_text().splitlines()[0].split(",")
    assert {"t", "speed", "slip_fl", "sinkage_rr", "Fx_rl", "Fz_fr"} <= set(header)


def test_more_brake_torque_brakes_shorter_until_lock(desc):
    # below the locking torque (about 1 kN m here) more torque gives a shorter stop, at a similar decreasing rate
    dist = [manoeuvres.run(manoeuvres.Manoeuvre(torque=t, settle=0.5, hold=0.0), desc=desc).summary
            for t in (300.0, 600.0, 900.0)]
    d = [r["braking_distance"] for r in dist]
    assert d[0] > d[1] > d[2]
    assert dist[0]["locked_time_fraction"] < dist[2]["locked_time_fraction"]


@pytest.mark.parametrize("s, alpha_deg", [(-0.4, 0.0), (0.0, 0.0), (0.3, 0.0), (0.0, 10.0)])
def test_rig_reproduces_the_physics_core(desc, s, alpha_deg):
    from offroad_tire import OperatingPoint, SteadyTire, load_soil, load_tire

    load = 6671.0
    [row] = rig.sweep(desc, "dry_sand_seed000", load, [(s, math.radians(alpha_deg))], speed=15 / 3.6, dt=0.01,
                      settle=5.0, parameters={})
    core = SteadyTire(load_tire("contitrac_suv_p265_70r17"), load_soil("dry_sand_seed000"))
    ref = core.at_load(load, OperatingPoint(s, math.radians(alpha_deg)))
    assert row["Fz"] == pytest.approx(load, rel=1e-6)
    for name in ("Fx", "Fy", "My", "Mz", "sinkage"):
        # 5 m of settling leaves exp(-5 / 0.6) = 2.4e-4 of the bulldozing build-up (about 1 % of Fy on sand, so
        # 2.4e-6 of Fy; measured 2.7e-6 at 10 deg) and far less of the slip lags; rel 2e-5 keeps a 7x margin
        assert row[name] == pytest.approx(getattr(ref, name), rel=2e-5, abs=1e-6), name


def test_regression_compare_names_the_channel_and_the_difference():
    t = list(np.arange(0.0, 1.0, 0.02))
    ref = {"scalars": {k: 1.0 for k in regression.SCALARS}, "t": t,
           "channels": {c: [0.0] * len(t) for c in regression.CHANNELS}}
    cur = copy.deepcopy(ref)
    assert all(diff <= tol for _, diff, tol, _ in regression.compare(ref, cur))
    cur["channels"]["Fz_rl"][10] = 80.0
    cur["scalars"]["braking_distance"] = 1.02
    bad = {k: (d, w) for k, d, tol, w in regression.compare(ref, cur) if d > tol}
    assert set(bad) == {"Fz_rl", "braking_distance"}
    assert bad["Fz_rl"] == (80.0, "at t = 0.20 s")
    assert bad["braking_distance"][0] == pytest.approx(0.02)


@pytest.mark.slow
def test_regression_command_passes_on_the_stored_references():
    done = subprocess.run([sys.executable, "-m", "example_hosts.regression"], cwd=ROOT, capture_output=True,
                          text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stdout + done.stderr


@pytest.mark.slow
def test_curve_braking_holds_the_path(desc):
    r = manoeuvres.run(manoeuvres.Manoeuvre(kind="curve", torque=800.0), desc=desc)
    s = r.summary
    assert s["stopped"] and s["finite"]
    assert s["yaw_rate_at_brake"] == pytest.approx(15 / 3.6 / 10.0, rel=0.35)
    assert s["max_path_deviation"] < 0.5


@pytest.mark.slow
def test_sweep_command_writes_rows_and_figure(tmp_path, fmu_path):
    sweep.main(["--torques", "300,900", "--soils", "dry_sand_seed000", "--jobs", "2", "--fmu", str(fmu_path),
                "--out", str(tmp_path)])
    rows = (tmp_path / "braking_sweep_straight.csv").read_text().splitlines()
    assert len(rows) == 3 and (tmp_path / "braking_sweep_straight.png").stat().st_size > 10000
    column = rows[0].split(",").index("braking_distance (m)")
    d300, d900 = (float(r.split(",")[column]) for r in rows[1:])
    assert d300 > d900 > 0.0


@pytest.mark.parametrize("torque", [2000.0, 6000.0])
@pytest.mark.parametrize("dt", [1e-3, 1e-2])
def test_a_hard_stop_on_sand_has_no_lock_chatter_and_one_slow_roll_back(desc, torque, dt):
    """Issue 14 through the 4x4 host, default tire dynamics: no lock-unlock cycle shorter than 50 ms (there were 3-4
    in the last 10 ms of a 2000 N m stop, and at 10 ms from 0.6 m/s down); after the stop the vehicle rolls back once,
    by at most the carcass spring-back |Fx| / c_x of the stop force and slower than 0.15 m/s (critically damped it
    reached 0.2 m/s). Every wheel keeps its contact: rolling back into a terrain cell its own pass has just left is
    not a second pass (before that, the wheels read their own fresh rut as an earlier one and lost contact for
    30-100 ms after the stop)."""
    r = manoeuvres.run(manoeuvres.Manoeuvre(torque=torque, dt=dt, hold=1.0), desc=desc)
    s, h = r.summary, r.history
    assert s["stopped"]
    assert all((h[f"Fz_{w}"] > 0.0).all() for w in WHEELS)
    braking = h["t"] >= s["brake_start"]
    for w in WHEELS:
        locked = h[f"omega_{w}"][braking] == 0.0
        starts = np.flatnonzero(locked[1:] & ~locked[:-1]) + 1
        ends = np.flatnonzero(~locked[1:] & locked[:-1]) + 1
        for end in ends:  # every unlock: the lock it ends lasted 50 ms or more
            begin = starts[starts < end].max() if (starts < end).any() else 0
            assert (end - begin) * dt >= 0.05, f"{w}: locked for {(end - begin) * dt:.3f} s"
        assert len(starts) + int(locked[0]) <= 2  # 6000 N m: one lock; 2000 N m: the ramp lock and the stop
    stop = int(np.argmin(np.abs(h["t"] - (s["brake_start"] + s["stopping_time"]))))
    before = (h["t"] > h["t"][stop] - 0.1) & (h["t"] <= h["t"][stop])
    c_x = load_tire("contitrac_suv_p265_70r17").longitudinal_stiffness
    stored = max(np.abs(h[f"Fx_{w}"][before]).max() for w in WHEELS) / c_x  # the front spring-back, 25-36 mm
    rest = h["path_s"][stop:]
    assert 0.0 < rest[0] - rest.min() < stored
    assert np.all(np.diff(rest[1:]) <= 1e-5)  # back once, never forwards again by more than 10 um a step
    assert -h["u"][stop:].min() < 0.15  # 0.05-0.11 m/s; critically damped it was 0.2 m/s

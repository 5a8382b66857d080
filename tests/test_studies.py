"""Studies (docs/studies.md): the batch API against the single-point API, maps and sweeps on Dask (LocalCluster
and a cluster started with the `dask` command-line tools), resume, lost workers, saved datasets, the CLI."""

import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from offroad_tire import OperatingPoint, SteadyTire, load_soil, load_tire
from offroad_tire.batch import OUTPUTS, steady_batch
from offroad_tire_studies import cli, execute, maps, store, sweeps
from example_hosts.vehicle import DEFAULT_VEHICLE

TIRE, SAND, YOLO = "contitrac_suv_p265_70r17", "dry_sand_seed000", "yolo_loam_seed000"
LOADS, SLIPS, ANGLES, PASSES = [2000.0, 6000.0], [-0.4, 0.0, 0.3], [0.0, math.radians(8.0)], [1, 2]


def small_spec(chunk=5):
    return maps.map_spec(TIRE, [SAND, YOLO], pose="load", pose_values=LOADS, slip_ratios=SLIPS,
                         slip_angles=ANGLES, passes=PASSES, chunk=chunk)


def serial_reference(soil: str) -> dict:
    """The whole grid of one soil in one batch call, no chunks, no Dask: what every map must reproduce."""
    model = SteadyTire(load_tire(TIRE), load_soil(soil))
    p_i = model.tire.inflation_pressure
    return steady_batch(model, load=np.array(LOADS)[:, None, None, None, None],
                        slip_ratio=np.array(SLIPS)[:, None, None, None], slip_angle=np.array(ANGLES)[:, None, None],
                        inflation_pressure=np.array([p_i])[:, None], passes=np.array(PASSES))


def assert_map_equals_serial(ds):
    for soil in (SAND, YOLO):
        ref = serial_reference(soil)
        for name in OUTPUTS:
            got = ds[name].sel(soil=soil).values
            assert got.tobytes() == np.ascontiguousarray(ref[name]).tobytes(), (soil, name)  # bit for bit
    assert not ds["failed"].any()


@pytest.fixture(scope="module")
def local_client():
    client = execute.open_client(workers=2)
    yield client
    execute.close_client(client)


# --- batch API -----------------------------------------------------------------------------------------------
def test_batch_gives_the_single_point_numbers_bit_for_bit():
    model = SteadyTire(load_tire(TIRE), load_soil(YOLO))
    loads = np.array([1500.0, 5000.0])[:, None, None]
    slips, angles, p_i = np.array([-0.6, 0.05, 0.5])[:, None], np.array([0.0, 0.3]), 180e3
    out = steady_batch(model, load=loads, slip_ratio=slips, slip_angle=angles, inflation_pressure=p_i)
    assert out["Fx"].shape == (2, 3, 2)
    for i, j, k in np.ndindex(2, 3, 2):
        state = model.at_load(loads[i, 0, 0], OperatingPoint(slips[j, 0], angles[k], 0.0, p_i))
        assert out["Fx"][i, j, k] == state.Fx and out["Fy"][i, j, k] == state.Fy
        assert out["sinkage"][i, j, k] == state.sinkage and out["Mz"][i, j, k] == state.Mz
        assert out["drawbar_pull_ratio"][i, j, k] == state.Fx / state.Fz
    heights = steady_batch(model, hub_height=[0.36, 0.37], slip_ratio=0.2)
    assert heights["Fz"][1] == model.at_height(0.37, OperatingPoint(0.2)).Fz


def test_second_pass_meets_the_rut_of_the_first():
    model = SteadyTire(load_tire(TIRE), load_soil(SAND))
    out = steady_batch(model, load=4000.0, slip_ratio=0.2, passes=[1, 2, 3])
    first = model.at_load(4000.0, OperatingPoint(0.2))
    second = model.at_load(4000.0, OperatingPoint(0.2, 0.0, first.sinkage))
    third = model.at_load(4000.0, OperatingPoint(0.2, 0.0, max(first.sinkage, second.sinkage)))
    assert list(out["sinkage"]) == [first.sinkage, second.sinkage, third.sinkage]
    assert out["rut_surface"][0] == 0.0 < out["rut_surface"][1]


def test_a_point_the_model_cannot_carry_is_nan_with_its_reason_and_the_others_stay():
    model = SteadyTire(load_tire(TIRE), load_soil(SAND))
    out = steady_batch(model, load=[4000.0, 9e5], slip_ratio=[0.1, 1.5][:1])
    assert np.isfinite(out["Fx"][0]) and np.isnan(out["Fx"][1])
    assert out["error"][0] == "" and "load = 900000.0 N cannot be carried" in out["error"][1]
    bad = steady_batch(model, load=4000.0, slip_ratio=1.5)
    assert "slip_ratio = 1.5" in bad["error"][()] and "[-1, 1]" in bad["error"][()]
    with pytest.raises(ValueError, match="exactly one of load"):
        steady_batch(model, load=1.0, hub_height=0.3)


# --- maps on Dask ---------------------------------------------------------------------------------------------
def test_map_on_a_two_worker_local_cluster_equals_the_serial_batch_bit_for_bit(local_client, tmp_path):
    assert len(local_client.scheduler_info()["workers"]) == 2
    ds, counts = maps.run_map(small_spec(chunk=5), tmp_path / "map", local_client)
    assert counts == {"total": 6, "reused": 0, "computed": 6, "failed": 0}  # 12 points per soil, 5 a chunk
    assert_map_equals_serial(ds)


def test_the_default_task_size_bounds_the_work_per_task_and_still_spreads_a_small_grid():
    big = maps.map_spec(TIRE, [SAND], pose="load", pose_values=np.linspace(2000.0, 8000.0, 40),
                        slip_ratios=np.linspace(-0.8, 0.8, 41), slip_angles=[0.0, 0.1], passes=[1, 2, 3])
    assert big["chunk"] * 3 <= maps.CHUNK_POINTS["load"] < (big["chunk"] + 3) * 3  # evaluations, all passes
    small = maps.map_spec(TIRE, [SAND], pose="hub_height", pose_values=[0.33, 0.35], slip_ratios=SLIPS,
                          slip_angles=np.linspace(0.0, 0.3, 10))  # 60 points
    assert len(maps.tasks(small)) == maps.TASKS_PER_SOIL


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_map_on_a_cluster_started_with_the_dask_command_line_tools(tmp_path):
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).with_name("dask"))
    env = dict(os.environ, DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="1")
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp_path)]
    try:
        procs.append(subprocess.Popen([dask, "worker", address, "--nworkers", "2", "--nthreads", "1", "--host",
                                       "127.0.0.1", "--no-dashboard"], env=env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, cwd=tmp_path))
        from distributed import Client
        deadline = time.monotonic() + 60
        while True:
            try:
                with Client(address, timeout="2s") as c:
                    c.wait_for_workers(2, timeout=60)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        out = tmp_path / "out"
        argv = ["map", "--tire", TIRE, "--soils", f"{SAND},{YOLO}", "--loads", "2000,6000", "--slip-ratios",
                "-0.4,0,0.3", "--slip-angles", "0,8", "--passes", "1,2", "--chunk", "5", "--scheduler", address,
                "--out", str(out), "--no-csv"]
        assert cli.main(argv) == 0
        assert_map_equals_serial(store.open_study(out / "map.nc"))
    finally:
        for p in reversed(procs):
            p.send_signal(signal.SIGINT)
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_a_resumed_study_recomputes_nothing_that_was_saved(tmp_path, monkeypatch):
    calls = []
    real = maps.map_chunk

    def counted(*args):
        calls.append(len(args[3]))
        return real(*args)

    monkeypatch.setattr(maps, "map_chunk", counted)

    def killed_after_two(key, counts):
        if counts["computed"] == 2:
            raise KeyboardInterrupt  # the study is stopped half-way, two chunks saved

    spec = small_spec(chunk=5)
    with pytest.raises(KeyboardInterrupt):
        maps.run_map(spec, tmp_path, on_saved=killed_after_two)
    assert len(calls) == 2
    ds, counts = maps.run_map(spec, tmp_path)  # started again: only the 4 missing chunks
    assert len(calls) == 6 and counts == {"total": 6, "reused": 2, "computed": 4, "failed": 0}
    assert_map_equals_serial(ds)
    _, counts = maps.run_map(spec, tmp_path)
    assert len(calls) == 6 and counts["computed"] == 0
    with pytest.raises(execute.StudyError, match="different study"):
        maps.run_map(small_spec(chunk=4), tmp_path)


def test_a_study_process_killed_half_way_resumes_with_the_missing_tasks_only(tmp_path, capsys):
    out = tmp_path / "m"
    argv = ["map", "--soils", f"{SAND},{YOLO}", "--loads", "2000:8000:7", "--slip-ratios", "-0.6:0.6:13",
            "--slip-angles", "0,10", "--chunk", "1", "--serial", "--no-csv", "--out", str(out)]
    script = Path(sys.executable).with_name("offroad-tire")
    proc = subprocess.Popen([str(script), *argv], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while len(list((out / "parts").glob("*.pkl"))) < 5 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    saved = len(list((out / "parts").glob("*.pkl")))
    total = 2 * 7 * 13 * 2
    assert 5 <= saved < total, f"{saved} of {total} tasks saved when the study was killed"
    assert cli.main(argv) == 0
    summary = capsys.readouterr().out
    assert f"{total} tasks: {total - saved} computed, {saved} reused" in summary
    ds = store.open_study(out / "map.nc")
    model = SteadyTire(load_tire(TIRE), load_soil(YOLO))
    ref = steady_batch(model, load=ds["load"].values[:, None, None], slip_ratio=ds["slip_ratio"].values[:, None],
                       slip_angle=ds["slip_angle"].values)
    assert ds["Fx"].sel(soil=YOLO).values.ravel().tobytes() == ref["Fx"].ravel().tobytes()


def test_tasks_of_a_worker_that_dies_twice_are_reported_failed_with_the_reason(local_client, tmp_path):
    attempts = tmp_path / "attempts"

    def dies(x):  # defined here so that Dask ships it by value
        if x == 1:
            with open(attempts, "a") as f:
                f.write("attempt\n")
            os._exit(3)
        return x

    folder = execute.StudyFolder(tmp_path / "study", {"kind": "test"})
    results, counts = execute.run_tasks(local_client, dies, {"a": (0,), "b": (1,)}, folder,
                                        failed=lambda args, reason: reason, label="dies")
    assert results["a"] == 0 and "KilledWorker" in results["b"] and counts["failed"] == 1
    assert attempts.read_text().count("attempt") == 2  # the first try and one retry
    assert folder.done() == {"a"}  # the failure is not saved: a resumed study tries that point again


# --- sweeps through the FMU -------------------------------------------------------------------------------------
def test_a_worker_killed_during_a_sweep_loses_no_point(local_client, tmp_path, fmu_path):
    spec, files = sweeps.sweep_spec("straight", [SAND], [600.0, 900.0, 1200.0, 1500.0], [15 / 3.6], fmu=fmu_path,
                                    vehicles=[DEFAULT_VEHICLE], ramp=0.2, dt=2e-3, t_max=10.0,
                                    model="terramechanics", settle=0.5)
    local_client.wait_for_workers(2, timeout=60)  # an earlier test may have had a worker restarted
    killed = []

    def kill_a_busy_worker(key, counts):
        if killed:
            return
        busy = [w for w, keys in local_client.processing().items() if keys]
        if busy:
            pid = local_client.run(os.getpid, workers=busy[:1])[busy[0]]
            os.kill(pid, signal.SIGKILL)
            killed.append(busy[0])

    ds, counts = sweeps.run_sweep(spec, files, tmp_path, local_client, on_saved=kill_a_busy_worker)
    assert killed, "no worker was busy after the first run: the test killed nothing"
    assert counts == {"total": 4, "reused": 0, "computed": 4, "failed": 0}
    assert not ds["failed"].any() and np.isfinite(ds["braking_distance"]).all()
    d = ds["braking_distance"].values.ravel()
    assert (np.diff(d) < 0).all()  # more brake torque, shorter braking distance
    local_client.wait_for_workers(2, timeout=60)  # the nanny restarted the killed worker


def test_a_sweep_over_two_vehicles_brakes_the_heavier_one_longer(tmp_path, fmu_path):
    heavy = tmp_path / "suv_4x4_heavy.toml"
    text = Path(DEFAULT_VEHICLE).read_text()
    assert "mass          = 2100.0" in text
    heavy.write_text(text.replace("mass          = 2100.0", "mass          = 2600.0"))
    spec, files = sweeps.sweep_spec("straight", [SAND], [600.0], [15 / 3.6], fmu=fmu_path,
                                    vehicles=[DEFAULT_VEHICLE, heavy], ramp=0.2, dt=2e-3, t_max=10.0,
                                    model="terramechanics", settle=0.5)
    ds, counts = sweeps.run_sweep(spec, files, tmp_path / "sweep")  # in process: two runs
    assert counts["computed"] == 2 and ds["braking_distance"].dims == ("vehicle", "soil", "speed", "torque")
    assert list(ds["vehicle"].values) == ["suv_4x4", "suv_4x4_heavy"]  # same name inside: the file names
    assert ds["vehicle_sha256"].values[1] == sweeps.provenance.sha256(heavy.read_bytes())
    light, heavier = ds["braking_distance"].values.ravel()
    assert heavier > light > 0.0  # the same brake torque stops 500 kg more later
    store.save(ds, tmp_path / "sweep.nc")
    table = store.write_csv(ds, tmp_path / "sweep.csv", ("vehicle", "soil", "torque")).read_text().splitlines()
    assert table[0].startswith("vehicle,soil,torque (N m),speed (m/s),braking_distance (m)") and len(table) == 3


# --- saved datasets and the command line ------------------------------------------------------------------------
def test_the_saved_map_reopens_with_units_and_provenance(tmp_path):
    out = tmp_path / "m"
    argv = ["map", "--soils", SAND, "--loads", "3000", "--slip-ratios", "-0.2,0.2", "--slip-angles", "0,5",
            "--serial", "--out", str(out)]
    assert cli.main(argv) == 0
    ds = store.open_study(out / "map.nc")
    assert ds["Fx"].attrs["units"] == "N" and ds["slip_angle"].attrs["units"] == "rad"
    assert ds["slip_angle"].values[1] == pytest.approx(math.radians(5.0))
    assert ds.attrs["command_line"] == "offroad-tire " + " ".join(argv)
    assert ds.attrs["tire_name"] == TIRE and "seed 000 Table 2" in ds.attrs["tire_source"]
    assert "seed 000 Table 1" in str(ds["soil_source"].sel(soil=SAND).values)
    assert len(str(ds["soil_sha256"].values[0])) == 64
    assert "xarray==" in ds.attrs["package_versions"] and "dask==" in ds.attrs["package_versions"]
    header = (out / "map.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["soil", "load (N)", "slip_ratio (1)"] and "Fx (N)" in header
    assert len((out / "map.csv").read_text().splitlines()) == 1 + 4
    assert (out / "map_envelopes.png").stat().st_size > 10000 and (out / "map_ratios.png").stat().st_size > 10000


def test_a_braking_run_is_saved_as_a_dataset_with_units_provenance_csv_and_figure(tmp_path, fmu_path):
    out = tmp_path / "b"
    argv = ["brake", "straight", "--torque", "1500", "--settle", "0.3", "--fmu", str(fmu_path), "--out", str(out)]
    assert cli.main(argv) == 0
    ds = store.open_study(out / "straight_braking.nc")
    assert ds.attrs["study"] == "brake" and ds.attrs["command_line"] == "offroad-tire " + " ".join(argv)
    assert list(ds["wheel"].values) == ["fl", "fr", "rl", "rr"] and ds["Fz"].dims == ("time", "wheel")
    assert ds["time"].attrs["units"] == "s" and ds["Fx"].attrs["units"] == "N" and ds["speed"].attrs["units"] == "m/s"
    assert ds.attrs["fmu_sha256"] == sweeps.provenance.sha256(Path(fmu_path).read_bytes())
    assert "seed 000 Table 1" in ds.attrs["soil_source"] and ds.attrs["config_torque"] == 1500.0
    # the saved summary is the saved history's: distance along the path from brake start to standstill
    t, path_s = ds["time"].values, ds["path_s"].values
    start, stop = ds["brake_start"].item(), ds["brake_start"].item() + ds["stopping_time"].item()
    assert ds["stopped"].item() == 1 and ds["braking_distance"].attrs["units"] == "m"
    assert ds["braking_distance"].item() == pytest.approx(np.interp(stop, t, path_s) - np.interp(start, t, path_s),
                                                          abs=1e-9)
    assert (ds["Fz"].values > 0).all() and (ds["Fx"].sel(time=slice(start + 0.2, stop)).values < 0).all()
    lines = (out / "straight_braking.csv").read_text().splitlines()
    assert len(lines) == 1 + ds.sizes["time"] and {"t (s)", "Fx_rl (N)", "sinkage_fr (m)"} <= set(lines[0].split(","))
    png = out / "straight_braking.png"
    assert png.stat().st_size > 10000
    png.unlink()
    assert cli.main(["plot", str(out / "straight_braking.nc")]) == 0 and png.stat().st_size > 10000  # redrawn


def test_the_rig_saves_its_two_sweeps_as_datasets_over_commanded_slip(tmp_path, fmu_path):
    out = tmp_path / "r"
    assert cli.main(["rig", "--slip-ratios", "-0.3,0.3", "--at-angles", "0", "--slip-angles", "0,6", "--at-ratios",
                     "0", "--settle-distance", "1", "--fmu", str(fmu_path), "--out", str(out)]) == 0
    lon = store.open_study(out / f"rig_longitudinal_{SAND}.nc")
    lat = store.open_study(out / f"rig_lateral_{SAND}.nc")
    assert lon["Fx"].dims == ("slip_ratio", "slip_angle") and lon["Fx"].attrs["units"] == "N"
    assert lat["slip_angle"].attrs["units"] == "rad" and lat["slip_angle"].values[1] == pytest.approx(math.radians(6))
    fx = lon["Fx"].sel(slip_angle=0.0).values
    assert fx[0] < 0.0 < fx[1]  # braking slip pulls back, driving slip pushes
    assert lat["Fy"].isel(slip_ratio=0, slip_angle=1).item() < 0.0  # F_y opposes a positive slip angle
    assert lon.attrs["rig_load_N"] == 6671.0 and (lon["Fz"].values == pytest.approx(6671.0, rel=1e-6))
    assert lon.attrs["family"] == "longitudinal" and "fmu_sha256" in lat.attrs and lat.attrs["study"] == "rig"
    assert (out / f"rig_lateral_{SAND}.png").stat().st_size > 10000
    assert len((out / f"rig_longitudinal_{SAND}.csv").read_text().splitlines()) == 1 + 2


@pytest.mark.parametrize("argv, words", [
    (["map", "--slip-ratios", "-2:1:3"], ["--slip-ratios", "-2", "[-1, 1]"]),
    (["map", "--slip-angles", "95"], ["--slip-angles", "95", "[-89, 89] deg"]),
    (["map", "--passes", "0"], ["--passes", "0", "[1, 1000]"]),
    (["map", "--loads", "1000", "--hub-heights", "0.3"], ["--hub-heights", "not allowed with"]),
    (["map", "--scheduler", "http://127.0.0.1:8786"], ["--scheduler", "tcp://HOST:PORT"]),
    (["map", "--workers", "2", "--serial"], ["--serial", "not allowed with"]),
    (["map", "--soils", "moon_cheese", "--serial"], ["moon_cheese", "dry_sand_seed000"]),
    (["sweep", "--torques", "0:20000:1000"], ["--torques", "[0, 10000] N m"]),
    (["brake", "sideways"], ["sideways", "straight", "curve"]),
    (["brake", "straight", "--torque", "-5"], ["--torque", "-5", "[0, 10000] N m"]),
    (["catalogue", "soil", "moon_cheese"], ["moon_cheese", "yolo_loam_seed000"]),
    (["plot"], ["study"]),
    (["plot", "no_such_study.nc"], ["no_such_study.nc", "does not exist"]),
    (["map", "--chunk", "0"], ["--chunk", "[1, 100000]"]),
    (["map", "--workers", "0"], ["--workers", "[1, 256]"]),
    (["map", "--tire", "moon_tire"], ["offroad-tire map: error", "moon_tire", TIRE]),
    (["sweep", "--soils", "moon_cheese"], ["--soils", "moon_cheese", "dry_sand_seed000"]),
    (["rig", "--load", "5"], ["--load", "5", "[100, 100000] N"]),
])
def test_the_command_line_refuses_bad_arguments_clearly(capsys, argv, words):
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert all(w in err for w in words), err
    assert len(err) < 2000 and "Traceback" not in err  # one clear message, not a list of every allowed value


def test_a_file_that_is_no_study_and_an_out_folder_that_is_a_file_are_refused(tmp_path, capsys):
    (tmp_path / "notes.nc").write_text("not netCDF")
    with pytest.raises(SystemExit) as exc:
        cli.main(["plot", str(tmp_path / "notes.nc")])
    assert exc.value.code == 2 and "not a study file" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        cli.main(["map", "--soils", SAND, "--loads", "3000", "--serial", "--out", str(tmp_path / "notes.nc")])
    assert exc.value.code == 2 and "is a file, not a folder" in capsys.readouterr().err


def test_the_console_script_works_from_any_folder(tmp_path):
    script = Path(sys.executable).with_name("offroad-tire")
    run = subprocess.run([str(script), "catalogue", "soil", SAND], cwd=tmp_path, capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 0, run.stderr
    assert "friction_angle" in run.stdout and "deg" in run.stdout and "seed 000 Table 1" in run.stdout

"""Study throughput: steady map points per second per core (batch API) and manoeuvre runs per second, with 1 and
2 Dask workers, in one run.

    python benchmarks/bench_studies.py [--points 4000] [--runs 4] [--repeat 3]

Baselines measured in the same run: the single-point API in a plain loop (what the batch API is built on), the
batch API in this process on the whole grid in one call, and the map study in this process without Dask
(``--serial``: the same chunks, saved parts and dataset as on a cluster, so the difference to the 1-worker row is
what Dask costs). Each figure is the median of ``--repeat`` runs; the cluster start is not timed (a study pays it
once). The map studies use the default chunk (maps.auto_chunk) unless ``--chunk`` is given. The issue's target is
1e5 steady points per second per core. The load-pose grid is a tenth of ``--points``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fmu_src"))
sys.path.insert(0, str(ROOT))

from offroad_tire import OperatingPoint, SteadyTire, load_soil, load_tire  # noqa: E402
from offroad_tire.batch import steady_batch  # noqa: E402
from offroad_tire_studies import execute, maps, sweeps  # noqa: E402

TIRE, SOIL = "contitrac_suv_p265_70r17", "dry_sand_seed000"


def median_time(fn, repeat: int, clock=time.perf_counter) -> float:
    """Median seconds of ``repeat`` calls; ``clock=time.process_time``: CPU seconds of this process (the per-core
    cost even while other jobs load the machine)."""
    samples = []
    for _ in range(repeat):
        t0 = clock()
        fn()
        samples.append(clock() - t0)
    return statistics.median(samples)


def cpu_seconds() -> float:
    """CPU time of this process (run on each worker: the per-core cost, whatever else loads the machine)."""
    import resource
    use = resource.getrusage(resource.RUSAGE_SELF)
    return use.ru_utime + use.ru_stime


def grid(points: int, pose: str):
    """About ``points`` operating points: pose x 20 slip ratios x 5 slip angles."""
    n_pose = max(1, round(points / 100))
    values = np.linspace(2000.0, 8000.0, n_pose) if pose == "load" else np.linspace(0.33, 0.37, n_pose)
    return values, np.linspace(-0.8, 0.8, 20), np.radians([0.0, 2.0, 5.0, 10.0, 20.0])


def steady(args) -> None:
    model = SteadyTire(load_tire(TIRE), load_soil(SOIL))
    print(f"steady map points, tire {TIRE} on {SOIL} (median of {args.repeat}):")
    for pose, points in (("hub_height", args.points), ("load", args.points // 10)):
        values, slips, angles = grid(points, pose)
        n = len(values) * len(slips) * len(angles)
        at = model.at_height if pose == "hub_height" else model.at_load

        def single():
            for x in values:
                for s in slips:
                    for a in angles:
                        try:
                            at(float(x), OperatingPoint(float(s), float(a)))
                        except ValueError:
                            pass

        def batch():
            steady_batch(model, **{pose: values[:, None, None]}, slip_ratio=slips[:, None], slip_angle=angles)

        t_single, t_batch = median_time(single, args.repeat), median_time(batch, args.repeat)
        cpu_batch = median_time(batch, args.repeat, time.process_time)
        print(f"  {pose:10s} pose, {n:6d} points: single-point loop {n / t_single:9,.0f} points/s (baseline); "
              f"batch API in process {n / t_batch:9,.0f} points/s ({t_single / t_batch:.2f} x baseline), "
              f"{n / cpu_batch:9,.0f} points per CPU second")
        spec = maps.map_spec(TIRE, [SOIL], pose=pose, pose_values=values, slip_ratios=slips, slip_angles=angles,
                             chunk=args.chunk)

        def serial():
            with tempfile.TemporaryDirectory() as out:
                maps.run_map(spec, out)

        t = median_time(serial, args.repeat)
        print(f"  {pose:10s} pose, {n:6d} points, map study in process: {n / t:9,.0f} points/s "
              f"({n // spec['chunk'] + (n % spec['chunk'] > 0)} tasks of <= {spec['chunk']} points; "
              f"{t_batch / t:.2f} x the batch API)")
        per_core = {}
        for workers in (1, 2):
            client = execute.open_client(workers=workers)
            try:
                def on_cluster():
                    with tempfile.TemporaryDirectory() as out:
                        maps.run_map(spec, out, client)

                on_cluster()  # warm the workers (imports)
                cpu0 = sum(client.run(cpu_seconds).values())
                t = median_time(on_cluster, args.repeat)
                cpu = (sum(client.run(cpu_seconds).values()) - cpu0) / args.repeat
            finally:
                execute.close_client(client)
            per_core[workers] = n / t / workers
            print(f"  {pose:10s} pose, {n:6d} points on {workers} worker(s): {n / t:9,.0f} points/s, "
                  f"{n / t / workers:9,.0f} points/s per core (target 100,000; {t_batch / (t * workers):.2f} x "
                  f"the batch API per core); {n / cpu:9,.0f} points per worker CPU second "
                  f"({cpu_batch / cpu:.2f} x the batch API's)")
        print(f"  {pose:10s} pose: 2 workers / 1 worker: {2 * per_core[2] / per_core[1]:.2f} x "
              f"(cores on this machine: {os.cpu_count()})")


def manoeuvres(args) -> None:
    from example_hosts.fmu import ensure_fmu
    from example_hosts.vehicle import DEFAULT_VEHICLE

    fmu = ensure_fmu()
    torques = list(np.linspace(600.0, 1800.0, args.runs))
    spec, files = sweeps.sweep_spec("straight", [SOIL], torques, [15 / 3.6], fmu=fmu, vehicles=[DEFAULT_VEHICLE],
                                    ramp=0.2, dt=1e-3, t_max=10.0, model="terramechanics", settle=0.5)
    print(f"manoeuvre runs: straight braking, {args.runs} runs of 4 FMU tires at 1 ms (median of {args.repeat}):")
    rates = {}
    for workers in (1, 2):
        client = execute.open_client(workers=workers)
        try:
            def on_cluster():
                with tempfile.TemporaryDirectory() as out:
                    sweeps.run_sweep(spec, files, out, client)

            on_cluster()  # warm: every worker has the FMU extracted and loaded once
            t = median_time(on_cluster, args.repeat)
        finally:
            execute.close_client(client)
        rates[workers] = args.runs / t
        print(f"  {workers} worker(s): {rates[workers]:.3f} runs/s ({rates[workers] / workers:.3f} per worker)")
    print(f"  2 workers / 1 worker: {rates[2] / rates[1]:.2f} x (cores on this machine: {os.cpu_count()})")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=4000, help="steady points of the height-pose grid")
    parser.add_argument("--runs", type=int, default=4, help="manoeuvre runs per sweep")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--chunk", type=int, default=None, help="points per map task (default: maps.auto_chunk)")
    parser.add_argument("--steady-only", action="store_true", help="skip the manoeuvre runs")
    args = parser.parse_args()
    if args.points < 1000 or args.runs < 1 or args.repeat < 1 or (args.chunk is not None and args.chunk < 1):
        parser.error("--points >= 1000, --runs >= 1, --repeat >= 1, --chunk >= 1")
    steady(args)
    if not args.steady_only:
        manoeuvres(args)


if __name__ == "__main__":
    main()

"""Steady core speed: the numpy/Python reference and the compiled core (contact_kernel.c) side by side, same run.

    python benchmarks/bench_steady.py [--repeat 2000] [--points 20000]

Rows: one steady evaluation (ContactModel.evaluate), ``at_height`` rigid and flexible, ``at_load`` from no guess
and warm-started from the answer's neighbourhood (the FMU's load mode passes the last step's sinkage), ``at_load``
of a deflected tire (the load solve's slow case: the flat's edge is a kink in the integrand), and the
batch API over a traction map (points per second on one core: the batch runs in the calling thread). Medians; the
ratio is reference / compiled. Absolute microseconds depend on the machine and its load (this one is shared):
compare the ratios, and the trivial numpy call printed first, between machines.
"""

import argparse
import ctypes
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from offroad_tire import OperatingPoint, SteadyTire, load_soil, load_tire, native
from offroad_tire.batch import steady_batch

TIRE, SOIL = "contitrac_suv_p265_70r17", "dry_sand_seed000"


def median_seconds(fn, repeat, batch=50):
    samples = []
    for _ in range(max(repeat // batch, 5)):
        t0 = time.perf_counter()
        for _ in range(batch):
            fn()
        samples.append((time.perf_counter() - t0) / batch)
    return statistics.median(samples)


def batch_rate(model, pose, points, repeat=3):
    """Points per second of steady_batch over a load (or hub height) x slip x slip angle map of ``points``."""
    n_slip = 25
    n_pose = max(points // (n_slip * 4), 1)
    if pose == "load":
        grid = dict(load=np.linspace(1000.0, 9000.0, n_pose)[:, None, None])
    else:
        grid = dict(hub_height=np.linspace(0.30, 0.37, n_pose)[:, None, None])
    grid.update(slip_ratio=np.linspace(-0.6, 0.6, n_slip)[:, None], slip_angle=np.radians([0.0, 3.0, 8.0, 15.0]))
    rates = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = steady_batch(model, **grid)
        rates.append(out["Fx"].size / (time.perf_counter() - t0))
    assert (out["error"] == "").all()
    return statistics.median(rates)


def options(compiled, repeat):
    """The contact integral alone by each option: numpy, C through ctypes, numba (if installed; not a dependency),
    and each compiled option's cold start in a fresh process with an empty cache, as an FMU instantiates."""
    contact = compiled.contact
    law = contact.pressure_law(0.2, 0.0, 0.0875)
    pose = (0.352, 0.2, 0.0875, 0.4, 0.0, contact.entry_angle(0.352, 0.0))
    io = (ctypes.c_double * native.IO_SIZE)(*pose, law.k, law.n, law.memory_sinkage, law.rut_surface, law.k_u)
    rows = {"numpy (reference)": lambda: contact.integrate_numpy(*pose, law),
            "C through ctypes": lambda: contact._call(contact._ctx, io)}
    cold = {}
    here = Path(__file__).parent
    try:
        sys.path.insert(0, str(here))
        import numba_contact  # noqa: F401  (needs numba)

        arrays = (np.array(contact._model[:]), np.array(contact._u_c[:]), np.array(contact._w_c[:]))
        out_array = np.zeros(native.OUTPUTS)
        numba_args = (*arrays, *pose, law.k, law.n, law.memory_sinkage, law.rut_surface, law.k_u, out_array)
        numba_contact.integral(*numba_args)
        rows["numba, njit"] = lambda: numba_contact.integral(*numba_args)
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)  # read when numba is imported
            runs = [subprocess.run([sys.executable, str(here / "numba_contact.py")], capture_output=True, text=True,
                                   check=True, env=env).stdout.split() for _ in range(2)]
        cold["numba"] = [(float(r[0]), float(r[1])) for r in runs]
    except ImportError:
        rows["numba, njit"] = None
    with tempfile.TemporaryDirectory() as cache:  # the C kernel: first use compiles into the (empty) user cache
        script = ("import time, numpy, scipy.optimize; t = time.perf_counter(); from offroad_tire import native; "
                  "print(time.perf_counter() - t)")
        runs = []
        for switch in ("1", "1", "0"):  # compile on first use, load the cached build, no compiled core at all
            env = dict(os.environ, XDG_CACHE_HOME=cache, OFFROAD_TIRE_NATIVE=switch)
            runs.append(float(subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                                             check=True, env=env).stdout))
        cold["C"] = runs
    print("contact integral alone (one evaluation), by option")
    times = {name: median_seconds(fn, repeat if "numpy" not in name else repeat // 5, batch=10)
             for name, fn in rows.items() if fn is not None}
    for name in rows:
        if name not in times:
            print(f"  {name:28s} not installed (pip install numba to measure it)")
            continue
        print(f"  {name:28s} {times[name] * 1e6:9.2f} us {times['numpy (reference)'] / times[name]:7.1f}x")
    print("cold start in a fresh process, empty cache (an FMU's extraction folder is new every run)")
    if "numba" in cold:
        (imp, first), (imp2, first2) = cold["numba"]
        print(f"  numba: import {imp:.2f} s + first call (JIT compile) {first:.2f} s; with the cache warm: "
              f"import {imp2:.2f} s + first call {first2:.2f} s")
    compiling, loading, without = cold["C"]
    print(f"  C: package import {without:.2f} s without the compiled core, {compiling:.2f} s compiling it on first use, "
          f"{loading:.2f} s loading the cached build (the FMU ships it built)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2000, help="evaluations per timing row (default 2000)")
    parser.add_argument("--points", type=int, default=20000, help="points of the compiled batch map (default 20000)")
    args = parser.parse_args()
    if native.LIBRARY is None:
        raise SystemExit("the compiled core did not load (no C compiler?): nothing to compare")
    tire, soil = load_tire(TIRE), load_soil(SOIL)
    reference, compiled = SteadyTire(tire, soil, native=False), SteadyTire(tire, soil)
    point = OperatingPoint(0.2, math.radians(5.0))
    guess = compiled.at_load(4000.0, point).sinkage * 1.01  # the rigid answer's depth (R - hub), 1 % off
    q = point.lateral()
    flexible = OperatingPoint(0.3, 0.1, 0.0, 100e3)  # 12 kN at 100 kPa: the carcass deflects about 9 cm
    cases = {
        "evaluate (contact integral)": lambda m: m.contact.evaluate(0.352, 0.2, point.slip_angle, lateral_slip=q),
        "at_height rigid": lambda m: m.at_height(0.352, point),
        "at_height flexible": lambda m: m.at_height(0.30, point),
        "at_load, no guess": lambda m: m.at_load(4000.0, point),
        "at_load, warm guess": lambda m: m.at_load(4000.0, point, guess=guess),
        "at_load flexible, no guess": lambda m: m.at_load(12000.0, flexible),
    }
    nodes = np.linspace(0.0, 1.0, 32)
    base = median_seconds(lambda: np.cos(nodes), args.repeat * 10)
    print(f"{TIRE} on {SOIL}, slip 0.2, slip angle 5 deg; medians")
    print(f"trivial call np.cos(32 nodes): {base * 1e6:8.2f} us")
    print(f"{'':30s} {'reference':>12s} {'compiled':>12s} {'ratio':>8s}")
    for name, case in cases.items():
        slow_repeat = max(args.repeat // (20 if "load" in name else 5), 50)
        slow = median_seconds(lambda: case(reference), slow_repeat, batch=10)
        fast = median_seconds(lambda: case(compiled), args.repeat)
        print(f"{name:30s} {slow * 1e6:9.1f} us {fast * 1e6:9.2f} us {slow / fast:7.1f}x")
    print("batch API, points/s on one core (reference: the single-point loop over the numpy path)")
    for pose in ("hub_height", "load"):
        slow = batch_rate(reference, pose, 200 if pose == "load" else 1000, repeat=1)
        fast = batch_rate(compiled, pose, args.points)
        print(f"{'steady_batch by ' + pose:30s} {slow:12,.0f} {fast:12,.0f} {fast / slow:7.1f}x")
    options(compiled, args.repeat)
    print("targets (issue 16/17): at_height <= 5 us, at_load <= 20 us, batch >= 1e5 points/s/core")


if __name__ == "__main__":
    main()

"""Real-time factor of the four-FMU straight-braking host, and where its wall time goes.

    python benchmarks/bench_host.py [--repeat 3] [--fmu OTHER.fmu]

Runs ``example_hosts.manoeuvres`` straight braking (dry sand, 800 N m, 1 ms) ``--repeat`` times in one process on
one extracted FMU. The first run carries the one-time costs the CLI's printed factor includes (importing the
FMU's Python and scipy at the first instantiate); the later runs are the steady state, by wall time (what the CLI
prints) and by the process's CPU time (what a core of its own would give: on a shared machine the two differ). Then one vehicle step split
into its FMI calls and the host's own Python (set, doStep, get of the four tires; the vehicle model). Target
(issue 16): >= 10 x real time.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from example_hosts import manoeuvres, vehicle  # noqa: E402
from example_hosts.fmu import ModelDescription, ensure_fmu  # noqa: E402


def split(desc: ModelDescription, m: manoeuvres.Manoeuvre, steps: int = 1000) -> dict[str, float]:
    """Median microseconds per vehicle step of each part, the vehicle cruising with the drive torque on."""
    veh = vehicle.Vehicle(vehicle.load_vehicle(m.vehicle), desc, soil=m.soil,
                          model_parameters=desc.model_parameters(m.model), dt=m.dt, speed=m.speed)
    parts: dict[str, list[float]] = {"set (4 tires)": [], "doStep (4 tires)": [], "get (4 tires)": [],
                                     "vehicle model": []}
    try:
        for _ in range(steps):
            t0 = time.perf_counter()
            deltas = veh.wheel_steer()
            for i, tire in enumerate(veh.tires):
                tire.set_reals(veh.in_refs, veh.wheel_inputs(i, deltas[i]))
                tire.set_integers(veh.passes_in, [veh.passes_fed[i]])
            t1 = time.perf_counter()
            for tire in veh.tires:
                tire.step(m.dt)
            t2 = time.perf_counter()
            for i, tire in enumerate(veh.tires):
                veh.out[i] = tire.get_reals(veh.out_refs)
                veh.pass_count[i] = tire.get_integers(veh.passes_out)[0]
            t3 = time.perf_counter()
            veh._advance([0.0] * 4, [100.0] * 4, 0.0, deltas)
            veh._multipass()
            veh.time += m.dt
            t4 = time.perf_counter()
            for name, dt in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
                parts[name].append(dt)
    finally:
        veh.close()
    return {name: statistics.median(v[steps // 10:]) * 1e6 for name, v in parts.items()}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--fmu", default=None, help="tire FMU (default: the build in dist/), e.g. an older build")
    args = parser.parse_args()
    fmu = ensure_fmu(args.fmu)
    desc = ModelDescription(fmu)
    m = manoeuvres.Manoeuvre(kind="straight", soil="dry_sand_seed000", torque=800.0, ramp=0.2, speed=15.0 / 3.6,
                             dt=1e-3, settle=1.0, t_max=30.0, model="terramechanics", fmu=str(fmu))
    try:
        factors, cpu_factors = [], []
        for _ in range(args.repeat):
            cpu = time.process_time()
            s = manoeuvres.run(m, desc).summary
            cpu = time.process_time() - cpu
            factors.append(s["steps"] * m.dt / s["wall_time"])
            cpu_factors.append(s["steps"] * m.dt / cpu)
        later = slice(1, None) if len(factors) > 1 else slice(None)
        # on a shared machine the process gets part of a core: the CPU time says what a free core would give
        print(f"straight braking, four FMUs at 1 ms: first run {factors[0]:.1f} x real time (with the one-time costs), "
              f"then median {statistics.median(factors[later]):.1f} x by wall time, "
              f"{statistics.median(cpu_factors[later]):.1f} x by CPU time  (target >= 10 x)")
        parts = split(desc, m)
        total = sum(parts.values())
        print(f"one vehicle step, median: {total:.0f} us = " +
              ", ".join(f"{name} {us:.0f} us" for name, us in parts.items()) +
              f"; bound with no host Python at all: {1e3 / parts['doStep (4 tires)']:.1f} x real time")
    finally:
        desc.cleanup()


if __name__ == "__main__":
    main()

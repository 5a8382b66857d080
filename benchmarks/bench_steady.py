"""Median time of one steady evaluation of the physics core (rigid, combined slip, kinematic pose).

    python benchmarks/bench_steady.py [--repeat 20000]

Baseline measured in the same run: a bare numpy call of the same array size (np.cos on 32 nodes),
so the ratio says how many numpy-call costs one evaluation is.
"""

import argparse
import math
import statistics
import time

import numpy as np

from offroad_tire import OperatingPoint, SteadyTire, load_soil, load_tire


def median_seconds(fn, repeat, batch=100):
    samples = []
    for _ in range(max(repeat // batch, 5)):
        t0 = time.perf_counter()
        for _ in range(batch):
            fn()
        samples.append((time.perf_counter() - t0) / batch)
    return statistics.median(samples)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20000)
    args = parser.parse_args()
    model = SteadyTire(load_tire("contitrac_suv_p265_70r17"), load_soil("dry_sand_seed000"))
    point = OperatingPoint(0.2, math.radians(5.0))
    nodes = np.linspace(0.0, 1.0, 32)
    base = median_seconds(lambda: np.cos(nodes), args.repeat)
    steady = median_seconds(lambda: model.at_height(0.352, point), args.repeat)
    print(f"baseline np.cos(32 nodes): median {base * 1e6:8.2f} us")
    print(f"steady evaluation        : median {steady * 1e6:8.2f} us  ({1 / steady:,.0f} evaluations/s, "
          f"{steady / base:.1f} x baseline); target <= 50 us")


if __name__ == "__main__":
    main()

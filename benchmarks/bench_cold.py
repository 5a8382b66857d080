"""Cold first fmi2Instantiate of the tire FMU: a fresh process per sample, fmpy imported, the FMU extracted.

    python benchmarks/bench_cold.py [--repeat 5] [--fmu OTHER.fmu ...]

Each sample is a new Python process that imports fmpy, extracts the FMU into a new folder (as a host does on every
run) and then times ``FMU2Slave.instantiate`` alone: the embedded interpreter imports the FMU's Python (the model
package, numpy, and scipy where a module imports it) and builds the model. Several FMUs (e.g. an older build) are
sampled in turn, so their medians share the machine's load. Target (issue 16): <= 0.5 s.
"""

import argparse
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = """
import sys, tempfile, time
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
fmu = sys.argv[1]
md = read_model_description(fmu)
slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu, tempfile.mkdtemp()),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="cold")
t0 = time.perf_counter()
slave.instantiate()
print(time.perf_counter() - t0)
slave.terminate()
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--fmu", type=Path, nargs="+", default=[ROOT / "dist" / "OffroadTire.fmu"],
                        help="FMUs to sample (default: the build in dist/)")
    args = parser.parse_args()
    samples: dict[Path, list[float]] = {fmu: [] for fmu in args.fmu}
    for _ in range(args.repeat):
        for fmu in args.fmu:  # interleaved: every FMU sees the same load of the shared machine
            out = subprocess.run([sys.executable, "-c", SAMPLE, str(fmu)], capture_output=True, text=True, check=True)
            samples[fmu].append(float(out.stdout.split()[-1]))
    for fmu, values in samples.items():
        print(f"{str(fmu):60s} cold first instantiate: median {statistics.median(values):.3f} s "
              f"(min {min(values):.3f}, max {max(values):.3f}, {len(values)} processes)  (target <= 0.5 s)")


if __name__ == "__main__":
    main()

"""The FMU loads and runs in a plain C host on Linux: no LD_PRELOAD, no PYTHONHOME/PYTHONPATH, no environment at all.

tests/c_host/host.c is compiled here with the system C compiler against the FMI 2.0 headers fmpy ships, dlopens
binaries/linux64/OffroadTire.so of the extracted FMU with RTLD_LOCAL (as FMI Library does), runs a straight
rolling case and frees the instance. Its outputs must equal an fmpy run of the same inputs (same code, same
inputs, same numpy: bit-identical is expected, 1e-12 relative is allowed). docs/c_hosts.md explains what the
build does to make this work.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import sysconfig
import time
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest

from fmu_driver import Instance

HERE = Path(__file__).resolve().parent
HOST_SOURCE = HERE / "c_host" / "host.c"
FMI_HEADERS = Path(fmpy.__file__).resolve().parent / "c-code"

DT = 1e-3
STEPS = 3000
SPEED = 4.0                       # m/s
RADIUS = 0.4                      # default tire's unloaded radius
SLIP = 0.10                       # Wong driving slip 1 - V / (omega R)
OMEGA = SPEED / (RADIUS * (1 - SLIP))
HUB = 0.37                        # hub 0.37 m above the undisturbed surface: about 3 cm of sinkage
INPUTS = {"wheel.vx": SPEED, "wheel.omega": OMEGA, "wheel.z": HUB}
# mid-run changes, so the run is not only a steady state: slip up to 25 % at 1 s, hub 1 cm lower at 2 s
EVENTS = [(1000, "wheel.omega", SPEED / (RADIUS * (1 - 0.25))), (2000, "wheel.z", HUB - 0.01)]
FINAL_SLIP = 0.25
OUTPUTS = ["Fx", "Fz", "My", "sinkage", "slip_ratio"]


def _compiler() -> str | None:
    return shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")


@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    if not sys.platform.startswith("linux"):
        pytest.skip("the C host test loads the linux64 binary")
    compiler = _compiler()
    if compiler is None:
        pytest.skip("no C compiler (cc, gcc or clang) on PATH")
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        pytest.skip("the build Python has no shared libpython, so the build could not link the FMU binary to it")
    exe = tmp_path_factory.mktemp("c_host") / "host"
    # -ffp-contract=off: the host's own arithmetic (t += dt, x = v t) rounds exactly like Python's
    subprocess.run([compiler, "-std=c11", "-O2", "-Wall", "-ffp-contract=off", f"-I{FMI_HEADERS}",
                    str(HOST_SOURCE), "-o", str(exe), "-ldl"], check=True, capture_output=True, text=True)
    return exe


@pytest.fixture(scope="module")
def unzipped(fmu_path, tmp_path_factory) -> Path:
    # a space in the path: the host escapes it as %20 in the resource URI, pythonfmu decodes it
    target = tmp_path_factory.mktemp("c_host_fmu") / "unzipped FMU"
    with zipfile.ZipFile(fmu_path) as archive:
        archive.extractall(target)
    return target


def _input_file(unzipped: Path, path: Path, *, steps: int = STEPS, probe: bool = True, extra: str = "") -> Path:
    root = ET.parse(unzipped / "modelDescription.xml").getroot()
    vr = {v.get("name"): int(v.get("valueReference")) for v in root.iter("ScalarVariable")}
    lines = [f"model {root.find('CoSimulation').get('modelIdentifier')}", f"guid {root.get('guid')}",
             "instance tire", f"dt {DT!r}", f"steps {steps}", f"pyprobe {int(probe)}"]
    lines += [f"real {vr[name]} {value!r}" for name, value in INPUTS.items()]
    lines += [f"ramp {vr['wheel.x']} {SPEED!r}"]  # the hub moves: wheel.x = vx * t before every step
    lines += [f"at {step} {vr[name]} {value!r}" for step, name, value in EVENTS]
    lines += [f"output {vr[name]} {name}" for name in OUTPUTS]
    path.write_text("\n".join(lines) + "\n" + extra)
    return path


def _run_host(host: Path, unzipped: Path, work: Path, **kwargs) -> tuple[subprocess.CompletedProcess, float]:
    work.mkdir(parents=True, exist_ok=True)
    inputs = _input_file(unzipped, work / "input.txt", **{k: v for k, v in kwargs.items() if k != "timeout"})
    start = time.perf_counter()
    done = subprocess.run([str(host), str(unzipped), str(inputs), str(work / "out.csv")], env={}, cwd=work,
                          capture_output=True, text=True, timeout=kwargs.get("timeout", 600), check=False)
    return done, time.perf_counter() - start


def _fmpy_run(fmu_path, steps: int = STEPS) -> np.ndarray:
    inst = Instance(fmu_path, parameters=INPUTS).initialise()
    rows = []
    try:
        for step in range(steps):
            inst.set(**{name: value for when, name, value in EVENTS if when == step})
            inst.set(wheel__x=SPEED * inst.time)
            assert inst.step(DT) == 0
            rows.append([inst.time, *inst.get(*OUTPUTS)])
    finally:
        inst.close()
    return np.array(rows)


def test_c_host_runs_fmu_with_clean_environment_and_matches_fmpy(host, unzipped, fmu_path, tmp_path):
    done, seconds = _run_host(host, unzipped, tmp_path / "run")
    report = f"exit {done.returncode}\nstdout:\n{done.stdout[-4000:]}\nstderr:\n{done.stderr[-4000:]}"
    assert done.returncode == 0, report
    assert "freed" in done.stdout and f"done {STEPS} steps" in done.stdout, report
    assert "undefined symbol" not in done.stdout + done.stderr, report

    # the embedded interpreter found the build environment's numpy (not only some numpy)
    probe = json.loads(next(line for line in done.stdout.splitlines() if line.startswith("PYENV "))[6:])
    env = json.loads((unzipped / "resources" / "python_env.json").read_text())
    assert probe["version"][:2] == env["python"]
    assert any(probe["numpy"].startswith(site + "/") for site in env["site_packages"]), probe
    assert any(probe["scipy"].startswith(site + "/") for site in env["site_packages"]), probe

    c_rows = np.loadtxt(tmp_path / "run" / "out.csv", delimiter=",", skiprows=1)
    py_rows = _fmpy_run(fmu_path)
    assert c_rows.shape == py_rows.shape == (STEPS, 1 + len(OUTPUTS))
    assert np.all(np.isfinite(c_rows))
    scale = np.maximum(np.abs(py_rows).max(axis=0), 1e-300)
    worst = (np.abs(c_rows - py_rows) / scale).max()
    assert worst <= 1e-12, f"largest difference {worst:.3e} of the column scale"

    assert np.ptp(c_rows[:, 1]) > 1.0 and np.ptp(c_rows[:, 4]) > 0.005  # the changes went through
    fx, fz, my, sinkage, slip = c_rows[-1, 1:]
    assert 0.01 < sinkage < 0.06 and fz > 0 and fx > 0 and my < 0 and abs(slip - FINAL_SLIP) < 0.01
    print(f"\nC host: {STEPS} steps in {seconds:.2f} s (process start to exit); bit-identical to fmpy: "
          f"{np.array_equal(c_rows, py_rows)}; final Fx={fx:.2f} N Fz={fz:.1f} N My={my:.2f} N.m "
          f"sinkage={sinkage * 1000:.1f} mm")


def test_c_host_global_dlopen_and_no_dlclose(host, unzipped, tmp_path):
    """A host that dlopens with RTLD_GLOBAL and never unloads (the other common pattern) runs too."""
    done, _ = _run_host(host, unzipped, tmp_path / "run", steps=50, probe=False,
                        extra="dlopen global\ndlclose 0\n")
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "done 50 steps" in done.stdout

"""A Python host is left as it was, and two builds of the FMU run side by side in one process with their own code.

Both run in a fresh child interpreter (the test process has loaded other FMUs already). Loading and running the
FMU through fmpy must leave sys.path unchanged, and the host's own ``import pythonfmu`` / ``import offroad_tire``
must still give the host's installed copies, not the FMU's (build_scripts/native/fmu_boundary.py). For two builds,
a second FMU is made from the first with a marker in its slave code (its outputs doubled) and a new GUID, as a
rebuild has: instances of both, stepped alternately in one process, each give their own build's outputs.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import uuid
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
INPUTS = {"wheel.vx": 4.0, "wheel.omega": 11.1, "wheel.z": 0.37}

HYGIENE = """\
import json, sys
sys.path.insert(0, {tests!r})
import offroad_tire, pythonfmu                      # the host's own copies, imported before the FMU
host_files = {{"offroad_tire": offroad_tire.__file__, "pythonfmu": pythonfmu.__file__}}
for name in ("offroad_tire", "pythonfmu"):          # and imported afresh after it
    del sys.modules[name]
from fmu_driver import Instance                     # the test's own wrapper (it puts the repository on sys.path)
before = list(sys.path)
inst = Instance({fmu!r}, parameters={inputs!r}).initialise()
for _ in range(20):
    assert inst.step(1e-3) == 0
fz = inst.get("Fz")
folder = str(inst.dir)
after = list(sys.path)
import offroad_tire, pythonfmu
print(json.dumps({{"before": before, "after": after, "fz": fz, "folder": folder, "host": host_files,
                  "now": {{"offroad_tire": offroad_tire.__file__, "pythonfmu": pythonfmu.__file__}},
                  "from_fmu": sorted(k for k, m in sys.modules.items()
                                     if str(getattr(m, "__file__", "") or "").startswith(folder))}}))
inst.close()
"""

SIDE_BY_SIDE = """\
import json, sys
sys.path.insert(0, {tests!r})
from fmu_driver import Instance
a = Instance({first!r}, name="a", parameters={inputs!r}).initialise()
b = Instance({second!r}, name="b", parameters={inputs!r}).initialise()
rows = []
for _ in range(30):
    assert a.step(1e-3) == 0 and b.step(1e-3) == 0
    rows.append([a.get("Fz"), b.get("Fz"), a.get("Fx"), b.get("Fx")])
c = Instance({first!r}, name="c", parameters={inputs!r}).initialise()   # the first build again, loaded last
for _ in range(30):
    assert c.step(1e-3) == 0
print(json.dumps({{"rows": rows, "c_fz": c.get("Fz")}}))
"""

MARKER = '''

# --- marker of the second build (tests/test_python_host.py): the forces it reports doubled ---
# (marked in the step, not in get_real: the native boundary reads plain Real outputs without calling get_real)
_unmarked_evaluate = OffroadTire.evaluate


def _marked_evaluate(self, dt):
    _unmarked_evaluate(self, dt)
    for name in ("Fz", "Fx"):
        self.values[name] *= 2.0


OffroadTire.evaluate = _marked_evaluate
'''


def _child(script: str) -> dict:
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_python_host_sys_path_and_own_packages_unchanged(fmu_path):
    result = _child(HYGIENE.format(tests=str(HERE), fmu=str(fmu_path), inputs=INPUTS))
    assert result["after"] == result["before"]
    assert result["fz"] > 0
    assert result["now"] == result["host"]                       # the host's pythonfmu and offroad_tire
    assert not any(result["folder"] in p for p in result["after"])
    # from the FMU's folder only the build's slave module stays loaded, under its build-unique name
    assert len(result["from_fmu"]) == 1 and re.fullmatch(r"OffroadTire_[0-9a-f]{32}", result["from_fmu"][0])


def _second_build(fmu_path: Path, target: Path) -> Path:
    guid = str(uuid.uuid4())
    with zipfile.ZipFile(fmu_path) as src, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as out:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb'guid="[^"]+"', f'guid="{{{guid}}}"'.encode(), data, count=1)
            elif item.filename == "resources/runtime.json":
                record = json.loads(data)
                record["build_id"] = guid.replace("-", "")
                data = json.dumps(record).encode()
            elif item.filename == "resources/OffroadTire.py":
                data += MARKER.encode()
            out.writestr(item, data)
    return target


def test_two_builds_side_by_side_each_run_their_own_code(fmu_path, tmp_path):
    second = _second_build(fmu_path, tmp_path / "OffroadTire_marked.fmu")
    result = _child(SIDE_BY_SIDE.format(tests=str(HERE), first=str(fmu_path), second=str(second), inputs=INPUTS))
    for fz_a, fz_b, fx_a, fx_b in result["rows"]:
        assert fz_a > 0 and fz_b == 2.0 * fz_a and fx_b == 2.0 * fx_a
    assert result["c_fz"] == result["rows"][-1][0]               # the first build's code, not the last loaded

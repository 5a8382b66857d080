"""The FMU's native boundary: compile build_scripts/native/ and put it into the FMU with the runtime record.

pythonfmu still writes the slave's resources and the model description; this module then replaces pythonfmu's
Linux binary by our own (build_scripts/native/fmi2.c, compiled with the system C compiler against the FMI 2.0
headers fmpy ships and the build Python's headers, and linked to no libpython) and adds to resources/:

* ``runtime.json``: what the FMU needs (Python major.minor, the third-party packages its code imports, with the
  build's versions) and the build environment's runtime object (the last entry of the search order);
* ``fmu_boundary.py``: the Python half of the boundary (slave import under a build-unique name);
* ``prepare_runtime.py``: the command that prepares the runtime on another machine (docs/runtime.md).

The Windows binary stays pythonfmu's (docs/runtime.md, "Windows").
"""

from __future__ import annotations

import ast
import importlib.metadata
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy

HERE = Path(__file__).resolve().parent
NATIVE = HERE / "native"
SOURCES = ["fmi2.c", "fmi2_state.c", "slave.c", "fast_values.c", "runtime.c", "uri.c", "json_min.c"]
FMI_HEADERS = Path(fmpy.__file__).resolve().parent / "c-code"
DROPPED = {"resources/python_env.py", "resources/python_env.json"}  # the pre-boundary bootstrap, if pythonfmu packed it

sys.path.insert(0, str(HERE))
from prepare_runtime import runtime_object  # noqa: E402


class BuildError(RuntimeError):
    pass


def compiler() -> str:
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    raise BuildError("no C compiler (cc, gcc or clang) on PATH: the FMU's native layer cannot be built")


def compile_library(output: Path) -> Path:
    """binaries/linux64/<model>.so: the fmi2* entry points, no libpython dependency."""
    include = sysconfig.get_paths()["include"]
    if not (Path(include) / "Python.h").is_file():
        raise BuildError(f"Python.h not found in {include}: install the build Python's headers (python3.11-dev)")
    command = [compiler(), "-std=c11", "-O2", "-Wall", "-Wno-format-truncation", "-fPIC", "-shared",
               "-fvisibility=hidden", "-Wl,-Bsymbolic", f"-I{FMI_HEADERS}", f"-I{include}", *[str(NATIVE / s) for s in SOURCES],
               "-o", str(output), "-ldl", "-lpthread"]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise BuildError(f"compiling the native layer failed:\n{done.stderr}")
    return output


def third_party_imports(folder: Path) -> set[str]:
    """Top-level modules the slave and its package import that are neither standard library nor shipped."""
    shipped = {p.stem for p in folder.glob("*.py")} | {p.name for p in folder.iterdir() if (p / "__init__.py").exists()}
    found = set()
    for path in folder.rglob("*.py"):
        if "pythonfmu" in path.relative_to(folder).parts:  # pythonfmu's builder imports what the slave never runs
            continue
        for node in ast.walk(ast.parse(path.read_bytes())):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return {m for m in found if m not in sys.stdlib_module_names and m not in shipped and m != "__future__"
            and not m.startswith("offroad_tire")}


def requirements(folder: Path) -> dict:
    owners = importlib.metadata.packages_distributions()
    packages = {}
    for module in sorted(third_party_imports(folder)):
        for dist in owners.get(module, [module]):
            packages[dist.lower()] = importlib.metadata.version(dist)
    return {"python": "%d.%d" % sys.version_info[:2], "packages": packages}


def runtime_record(folder: Path, guid: str) -> bytes:
    build = runtime_object()
    if not build["libpython"]:
        raise BuildError(f"{sys.executable} has no shared libpython: C hosts could not run the FMU on the build's "
                         "runtime; build with a Python that has one (pyenv: PYTHON_CONFIGURE_OPTS=--enable-shared)")
    record = {
        "format": 2,
        "product": "OffroadTire",
        "about": "what this FMU needs and where the build's Python was; read by binaries/linux64 (docs/runtime.md)",
        "build_id": "".join(ch for ch in guid if ch.isalnum()),
        "requires": requirements(folder),
        "prepare": "python3.11 resources/prepare_runtime.py FOLDER, then OFFROAD_TIRE_RUNTIME=FOLDER",
        "build": build,
    }
    return (json.dumps(record, indent=2) + "\n").encode("utf-8")


def install(fmu: Path) -> None:
    """Rewrite the FMU zip in place: our binary for linux64, the runtime record and boundary files in resources."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(tmp / "fmu")
            items = archive.infolist()
        root = ET.parse(tmp / "fmu" / "modelDescription.xml").getroot()
        model = root.find("CoSimulation").get("modelIdentifier")
        library = compile_library(tmp / f"{model}.so").read_bytes()
        extra = {
            "resources/runtime.json": runtime_record(tmp / "fmu" / "resources", root.get("guid")),
            "resources/fmu_boundary.py": (NATIVE / "fmu_boundary.py").read_bytes(),
            "resources/prepare_runtime.py": (HERE / "prepare_runtime.py").read_bytes(),
        }
        replaced = {f"binaries/linux64/{model}.so": library}
        rewritten = tmp / "out.fmu"
        with zipfile.ZipFile(rewritten, "w", zipfile.ZIP_DEFLATED) as out:
            for item in items:
                if item.filename in DROPPED or item.filename in extra:
                    continue
                data = replaced.pop(item.filename, None)
                out.writestr(item, data if data is not None else (tmp / "fmu" / item.filename).read_bytes()
                             if not item.is_dir() else b"")
            for name, data in {**replaced, **extra}.items():
                out.writestr(name, data)
        shutil.move(rewritten, fmu)

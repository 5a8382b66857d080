"""Where a study's numbers come from: parameter files with their sources, the FMU build, versions, command line.

Everything is plain strings, so it fits netCDF attributes and coordinate variables.
"""

from __future__ import annotations

import functools
import hashlib
import subprocess
import sys
import tomllib
import zipfile
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from xml.etree import ElementTree

PACKAGES = ("offroad-tire", "numpy", "scipy", "xarray", "dask", "distributed", "fmpy", "pythonfmu")
REPO = Path(__file__).resolve().parents[2]


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def property_file(data: bytes, where: str) -> dict[str, str]:
    """name, title, source and checksum of one soil/tire TOML file (``where``: its path or FMU member)."""
    doc = tomllib.loads(data.decode())
    return {"file": where, "name": str(doc.get("name", "")), "title": str(doc.get("title", "")),
            "source": str(doc.get("source", "")), "sha256": sha256(data)}


def fmu_soil_file(fmu: Path, soil: str) -> dict[str, str]:
    """Provenance of a soil the FMU uses: a catalogue name is read from the FMU's resources, a path as is."""
    if soil.endswith(".toml"):
        return property_file(Path(soil).read_bytes(), str(soil))
    with zipfile.ZipFile(fmu) as z:
        member = next(n for n in z.namelist() if n.endswith(f"/soils/{soil}.toml"))
        return property_file(z.read(member), f"{fmu.name}:{member}")


def fmu_build(fmu: Path) -> dict[str, str]:
    """The FMU's file checksum and the build stamps of its model description."""
    data = Path(fmu).read_bytes()
    with zipfile.ZipFile(fmu) as z:
        root = ElementTree.fromstring(z.read("modelDescription.xml"))
    return {"fmu_file": str(fmu), "fmu_sha256": sha256(data), "fmu_guid": root.get("guid", ""),
            "fmu_generation_time": root.get("generationDateAndTime", ""),
            "fmu_generation_tool": root.get("generationTool", "")}


@functools.cache  # the installed versions do not change while a process runs
def versions() -> str:
    found = []
    for name in PACKAGES:
        try:
            found.append(f"{name}=={metadata.version(name)}")
        except metadata.PackageNotFoundError:
            pass
    return f"python=={sys.version.split()[0]}; " + "; ".join(found)


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True,
                             timeout=5)
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return out.stdout.strip() + (" (with uncommitted changes)" if dirty else "") if out.returncode == 0 else ""
    except (OSError, subprocess.SubprocessError):
        return ""


def common(command_line: list[str] | None) -> dict[str, str]:
    """Attributes every study dataset carries."""
    return {"command_line": " ".join(command_line) if command_line else "(called from Python)",
            "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "package_versions": versions(), "source_commit": git_commit(),
            "conventions": "SI units; ISO 8855 wheel frame W (x forward, y left, z up), forces on the wheel; "
                           "Wong slip ratio (< 0 braking); slip angle atan(v_y/v_x) (docs/physics.md 'Axes')"}

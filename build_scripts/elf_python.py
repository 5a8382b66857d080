"""Make the FMU's Linux binary load in a non-Python host: link libpython and record the build's Python environment.

pythonfmu's binaries/linux64 library (a copy of its libpythonfmu-export.so) uses the Python C API but declares no
libpython dependency: inside a Python process the symbols come from the interpreter, but a C host's dlopen fails
with "undefined symbol: _Py_NoneStruct" unless libpython is preloaded. At build time this module

* adds ``DT_NEEDED <INSTSONAME>`` (libpython3.11.so.1.0) and a ``DT_RUNPATH`` to the build interpreter's
  ``sysconfig`` LIBDIR to that library, with the ``patchelf`` tool (PyPI package ``patchelf``, or Debian's);
* writes ``python_env.json``: the build environment's Python version, prefixes and site-packages directories,
  read by fmu_src/python_env.py inside the FMU to find numpy/scipy (plain data, no code).

docs/c_hosts.md explains both, and what a host machine needs.
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path


class BuildError(RuntimeError):
    pass


def libpython() -> tuple[str, str]:
    """(soname, directory) of the build interpreter's shared libpython."""
    soname = sysconfig.get_config_var("INSTSONAME")
    libdir = sysconfig.get_config_var("LIBDIR")
    if not sysconfig.get_config_var("Py_ENABLE_SHARED") or not soname or not libdir:
        raise BuildError(f"{sys.executable} has no shared libpython (built without --enable-shared): a C host "
                         "cannot load the FMU's interpreter; build with a Python that has one")
    if not (Path(libdir) / soname).is_file():
        raise BuildError(f"libpython {soname} not found in sysconfig LIBDIR {libdir}")
    return soname, libdir


def find_patchelf() -> str:
    # the PyPI package installs the tool next to the interpreter (the venv's bin/), which need not be on PATH
    search = os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", os.defpath)])
    tool = shutil.which("patchelf", path=search)
    if tool is None:
        raise BuildError("patchelf not found: install the project's build/test extra "
                         "(pip install -e '.[test]') or Debian's patchelf")
    return tool


def _run(tool: str, *args: str) -> str:
    done = subprocess.run([tool, *args], capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise BuildError(f"patchelf {' '.join(args)} failed: {done.stderr.strip()}")
    return done.stdout


def link_libpython(binary: bytes) -> bytes:
    """The ELF shared library with DT_NEEDED libpython and DT_RUNPATH its directory; checked after patching."""
    soname, libdir = libpython()
    tool = find_patchelf()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fmu.so"
        path.write_bytes(binary)
        needed = _run(tool, "--print-needed", str(path)).split()
        if soname not in needed:
            _run(tool, "--add-needed", soname, str(path))
        _run(tool, "--set-rpath", libdir, str(path))  # patchelf writes DT_RUNPATH (not the legacy DT_RPATH)
        needed = _run(tool, "--print-needed", str(path)).split()
        runpath = _run(tool, "--print-rpath", str(path)).strip()
        if soname not in needed or runpath != libdir:
            raise BuildError(f"patched binary reads NEEDED {needed}, RUNPATH {runpath!r}")
        return path.read_bytes()


def environment_record() -> dict:
    """The build environment's Python, as data for fmu_src/python_env.py."""
    soname, libdir = sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LIBDIR")
    shared = bool(sysconfig.get_config_var("Py_ENABLE_SHARED") and soname and libdir)
    sites = list(site.getsitepackages())
    user = site.getusersitepackages()
    if site.ENABLE_USER_SITE and user in sys.path:
        sites.append(user)
    seen, ordered = set(), []
    for directory in sites:
        if os.path.isdir(directory) and directory not in seen:
            seen.add(directory)
            ordered.append(directory)
    return {
        "format": 1,
        "about": "written by build_scripts/build_fmu.py, read by resources/python_env.py (docs/c_hosts.md)",
        "python": list(sys.version_info[:2]),
        "version": sys.version.split()[0],
        "executable": sys.executable,
        "prefix": sys.prefix,
        "base_prefix": sys.base_prefix,
        "libpython": str(Path(libdir) / soname) if shared else None,
        "site_packages": ordered,
    }


def environment_json() -> bytes:
    return (json.dumps(environment_record(), indent=2) + "\n").encode("utf-8")

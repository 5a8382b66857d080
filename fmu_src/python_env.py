"""Bootstrap for hosts that are not Python: imported first by OffroadTire.py, before numpy.

When a C/C++ host loads the FMU, pythonfmu's binary starts an interpreter of its own in the host process. Two
things then differ from a run under the build environment's Python (see docs/c_hosts.md):

1. libpython is a dependency of the FMU binary (build_scripts/elf_python.py adds it). A host that dlopens the
   FMU with RTLD_LOCAL, as most do, keeps libpython's symbols out of the global scope, and every extension module
   (math, _json, numpy's core), none of which links libpython, then fails with "undefined symbol: Py...".
   ``_promote_libpython`` re-opens the libpython already loaded with RTLD_GLOBAL | RTLD_NOLOAD, which makes its
   symbols global and never loads a second copy.
2. The interpreter computes its prefix from the base installation, so it sees the base's site-packages and not
   the virtual environment the FMU was built in. The build writes the build environment's site-packages into
   ``python_env.json`` next to this file (plain JSON data: never code, never pickle); ``_add_build_sites`` adds the
   directories that are missing with ``site.addsitedir``.

Both steps do nothing in a process that already has what they provide (the build environment's own Python), and
outside the FMU (the source tree has no ``python_env.json``).
"""

from __future__ import annotations

import os
import sys

DATA_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "python_env.json")


def _loaded_library(soname: str) -> str | None:
    """Path of the mapped library called soname in this process (from /proc/self/maps), if any."""
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as maps:
            for line in maps:
                fields = line.split(None, 5)
                if len(fields) == 6 and os.path.basename(fields[5].strip()) == soname:
                    return fields[5].strip()
    except OSError:
        pass
    return None


def _promote_libpython() -> None:
    """Make the loaded libpython's symbols global, so extension modules find them under an RTLD_LOCAL host."""
    if not sys.platform.startswith("linux") or not hasattr(os, "RTLD_NOLOAD"):
        return
    import sysconfig

    soname = sysconfig.get_config_var("INSTSONAME")
    if not sysconfig.get_config_var("Py_ENABLE_SHARED") or not soname:
        return  # libpython is linked into the executable: its symbols are global already
    # No ctypes here (it is an extension module itself): the extension-module loader is the dlopen at hand.
    # dlopen(path, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD) promotes the copy already in the process and fails if
    # there is none (a second copy is never loaded); the ImportError that follows (libpython has no PyInit_
    # function) is expected, and the promotion stays. The loader needs a path with a slash: the mapped file's.
    path = _loaded_library(soname)
    if path is None:
        return  # not loaded: this process's interpreter is not that libpython, nothing to promote
    import _imp
    from importlib.machinery import ModuleSpec

    flags = sys.getdlopenflags()
    sys.setdlopenflags(os.RTLD_NOW | os.RTLD_GLOBAL | os.RTLD_NOLOAD)
    try:
        _imp.create_dynamic(ModuleSpec("_python_env_libpython", None, origin=path))
    except ImportError:
        pass
    finally:
        sys.setdlopenflags(flags)


def _norm(path: str) -> str:
    return os.path.normcase(os.path.realpath(path))


def _add_build_sites(data: dict) -> list[str]:
    """Add the build environment's site-packages that sys.path lacks; returns the sys.path entries added."""
    if list(sys.version_info[:2]) != list(data.get("python", [])):
        return []  # another Python: the build environment's compiled packages would not load in it
    wanted = [d for d in data.get("site_packages", []) if isinstance(d, str) and os.path.isdir(d)]
    present = {_norm(p) for p in sys.path if isinstance(p, str) and p}
    missing = [d for d in wanted if _norm(d) not in present]
    if not missing:
        return []
    import site

    before = list(sys.path)
    for directory in missing:
        site.addsitedir(directory)  # also runs its .pth files, as the build environment's Python does
    added = [p for p in sys.path if p not in before]
    # The embedded interpreter of a virtual environment's base installation sees the base's site-packages, which
    # the environment did not (include-system-site-packages = false): put the environment's directories ahead of
    # them, so its numpy/scipy are the ones imported, as under the build. In any other process, only append.
    base = data.get("base_prefix")
    if (isinstance(base, str) and data.get("prefix") != base
            and _norm(sys.prefix) == _norm(sys.base_prefix) == _norm(base)):
        base_sites = {_norm(d) for d in site.getsitepackages()} - {_norm(d) for d in wanted}
        rest = [p for p in sys.path if p not in added]
        at = next((i for i, p in enumerate(rest) if isinstance(p, str) and _norm(p) in base_sites), len(rest))
        sys.path[:] = rest[:at] + added + rest[at:]
    return added


PROBLEM: str | None = None  # why python_env.json was not used, if it was unreadable


def setup() -> list[str]:
    global PROBLEM
    _promote_libpython()
    if not os.path.isfile(DATA_FILE):
        return []
    import json

    try:
        with open(DATA_FILE, encoding="utf-8") as handle:
            data = json.load(handle)
        if not isinstance(data, dict) or not isinstance(data.get("site_packages", []), list):
            raise ValueError("not a python_env record")  # noqa: TRY004 (caught just below)
    except (OSError, ValueError) as exc:  # a damaged file only costs the extra search paths
        PROBLEM = f"{DATA_FILE}: {exc}"
        return []
    return _add_build_sites(data)


ADDED = setup()

"""The compiled contact integral (contact_kernel.c), loaded with ctypes; None where no build can be had.

Where the library comes from, first found wins:
1. ``contact_kernel-<hash>.so`` next to this file: the FMU build compiles it into the packaged copy
   (build_scripts/build_fmu.py, ``build_into``), so the FMU loads it from its extraction folder and never compiles.
2. The same name in the user cache (``$XDG_CACHE_HOME/offroad_tire`` or ``~/.cache/offroad_tire``), compiled on
   first use with the C compiler (``$CC`` or ``cc``) for an editable or pip install: about 0.2 s, once per source
   version (<hash> is the source's digest, so an edited kernel is never served stale).
3. Neither (no compiler, read-only cache) or ``OFFROAD_TIRE_NATIVE=0`` in the environment: None, and
   contact.py and steady.py run the Python and numpy path (the same equations, 10 to 50 times slower).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

SOURCE = Path(__file__).with_name("contact_kernel.c")
# compiled into the same library: the load solve (load_solve.c) calls contact_kernel.c's height_kernel;
# carcass_step.c is the deflection states' step (transient.py), on its own
SOURCES = (SOURCE, SOURCE.with_name("load_solve.c"), SOURCE.with_name("carcass_step.c"))
# carcass_step.c's layout: constants, inputs (outputs follow them in io), outputs
CARCASS_CONSTANTS, CARCASS_INPUTS, CARCASS_OUTPUTS = 14, 25, 9
# IEEE results kept (no -ffast-math, no fused multiply-add) so that they agree with numpy to rounding; libm need
# not set errno (it changes no result, and lets sqrt be one instruction)
OUTPUTS = 16  # values contact_kernel writes (O_COUNT), in the order ContactModel._state reads them
POSE_OUTPUTS = OUTPUTS + 3  # height_kernel and load_kernel add the hub height, deflection and entry angle
IO_OUT, IO_SIZE = 16, 16 + POSE_OUTPUTS  # contact_call / height_call / load_call: inputs, then outputs from IO_OUT
IO_ARRAY = ctypes.c_double * IO_SIZE  # the io array type, made once (a new one per call was a measurable cost)
MODEL_CONSTANTS = 22  # M_COUNT: 11 of the contact integral (ContactModel), 11 of the solves (SteadyTire)
# load_solve.c's state calls (height_state_call, load_state_call) write contact.py's ContactState fields, in this
# order, after the pose outputs; steady.py uses them only where ContactState has exactly these fields
STATE_FIELDS = (
    "Fx", "Fy", "Fz", "Mx", "My", "Mz", "sinkage", "entry_angle", "exit_angle", "max_stress_angle",
    "max_normal_stress", "contact_length", "deflection", "rolling_radius", "flexible", "gross_traction",
    "compaction_resistance", "lateral_shear_force", "bulldozing_force", "bulldozing_Mx", "bulldozing_Mz",
    "driving_torque", "slip_ratio", "slip_angle", "exponent", "rut_surface", "lateral_deflection", "patch_centre_x",
    "section_flat_width")
STATE_OUT = IO_SIZE  # the state fields from io[STATE_OUT]
STATE_IO_ARRAY = ctypes.c_double * (IO_SIZE + len(STATE_FIELDS))
CFLAGS = ["-O2", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-math-errno", "-Wall"]


def library_name() -> str:
    digest = hashlib.sha256(b"".join(path.read_bytes() for path in SOURCES) + " ".join(CFLAGS).encode()).hexdigest()[:16]
    return f"contact_kernel-{digest}.so"


def build_into(folder: Path) -> Path:
    """Compile the kernel into ``folder`` (atomically: concurrent first uses do not see half a file)."""
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / library_name()
    fd, tmp = tempfile.mkstemp(suffix=".so", dir=folder)
    os.close(fd)
    try:
        compiler = os.environ.get("CC", "cc")
        subprocess.run([compiler, *CFLAGS, "-o", tmp, *map(str, SOURCES), "-lm"], check=True, capture_output=True,
                       timeout=60)
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target


def _cache_folder() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "offroad_tire"


def _open(path: Path):
    lib = ctypes.CDLL(str(path))
    fn = lib.contact_kernel
    pointer, number = ctypes.c_void_p, ctypes.c_double
    fn.argtypes = [pointer, pointer, pointer, ctypes.c_int] + [number] * 11 + [pointer]
    fn.restype = ctypes.c_int
    # height_kernel(model, u, w, nodes, law, hub, s, q, p_i, load_hint, out)
    lib.height_kernel.argtypes = [pointer, pointer, pointer, ctypes.c_int, pointer] + [number] * 5 + [pointer]
    # load_kernel(model, u, w, nodes, law, s, q, p_i, load, surface, guess, out)
    lib.load_kernel.argtypes = [pointer, pointer, pointer, ctypes.c_int, pointer] + [number] * 6 + [pointer]
    # batch_kernel(model, u, w, nodes, by_load, count, laws, s, q, p_i, pose, surface, out, status)
    lib.batch_kernel.argtypes = [pointer, pointer, pointer, ctypes.c_int, ctypes.c_int, ctypes.c_long] + [pointer] * 8
    lib.batch_kernel.restype = None
    # load_solve.c: batch_kernel's arguments with the coarse rule (coarse_rule) after the node count
    lib.batch_solve_kernel.argtypes = lib.batch_kernel.argtypes[:4] + [pointer] + lib.batch_kernel.argtypes[4:]
    lib.batch_solve_kernel.restype = None
    for name, expected in (("contact_kernel_io_size", IO_SIZE), ("contact_kernel_io_out", IO_OUT),
                           ("contact_kernel_count", OUTPUTS), ("contact_kernel_pose_count", POSE_OUTPUTS),
                           ("contact_kernel_model_count", MODEL_CONSTANTS)):
        getattr(lib, name).restype = ctypes.c_int
        if getattr(lib, name)() != expected:
            raise OSError(f"{path}: {name} {getattr(lib, name)()}, the Python side expects {expected}")
    # load_solve.c indexes contact_kernel.c's arrays with its own copy of their layout: it must be the same
    lib.load_solve_layout.restype = ctypes.c_int
    lib.load_solve_layout.argtypes = [ctypes.c_int]
    for which, name in enumerate(("contact_kernel_model_count", "contact_kernel_pose_count", "contact_kernel_io_out")):
        if lib.load_solve_layout(which) != getattr(lib, name)():
            raise OSError(f"{path}: load_solve.c assumes {name} = {lib.load_solve_layout(which)}, contact_kernel.c "
                          f"has {getattr(lib, name)()}: update load_solve.c's layout")
    if lib.load_solve_layout(3) != len(STATE_FIELDS):
        raise OSError(f"{path}: load_solve.c writes {lib.load_solve_layout(3)} state fields, native.py names "
                      f"{len(STATE_FIELDS)}")
    lib.carcass_step_layout.restype = ctypes.c_int
    lib.carcass_step_layout.argtypes = [ctypes.c_int]
    if [lib.carcass_step_layout(k) for k in range(3)] != [CARCASS_CONSTANTS, CARCASS_INPUTS, CARCASS_OUTPUTS]:
        raise OSError(f"{path}: carcass_step.c's layout differs from native.py's CARCASS_* sizes")
    return lib


def load():
    """The loaded library, or None (then the numpy integral is used; see the module text)."""
    if os.environ.get("OFFROAD_TIRE_NATIVE", "1") == "0" or sys.platform == "win32" or \
            not all(path.exists() for path in SOURCES):
        return None
    name = library_name()
    packaged = SOURCE.with_name(name)
    if packaged.exists():
        return _open(packaged)
    cached = _cache_folder() / name
    try:
        if not cached.exists():
            build_into(cached.parent)
        return _open(cached)
    except (OSError, subprocess.SubprocessError) as exc:  # no compiler or no writable cache: the numpy fallback
        detail = getattr(exc, "stderr", b"") or b""
        warnings.warn(f"offroad_tire: the compiled steady core is unavailable ({exc} {detail.decode()[:400]}); "
                      f"using the Python and numpy path (same results, 10 to 50 times slower)", RuntimeWarning)
        return None


LIBRARY = load()


def kernel():
    """contact_kernel (the C function), or None: the numpy integral is used."""
    return None if LIBRARY is None else LIBRARY.contact_kernel


def context(constants, u, w_half) -> ctypes.Array:
    """The ``ctx`` of contact_kernel.c's *_call functions: model constants, node count, nodes, half weights."""
    return (ctypes.c_double * (len(constants) + 1 + 2 * len(u)))(*constants, len(u), *u, *w_half)


def coarse_rule(u, w_half) -> list:
    """The coarse Gauss rule of load_solve.c's first phase as it reads it: node count, nodes, half weights."""
    return [len(u), *u, *w_half]


def state_context(constants, u, w_half, lateral_compliance: float, coarse: list) -> ctypes.Array:
    """``context`` with the tire's lateral compliance after the weights, then the coarse rule (``coarse_rule``):
    the ctx of load_solve.c's calls."""
    return (ctypes.c_double * (len(constants) + 2 + 2 * len(u) + len(coarse)))(
        *constants, len(u), *u, *w_half, lateral_compliance, *coarse)


def law_array(law) -> ctypes.Array:
    """A PressureSinkage as contact_kernel.c reads it."""
    return (ctypes.c_double * 6)(law.k, law.n, law.memory_sinkage, law.rut_surface, law.k_u, law.p_u)

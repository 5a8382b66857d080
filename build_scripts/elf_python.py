"""Make the FMU's Linux binary load in a non-Python host: link libpython and record the build's Python environment.

pythonfmu's binaries/linux64 library (a copy of its libpythonfmu-export.so) uses the Python C API but declares no
libpython dependency: inside a Python process the symbols come from the interpreter, but a C host's dlopen fails
with "undefined symbol: _Py_NoneStruct" unless libpython is preloaded. At build time this module

* adds ``DT_NEEDED <INSTSONAME>`` (libpython3.11.so.1.0) and a ``DT_RUNPATH`` to the build interpreter's
  ``sysconfig`` LIBDIR to that library, with the ``patchelf`` tool (PyPI package ``patchelf``, or Debian's);
* writes ``python_env.json``: the build environment's Python version, prefixes and site-packages directories,
  read by fmu_src/python_env.py inside the FMU to find numpy/scipy (plain data, no code);
* points the binary's .fini_array entry for pythonfmu's exit hook ``onLibraryUnload``, which writes to freed memory
  at every process exit, at the library's empty ``_fini`` (``disable_exit_finaliser``, standard library only).

docs/c_hosts.md explains both, and what a host machine needs.
"""

from __future__ import annotations

import json
import os
import shutil
import site
import struct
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


# --- pythonfmu's exit-time finaliser ---------------------------------------------------------------------------
#
# pythonfmu 0.7.0 keeps its interpreter state in a namespace-scope std::shared_ptr<PyState> (PySlaveInstance.cpp).
# The shared_ptr's static destructor is registered with __cxa_atexit when the library is loaded, and the library
# also has an __attribute__((destructor)) function, onLibraryUnload, in .fini_array, which calls
# finalizePythonInterpreter() { pyState = nullptr; }. At exit() glibc runs the __cxa_atexit handlers first (that
# releases the PyState, requests Py_Finalize on pythonfmu's worker thread when the library started Python, and
# deletes the shared_ptr's control block), then _dl_fini runs .fini_array, and onLibraryUnload decrements the use
# count in the deleted control block: a write to freed heap memory (docs/c_hosts.md, "Process exit").
#
# glibc calls every .fini_array entry (no 0 or -1 sentinel is skipped: _dl_call_fini / dl-close call_destructors
# loop `while (sz-- > 0) ((fini_t) array[sz]) ();`), so the entry cannot be blanked: the build points the entry's
# R_X86_64_RELATIVE relocation at the library's DT_FINI function, _fini, once its code is verified to be the empty
# crti/crtn pair ([endbr64;] sub $8,%rsp; add $8,%rsp; ret). The library's own reference is still released by the
# shared_ptr's static destructor, which does exactly what `pyState = nullptr` did.

EXIT_HOOK_NAMES = frozenset({"onLibraryUnload", "_ZN12_GLOBAL__N_115onLibraryUnloadEv", "_Z15onLibraryUnloadv"})

_ENDBR64 = b"\xf3\x0f\x1e\xfa"
_NOOP_BODIES = (b"\x48\x83\xec\x08\x48\x83\xc4\x08\xc3", b"\xc3")  # crti+crtn with nothing between; a bare ret
_R_X86_64_RELATIVE = 8
_PF_X = 1


class _Refused(Exception):
    """An assumption about the binary did not hold: it is left unchanged."""


class _Elf:
    """The parts of an x86-64 ELF shared object that ld.so uses to run .fini_array (standard library only)."""

    def __init__(self, data: bytes):
        self.data = data
        if len(data) < 64 or data[:4] != b"\x7fELF":
            raise _Refused("not an ELF file")
        if data[4] != 2 or data[5] != 1 or data[6] != 1:
            raise _Refused(f"not ELF64 little-endian version 1 (class {data[4]}, data {data[5]}, version {data[6]})")
        (e_type, e_machine, _version, _entry, e_phoff, e_shoff, _flags, _ehsize, e_phentsize, e_phnum,
         e_shentsize, e_shnum, _shstrndx) = struct.unpack_from("<HHIQQQIHHHHHH", data, 16)
        if e_type != 3 or e_machine != 62:
            raise _Refused(f"not an x86-64 shared object (e_type {e_type}, e_machine {e_machine})")
        if e_phentsize != 56 or e_phnum == 0 or e_phoff + 56 * e_phnum > len(data):
            raise _Refused("unexpected program header table")
        self.loads, self.dynamic_segment, self.notes = [], None, []
        for i in range(e_phnum):
            p_type, p_flags, p_offset, p_vaddr, _paddr, p_filesz, _memsz, p_align = struct.unpack_from(
                "<IIQQQQQQ", data, e_phoff + 56 * i)
            if p_offset + p_filesz > len(data):
                raise _Refused(f"program header {i} reaches past the end of the file")
            if p_type == 1:                                    # PT_LOAD
                self.loads.append((p_vaddr, p_offset, p_filesz, p_flags))
            elif p_type == 2:                                  # PT_DYNAMIC
                if self.dynamic_segment is not None:
                    raise _Refused("two PT_DYNAMIC segments")
                self.dynamic_segment = (p_offset, p_filesz)
            elif p_type in (4, 0x6474E553):                    # PT_NOTE, PT_GNU_PROPERTY
                self.notes.append((p_offset, p_filesz, p_align))
        if self.dynamic_segment is None:
            raise _Refused("no PT_DYNAMIC segment")
        self.dynamic = self._read_dynamic()
        self.symbols = self._read_symbols(e_shoff, e_shentsize, e_shnum)

    def offset(self, vaddr: int, size: int, *, executable: bool = False) -> int:
        """File offset of `size` bytes at `vaddr`, which must lie in the file part of one PT_LOAD segment."""
        for p_vaddr, p_offset, p_filesz, p_flags in self.loads:
            if p_vaddr <= vaddr and vaddr + size <= p_vaddr + p_filesz:
                if executable and not p_flags & _PF_X:
                    raise _Refused(f"{vaddr:#x} is not in an executable segment")
                return p_offset + vaddr - p_vaddr
        raise _Refused(f"address {vaddr:#x} (+{size}) is not in the file part of a PT_LOAD segment")

    def _read_dynamic(self) -> dict[int, list[int]]:
        offset, size = self.dynamic_segment
        dynamic: dict[int, list[int]] = {}
        for at in range(offset, offset + size - 15, 16):
            tag, value = struct.unpack_from("<qQ", self.data, at)
            if tag == 0:                                       # DT_NULL
                return dynamic
            dynamic.setdefault(tag, []).append(value)
        raise _Refused("dynamic section without DT_NULL")

    def one(self, tag: int, name: str) -> int | None:
        values = self.dynamic.get(tag, [])
        if len(values) > 1:
            raise _Refused(f"{name} appears {len(values)} times in the dynamic section")
        return values[0] if values else None

    def relocations(self) -> list[tuple[int, int, int, int, int]]:
        """(entry file offset, r_offset, type, symbol index, addend) of DT_RELA and, if RELA, DT_JMPREL."""
        if self.dynamic.get(17) or self.dynamic.get(36):      # DT_REL, DT_RELR: not what this code reads
            raise _Refused("the binary uses DT_REL or DT_RELR relocations")
        out = []
        tables = [(self.one(7, "DT_RELA"), self.one(8, "DT_RELASZ"))]
        entsize = self.one(9, "DT_RELAENT")
        if tables[0][0] is None or tables[0][1] is None or entsize != 24:
            raise _Refused("no DT_RELA table with 24-byte entries")
        jmprel, pltrelsz, pltrel = self.one(23, "DT_JMPREL"), self.one(2, "DT_PLTRELSZ"), self.one(20, "DT_PLTREL")
        if jmprel is not None:
            if pltrel != 7 or pltrelsz is None:
                raise _Refused("DT_JMPREL is not a RELA table")
            tables.append((jmprel, pltrelsz))
        for vaddr, size in tables:
            if size % 24:
                raise _Refused("relocation table size not a multiple of 24")
            base = self.offset(vaddr, size) if size else 0
            for at in range(base, base + size, 24):
                r_offset, r_info, r_addend = struct.unpack_from("<QQq", self.data, at)
                out.append((at, r_offset, r_info & 0xFFFFFFFF, r_info >> 32, r_addend))
        return out

    def _read_symbols(self, e_shoff: int, e_shentsize: int, e_shnum: int) -> list[tuple[str, int, int, int]]:
        """(name, value, type, section index) of the defined symbols of .symtab and .dynsym."""
        if e_shoff == 0 or e_shnum == 0:
            return []
        if e_shentsize != 64 or e_shoff + 64 * e_shnum > len(self.data):
            raise _Refused("unexpected section header table")
        headers = [struct.unpack_from("<IIQQQQIIQQ", self.data, e_shoff + 64 * i) for i in range(e_shnum)]
        symbols = []
        for _name, sh_type, _flags, _addr, sh_offset, sh_size, sh_link, _info, _align, sh_entsize in headers:
            if sh_type not in (2, 11):                         # SHT_SYMTAB, SHT_DYNSYM
                continue
            if sh_entsize != 24 or sh_link >= e_shnum or sh_offset + sh_size > len(self.data):
                raise _Refused("unexpected symbol table")
            str_offset, str_size = headers[sh_link][4], headers[sh_link][5]
            strings = self.data[str_offset:str_offset + str_size]
            for at in range(sh_offset, sh_offset + sh_size - 23, 24):
                st_name, st_info, _other, st_shndx, st_value, _size = struct.unpack_from("<IBBHQQ", self.data, at)
                if st_shndx == 0 or st_name >= len(strings):
                    continue
                end = strings.find(b"\0", st_name)
                name = strings[st_name:end if end >= 0 else None].decode("utf-8", "replace")
                symbols.append((name, st_value, st_info & 0xF, st_shndx))
        return symbols

    def names_at(self, vaddr: int) -> list[str]:
        return sorted({name for name, value, kind, _ in self.symbols if value == vaddr and kind == 2 and name})

    def ibt(self) -> bool:
        """Whether a GNU property note marks the object IBT-enabled (indirect-call targets need endbr64)."""
        for offset, size, align in self.notes:
            pad = 8 if align == 8 else 4                       # note fields are padded to the segment alignment
            at, end = offset, offset + size
            while at + 12 <= end:
                namesz, descsz, kind = struct.unpack_from("<III", self.data, at)
                desc = at + -(-(12 + namesz) // pad) * pad       # header and name, padded
                if self.data[at + 12:at + 12 + namesz] == b"GNU\0" and kind == 5:  # NT_GNU_PROPERTY_TYPE_0
                    p = desc
                    while p + 8 <= desc + descsz:
                        pr_type, pr_datasz = struct.unpack_from("<II", self.data, p)
                        feature = struct.unpack_from("<I", self.data, p + 8)[0] if pr_datasz >= 4 else 0
                        if pr_type == 0xC0000002 and feature & 1:  # GNU_PROPERTY_X86_FEATURE_1_AND, bit 0: IBT
                            return True
                        p += 8 + -(-pr_datasz // 8) * 8
                at = desc + -(-descsz // pad) * pad
        return False


def fini_array_entries(binary: bytes) -> list[dict]:
    """The .fini_array entries of an x86-64 shared object: slot address, target (the addend of the one
    R_X86_64_RELATIVE relocation of the slot, None if the slot has none or another kind) and the function
    symbols at the target. Raises ValueError when the binary is not one this module can read."""
    try:
        elf = _Elf(binary)
        return _fini_slots(elf, elf.relocations())
    except (_Refused, struct.error, IndexError) as exc:
        raise ValueError(str(exc)) from None


def _fini_slots(elf: _Elf, relocations) -> list[dict]:
    start, size = elf.one(26, "DT_FINI_ARRAY"), elf.one(28, "DT_FINI_ARRAYSZ")
    if start is None:
        return []
    if size is None or size % 8 or start % 8:
        raise _Refused("DT_FINI_ARRAY without a multiple-of-8 DT_FINI_ARRAYSZ, or misaligned")
    slots = []
    for slot in range(start, start + size, 8):
        touching = [r for r in relocations if slot - 8 < r[1] < slot + 8]
        entry = {"slot": slot, "target": None, "names": [], "relocation": None,
                 "content": struct.unpack_from("<Q", elf.data, elf.offset(slot, 8))[0]}
        if len(touching) == 1 and touching[0][1] == slot and touching[0][2] == _R_X86_64_RELATIVE \
                and touching[0][3] == 0:
            entry["relocation"] = touching[0][0]
            entry["target"] = touching[0][4]
            entry["names"] = elf.names_at(touching[0][4])
        slots.append(entry)
    return slots


def _verified_noop(elf: _Elf) -> int:
    """The address of DT_FINI (_fini), checked to be a function that only returns."""
    fini = elf.one(13, "DT_FINI")
    if fini is None:
        raise _Refused("no DT_FINI (_fini) function to redirect to")
    named = [value for name, value, kind, _ in elf.symbols if name == "_fini"]
    if named and set(named) != {fini}:
        raise _Refused(f"symbol _fini {sorted(set(named))} is not DT_FINI {fini:#x}")
    code = elf.data[elf.offset(fini, 4, executable=True):][:16]
    prefix = _ENDBR64 if code.startswith(_ENDBR64) else b""
    if elf.ibt() and not prefix:
        raise _Refused("the binary is IBT-marked and _fini does not start with endbr64")
    body = next((pattern for pattern in _NOOP_BODIES if code[len(prefix):].startswith(pattern)), None)
    if body is None:
        raise _Refused(f"_fini at {fini:#x} is not an empty function (code {code[:13].hex()})")
    elf.offset(fini, len(prefix) + len(body), executable=True)   # the whole function is in the executable segment
    return fini


def _exit_hook(elf: _Elf) -> int:
    addresses = {value for name, value, kind, _ in elf.symbols if name in EXIT_HOOK_NAMES and kind == 2}
    if not elf.symbols:
        raise _Refused("the binary has no symbol table (stripped): onLibraryUnload cannot be identified")
    if len(addresses) != 1:
        raise _Refused(f"expected one onLibraryUnload function, found {len(addresses)} "
                       "(pythonfmu changed: re-check its exit path, docs/c_hosts.md)")
    return addresses.pop()


def disable_exit_finaliser(binary: bytes) -> tuple[bytes, str | None]:
    """Point pythonfmu's .fini_array entry for onLibraryUnload at the library's empty _fini.

    Returns (patched binary, None), or (the unchanged binary, None) when the entry is already redirected, or
    (the unchanged binary, reason) when any expectation does not hold: ELF64 x86-64 shared object, one
    onLibraryUnload symbol, exactly one .fini_array slot whose single R_X86_64_RELATIVE relocation targets it,
    an empty _fini (IBT-compatible when the object is IBT-marked). The patched binary is parsed again and
    must differ only in the relocation's addend and the slot's stored value, with no slot left on the hook.
    """
    try:
        elf = _Elf(binary)
        relocations = elf.relocations()
        hook, noop = _exit_hook(elf), _verified_noop(elf)
        slots = _fini_slots(elf, relocations)
        if hook == elf.one(13, "DT_FINI"):
            raise _Refused("onLibraryUnload is DT_FINI itself")
        unknown = [s for s in slots if s["target"] is None]
        if unknown:
            raise _Refused(f".fini_array slot {unknown[0]['slot']:#x} is not set by exactly one "
                           "R_X86_64_RELATIVE relocation")
        hooked = [s for s in slots if s["target"] == hook]
        if not hooked:
            if any(s["target"] == noop for s in slots):
                return binary, None                            # already redirected (this function ran before)
            raise _Refused("no .fini_array entry calls onLibraryUnload (pythonfmu changed: re-check its exit path)")
        if len(hooked) != 1:
            raise _Refused(f"{len(hooked)} .fini_array entries call onLibraryUnload, expected one")
        slot = hooked[0]
        if slot["content"] not in (hook, 0):
            raise _Refused(f"the slot's stored value {slot['content']:#x} is neither the addend nor 0")

        patched = bytearray(binary)
        struct.pack_into("<q", patched, slot["relocation"] + 16, noop)          # r_addend: what ld.so writes
        if slot["content"] == hook:                                            # the link-time value, kept in step
            struct.pack_into("<Q", patched, elf.offset(slot["slot"], 8), noop)
        patched = bytes(patched)

        after = _Elf(patched)
        check = _fini_slots(after, after.relocations())
        changed = [i for i in range(len(binary)) if binary[i] != patched[i]] if len(binary) == len(patched) else None
        allowed = set(range(slot["relocation"] + 16, slot["relocation"] + 24)) | set(
            range(elf.offset(slot["slot"], 8), elf.offset(slot["slot"], 8) + 8))
        if (changed is None or not set(changed) <= allowed or _exit_hook(after) != hook
                or any(s["target"] == hook for s in check)
                or [s["target"] for s in check] != [noop if s is slot else s["target"] for s in slots]):
            raise _Refused("verification of the patched binary failed")
        return patched, None
    except (_Refused, struct.error, ValueError, IndexError) as exc:  # struct.error etc.: a malformed binary
        return binary, f"pythonfmu's exit-time finaliser was NOT disabled: {exc}; the binary is unchanged"

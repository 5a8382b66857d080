"""The ``offroad-tire`` command line: build, validate, brake, sweep, map, rig, catalogue, plot.

    offroad-tire map --soils dry_sand_seed000,yolo_loam_seed000 --loads 2000:8000:4 --out out/map
    offroad-tire brake straight --soil dry_sand_seed000 --torque 800 --out out/straight
    offroad-tire sweep --manoeuvre straight --torques 300:2700:600 --out out/sweep --scheduler tcp://127.0.0.1:8786

Bad arguments are refused by argparse (exit code 2, the option, its value and the allowed range); a problem
found later (a scheduler that cannot be reached, a folder holding another study) is one ``error:`` line, exit 2.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
from pathlib import Path

from example_hosts.cli import add_common, bounded, fail
from example_hosts.fmu import HostError, ensure_fmu
from example_hosts.rig import grid

from .execute import StudyError, check_scheduler
from .provenance import REPO

EPILOG = {
    "build": "examples:\n  offroad-tire build\n  offroad-tire build --dest /tmp/fmus",
    "validate": "examples:\n  offroad-tire validate\n  offroad-tire validate --fmu /tmp/fmus/OffroadTire.fmu",
    "brake": "examples:\n  offroad-tire brake straight --soil dry_sand_seed000 --torque 800 --out out/straight\n"
             "  offroad-tire brake curve --soil yolo_loam_seed000 --radius 10 --out out/curve",
    "rig": "examples:\n  offroad-tire rig --soil dry_sand_seed000 --load 6671 --out out/rig",
    "sweep": "examples:\n  offroad-tire sweep --manoeuvre straight --torques 100:3000:200 --out out/sweep\n"
             "  offroad-tire sweep --vehicles suv.toml,suv_loaded.toml --soils dry_sand_seed000 --out out/load\n"
             "  offroad-tire sweep --manoeuvre curve --speeds 10,15 --scheduler tcp://127.0.0.1:8786 --out out/c",
    "map": "examples:\n  offroad-tire map --loads 2000:8000:4 --slip-ratios -0.8:0.8:17 --slip-angles 0,5,10 "
           "--out out/map\n  offroad-tire map --soils wong_lete_sand --hub-heights 0.30:0.36:4 --passes 1,2,3 "
           "--workers 2 --out out/map_passes",
    "catalogue": "examples:\n  offroad-tire catalogue soils\n  offroad-tire catalogue soil dry_sand_seed000",
    "plot": "examples:\n  offroad-tire plot out/map/map.nc\n"
            "  offroad-tire plot out/straight/straight_braking.nc --out figures",
}
TOP_EPILOG = ("examples (offroad-tire COMMAND --help for each command's options and more examples):\n"
              + "\n".join(text.split("\n")[1] for text in EPILOG.values())
              + "\n\nEach study writes a netCDF dataset (units, provenance), a CSV and figures to its --out folder;"
                "\nmap and sweep run on Dask (docs/studies.md).")


def torques(text: str) -> list[float]:
    """'start:stop:step' or a comma list of brake torques, N m, each in [0, 10000], at most 200."""
    try:
        if ":" in text:
            a, b, step = (float(v) for v in text.split(":"))
            values = [a + i * step for i in range(int(math.floor((b - a) / step + 0.5)) + 1)] if step > 0 else []
        else:
            values = [float(v) for v in text.split(",")]
    except (ValueError, OverflowError):
        raise argparse.ArgumentTypeError(f"{text!r} is neither 'start:stop:step' nor a comma list") from None
    if not values or len(values) > 200 or any(not 0.0 <= v <= 10000.0 for v in values):
        raise argparse.ArgumentTypeError(f"{text}: 1-200 torques in the allowed range [0, 10000] N m")
    return values


def values_in(low: float, high: float, unit: str, scale: float = 1.0, integer: bool = False):
    """argparse type: a grid ('start:stop:count' or a comma list), every value finite and in [low, high]."""

    def convert(text: str) -> list[float]:
        values = grid(text)
        bad = [v for v in values if not (math.isfinite(v) and low <= v <= high)]
        if bad:
            text = f"{bad[0]:g} is outside the allowed range [{low:g}, {high:g}] {unit}"
            raise argparse.ArgumentTypeError(text.rstrip())
        if integer and any(v != int(v) for v in values):
            raise argparse.ArgumentTypeError(f"{text}: whole numbers expected")
        return [int(v) if integer else v * scale for v in values]

    return convert


def whole(low: int, high: int):
    """argparse type: a whole number in [low, high] (the error names the range, not every allowed value)."""

    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text} is outside the allowed range [{low}, {high}]")
        return value

    return convert


def scheduler_address(text: str) -> str:
    try:
        return check_scheduler(text)
    except StudyError as exc:
        raise argparse.ArgumentTypeError(str(exc).split(": ", 1)[1]) from None


def add_execution(p: argparse.ArgumentParser) -> None:
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", "--jobs", type=whole(1, 256), metavar="1..256", default=None,
                       help="worker processes of the LocalCluster (default: the number of cores)")
    where.add_argument("--scheduler", type=scheduler_address, default=None, metavar="tcp://HOST:PORT",
                       help="run on an existing Dask cluster (started with `dask scheduler` / `dask worker`)")
    where.add_argument("--serial", action="store_true", help="no Dask: compute in this process")
    p.add_argument("--fresh", action="store_true",
                   help="discard the results saved in --out (default: resume, computing only missing points)")
    p.add_argument("--csv", action=argparse.BooleanOptionalAction, default=True,
                   help="also write the flat CSV table (default: yes)")


def parser(prog: str = "offroad-tire") -> argparse.ArgumentParser:
    raw = argparse.RawDescriptionHelpFormatter
    top = argparse.ArgumentParser(prog=prog, formatter_class=raw, epilog=TOP_EPILOG,
                                  description="Studies with the off-road tire model: braking runs, the test rig, "
                                              "steady traction maps and manoeuvre sweeps, the parameter catalogue.")
    sub = top.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def command(name: str, text: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=text, description=text[:1].upper() + text[1:] + ".", epilog=EPILOG[name],
                              formatter_class=raw)

    b = command("build", "build dist/OffroadTire.fmu from the sources")
    b.add_argument("--dest", default=None, help="output folder (default: dist)")
    v = command("validate", "fmpy.validate the FMU (no messages = valid)")
    v.add_argument("--fmu", default=None, help="FMU (default: dist/OffroadTire.fmu, built if missing)")
    for name, text in (("brake", "one braking manoeuvre of the 4x4 on four FMU tires"),
                       ("rig", "single-wheel test rig through the FMU (load mode, slip sweeps)")):
        sub.add_parser(name, help=text)  # never parsed here: forward() hands the options to the host
    s = command("sweep", "braking distance over vehicle x soil x speed x brake torque, one FMU run per point "
                         "(Dask)")
    s.add_argument("--manoeuvre", choices=("straight", "curve"), default="straight",
                   help="straight-line braking or braking on a circle (default: %(default)s)")
    s.add_argument("--soils", default="dry_sand_seed000,yolo_loam_seed000,wong_heavy_clay_25",
                   help="comma-separated FMU catalogue names or .toml paths (default: %(default)s)")
    s.add_argument("--torques", type=torques, default="100:3000:200",
                   help="brake torques per wheel, N m: 'start:stop:step' or a comma list (default: %(default)s)")
    s.add_argument("--speeds", type=values_in(1.0, 60.0, "km/h"), default=None,
                   help="cruise speeds, km/h, 1-60: 'start:stop:count' or a comma list (default: --speed)")
    s.add_argument("--settle", type=bounded(0.2, 60.0, "s"), default=None,
                   help="time at cruise speed before braking, s (default: 1 straight, 4 curve)")
    s.add_argument("--vehicles", default=None,
                   help="comma-separated vehicle .toml files, one point of the vehicle dimension each (default: "
                        "example_hosts/data/suv_4x4.toml)")
    s.add_argument("--figure", default=None, help="also save the braking-distance PNG here")
    add_common(s, "out/sweep")
    add_execution(s)
    s.set_defaults(soil=None)
    for action in s._actions:
        if action.dest in ("soil", "vehicle"):  # --soils and --vehicles are the sweep's (--vehicle still works)
            action.help = argparse.SUPPRESS
        if action.dest == "out":
            action.help = "output folder for the .nc, .csv, .png and the resumable parts (default: out/sweep)"
    m = command("map", "steady traction / mobility map: soils x load x slip x slip angle, batch API (Dask)")
    m.add_argument("--tire", default="contitrac_suv_p265_70r17",
                   help="tire: catalogue name or .toml path (default: %(default)s)")
    m.add_argument("--soils", default="dry_sand_seed000,yolo_loam_seed000",
                   help="comma-separated soils: catalogue names or .toml paths (default: %(default)s)")
    pose = m.add_mutually_exclusive_group()
    pose.add_argument("--loads", type=values_in(1.0, 1e6, "N"), default=None,
                      help="vertical loads, N: 'start:stop:count' or a comma list (default: 2000:8000:4)")
    pose.add_argument("--hub-heights", type=values_in(1e-3, 10.0, "m"), default=None,
                      help="wheel-centre heights above the surface, m (kinematic pose instead of loads)")
    m.add_argument("--slip-ratios", type=values_in(-1.0, 1.0, ""), default="-0.8:0.8:17",
                   help="Wong slip ratios in [-1, 1] (default: %(default)s)")
    m.add_argument("--slip-angles", type=values_in(-89.0, 89.0, "deg", math.pi / 180.0), default="0,5,10,20",
                   help="slip angles, deg, in [-89, 89] (default: %(default)s)")
    m.add_argument("--inflation", type=values_in(10.0, 2000.0, "kPa", 1e3), default=None,
                   help="inflation pressures, kPa, 10-2000 (default: the tire file's value)")
    m.add_argument("--passes", type=values_in(1, 1000, "", integer=True), default="1",
                   help="pass numbers in the same rut, 1 = virgin soil (default: %(default)s)")
    m.add_argument("--chunk", type=whole(1, 100000), metavar="1..100000", default=None,
                   help="points per Dask task (default: up to 8192 with --hub-heights, 2048 with --loads, fewer "
                        "for a small grid so that each soil gives 4 tasks)")
    m.add_argument("--out", default="out/map",
                   help="output folder for the .nc, .csv, .png and the resumable parts (default: %(default)s)")
    add_execution(m)
    c = command("catalogue", "list or show the soils and tires with units and sources")
    c.add_argument("kind", choices=("soils", "tires", "soil", "tire"),
                   help="soils / tires: list them; soil / tire NAME: show one")
    c.add_argument("name", nargs="?", default=None, help="show this one (catalogue name or .toml path)")
    f = command("plot", "redraw the figures of a saved study (.nc)")
    f.add_argument("study", help="a study file (.nc) written by map, sweep, brake or rig")
    f.add_argument("--out", default=None, help="folder for the PNGs (default: next to the study file)")
    return top


def _join_negative_values(argv: list[str]) -> list[str]:
    """``--slip-ratios -0.5:0.5:5`` as ``--slip-ratios=-0.5:0.5:5``: argparse takes a value that starts with '-'
    and is no plain number for an option and would refuse it as 'expected one argument'."""
    out = []
    for arg in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and arg[:1] == "-" and arg[1:2] in "0123456789.":
            if len(arg) > 1:
                out[-1] = f"{out[-1]}={arg}"
                continue
        out.append(arg)
    return out


def main(argv: list[str] | None = None, prog: str = "offroad-tire", alias: str | None = None) -> int:
    """Run one command. ``alias``: the program name of a host that stands for ``argv[0]`` (e.g.
    ``python -m example_hosts.sweep``), used in its messages and in the recorded command line."""
    argv = list(sys.argv[1:] if argv is None else argv)
    command_line = [alias, *argv[1:]] if alias else [prog, *argv]  # as typed, for the provenance
    argv = _join_negative_values(argv)
    if argv and argv[0] in ("brake", "rig"):
        return forward(argv[0], argv[1:], prog, command_line)
    p = parser(prog)
    if alias and argv:
        p._subparsers._group_actions[0].choices[argv[0]].prog = alias
    args = p.parse_args(argv)
    try:
        if args.command == "build":
            return build(args.dest)
        if args.command == "validate":
            return validate(args.fmu)
        if args.command == "catalogue":
            from .catalogue_cmd import show
            return show(args.kind, args.name)
        if args.command == "plot":
            from .figures import draw
            if not Path(args.study).is_file():
                fail(f"plot: study file {args.study!r} does not exist")
            for path in draw(args.study, args.out):
                print(f"wrote {path}")
            return 0
        from .commands import map_command, sweep_command
        command = p._subparsers._group_actions[0].choices[args.command]  # its errors show its own usage
        if args.command == "map":
            return map_command(args, command, command_line)
        return sweep_command(args, command, command_line)
    except (HostError, StudyError, ValueError) as exc:
        fail(str(exc))
    except BrokenPipeError:  # `offroad-tire catalogue soils | head`: the reader has gone, nothing to report
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as exc:  # an output folder that is a file, a disk that is full, ...
        fail(f"{exc.strerror or exc}: {exc.filename}" if exc.filename else str(exc))


def forward(command: str, argv: list[str], prog: str, command_line: list[str]) -> int:
    """brake and rig take the example hosts' options and checks (brake.py, rig_cmd.py save their datasets)."""
    try:
        if command == "rig":
            from .rig_cmd import rig_command
            return rig_command(argv, f"{prog} rig", command_line)
        kinds = ("straight", "curve")
        if not argv or argv[0] not in kinds:
            usage = f"usage: {prog} brake {{straight,curve}} [options]"
            if argv and argv[0] in ("-h", "--help"):
                print(f"{usage}\n\none braking manoeuvre of the 4x4 on four FMU tires, saved as a dataset\n"
                      f"  {prog} brake straight --help\n  {prog} brake curve --help\n\n" + EPILOG["brake"])
                return 0
            print(f"{usage}\n{prog} brake: error: argument manoeuvre: invalid choice: {argv[0] if argv else ''!r} "
                  "(choose from 'straight', 'curve')", file=sys.stderr)
            raise SystemExit(2)
        from .brake import brake_command
        return brake_command(argv[0], argv[1:], f"{prog} brake {argv[0]}", command_line)
    except (HostError, StudyError, ValueError) as exc:
        fail(str(exc))
    except OSError as exc:
        fail(f"{exc.strerror or exc}: {exc.filename}" if exc.filename else str(exc))


def build(dest: str | None) -> int:
    script = REPO / "build_scripts" / "build_fmu.py"
    if not script.is_file():
        raise StudyError(f"{script} not found: `build` needs the source tree (an editable install of the repo)")
    return subprocess.run([sys.executable, str(script)] + (["--dest", dest] if dest else [])).returncode


def validate(fmu: str | None) -> int:
    from fmpy.validation import validate_fmu
    path = ensure_fmu(fmu)
    problems = validate_fmu(str(path))
    for line in problems:
        print(line)
    print(f"{path}: " + (f"{len(problems)} problem(s)" if problems else "valid, no messages"))
    return 1 if problems else 0


"""Curve braking (seed 001 section 3.5): settle on a 10 m circle under the path controller, then brake with the
controller still active. Braking distance along the path, path deviation, yaw rate and lateral forces.

    python -m example_hosts.curve_braking --soil dry_sand_seed000 --torque 800 --out out/curve
"""

from __future__ import annotations

from .cli import guarded
from .straight_braking import run_cli


@guarded
def main(argv=None):
    run_cli("curve", argv)


if __name__ == "__main__":
    main()

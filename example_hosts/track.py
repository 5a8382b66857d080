"""Host-side memory of the front wheels' tracks, so the rear wheels see the ground the front wheels rutted.

Each FMU instance remembers only its own track (docs/fmu.md "Terrain memory"); ruts made by another wheel reach
it through the inputs terrain.rut_depth / terrain.passes. The front wheels' outputs rut_depth and pass_count are
stored at their hub positions (a point every ``spacing`` of travel, in a hash grid); a rear wheel takes the values
of the nearest stored point if its centre is within ``reach`` of it, otherwise virgin ground (0, 0).
"""

from __future__ import annotations

import math


class TrackMemory:
    def __init__(self, reach: float, spacing: float = 0.02, cell: float = 0.25):
        self.reach, self.spacing, self.cell = reach, spacing, cell
        self.grid: dict[tuple[int, int], list[tuple[float, float, float, int]]] = {}
        self.last: dict[int, tuple[tuple[int, int], int]] = {}  # wheel -> (cell, index) of its latest point

    def _key(self, x: float, y: float) -> tuple[int, int]:
        return (math.floor(x / self.cell), math.floor(y / self.cell))

    def record(self, x: float, y: float, rut_depth: float, passes: int, wheel: int = 0) -> None:
        last = self.last.get(wheel)
        if last is not None:
            points = self.grid[last[0]]
            lx, ly, depth, count = points[last[1]]
            if math.hypot(x - lx, y - ly) < self.spacing:
                # same ground: keep the deepest rut and the highest pass count seen there
                points[last[1]] = (lx, ly, max(depth, rut_depth), max(count, passes))
                return
        key = self._key(x, y)
        points = self.grid.setdefault(key, [])
        points.append((x, y, rut_depth, passes))
        self.last[wheel] = (key, len(points) - 1)

    def lookup(self, x: float, y: float) -> tuple[float, int]:
        kx, ky = self._key(x, y)
        best, found = self.reach, (0.0, 0)
        for i in (kx - 1, kx, kx + 1):
            for j in (ky - 1, ky, ky + 1):
                for px, py, depth, count in self.grid.get((i, j), ()):
                    d = math.hypot(px - x, py - y)
                    if d <= best:
                        best, found = d, (depth, count)
        return found

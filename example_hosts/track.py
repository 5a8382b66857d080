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
        # only the cells the circle of ``reach`` around (x, y) overlaps (one to four of the 3 x 3 around its own
        # cell when reach < cell), in the same order: the nearest point, and the last of equals, as a full scan
        # gives. The margin keeps a point at exactly ``reach`` inside despite the rounding of x +- reach.
        margin = self.reach * (1.0 + 1e-9) + 1e-12
        cell, grid, hypot = self.cell, self.grid, math.hypot
        kx, ky = self._key(x, y)  # never beyond the 3 x 3 cells around (x, y) (reach > cell: still those only)
        best, found = self.reach, (0.0, 0)
        for i in range(max(kx - 1, math.floor((x - margin) / cell)), min(kx + 1, math.floor((x + margin) / cell)) + 1):
            for j in range(max(ky - 1, math.floor((y - margin) / cell)),
                           min(ky + 1, math.floor((y + margin) / cell)) + 1):
                for px, py, depth, count in grid.get((i, j), ()):
                    d = hypot(px - x, py - y)
                    if d <= best:
                        best, found = d, (depth, count)
        return found

"""Terrain loading: STL height surface → regular height grid → MuJoCo height field.

The seed loads a terrain STL and interpolates it onto a regular grid; we do the same:

* :func:`load_stl_height_grid` reads any STL that is a height surface z = f(x, y) (world
  coordinates, z up; a closed solid with a flat bottom works too, its top surface is used) and
  samples it on a regular grid by barycentric interpolation inside the mesh's own triangles.
* :class:`HeightGrid` is that grid, with height, slope and bounds queries.
* :func:`add_height_field` puts the grid into an ``mujoco.MjSpec`` as an hfield asset plus a static
  geom, placed so that MuJoCo's surface coincides with the grid in world coordinates.

**Triangulation.** MuJoCo splits every height-field cell into two triangles along the diagonal from
its (−x, −y) corner to its (+x, +y) corner (established with ``mj_ray`` against random grids: the
ray heights match that split to float32 precision and differ from bilinear interpolation by up to
a quarter of the cell's corner-height mismatch). :meth:`HeightGrid.height_at` interpolates
linearly in those same triangles, so it *is* MuJoCo's contact surface, not an approximation of it.
The terrain generator (``server.sim.mars_terrain``) writes its STL with the same split, so the STL,
the grid and MuJoCo all describe the same surface.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import overload

import mujoco
import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Largest grid side the default resolution picks for an irregular mesh.
_MAX_DEFAULT_SIDE = 4000
#: Grid points examined per rasterisation chunk (bounds memory use).
_CHUNK_CANDIDATES = 4_000_000
#: Barycentric tolerance: grid points this far outside a triangle (in barycentric units) count.
_BARY_TOL = 1e-9
#: z range [m] used for a perfectly flat grid (MuJoCo needs a positive hfield height).
_FLAT_Z_TOP_M = 1e-3


class TerrainError(ValueError):
    """A terrain file cannot be used (missing, unreadable, empty, not a height surface, ...)."""


@dataclass(frozen=True, eq=False)
class HeightGrid:
    """A regular height grid in world coordinates (z up).

    ``heights[j, i]`` is the ground height at ``(x0 + i * dx, y0 + j * dy)``: row index along +y,
    column index along +x; sample ``[0, 0]`` is the (−x, −y) corner. Between samples the surface
    is linear in the two triangles of each cell split along its (−x, −y)–(+x, +y) diagonal —
    exactly MuJoCo's height-field surface.

    The heights array is stored as a read-only float64 copy.
    """

    x0: float  #: x of sample [0, 0] [m]
    y0: float  #: y of sample [0, 0] [m]
    dx: float  #: column spacing [m]
    dy: float  #: row spacing [m]
    heights: FloatArray  #: (ny, nx) heights [m]

    def __post_init__(self) -> None:
        h = np.array(self.heights, dtype=np.float64, order="C", copy=True)
        if h.ndim != 2 or h.shape[0] < 2 or h.shape[1] < 2:
            raise ValueError(f"heights must be a 2-D array of at least 2 x 2, got {h.shape}")
        if not np.all(np.isfinite(h)):
            raise ValueError("heights must be finite")
        for key in ("x0", "y0", "dx", "dy"):
            value = float(getattr(self, key))
            if not math.isfinite(value):
                raise ValueError(f"{key} must be finite, got {value}")
            object.__setattr__(self, key, value)
        if self.dx <= 0 or self.dy <= 0:
            raise ValueError(f"dx and dy must be positive, got {self.dx}, {self.dy}")
        h.setflags(write=False)
        object.__setattr__(self, "heights", h)

    @classmethod
    def from_axes(cls, xs: ArrayLike, ys: ArrayLike, heights: ArrayLike) -> HeightGrid:
        """Build a grid from uniformly spaced axes ``xs`` (nx,), ``ys`` (ny,) [m] and heights
        (ny, nx) [m]."""
        ax = np.asarray(xs, dtype=np.float64)
        ay = np.asarray(ys, dtype=np.float64)
        h = np.asarray(heights, dtype=np.float64)
        if ax.ndim != 1 or ay.ndim != 1 or h.shape != (len(ay), len(ax)):
            raise ValueError(f"axes {ax.shape}, {ay.shape} do not match heights {h.shape}")
        if len(ax) < 2 or len(ay) < 2:
            raise ValueError("need at least 2 samples per axis")
        dx = (ax[-1] - ax[0]) / (len(ax) - 1)
        dy = (ay[-1] - ay[0]) / (len(ay) - 1)
        for name, axis, step in (("xs", ax, dx), ("ys", ay, dy)):
            if not step > 0 or np.max(np.abs(np.diff(axis) - step)) > 1e-6 * step:
                raise ValueError(f"{name} must be increasing and uniformly spaced")
        return cls(x0=float(ax[0]), y0=float(ay[0]), dx=float(dx), dy=float(dy), heights=h)

    # -- extents ---------------------------------------------------------------------------------

    @property
    def nx(self) -> int:
        """Number of columns (samples along x)."""
        return int(self.heights.shape[1])

    @property
    def ny(self) -> int:
        """Number of rows (samples along y)."""
        return int(self.heights.shape[0])

    @property
    def x1(self) -> float:
        """x of the last column [m]."""
        return self.x0 + (self.nx - 1) * self.dx

    @property
    def y1(self) -> float:
        """y of the last row [m]."""
        return self.y0 + (self.ny - 1) * self.dy

    @property
    def z_min(self) -> float:
        """Lowest height [m]."""
        return float(self.heights.min())

    @property
    def z_max(self) -> float:
        """Highest height [m]."""
        return float(self.heights.max())

    @property
    def xs(self) -> FloatArray:
        """Column x coordinates (nx,) [m]."""
        return np.arange(self.nx, dtype=np.float64) * self.dx + self.x0

    @property
    def ys(self) -> FloatArray:
        """Row y coordinates (ny,) [m]."""
        return np.arange(self.ny, dtype=np.float64) * self.dy + self.y0

    # -- queries ---------------------------------------------------------------------------------

    @overload
    def height_at(self, x: float, y: float) -> float: ...
    @overload
    def height_at(self, x: FloatArray, y: FloatArray | float) -> FloatArray: ...
    @overload
    def height_at(self, x: float, y: FloatArray) -> FloatArray: ...
    def height_at(self, x: ArrayLike, y: ArrayLike) -> float | FloatArray:
        """Ground height [m] at world (x, y) [m]; arrays broadcast.

        Linear in MuJoCo's two triangles per cell (see the class docstring); equal to the grid at
        its nodes and linear along cell edges. Points outside the grid take the height of the
        nearest point on its border (use :meth:`contains` to tell).
        """
        px = np.asarray(x, dtype=np.float64)
        py = np.asarray(y, dtype=np.float64)
        fx = np.clip((px - self.x0) / self.dx, 0.0, self.nx - 1.0)
        fy = np.clip((py - self.y0) / self.dy, 0.0, self.ny - 1.0)
        c = np.minimum(np.floor(fx).astype(np.intp), self.nx - 2)
        r = np.minimum(np.floor(fy).astype(np.intp), self.ny - 2)
        u = fx - c
        v = fy - r
        h = self.heights
        z00 = h[r, c]
        z01 = h[r, c + 1]  # +x neighbour
        z10 = h[r + 1, c]  # +y neighbour
        z11 = h[r + 1, c + 1]
        lower = z00 + u * (z01 - z00) + v * (z11 - z01)  # triangle (00, 01, 11): u >= v
        upper = z00 + v * (z10 - z00) + u * (z11 - z10)  # triangle (00, 11, 10): u < v
        z = np.where(u >= v, lower, upper)
        if z.ndim == 0:
            return float(z)
        return np.asarray(z, dtype=np.float64)

    @overload
    def contains(self, x: float, y: float, margin: float = 0.0) -> bool: ...
    @overload
    def contains(self, x: FloatArray, y: FloatArray | float, margin: float = 0.0) -> BoolArray: ...
    @overload
    def contains(self, x: float, y: FloatArray, margin: float = 0.0) -> BoolArray: ...
    def contains(self, x: ArrayLike, y: ArrayLike, margin: float = 0.0) -> bool | BoolArray:
        """True where (x, y) [m] lies on the grid at least ``margin`` [m] from its border
        (borders included)."""
        px = np.asarray(x, dtype=np.float64)
        py = np.asarray(y, dtype=np.float64)
        inside = (
            (px >= self.x0 + margin)
            & (px <= self.x1 - margin)
            & (py >= self.y0 + margin)
            & (py <= self.y1 - margin)
        )
        if inside.ndim == 0:
            return bool(inside)
        return np.asarray(inside, dtype=np.bool_)

    @overload
    def distance_to_edge(self, x: float, y: float) -> float: ...
    @overload
    def distance_to_edge(self, x: FloatArray, y: FloatArray | float) -> FloatArray: ...
    @overload
    def distance_to_edge(self, x: float, y: FloatArray) -> FloatArray: ...
    def distance_to_edge(self, x: ArrayLike, y: ArrayLike) -> float | FloatArray:
        """Signed distance [m] from (x, y) to the grid's border: positive inside (distance to the
        nearest edge), zero on it, negative outside (minus the distance to the rectangle)."""
        px = np.asarray(x, dtype=np.float64)
        py = np.asarray(y, dtype=np.float64)
        inner = np.minimum(
            np.minimum(px - self.x0, self.x1 - px), np.minimum(py - self.y0, self.y1 - py)
        )
        ox = np.maximum(np.maximum(self.x0 - px, px - self.x1), 0.0)
        oy = np.maximum(np.maximum(self.y0 - py, py - self.y1), 0.0)
        d = np.where(inner >= 0.0, inner, -np.hypot(ox, oy))
        if d.ndim == 0:
            return float(d)
        return np.asarray(d, dtype=np.float64)

    def gradient_at(self, x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Height gradient (∂z/∂x, ∂z/∂y) [m/m] at (x, y) [m] by central differences of
        :meth:`height_at` over ±1 grid spacing (one-sided at the border)."""
        px, py = np.broadcast_arrays(
            np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        )
        xp = np.minimum(px + self.dx, self.x1)
        xm = np.maximum(px - self.dx, self.x0)
        yp = np.minimum(py + self.dy, self.y1)
        ym = np.maximum(py - self.dy, self.y0)
        gx = (self.height_at(xp, py) - self.height_at(xm, py)) / (xp - xm)
        gy = (self.height_at(px, yp) - self.height_at(px, ym)) / (yp - ym)
        return np.asarray(gx, dtype=np.float64), np.asarray(gy, dtype=np.float64)

    @overload
    def slope_at(self, x: float, y: float) -> float: ...
    @overload
    def slope_at(self, x: FloatArray, y: FloatArray | float) -> FloatArray: ...
    @overload
    def slope_at(self, x: float, y: FloatArray) -> FloatArray: ...
    def slope_at(self, x: ArrayLike, y: ArrayLike) -> float | FloatArray:
        """Ground slope [rad] (angle between the surface normal and +z) at (x, y) [m], from
        :meth:`gradient_at`."""
        gx, gy = self.gradient_at(x, y)
        s = np.arctan(np.hypot(gx, gy))
        if s.ndim == 0:
            return float(s)
        return np.asarray(s, dtype=np.float64)

    def normal_at(self, x: ArrayLike, y: ArrayLike) -> FloatArray:
        """Unit upward surface normal(s), shape (..., 3), at (x, y) [m], from
        :meth:`gradient_at`."""
        gx, gy = self.gradient_at(x, y)
        n = np.stack([-gx, -gy, np.ones_like(gx)], axis=-1)
        return np.asarray(n / np.linalg.norm(n, axis=-1, keepdims=True), dtype=np.float64)


# ------------------------------------------------------------------------------------------------
# STL → grid


def _read_stl_triangles(path: Path) -> FloatArray:
    """Triangles (m, 3, 3) [m] of the STL at ``path``; raises TerrainError naming the file."""
    try:
        data = path.read_bytes()
    except FileNotFoundError as exc:
        raise TerrainError(f"terrain STL {path}: file not found") from exc
    except OSError as exc:
        raise TerrainError(f"terrain STL {path}: cannot read file ({exc})") from exc
    if not data:
        raise TerrainError(f"terrain STL {path}: file is empty")
    try:
        mesh = trimesh.load_mesh(io.BytesIO(data), file_type="stl", process=False)
    except Exception as exc:  # trimesh raises many types for malformed input
        raise TerrainError(
            f"terrain STL {path}: not a readable STL file ({type(exc).__name__}: {exc})"
        ) from exc
    if isinstance(mesh, trimesh.Scene):
        parts = [g for g in mesh.geometry.values() if isinstance(g, trimesh.Trimesh)]
        mesh = trimesh.util.concatenate(parts) if parts else None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise TerrainError(f"terrain STL {path}: the mesh has no triangles")
    tris = np.asarray(mesh.triangles, dtype=np.float64)
    if not np.all(np.isfinite(tris)):
        raise TerrainError(f"terrain STL {path}: the mesh has non-finite vertex coordinates")
    return tris


def _regular_axis(values: FloatArray) -> int | None:
    """Sample count if the sorted unique ``values`` are uniformly spaced, else None."""
    if len(values) < 2 or len(values) > 100_000:
        return None
    steps = np.diff(values)
    step = (values[-1] - values[0]) / (len(values) - 1)
    # STL coordinates are float32: allow their rounding on top of a relative tolerance.
    tol = max(1e-4 * step, 8.0 * float(np.finfo(np.float32).eps) * float(np.max(np.abs(values))))
    return len(values) if float(np.max(np.abs(steps - step))) <= tol else None


def _rasterize_top(
    tris: FloatArray, xs: FloatArray, ys: FloatArray
) -> tuple[FloatArray, BoolArray]:
    """Highest surface z over each grid node (ny, nx) by barycentric interpolation, and a mask of
    the nodes no triangle covers."""
    nx, ny = len(xs), len(ys)
    x0, y0 = xs[0], ys[0]
    dx = (xs[-1] - x0) / (nx - 1)
    dy = (ys[-1] - y0) / (ny - 1)
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    lo = np.minimum(np.minimum(a, b), c)
    hi = np.maximum(np.maximum(a, b), c)
    i_lo = np.clip(np.ceil((lo[:, 0] - x0) / dx - 1e-7), 0, nx - 1).astype(np.intp)
    i_hi = np.clip(np.floor((hi[:, 0] - x0) / dx + 1e-7), -1, nx - 1).astype(np.intp)
    j_lo = np.clip(np.ceil((lo[:, 1] - y0) / dy - 1e-7), 0, ny - 1).astype(np.intp)
    j_hi = np.clip(np.floor((hi[:, 1] - y0) / dy + 1e-7), -1, ny - 1).astype(np.intp)
    width = np.maximum(i_hi - i_lo + 1, 0)
    counts = width * np.maximum(j_hi - j_lo + 1, 0)

    top = np.full(nx * ny, -np.inf)
    cum = np.cumsum(counts)
    start = 0
    while start < len(tris):
        base = cum[start - 1] if start else 0
        stop = int(np.searchsorted(cum, base + _CHUNK_CANDIDATES, side="right"))
        stop = max(stop, start + 1)
        sel = np.arange(start, stop)
        n_sel = counts[sel]
        total = int(n_sel.sum())
        start = stop
        if total == 0:
            continue
        t = np.repeat(sel, n_sel)
        offset = np.arange(total) - np.repeat(np.cumsum(n_sel) - n_sel, n_sel)
        ii = i_lo[t] + offset % width[t]
        jj = j_lo[t] + offset // width[t]
        px = x0 + ii * dx
        py = y0 + jj * dy
        ax, ay = a[t, 0], a[t, 1]
        e1x, e1y = b[t, 0] - ax, b[t, 1] - ay
        e2x, e2y = c[t, 0] - ax, c[t, 1] - ay
        det = e1x * e2y - e1y * e2x
        qx, qy = px - ax, py - ay
        l1 = (qx * e2y - qy * e2x) / det
        l2 = (e1x * qy - e1y * qx) / det
        l0 = 1.0 - l1 - l2
        ok = (l0 >= -_BARY_TOL) & (l1 >= -_BARY_TOL) & (l2 >= -_BARY_TOL)
        z = l0 * a[t, 2] + l1 * b[t, 2] + l2 * c[t, 2]
        np.maximum.at(top, (jj * nx + ii)[ok], z[ok])
    missing = ~np.isfinite(top)
    return top.reshape(ny, nx), missing.reshape(ny, nx)


def load_stl_height_grid(
    path: str | os.PathLike[str],
    spacing_m: float | None = None,
    shape: tuple[int, int] | None = None,
    bounds: tuple[float, float, float, float] | None = None,
) -> HeightGrid:
    """Load an STL height surface and sample it on a regular grid.

    Args:
        path: the STL file (binary or ASCII), world coordinates [m], z up. Any mesh whose top
            surface is a height field works (a surface or a closed solid); where surfaces
            overlap in x-y the highest is used. Faces that are vertical (no x-y area) are ignored.
        spacing_m: wanted grid spacing [m]; the sample counts are rounded so the grid spans the
            bounds exactly (dx, dy are then within half a step of it).
        shape: ``(ny, nx)`` sample counts instead of a spacing (the seed used 100 x 100).
        bounds: ``(x_min, y_min, x_max, y_max)`` [m] to sample; default: the mesh's x-y extent.

    With neither ``spacing_m`` nor ``shape``: if the mesh vertices lie on a regular grid (as an
    STL written by ``server.sim.mars_terrain`` does) that grid is used, which reproduces the
    file's heights exactly (to float32); otherwise the spacing is the median x-y edge length,
    capped to at most 4000 samples a side.

    Raises:
        TerrainError: the file is missing, unreadable, empty, has non-finite coordinates, has no
            face with x-y area, or a grid point lies outside the mesh (the message names the
            file and the first such point).
        ValueError: both ``spacing_m`` and ``shape`` are given, or they or ``bounds`` are invalid.
    """
    if spacing_m is not None and shape is not None:
        raise ValueError("give spacing_m or shape, not both")
    if spacing_m is not None and not (math.isfinite(spacing_m) and spacing_m > 0):
        raise ValueError(f"spacing_m must be positive, got {spacing_m}")
    if shape is not None and (len(shape) != 2 or min(shape) < 2):
        raise ValueError(f"shape must be (ny, nx) with at least 2 each, got {shape}")
    if bounds is not None and not (
        len(bounds) == 4
        and all(math.isfinite(v) for v in bounds)
        and bounds[2] > bounds[0]
        and bounds[3] > bounds[1]
    ):
        raise ValueError(f"bounds must be finite (x_min, y_min, x_max, y_max), got {bounds}")

    file = Path(path)
    tris = _read_stl_triangles(file)
    e1 = tris[:, 1, :2] - tris[:, 0, :2]
    e2 = tris[:, 2, :2] - tris[:, 0, :2]
    area2 = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    span = float(np.ptp(tris[..., :2].reshape(-1, 2), axis=0).max())
    tris = tris[area2 > 1e-12 * span * span]
    if len(tris) == 0:
        raise TerrainError(f"terrain STL {file}: no face has x-y area (not a height surface)")
    verts = tris.reshape(-1, 3)
    if bounds is None:
        x0, y0 = float(verts[:, 0].min()), float(verts[:, 1].min())
        x1, y1 = float(verts[:, 0].max()), float(verts[:, 1].max())
    else:
        x0, y0, x1, y1 = (float(v) for v in bounds)
    if not (x1 > x0 and y1 > y0):
        raise TerrainError(f"terrain STL {file}: the mesh has no x-y extent")

    if shape is not None:
        ny, nx = int(shape[0]), int(shape[1])
    elif spacing_m is not None:
        nx = max(round((x1 - x0) / spacing_m), 1) + 1
        ny = max(round((y1 - y0) / spacing_m), 1) + 1
    else:
        ux = np.unique(verts[:, 0])
        uy = np.unique(verts[:, 1])
        native = (_regular_axis(ux), _regular_axis(uy))
        if bounds is None and native[0] is not None and native[1] is not None:
            nx, ny = native[0], native[1]
        else:
            e3 = e2 - e1
            edges = np.concatenate([np.hypot(*e1.T), np.hypot(*e2.T), np.hypot(*e3.T)])
            step = float(np.median(edges[edges > 0]))
            step = max(
                step, (x1 - x0) / (_MAX_DEFAULT_SIDE - 1), (y1 - y0) / (_MAX_DEFAULT_SIDE - 1)
            )
            nx = max(round((x1 - x0) / step), 1) + 1
            ny = max(round((y1 - y0) / step), 1) + 1
    xs = np.linspace(x0, x1, nx)
    ys = np.linspace(y0, y1, ny)
    heights, missing = _rasterize_top(tris, xs, ys)
    if missing.any():
        j, i = np.argwhere(missing)[0]
        raise TerrainError(
            f"terrain STL {file}: {int(missing.sum())} of {nx * ny} grid points are not over "
            f"the mesh, e.g. ({xs[i]:.4g}, {ys[j]:.4g}) m; is it a height surface covering "
            f"x {x0:.4g}..{x1:.4g}, y {y0:.4g}..{y1:.4g} m?"
        )
    return HeightGrid(
        x0=x0, y0=y0, dx=(x1 - x0) / (nx - 1), dy=(y1 - y0) / (ny - 1), heights=heights
    )


# ------------------------------------------------------------------------------------------------
# grid → MuJoCo


def add_height_field(
    spec: mujoco.MjSpec,
    grid: HeightGrid,
    name: str = "terrain",
    base_thickness_m: float = 1.0,
    friction: Sequence[float] = (0.8, 0.005, 0.0001),
) -> tuple[mujoco.MjsHField, mujoco.MjsGeom]:
    """Add ``grid`` to ``spec`` as a height-field asset and a static geom on the worldbody.

    The hfield has ``nrow = grid.ny``, ``ncol = grid.nx`` (row 0 at −y, column 0 at −x),
    ``size = [rx, ry, z_top, z_base]`` with ``rx = (x1 − x0) / 2``, ``ry = (y1 − y0) / 2``,
    ``z_top = z_max − z_min`` (1 mm for a flat grid) and ``z_base = base_thickness_m``, and its
    data are the heights normalised to [0, 1]. The geom (same ``name``) sits at
    ``(grid centre x, grid centre y, z_min)`` with identity orientation, so MuJoCo's surface is
    :meth:`HeightGrid.height_at` in world coordinates (to MuJoCo's float32 storage: about
    ``(z_max − z_min) · 1e-7`` m). The solid extends ``base_thickness_m`` below ``z_min``.

    Args:
        spec: the model being built. Height fields involve no angles, but note that ``MjSpec``
            defaults to degrees: set ``spec.compiler.degree = False`` for the rest of the model.
        grid: the terrain.
        name: name of both the hfield asset and the geom.
        base_thickness_m: depth of the solid below the lowest point [m] (> 0).
        friction: the geom's (sliding, torsional, rolling) friction; sliding μ = 0.8 by default.

    Returns:
        ``(hfield, geom)``: the ``MjsHField`` and ``MjsGeom`` added.
    """
    if not (math.isfinite(base_thickness_m) and base_thickness_m > 0):
        raise ValueError(f"base_thickness_m must be positive, got {base_thickness_m}")
    fr = [float(f) for f in friction]
    if len(fr) != 3 or not all(math.isfinite(f) and f >= 0 for f in fr):
        raise ValueError(f"friction must be 3 non-negative numbers, got {friction}")
    z_min, z_max = grid.z_min, grid.z_max
    z_range = z_max - z_min
    if z_range > 0:
        normalised = (grid.heights - z_min) / z_range
        z_top = z_range
    else:
        normalised = np.zeros_like(grid.heights)
        z_top = _FLAT_Z_TOP_M
    hfield = spec.add_hfield(
        name=name,
        nrow=grid.ny,
        ncol=grid.nx,
        size=[0.5 * (grid.x1 - grid.x0), 0.5 * (grid.y1 - grid.y0), z_top, base_thickness_m],
        userdata=normalised.ravel().tolist(),
    )
    geom = spec.worldbody.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_HFIELD,
        hfieldname=name,
        pos=[0.5 * (grid.x0 + grid.x1), 0.5 * (grid.y0 + grid.y1), z_min],
        friction=fr,
    )
    return hfield, geom

"""Deterministic generator of the Mars-like terrain shipped as ``scenarios/terrain/mars_yard.stl``.

The terrain is a height surface z = f(x, y) in world coordinates (z up) made of layers:

1. **base**: a smooth thin-plate-spline surface fitted (with smoothing) to the ``z_m`` column of
   the mission paths ``scenarios/paths/path1.csv`` and ``path2.csv``, so the ground along the paths
   has the original's relief (path 2 climbs about 2 m);
2. **noise**: a few octaves of smooth random ripples (sums of plane waves with random directions
   and phases; wavelengths of metres to tens of metres, amplitudes of cm to dm);
3. **craters**: bowls with a raised rim, 3–10 m across, 0.3–1 m deep;
4. **rocks**: rounded bumps 0.2–0.8 m across and 0.05–0.4 m high, kept away from the paths;
5. **pebbles**: low, wide bumps (at most 0.06 m high) anywhere, so the ground under the wheels is
   uneven enough to work the rocker-bogie suspension. Their steepness is capped so that they do not
   push the local slope over :data:`PEBBLE_SLOPE_CAP_RAD`.

Craters and rocks stay at least :data:`PATH_CLEARANCE_M` away from both paths' polylines and
:data:`SAMPLE_CLEARANCE_M` away from the sample site; near the sample only very low pebbles remain.

Every layer is a continuous function of (x, y) and every random draw depends only on the seed (not
on the grid), so another ``--spacing`` samples the same terrain more finely or coarsely.

Run ``python -m server.sim.mars_terrain [--seed 2026] [--out scenarios/terrain/mars_yard.stl]
[--spacing 0.25]`` to regenerate the shipped file.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.interpolate import RBFInterpolator

FloatArray = NDArray[np.float64]

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_PATH_FILES: tuple[Path, ...] = (
    REPO_ROOT / "scenarios" / "paths" / "path1.csv",
    REPO_ROOT / "scenarios" / "paths" / "path2.csv",
)
DEFAULT_OUT = REPO_ROOT / "scenarios" / "terrain" / "mars_yard.stl"

DEFAULT_SEED = 2026
DEFAULT_SPACING_M = 0.25
#: (x_min, y_min, x_max, y_max) [m] of the generated terrain in world coordinates.
DEFAULT_BOUNDS: tuple[float, float, float, float] = (40.0, 15.0, 95.0, 55.0)
#: Sample site (x, y) [m] the arm picks from.
SAMPLE_XY: tuple[float, float] = (72.3, 30.47)

#: Craters and rocks keep at least this far from both paths' polylines [m].
PATH_CLEARANCE_M = 2.5
#: Craters and rocks keep at least this far from the sample site [m].
SAMPLE_CLEARANCE_M = 3.0
#: No pebble closer than this to the sample site [m]; between this and SAMPLE_CLEARANCE_M pebbles
#: are at most SAMPLE_PEBBLE_MAX_M high.
SAMPLE_BARE_RADIUS_M = 1.0
SAMPLE_PEBBLE_MAX_M = 0.03
#: Pebbles are never higher than this [m].
PEBBLE_MAX_HEIGHT_M = 0.06
#: A pebble is made low enough that its flank plus the slope under it stays below this [rad].
PEBBLE_SLOPE_CAP_RAD = math.radians(14.0)

#: Smoothing of the thin-plate-spline base fit [m²]; larger = smoother, flatter slopes.
BASE_SMOOTHING = 300.0
#: Noise octaves: (nominal wavelength [m], RMS amplitude [m]).
NOISE_OCTAVES: tuple[tuple[float, float], ...] = (
    (40.0, 0.10),
    (16.0, 0.035),
    (6.0, 0.012),
    (2.5, 0.004),
)
NOISE_WAVES_PER_OCTAVE = 10

CRATER_COUNT = 6
CRATER_DIAMETER_RANGE_M = (3.0, 10.0)
CRATER_DEPTH_RANGE_M = (0.3, 1.0)
#: Outer edge of a crater's ejecta skirt, in rim radii.
CRATER_SKIRT_RADII = 1.8

ROCK_COUNT = 260
ROCKS_PER_CRATER = 12
ROCK_DIAMETER_RANGE_M = (0.2, 0.8)
ROCK_HEIGHT_RANGE_M = (0.05, 0.4)

PEBBLE_DENSITY_PER_M2 = 1.0
PEBBLE_DIAMETER_RANGE_M = (0.4, 1.2)


@dataclass(frozen=True)
class Crater:
    """A crater: floor ``depth_m`` below the surrounding ground, rim ``rim_m`` above it."""

    x: float  #: centre [m]
    y: float  #: centre [m]
    radius_m: float  #: rim radius [m]
    depth_m: float  #: floor below the surrounding ground [m]
    rim_m: float  #: rim crest above the surrounding ground [m]

    @property
    def outer_radius_m(self) -> float:
        """Radius beyond which the crater does not change the ground [m]."""
        return CRATER_SKIRT_RADII * self.radius_m


@dataclass(frozen=True)
class Bump:
    """A rounded bump (rock or pebble) of height ``height_m`` over a disc of ``radius_m``."""

    x: float  #: centre [m]
    y: float  #: centre [m]
    radius_m: float  #: footprint radius [m]
    height_m: float  #: peak height above the ground [m]


@dataclass(frozen=True)
class TerrainLayers:
    """The sampled terrain, layer by layer, on the grid ``xs`` × ``ys``.

    Arrays have shape (ny, nx): row index along +y, column index along +x.
    """

    xs: FloatArray  #: column x coordinates [m], increasing
    ys: FloatArray  #: row y coordinates [m], increasing
    base: FloatArray  #: smooth base fitted to the paths' heights [m]
    noise: FloatArray  #: smooth multi-octave noise [m]
    craters: FloatArray  #: crater relief (negative bowls, positive rims) [m]
    rocks: FloatArray  #: rock bumps [m] (>= 0)
    pebbles: FloatArray  #: pebble bumps [m] (>= 0)
    crater_list: tuple[Crater, ...]
    rock_list: tuple[Bump, ...]
    pebble_list: tuple[Bump, ...]

    @property
    def smooth(self) -> FloatArray:
        """Ground without craters, rocks and pebbles: base + noise [m]."""
        return self.base + self.noise

    @property
    def bumps(self) -> FloatArray:
        """Rocks and pebbles combined (their maximum where they overlap) [m]."""
        return np.maximum(self.rocks, self.pebbles)

    @property
    def heights(self) -> FloatArray:
        """The terrain height [m]."""
        return self.base + self.noise + self.craters + self.bumps


# ----------------------------------------------------------------------------------------------
# Paths


def load_path_csv(path: str | os.PathLike[str]) -> FloatArray:
    """Read a path CSV with columns ``x_m,y_m,z_m`` into an (n, 3) array [m]."""
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValueError(f"{path}: no waypoints")
    try:
        pts = np.array([[float(r["x_m"]), float(r["y_m"]), float(r["z_m"])] for r in rows])
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path}: expected numeric columns x_m,y_m,z_m ({exc})") from exc
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"{path}: non-finite waypoint values")
    return pts


def load_default_paths() -> tuple[FloatArray, ...]:
    """The two mission paths shipped in ``scenarios/paths`` as (n, 3) arrays [m]."""
    return tuple(load_path_csv(p) for p in DEFAULT_PATH_FILES)


def distance_to_polylines(
    x: FloatArray, y: FloatArray, polylines: Sequence[FloatArray]
) -> FloatArray:
    """Distance [m] in the x-y plane from points (x, y) to the nearest of the polylines.

    Each polyline is an (n, >=2) array of vertices; only columns 0 and 1 are used.
    """
    px = np.asarray(x, dtype=np.float64)
    py = np.asarray(y, dtype=np.float64)
    best = np.full(np.broadcast(px, py).shape, np.inf)
    for line in polylines:
        v = np.asarray(line, dtype=np.float64)[:, :2]
        if len(v) == 1:
            best = np.minimum(best, np.hypot(px - v[0, 0], py - v[0, 1]))
            continue
        for (ax, ay), (bx, by) in itertools.pairwise(v):
            ex, ey = bx - ax, by - ay
            seg2 = ex * ex + ey * ey
            t = np.zeros_like(best) if seg2 == 0.0 else ((px - ax) * ex + (py - ay) * ey) / seg2
            t = np.clip(t, 0.0, 1.0)
            best = np.minimum(best, np.hypot(px - (ax + t * ex), py - (ay + t * ey)))
    return best


def _keepout_distance(
    x: FloatArray | float, y: FloatArray | float, paths: Sequence[FloatArray]
) -> tuple[FloatArray, FloatArray]:
    """(distance to the paths, distance to the sample) [m]."""
    px = np.atleast_1d(np.asarray(x, dtype=np.float64))
    py = np.atleast_1d(np.asarray(y, dtype=np.float64))
    return distance_to_polylines(px, py, paths), np.hypot(px - SAMPLE_XY[0], py - SAMPLE_XY[1])


# ----------------------------------------------------------------------------------------------
# Continuous layers


class _SmoothGround:
    """Base surface + noise as continuous functions of (x, y)."""

    def __init__(self, rng: np.random.Generator, paths: Sequence[FloatArray]) -> None:
        pts = np.vstack([np.asarray(p, dtype=np.float64)[:, :3] for p in paths])
        # The two paths share their first waypoints: drop exact duplicates.
        pts = np.unique(np.round(pts, 9), axis=0)
        waves: list[tuple[float, float, float, float]] = []
        for wavelength, rms in NOISE_OCTAVES:
            n = NOISE_WAVES_PER_OCTAVE
            theta = rng.uniform(0.0, 2.0 * np.pi, n)
            lam = wavelength * np.exp(rng.uniform(np.log(0.8), np.log(1.25), n))
            phase = rng.uniform(0.0, 2.0 * np.pi, n)
            amp = rms * math.sqrt(2.0 / n)  # n waves of amplitude a have RMS a * sqrt(n / 2)
            for th, la, ph in zip(theta, lam, phase, strict=True):
                k = 2.0 * np.pi / la
                waves.append((amp, k * math.cos(th), k * math.sin(th), ph))
        self._waves = np.array(waves)
        # Fit the base to the waypoint heights minus the noise there, so that base + noise follows
        # the original heights as closely as the smoothing allows.
        target = pts[:, 2] - self.noise(pts[:, 0], pts[:, 1])
        self._base = RBFInterpolator(
            pts[:, :2], target, kernel="thin_plate_spline", smoothing=BASE_SMOOTHING, degree=1
        )

    def base(self, x: FloatArray, y: FloatArray) -> FloatArray:
        pts = np.column_stack([np.ravel(x), np.ravel(y)])
        return np.asarray(self._base(pts), dtype=np.float64).reshape(np.shape(x))

    def noise(self, x: FloatArray, y: FloatArray) -> FloatArray:
        out = np.zeros(np.shape(x))
        for amp, kx, ky, ph in self._waves:
            out += amp * np.cos(kx * x + ky * y + ph)
        return out


def _crater_relief(c: Crater, x: FloatArray, y: FloatArray) -> FloatArray:
    """Crater relief at (x, y): parabolic bowl inside the rim, smooth ejecta skirt outside [m]."""
    s = np.hypot(x - c.x, y - c.y) / c.radius_m
    inner = -c.depth_m + (c.depth_m + c.rim_m) * s * s
    t = np.clip((s - 1.0) / (CRATER_SKIRT_RADII - 1.0), 0.0, 1.0)
    outer = c.rim_m * (1.0 - 3.0 * t * t + 2.0 * t * t * t)
    return np.where(s <= 1.0, inner, outer)


def _craters_at(craters: Sequence[Crater], x: FloatArray, y: FloatArray) -> FloatArray:
    out = np.zeros(np.shape(x))
    for c in craters:
        out += _crater_relief(c, x, y)
    return out


def _rock_profile(s: FloatArray) -> FloatArray:
    """Rounded boulder (half spheroid) of unit height over s = r / radius in [0, 1]."""
    return np.sqrt(np.clip(1.0 - s * s, 0.0, None))


def _pebble_profile(s: FloatArray) -> FloatArray:
    """Smooth low bump (cos²) of unit height over s in [0, 1]; max slope π / 2 per radius."""
    return np.where(s < 1.0, np.cos(0.5 * np.pi * np.clip(s, 0.0, 1.0)) ** 2, 0.0)


# ----------------------------------------------------------------------------------------------
# Random features


def _inside(x: float, y: float, bounds: tuple[float, float, float, float], margin: float) -> bool:
    return bool(
        bounds[0] + margin <= x <= bounds[2] - margin
        and bounds[1] + margin <= y <= bounds[3] - margin
    )


def _place_craters(
    rng: np.random.Generator,
    paths: Sequence[FloatArray],
    bounds: tuple[float, float, float, float],
) -> list[Crater]:
    craters: list[Crater] = []
    lo, hi = CRATER_DIAMETER_RANGE_M
    for _ in range(200 * CRATER_COUNT):
        if len(craters) == CRATER_COUNT:
            break
        diameter = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
        radius = 0.5 * diameter
        depth = float(
            np.clip(rng.uniform(0.1, 0.2) * diameter, *CRATER_DEPTH_RANGE_M)  # depth/diameter
        )
        rim = float(rng.uniform(0.15, 0.3) * depth)
        x = float(rng.uniform(bounds[0], bounds[2]))
        y = float(rng.uniform(bounds[1], bounds[3]))
        cand = Crater(x, y, radius, depth, rim)
        r_out = cand.outer_radius_m
        if not _inside(x, y, bounds, radius):
            continue
        d_path, d_sample = _keepout_distance(x, y, paths)
        if d_path[0] < PATH_CLEARANCE_M + r_out or d_sample[0] < SAMPLE_CLEARANCE_M + r_out:
            continue
        if any(math.hypot(x - c.x, y - c.y) < r_out + c.outer_radius_m for c in craters):
            continue
        craters.append(cand)
    return craters


def _place_rocks(
    rng: np.random.Generator,
    paths: Sequence[FloatArray],
    bounds: tuple[float, float, float, float],
    craters: Sequence[Crater],
) -> list[Bump]:
    n_scatter = ROCK_COUNT
    n_ejecta = ROCKS_PER_CRATER * len(craters)
    # Candidate centres: uniform scatter, plus ejecta around each crater's rim.
    cx = list(rng.uniform(bounds[0], bounds[2], n_scatter))
    cy = list(rng.uniform(bounds[1], bounds[3], n_scatter))
    for c in craters:
        ang = rng.uniform(0.0, 2.0 * np.pi, ROCKS_PER_CRATER)
        dist = c.radius_m * rng.uniform(1.0, CRATER_SKIRT_RADII + 0.5, ROCKS_PER_CRATER)
        cx.extend(c.x + dist * np.cos(ang))
        cy.extend(c.y + dist * np.sin(ang))
    n = n_scatter + n_ejecta
    d_lo, d_hi = ROCK_DIAMETER_RANGE_M
    diameter = d_lo + (d_hi - d_lo) * rng.uniform(0.0, 1.0, n) ** 2  # many small, few large
    height = np.clip(diameter * rng.uniform(0.25, 0.55, n), *ROCK_HEIGHT_RANGE_M)
    x = np.array(cx)
    y = np.array(cy)
    radius = 0.5 * diameter
    d_path, d_sample = _keepout_distance(x, y, paths)
    keep = (
        (d_path >= PATH_CLEARANCE_M + radius)
        & (d_sample >= SAMPLE_CLEARANCE_M + radius)
        & (x >= bounds[0])
        & (x <= bounds[2])
        & (y >= bounds[1])
        & (y <= bounds[3])
    )
    return [
        Bump(float(x[i]), float(y[i]), float(radius[i]), float(height[i]))
        for i in np.flatnonzero(keep)
    ]


def _place_pebbles(
    rng: np.random.Generator,
    paths: Sequence[FloatArray],
    bounds: tuple[float, float, float, float],
    ground: _SmoothGround,
    craters: Sequence[Crater],
) -> list[Bump]:
    area = (bounds[2] - bounds[0]) * (bounds[3] - bounds[1])
    n = round(PEBBLE_DENSITY_PER_M2 * area)
    x = rng.uniform(bounds[0], bounds[2], n)
    y = rng.uniform(bounds[1], bounds[3], n)
    d_lo, d_hi = PEBBLE_DIAMETER_RANGE_M
    radius = 0.5 * rng.uniform(d_lo, d_hi, n)
    height = rng.uniform(0.01, PEBBLE_MAX_HEIGHT_M, n)

    # Cap the pebble's flank slope (π/2 · h / r for the cos² profile) so that, added to the slope
    # of the ground under it, it stays below PEBBLE_SLOPE_CAP_RAD.
    def smooth_z(px: FloatArray, py: FloatArray) -> FloatArray:
        return ground.base(px, py) + ground.noise(px, py) + _craters_at(craters, px, py)

    e = 0.05
    gx = (smooth_z(x + e, y) - smooth_z(x - e, y)) / (2 * e)
    gy = (smooth_z(x, y + e) - smooth_z(x, y - e)) / (2 * e)
    allowed = np.clip(math.tan(PEBBLE_SLOPE_CAP_RAD) - np.hypot(gx, gy), 0.0, None)
    height = np.minimum(height, allowed * radius * 2.0 / np.pi)

    # Gentle ground at the sample site.
    d_sample = np.hypot(x - SAMPLE_XY[0], y - SAMPLE_XY[1])
    near = d_sample < SAMPLE_CLEARANCE_M + radius
    height = np.where(near, np.minimum(height, SAMPLE_PEBBLE_MAX_M), height)
    keep = (d_sample >= SAMPLE_BARE_RADIUS_M + radius) & (height >= 0.005)
    return [
        Bump(float(x[i]), float(y[i]), float(radius[i]), float(height[i]))
        for i in np.flatnonzero(keep)
    ]


def _stamp(
    layer: FloatArray,
    xs: FloatArray,
    ys: FloatArray,
    bumps: Sequence[Bump],
    profile: str,
) -> None:
    """Add bumps into ``layer`` in place, combining overlaps by their maximum."""
    for b in bumps:
        i0, i1 = np.searchsorted(xs, [b.x - b.radius_m, b.x + b.radius_m], side="left")
        j0, j1 = np.searchsorted(ys, [b.y - b.radius_m, b.y + b.radius_m], side="left")
        i1 = min(int(i1) + 1, len(xs))
        j1 = min(int(j1) + 1, len(ys))
        if i0 >= i1 or j0 >= j1:
            continue
        gx, gy = np.meshgrid(xs[i0:i1], ys[j0:j1])
        s = np.hypot(gx - b.x, gy - b.y) / b.radius_m
        shape = _rock_profile(s) if profile == "rock" else _pebble_profile(s)
        window = layer[j0:j1, i0:i1]
        np.maximum(window, b.height_m * shape, out=window)


# ----------------------------------------------------------------------------------------------
# Public API


def grid_axes(
    bounds: tuple[float, float, float, float] = DEFAULT_BOUNDS,
    spacing_m: float = DEFAULT_SPACING_M,
) -> tuple[FloatArray, FloatArray]:
    """Grid axes (xs, ys) [m] starting at (x_min, y_min) with the given spacing.

    The grid covers at least ``bounds`` (the last sample may lie past x_max / y_max when the extent
    is not a multiple of the spacing).
    """
    if not (math.isfinite(spacing_m) and spacing_m > 0):
        raise ValueError(f"spacing_m must be positive, got {spacing_m}")
    x0, y0, x1, y1 = bounds
    if not (x1 > x0 and y1 > y0):
        raise ValueError(f"bounds must be (x_min, y_min, x_max, y_max), got {bounds}")
    nx = math.ceil((x1 - x0) / spacing_m - 1e-9) + 1
    ny = math.ceil((y1 - y0) / spacing_m - 1e-9) + 1
    xs = np.arange(nx, dtype=np.float64) * spacing_m + x0
    ys = np.arange(ny, dtype=np.float64) * spacing_m + y0
    return xs, ys


def generate_layers(
    seed: int = DEFAULT_SEED,
    spacing_m: float = DEFAULT_SPACING_M,
    bounds: tuple[float, float, float, float] = DEFAULT_BOUNDS,
    paths: Sequence[FloatArray] | None = None,
) -> TerrainLayers:
    """Generate the terrain layer by layer on a regular grid.

    Args:
        seed: seed of ``numpy.random.default_rng``; the same seed gives the same terrain.
        spacing_m: grid spacing [m] (x and y).
        bounds: (x_min, y_min, x_max, y_max) [m] to cover.
        paths: (n, 3) waypoint arrays (x, y, z [m]) the base surface is fitted to and the
            craters and rocks keep clear of; default: the two shipped mission paths.
    """
    path_list = list(load_default_paths() if paths is None else paths)
    if not path_list:
        raise ValueError("at least one path is needed to fit the base surface")
    noise_rng, crater_rng, rock_rng, pebble_rng = np.random.default_rng(seed).spawn(4)

    xs, ys = grid_axes(bounds, spacing_m)
    gx, gy = np.meshgrid(xs, ys)
    ground = _SmoothGround(noise_rng, path_list)
    craters = _place_craters(crater_rng, path_list, bounds)
    rocks = _place_rocks(rock_rng, path_list, bounds, craters)
    pebbles = _place_pebbles(pebble_rng, path_list, bounds, ground, craters)

    rock_layer = np.zeros(gx.shape)
    _stamp(rock_layer, xs, ys, rocks, "rock")
    pebble_layer = np.zeros(gx.shape)
    _stamp(pebble_layer, xs, ys, pebbles, "pebble")
    return TerrainLayers(
        xs=xs,
        ys=ys,
        base=ground.base(gx, gy),
        noise=ground.noise(gx, gy),
        craters=_craters_at(craters, gx, gy),
        rocks=rock_layer,
        pebbles=pebble_layer,
        crater_list=tuple(craters),
        rock_list=tuple(rocks),
        pebble_list=tuple(pebbles),
    )


def generate_heights(
    seed: int = DEFAULT_SEED,
    spacing_m: float = DEFAULT_SPACING_M,
    bounds: tuple[float, float, float, float] = DEFAULT_BOUNDS,
    paths: Sequence[FloatArray] | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Generate the terrain heights on a regular grid.

    See :func:`generate_layers` for the arguments.

    Returns:
        ``(xs, ys, Z)``: column x coordinates (nx,) [m], row y coordinates (ny,) [m], and heights
        ``Z`` of shape (ny, nx) [m] with ``Z[j, i]`` at ``(xs[i], ys[j])``.
    """
    layers = generate_layers(seed, spacing_m, bounds, paths)
    return layers.xs, layers.ys, layers.heights


def height_grid_mesh(xs: FloatArray, ys: FloatArray, heights: FloatArray) -> trimesh.Trimesh:
    """Triangulate a height grid into a mesh with upward normals.

    Each cell is split along its (−x, −y)–(+x, +y) diagonal, the same split MuJoCo uses for its
    height fields, so the mesh, the loaded grid and MuJoCo's surface agree exactly.
    """
    xs = np.asarray(xs, dtype=np.float64)
    ys = np.asarray(ys, dtype=np.float64)
    z = np.asarray(heights, dtype=np.float64)
    if z.ndim != 2:
        raise ValueError(f"heights must be 2-D, got shape {z.shape}")
    ny, nx = z.shape
    if xs.shape != (nx,) or ys.shape != (ny,) or nx < 2 or ny < 2:
        raise ValueError(f"axes {xs.shape}, {ys.shape} do not match heights {z.shape}")
    if not np.all(np.isfinite(z)):
        raise ValueError("heights must be finite")
    gx, gy = np.meshgrid(xs, ys)
    vertices = np.column_stack([gx.ravel(), gy.ravel(), z.ravel()])
    idx = np.arange(ny * nx).reshape(ny, nx)
    v00 = idx[:-1, :-1].ravel()
    v01 = idx[:-1, 1:].ravel()  # +x
    v10 = idx[1:, :-1].ravel()  # +y
    v11 = idx[1:, 1:].ravel()
    faces = np.concatenate(
        [np.column_stack([v00, v01, v11]), np.column_stack([v00, v11, v10])], axis=0
    )
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)


def write_height_stl(
    path: str | os.PathLike[str], xs: FloatArray, ys: FloatArray, heights: FloatArray
) -> int:
    """Write the height grid as a binary STL (float32 coordinates); returns the size [bytes].

    The file is written to a temporary name and moved into place; parent folders are created.
    """
    mesh = height_grid_mesh(xs, ys, heights)
    data = mesh.export(file_type="stl")
    if not isinstance(data, bytes):
        raise TypeError("trimesh did not export binary STL bytes")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return len(data)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: generate the terrain and write it as a binary STL."""
    parser = argparse.ArgumentParser(
        prog="python -m server.sim.mars_terrain", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED, help="random seed")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="STL file to write")
    parser.add_argument("--spacing", type=float, default=DEFAULT_SPACING_M, help="grid spacing [m]")
    args = parser.parse_args(argv)
    layers = generate_layers(seed=args.seed, spacing_m=args.spacing)
    z = layers.heights
    size = write_height_stl(args.out, layers.xs, layers.ys, z)
    print(
        f"wrote {args.out}: {size} bytes, grid {len(layers.xs)} x {len(layers.ys)}, "
        f"x {layers.xs[0]:g}..{layers.xs[-1]:g} m, y {layers.ys[0]:g}..{layers.ys[-1]:g} m, "
        f"z {z.min():.3f}..{z.max():.3f} m, {len(layers.crater_list)} craters, "
        f"{len(layers.rock_list)} rocks, {len(layers.pebble_list)} pebbles"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

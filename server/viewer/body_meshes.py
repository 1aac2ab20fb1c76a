"""Triangle meshes of the rover's bodies, built from the compiled MuJoCo model's geoms.

Each moving body (everything but the world and the terrain) becomes a few meshes in its own
frame, one per colour: the boxes, cylinders, capsules and spheres MuJoCo simulates, at their
``geom_pos``/``geom_quat`` in the body and with their ``geom_rgba``. Invisible geoms (alpha 0)
are left out. The viewer then only moves one frame per body: ``data.xpos``/``data.xquat``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh
from numpy.typing import NDArray

_SECTIONS = 16
"""Facets around cylinders and capsules: round enough at a wheel's size, few triangles."""


@dataclass(frozen=True)
class MeshPart:
    """One colour of one body: vertices [m] in the body frame, faces, and an RGB colour."""

    vertices: NDArray[np.float32]
    faces: NDArray[np.uint32]
    rgb: tuple[int, int, int]


@dataclass(frozen=True)
class BodyMesh:
    """A body's name, id and mesh parts."""

    body_id: int
    name: str
    parts: tuple[MeshPart, ...]


def _primitive(kind: int, size: NDArray[np.float64]) -> trimesh.Trimesh | None:
    """The geom's shape at the origin, axis along z (MuJoCo's convention); None if unsupported."""
    g = mujoco.mjtGeom
    shape: trimesh.Trimesh
    if kind == g.mjGEOM_BOX:
        shape = trimesh.creation.box(extents=2.0 * size[:3])
    elif kind == g.mjGEOM_SPHERE:
        shape = trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    elif kind == g.mjGEOM_ELLIPSOID:
        shape = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
        shape.apply_transform(np.diag([*size[:3], 1.0]))
    elif kind == g.mjGEOM_CYLINDER:
        shape = trimesh.creation.cylinder(radius=size[0], height=2.0 * size[1], sections=_SECTIONS)
    elif kind == g.mjGEOM_CAPSULE:
        shape = trimesh.creation.capsule(
            radius=size[0], height=2.0 * size[1], count=(_SECTIONS, _SECTIONS // 2)
        )
    else:
        return None
    return shape


def geom_mesh(model: mujoco.MjModel, geom: int) -> trimesh.Trimesh | None:
    """Geom ``geom`` as a mesh in its body's frame, or None (a height field, plane or mesh)."""
    shape = _primitive(int(model.geom_type[geom]), np.asarray(model.geom_size[geom]))
    if shape is None:
        return None
    transform = np.eye(4)
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, np.asarray(model.geom_quat[geom], dtype=np.float64))
    transform[:3, :3] = rotation.reshape(3, 3)
    transform[:3, 3] = model.geom_pos[geom]
    shape.apply_transform(transform)
    return shape


def body_meshes(model: mujoco.MjModel) -> list[BodyMesh]:
    """Every body with a visible geom, its geoms merged into one mesh per colour."""
    by_body: dict[int, dict[tuple[int, int, int], list[trimesh.Trimesh]]] = {}
    for geom in range(model.ngeom):
        body = int(model.geom_bodyid[geom])
        rgba = model.geom_rgba[geom]
        if body == 0 or rgba[3] <= 0.0:
            continue
        mesh = geom_mesh(model, geom)
        if mesh is None:
            continue
        r, g, b = (int(v) for v in np.round(np.asarray(rgba[:3]) * 255.0))
        rgb = (r, g, b)
        by_body.setdefault(body, {}).setdefault(rgb, []).append(mesh)
    bodies = []
    for body, colours in sorted(by_body.items()):
        parts = []
        for rgb, meshes in colours.items():
            merged: trimesh.Trimesh = trimesh.util.concatenate(meshes)  # type: ignore[assignment]
            parts.append(
                MeshPart(
                    np.asarray(merged.vertices, dtype=np.float32),
                    np.asarray(merged.faces, dtype=np.uint32),
                    rgb,
                )
            )
        bodies.append(BodyMesh(body, model.body(body).name, tuple(parts)))
    return bodies

"""The certificate's own reading of a robot's collision meshes: the mesh files read with trimesh, as python-fcl BVHs.

The planner checks each mesh's convex hull (tcmpc.model.meshes); the certificate reads the same file again (the path
Pinocchio resolved from the URDF, and its scale) and checks its triangles, so that neither coal's reading of the
file nor the hull enters the certificate. A BVH is a surface: an obstacle wholly inside a link is not seen, but no
obstacle gets there without crossing the surface, which the check's fine interpolation between samples would catch.
"""

from __future__ import annotations

import functools
from typing import Any

import fcl
import numpy as np

from .result import CertificateUnsupported


@functools.lru_cache(maxsize=256)
def _triangles(path: str, scale: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    import trimesh  # only a robot with meshes needs it (and pycollada, which trimesh uses for DAE files)

    try:
        mesh: Any = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds (ValueError, KeyError, its own, a missing pycollada)
        raise CertificateUnsupported(f"the certificate cannot read the collision mesh {path}: {exc}") from None
    vertices = np.asarray(mesh.vertices, dtype=np.float64) * np.asarray(scale)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if len(faces) == 0:
        raise CertificateUnsupported(f"the collision mesh {path} has no triangles")
    vertices.flags.writeable = False
    faces.flags.writeable = False
    return vertices, faces


def mesh_shape(obj: Any) -> tuple[Any, int] | None:
    """A python-fcl BVH of a Pinocchio geometry object's mesh file and its number of triangles; None when the
    object is not a mesh (a box, sphere, cylinder or capsule)."""
    if not type(obj.geometry).__name__.startswith(("BVHModel", "Convex")):
        return None
    vertices, faces = _triangles(str(obj.meshPath), tuple(float(x) for x in obj.meshScale))
    model = fcl.BVHModel()
    model.beginModel(len(vertices), len(faces))
    model.addSubModel(vertices, faces)
    model.endModel()
    return model, len(faces)


def mesh_triangles(geometry_objects: Any) -> int:
    """How many triangles the certificate reads from the mesh files of these Pinocchio geometry objects."""
    return sum(shape[1] for shape in map(mesh_shape, geometry_objects) if shape is not None)

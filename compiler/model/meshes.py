"""Collision meshes of a URDF for the planner: where their files are found, and the convex hulls it checks.

Pinocchio reads a URDF's collision meshes (STL, DAE, OBJ; through coal and assimp). A file name
`package://NAME/REST` is looked up as FOLDER/NAME/REST in each folder of the search path, in this order: the task's
`robot.package_path` (relative to the task file), the folders of ROS_PACKAGE_PATH, the folder that holds a built-in
model's package, and the folder above the URDF's package (the URDF's folder's grandparent, so that
`pkg/urdf/arm.urdf` finds `package://pkg/meshes/...`). A relative file name is looked up in the same folders and
in the URDF's own folder.

The planner checks each mesh's convex hull, not its triangles: a hull is what coal's GJK queries answer fastest and
with a signed distance (needed for the clearance margins and the conservative-advancement bounds), and it holds the
mesh, so a configuration the planner finds clear of a hull is at least as clear of the mesh. The certificate
checks the triangles themselves (tcmpc.verify.meshes), so it never accepts less than the planner assumed. The cost
is that a concave link (a U-shaped bracket) is planned as if it were filled in.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from pathlib import Path

import coal
import pinocchio as pin

from tcmpc.errors import RobotModelError


def search_path(package_path: Iterable[str], task_dir: Path, urdf: Path, extra: Iterable[Path] = ()) -> tuple[str, ...]:
    """The folders Pinocchio looks mesh files up in (absolute, in search order, each once)."""
    folders = [Path(p) if os.path.isabs(p) else task_dir / p for p in package_path]
    folders += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    folders += list(extra)
    urdf = urdf.resolve()
    folders += [urdf.parent.parent.parent, urdf.parent]
    out: list[str] = []
    for folder in folders:
        name = str(folder.resolve())
        if name not in out:
            out.append(name)
    return tuple(out)


def is_mesh(geometry: coal.CollisionGeometry) -> bool:
    """Whether a collision shape came from a mesh file (a BVH of triangles, or a convex hull of one)."""
    return isinstance(geometry, (coal.BVHModelBase, coal.ConvexBase))


def convex_hulls(geometry: pin.GeometryModel) -> pin.GeometryModel:
    """The same objects, each mesh replaced by its convex hull (meshPath and meshScale kept: the certificate reads
    the file itself)."""
    out = pin.GeometryModel()
    for obj in geometry.geometryObjects:
        g = obj.geometry
        if isinstance(g, coal.BVHModelBase):
            g.buildConvexHull(False, "Qt")
            hull = pin.GeometryObject(obj.name, obj.parentJoint, obj.parentFrame, obj.placement, g.convex)
            hull.meshPath, hull.meshScale = obj.meshPath, obj.meshScale
            obj = hull
        out.addGeometryObject(obj)
    return out


def disabled_collisions(path: Path) -> frozenset[tuple[str, str]]:
    """The link pairs an SRDF's `disable_collisions` elements name, each as a sorted pair of link names.

    Raises:
        RobotModelError: the file cannot be read or is not XML (TC101).
    """
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise RobotModelError(f"SRDF {path.name} is unreadable: {exc}", field="srdf") from None
    pairs = set()
    for element in root.iter("disable_collisions"):
        a, b = element.get("link1"), element.get("link2")
        if a is None or b is None:
            raise RobotModelError(f"SRDF {path.name}: a disable_collisions element lacks link1 or link2", field="srdf")
        pairs.add((min(a, b), max(a, b)))
    return frozenset(pairs)


def resolve_mesh(filename: str, package_dirs: Sequence[str]) -> Path | None:
    """The file a URDF's mesh file name names, looked up as Pinocchio does (`package://NAME/REST` as
    FOLDER/NAME/REST, a relative name as FOLDER/NAME, in each folder in turn); None when there is none."""
    if filename.startswith("file://"):
        filename = filename[len("file://") :]
    if filename.startswith("package://"):
        filename = filename[len("package://") :]
    elif os.path.isabs(filename):
        return Path(filename) if os.path.isfile(filename) else None
    for folder in package_dirs:
        candidate = Path(folder) / filename
        if candidate.is_file():
            return candidate
    return None


def self_contained_urdf(urdf: Path, package_dirs: Sequence[str]) -> tuple[bytes, dict[str, Path]]:
    """A URDF that finds its collision meshes beside it: the text with each collision mesh's file name replaced by
    `meshes/<k>-<file name>`, and those names' source files (the plan folder's copy of a user's robot). A URDF
    without collision meshes is returned as it is.

    Raises:
        RobotModelError: a collision mesh is not found (TC101).
    """
    data = urdf.read_bytes()
    root = ET.fromstring(data)
    copies: dict[str, Path] = {}
    by_source: dict[Path, str] = {}
    for collision in root.iter("collision"):
        for mesh in collision.iter("mesh"):
            written = mesh.get("filename", "")
            source = resolve_mesh(written, package_dirs)
            if source is None:
                raise RobotModelError(f"URDF {urdf.name}: mesh {written} is not found", field="urdf")
            if source not in by_source:
                by_source[source] = f"meshes/{len(by_source)}-{source.name}"
                copies[by_source[source]] = source
            mesh.set("filename", by_source[source])
    if not copies:
        return data, {}
    return ET.tostring(root, encoding="utf-8", xml_declaration=True), copies

"""A foot's contact rectangle from its URDF geometry (``wpsynth robot init``).

The geometry of a foot is every collision (else visual) object that pinocchio's geometry model
attaches to the ankle joint: the foot link and the links fixed to it (a sole link, toe plates).
Boxes and upright cylinders are taken exactly; meshes are read here (STL, Collada, OBJ) rather
than through coal, because coal/assimp ignores a Collada file's ``<up_axis>``: iCub's Y_UP
foot meshes come out lying on their side (15.7 cm wide and 6 cm long) through coal, and 15.6 cm
long and 6 cm wide as Collada defines them.

The rule, stated once:

* **Lowest face.** In the sole frame the face is the set of the geometry's points within
  :data:`FACE_BAND` (3 mm) of its lowest point (a sphere contributes its lowest point, so
  several spheres make a face of contact points). One sphere, a lying cylinder or a rounded
  mesh has none with an extent of :data:`MIN_FACE` (2 cm) both ways: "no flat face".
* **Inset.** A box's or cylinder's face is exact, so the rectangle may reach its edges. A
  mesh's lowest face is a tessellated pad whose edges are rounded or chamfered (Talos' sole
  rises 2.6 mm across it), so its convex hull is inset by :data:`MESH_INSET` (3 mm), the
  clearance the hand-written Talos file kept from its footprint.
* **Rectangle.** The contact rectangle is the axis-aligned one of largest area inside the
  (inset) hull; toe/heel/inner/outer are its distances from the sole origin.
"""

from __future__ import annotations

import re
import struct
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import SpecError

FACE_BAND = 3e-3  # [m] points this close to the lowest one form the lowest face
MIN_FACE = 0.02  # [m] a flat face is at least this long and this wide
MESH_INSET = 3e-3  # [m] a mesh face's hull is inset this much (rounded, chamfered edges)


# ---------------------------------------------------------------------------------------------
# mesh readers: vertices only (the lowest face needs no triangles)
# ---------------------------------------------------------------------------------------------
def read_stl(path: Path) -> np.ndarray:
    """Vertices (n x 3) of a binary or ASCII STL file."""
    raw = path.read_bytes()
    if len(raw) >= 84:
        (n,) = struct.unpack("<I", raw[80:84])
        if len(raw) == 84 + 50 * n:
            rec = np.frombuffer(raw[84:], dtype=np.dtype([("d", "<f4", (12,)), ("a", "<u2")]))
            return rec["d"][:, 3:].reshape(-1, 3).astype(float)
    text = raw.decode("ascii", errors="replace")
    pts = re.findall(r"vertex\s+(\S+)\s+(\S+)\s+(\S+)", text)
    return np.array(pts, float).reshape(-1, 3)


def read_obj(path: Path) -> np.ndarray:
    """Vertices (n x 3) of a Wavefront OBJ file (its ``v`` lines)."""
    pts = [
        ln.split()[1:4] for ln in path.read_text(errors="replace").splitlines() if ln[:2] == "v "
    ]
    return np.array(pts, float).reshape(-1, 3)


def _strip(root: ET.Element) -> None:
    for el in root.iter():
        if "}" in el.tag:
            el.tag = el.tag.split("}", 1)[1]


def _node_matrix(node: ET.Element) -> np.ndarray:
    """The 4x4 transform of a Collada ``<node>`` (its transform elements, in order)."""
    T = np.eye(4)
    for el in node:
        vals = np.array((el.text or "").split(), float)
        M = np.eye(4)
        if el.tag == "matrix":
            M = vals.reshape(4, 4)
        elif el.tag == "translate":
            M[:3, 3] = vals
        elif el.tag == "scale":
            M[:3, :3] = np.diag(vals)
        elif el.tag == "rotate":
            M[:3, :3] = pin.AngleAxis(
                np.deg2rad(vals[3]), vals[:3] / np.linalg.norm(vals[:3])
            ).matrix()
        else:
            continue
        T = T @ M
    return T


UP_AXIS = {  # Collada up axis -> rotation onto z up (x stays x for Y_UP, as Collada defines it)
    "Z_UP": np.eye(3),
    "Y_UP": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
    "X_UP": np.array([[0.0, 0, -1], [0, 1, 0], [1, 0, 0]]),
}


def read_dae(path: Path) -> np.ndarray:
    """Vertices (n x 3) of a Collada file in metres, z up: each ``<instance_geometry>`` of the
    visual scene under its nodes' transforms (every geometry untransformed if there is no
    scene), scaled by ``<unit meter>`` and turned by ``<up_axis>`` (Collada's default Y_UP).
    """
    root = ET.parse(path).getroot()
    _strip(root)
    unit = root.find("asset/unit")
    scale = float(unit.get("meter", "1")) if unit is not None else 1.0
    up = root.find("asset/up_axis")
    R = UP_AXIS.get((up.text or "").strip() if up is not None else "Y_UP", UP_AXIS["Y_UP"])
    geoms: dict[str, np.ndarray] = {}
    for g in root.iter("geometry"):
        mesh = g.find("mesh")
        if mesh is None:
            continue
        arrays = {s.get("id"): s.find("float_array") for s in mesh.findall("source")}
        inp = mesh.find("vertices/input[@semantic='POSITION']")
        if inp is None:
            continue
        fa = arrays.get(inp.get("source", "").lstrip("#"))
        if fa is not None and fa.text:
            geoms[g.get("id")] = np.array(fa.text.split(), float).reshape(-1, 3)
    pts: list[np.ndarray] = []

    def visit(node: ET.Element, T: np.ndarray) -> None:
        T = T @ _node_matrix(node)
        for ig in node.findall("instance_geometry"):
            V = geoms.get(ig.get("url", "").lstrip("#"))
            if V is not None:
                pts.append(V @ T[:3, :3].T + T[:3, 3])
        for child in node.findall("node"):
            visit(child, T)

    scenes = list(root.iter("visual_scene"))
    for scene in scenes:
        for node in scene.findall("node"):
            visit(node, np.eye(4))
    if not scenes:
        pts = list(geoms.values())
    V = np.concatenate(pts) if pts else np.zeros((0, 3))
    return scale * V @ R.T


def mesh_vertices(path: str | Path) -> np.ndarray:
    """Vertices of a mesh file (by its extension: .stl, .dae, .obj) [file units]."""
    path = Path(path)
    ext = path.suffix.lower()
    readers = {".stl": read_stl, ".dae": read_dae, ".obj": read_obj}
    if ext not in readers:
        raise ValueError(f"unsupported mesh format {ext!r} ({path.name}; .stl, .dae, .obj)")
    return readers[ext](path)


# ---------------------------------------------------------------------------------------------
# the lowest face and its rectangle
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FootFace:
    """The lowest face of a foot in its sole frame.

    Attributes
    ----------
    points: Points of the face (n x 2, sole x/y) [m].
    z_low: Height of the lowest point above the sole plane [m] (negative: below it).
    exact: True when every point comes from a box or an upright cylinder (no inset).
    sources: The geometry objects it was read from (names and files), for the report.
    """

    points: np.ndarray
    z_low: float
    exact: bool
    sources: tuple[str, ...]


def _primitive_points(geo, M: pin.SE3) -> tuple[np.ndarray, bool] | None:
    """Points of a primitive shape in the frame ``M`` maps them into, and whether they are
    exact contact points there: a box (with an upright axis) or upright cylinder, the lowest
    point of a sphere, those of a capsule's end spheres (G1's feet are four spheres); None for
    meshes.
    """
    name = type(geo).__name__
    upright = abs(abs(M.rotation[2, 2]) - 1.0) < 1e-6
    if name == "Box":
        h = np.asarray(geo.halfSide)
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
        box_flat = any(abs(abs(M.rotation[2, k]) - 1.0) < 1e-6 for k in range(3))
        return np.array([M.act(p) for p in local]), box_flat
    if name == "Cylinder":
        a = np.linspace(0, 2 * np.pi, 73)[:-1]
        r, hl = float(geo.radius), float(geo.halfLength)
        local = np.array([[r * np.cos(t), r * np.sin(t), s * hl] for t in a for s in (-1, 1)])
        return np.array([M.act(p) for p in local]), upright
    if name == "Sphere":  # its lowest point: a contact point (four of them make a sole)
        return np.array([M.translation - [0.0, 0.0, float(geo.radius)]]), True
    if name == "Capsule":  # the lowest points of its two end spheres
        ends = [M.act(np.array([0.0, 0.0, s * float(geo.halfLength)])) for s in (-1, 1)]
        return np.array([e - [0.0, 0.0, float(geo.radius)] for e in ends]), True
    if name in ("Cone", "Ellipsoid"):
        return np.array([M.translation]), False
    return None


def foot_face(
    geom: pin.GeometryModel, joint_id: int, oMj: pin.SE3, oMs: pin.SE3, where: str
) -> FootFace:
    """The lowest face of the geometry attached to joint ``joint_id``, in the sole frame
    (``oMj``, ``oMs``: the joint's and the sole's world placements). ``where`` names the URDF
    in the errors. Raises :class:`SpecError` if there is no geometry or no flat face.
    """
    pts, flat, names = [], [], []
    sMj = oMs.actInv(oMj)
    for go in geom.geometryObjects:
        if go.parentJoint != joint_id:
            continue
        M = sMj * go.placement
        prim = _primitive_points(go.geometry, M)
        if prim is None:
            try:
                V = mesh_vertices(go.meshPath) * np.asarray(go.meshScale)
            except (OSError, ValueError, ET.ParseError) as exc:
                raise SpecError(where, "foot", f"cannot read mesh {go.meshPath}: {exc}") from exc
            P, ok = V @ M.rotation.T + M.translation, False
            names.append(f"{go.name} ({Path(go.meshPath).name})")
        else:
            P, ok = prim
            names.append(f"{go.name} ({type(go.geometry).__name__.lower()})")
        pts.append(P)
        flat.append(np.full(len(P), ok))
    if not pts:
        raise SpecError(where, "foot", f"no collision or visual geometry on joint {joint_id}")
    P, F = np.concatenate(pts), np.concatenate(flat)
    z_low = float(P[:, 2].min())
    sel = P[:, 2] <= z_low + FACE_BAND
    face = P[sel, :2]
    ext = face.max(0) - face.min(0) if len(face) else np.zeros(2)
    if len(face) < 3 or ext.min() < MIN_FACE:
        raise SpecError(
            where,
            "foot",
            f"no flat face: the points within {1000 * FACE_BAND:.1f} mm of the lowest one of "
            f"{', '.join(names)} span {1000 * ext[0]:.1f} x {1000 * ext[1]:.1f} mm "
            f"(need {1000 * MIN_FACE:.0f} mm both ways)",
        )
    return FootFace(face, z_low, bool(F[sel].all()), tuple(names))


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise) of 2-D points, monotone chain."""
    P = np.unique(np.round(points, 12), axis=0)
    P = P[np.lexsort((P[:, 1], P[:, 0]))]

    def half(seq):
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2 and _cross(out[-1] - out[-2], p - out[-2]) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(P), half(P[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _inset_bounds(hull: np.ndarray, inset: float, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper y of the hull inset by ``inset`` (its half-planes moved inwards) at ``xs``
    (nan where the inset hull has no point at that x).
    """
    lo = np.full(len(xs), -np.inf)
    hi = np.full(len(xs), np.inf)
    bad = np.zeros(len(xs), bool)
    for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True):
        d = b - a
        n = np.array([-d[1], d[0]]) / np.linalg.norm(d)  # inward normal (counter-clockwise)
        c = n @ a + inset  # inside: n . p >= c
        if abs(n[1]) < 1e-12:
            bad |= n[0] * xs < c - 1e-15
            continue
        y = (c - n[0] * xs) / n[1]
        if n[1] > 0:
            lo = np.maximum(lo, y)
        else:
            hi = np.minimum(hi, y)
    lo[bad | (lo > hi)] = np.nan
    hi[np.isnan(lo)] = np.nan
    return lo, hi


def contact_rectangle(
    face: FootFace, inset: float | None = None
) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) of the largest axis-aligned rectangle inside the face's
    convex hull inset by ``inset`` (:data:`MESH_INSET` for a mesh, 0 for an exact face by
    default). A rectangle lies in a convex polygon iff its corners do, so for each pair of
    x edges the y range is the overlap of the hull's ranges there; the x edges are searched on
    a 0.5 mm grid, then refined to 0.01 mm around the best pair.
    """
    inset = (0.0 if face.exact else MESH_INSET) if inset is None else inset
    hull = _hull(face.points)
    x0, x1 = hull[:, 0].min() + inset, hull[:, 0].max() - inset
    if x1 - x0 < MIN_FACE:
        raise SpecError("<foot>", "foot", "the inset face is shorter than 2 cm")
    if face.exact and inset == 0.0:  # a box: its face is the rectangle (no search error)
        lo, hi = _inset_bounds(hull, 0.0, np.array([x0, x1]))
        return float(x0), float(x1), float(max(lo)), float(min(hi))

    def best(xs: np.ndarray) -> tuple[float, int, int]:
        lo, hi = _inset_bounds(hull, inset, xs)
        ylo = np.maximum(lo[:, None], lo[None, :])
        yhi = np.minimum(hi[:, None], hi[None, :])
        area = (xs[None, :] - xs[:, None]) * (yhi - ylo)
        area = np.where(np.isnan(area) | (xs[None, :] <= xs[:, None]), -1.0, area)
        i, j = np.unravel_index(int(np.argmax(area)), area.shape)
        return float(area[i, j]), int(i), int(j)

    xs = np.arange(x0, x1 + 1e-12, 5e-4)
    _, i, j = best(xs)
    fine_a = np.arange(xs[max(i - 1, 0)], xs[min(i + 1, len(xs) - 1)] + 1e-12, 1e-5)
    fine_b = np.arange(xs[max(j - 1, 0)], xs[min(j + 1, len(xs) - 1)] + 1e-12, 1e-5)
    xs2 = np.concatenate([fine_a, fine_b])
    _, i, j = best(xs2)
    lo, hi = _inset_bounds(hull, inset, np.array([xs2[i], xs2[j]]))
    return float(xs2[i]), float(xs2[j]), float(np.nanmax(lo)), float(np.nanmin(hi))

"""Triangle meshes of the simulator's scenes, tagged per triangle with what they are.

A :class:`SceneMesh` gathers parts (boxes, prisms, cylinders, spheres). Every triangle
carries a *kind* (floor, tread, riser, ...), a *step index* (ascent order of the flight,
0 where none), a *material* and an *instance* id, so that the renderer can turn a ray hit
into a semantic label, a colour and an object box. World frame: z up, metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# Kinds of surface; the renderer maps (kind, step index) to the label image's values.
KINDS = ("floor", "tread", "riser", "wall", "obstacle", "debris", "other")
KIND_ID = {name: i for i, name in enumerate(KINDS)}


@dataclass
class SceneMesh:
    """Growing triangle soup with per-triangle tags; ``vertices`` (V, 3), ``triangles`` (T, 3)."""

    vertices: list = field(default_factory=list)
    triangles: list = field(default_factory=list)
    kind: list = field(default_factory=list)
    step: list = field(default_factory=list)
    material: list = field(default_factory=list)
    instance: list = field(default_factory=list)
    _num_vertices: int = 0
    num_instances: int = 0

    def new_instance(self) -> int:
        self.num_instances += 1
        return self.num_instances

    def add(self, vertices: np.ndarray, triangles: np.ndarray, kind, material, step=0,
            instance: int = 0) -> None:
        """Append a part. ``kind``, ``material`` and ``step`` are scalars or per-triangle arrays."""
        vertices = np.asarray(vertices, dtype=np.float64)
        triangles = np.asarray(triangles, dtype=np.int64)
        n = len(triangles)
        if isinstance(kind, str):
            kind_ids = np.full(n, KIND_ID[kind])
        else:
            kind_ids = np.array([KIND_ID[k] for k in np.asarray(kind).tolist()])
        self.vertices.append(vertices)
        self.triangles.append(triangles + self._num_vertices)
        self.kind.append(kind_ids.astype(np.int16))
        self.step.append(np.broadcast_to(np.asarray(step, dtype=np.int16), (n,)).copy())
        self.material.append(np.broadcast_to(np.asarray(material, dtype=np.int16), (n,)).copy())
        self.instance.append(np.full(n, instance, dtype=np.int32))
        self._num_vertices += len(vertices)

    def arrays(self) -> dict[str, np.ndarray]:
        """Concatenated arrays: vertices float32 (V, 3), triangles uint32 (T, 3), tags (T,)."""
        return {
            "vertices": np.concatenate(self.vertices).astype(np.float32),
            "triangles": np.concatenate(self.triangles).astype(np.uint32),
            "kind": np.concatenate(self.kind),
            "step": np.concatenate(self.step),
            "material": np.concatenate(self.material),
            "instance": np.concatenate(self.instance),
        }


def prism(polygon_xy: np.ndarray, z0: float, z1: float) -> tuple[np.ndarray, np.ndarray]:
    """Closed prism over a convex, counter-clockwise polygon (K, 2), from z0 up to z1.

    Returns vertices (2K, 3) and outward-facing triangles (4K - 4, 3).
    """
    poly = np.asarray(polygon_xy, dtype=np.float64)
    k = len(poly)
    bottom = np.column_stack([poly, np.full(k, z0)])
    top = np.column_stack([poly, np.full(k, z1)])
    vertices = np.vstack([bottom, top])
    tris = []
    for i in range(1, k - 1):
        tris.append((0, i + 1, i))            # bottom, facing down
        tris.append((k, k + i, k + i + 1))    # top, facing up
    for i in range(k):
        j = (i + 1) % k
        tris.append((i, j, k + j))
        tris.append((i, k + j, k + i))
    return vertices, np.array(tris, dtype=np.int64)


def box(size_xyz, center_xyz=(0.0, 0.0, 0.0), rotation: np.ndarray | None = None):
    """Box of ``size_xyz`` centred at ``center_xyz``, optionally rotated (3x3) about its centre."""
    sx, sy, sz = (0.5 * float(s) for s in size_xyz)
    rect = np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy]])
    vertices, triangles = prism(rect, -sz, sz)
    if rotation is not None:
        vertices = vertices @ np.asarray(rotation, dtype=np.float64).T
    return vertices + np.asarray(center_xyz, dtype=np.float64), triangles


def aabb(lo_xyz, hi_xyz):
    """Axis-aligned box between two corners."""
    lo, hi = np.asarray(lo_xyz, dtype=np.float64), np.asarray(hi_xyz, dtype=np.float64)
    return box(hi - lo, 0.5 * (lo + hi))


def cylinder(radius: float, z0: float, z1: float, center_xy=(0.0, 0.0), segments: int = 24,
             top_radius: float | None = None):
    """Closed (possibly tapered) cylinder about a vertical axis; ``top_radius`` tapers it."""
    a = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    ring = np.column_stack([np.cos(a), np.sin(a)])
    vertices, triangles = prism(ring * radius, z0, z1)
    if top_radius is not None:
        vertices[segments:, :2] *= top_radius / radius
    vertices[:, :2] += np.asarray(center_xy, dtype=np.float64)
    return vertices, triangles


def sphere(radius: float, center_xyz, rings: int = 8, segments: int = 12):
    """UV sphere (ellipsoid when ``radius`` is a 3-vector) with outward triangles."""
    r = np.broadcast_to(np.asarray(radius, dtype=np.float64), (3,))
    theta = np.linspace(0.0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring_vertices = np.column_stack([(np.sin(t) * np.cos(p)).ravel(),
                                     (np.sin(t) * np.sin(p)).ravel(), np.cos(t).ravel()])
    vertices = np.vstack([[0.0, 0.0, 1.0], ring_vertices, [0.0, 0.0, -1.0]])
    south = len(vertices) - 1
    tris = []
    for j in range(segments):
        jn = (j + 1) % segments
        tris.append((0, 1 + j, 1 + jn))
        last = 1 + (rings - 2) * segments
        tris.append((south, last + jn, last + j))
        for i in range(rings - 2):
            a, b = 1 + i * segments + j, 1 + i * segments + jn
            c, d = a + segments, b + segments
            tris.append((a, c, d))
            tris.append((a, d, b))
    return vertices * r + np.asarray(center_xyz, dtype=np.float64), np.array(tris, dtype=np.int64)


def rotation_z(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_y(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def triangle_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(T, 3) unit normals of the triangles (right-hand rule)."""
    v = vertices[triangles]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)

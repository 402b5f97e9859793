"""Ray casting of a scene into ideal depth, registered colour and per-pixel tags.

Rays leave the optical centre through pixel centres with direction
``R_world_from_camera @ ((u - cx) / fx, (v - cy) / fy, 1)``; since that direction has unit
camera-frame z, Open3D's hit distance *is* the z-depth. Only every fourth row and column
is cast at first. A pixel halfway between grid pixels that all hit one triangle, and
farther from every projected triangle edge than from them, hits that triangle as well
(nothing can come between without an edge nearby), so its depth is its ray's
intersection with the triangle's plane; so the grid is refined twice, to every pixel,
casting only the pixels it does not settle. Colour is Lambert shading of the
materials' albedo textures under a directional light plus ambient, with a Blinn-Phong
highlight on shiny materials; textures are display-space albedo and the shading is
gamma-encoded (1 / 2.2) before it multiplies them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stairsense._extras import require
from stairsense.geometry import normalized_coordinates, rotation_from_pitch_roll
from stairsense.sim._kernels import edge_bands, fill_between_grid, shade_pixels, world_rays
from stairsense.sim.materials import TEXTURE_SIZE
from stairsense.sim.mesh import rotation_z, triangle_normals
from stairsense.sim.scenes import Scene
from stairsense.sim.sensor import SurfaceInfo
from stairsense.types import CameraIntrinsics


@dataclass
class CameraPose:
    """Camera in the world: optical centre ``position_m`` (3,), heading ``yaw_deg`` about z
    (counter-clockwise from +x), ``pitch_down_deg`` and ``roll_deg`` about the optical axis."""

    position_m: np.ndarray
    yaw_deg: float = 0.0
    pitch_down_deg: float = 0.0
    roll_deg: float = 0.0

    def world_from_camera(self) -> np.ndarray:
        """(3, 3) rotation taking camera-frame vectors to the world frame."""
        return rotation_z(np.radians(self.yaw_deg)) @ rotation_from_pitch_roll(
            self.pitch_down_deg, self.roll_deg)


@dataclass
class Lighting:
    """A directional light (``direction``: unit vector towards the light) plus ambient."""

    direction: np.ndarray
    ambient: float = 0.35
    intensity: float = 1.0
    background: tuple = (0.55, 0.6, 0.65)

    @classmethod
    def sample(cls, rng: np.random.Generator) -> Lighting:
        elevation = np.radians(rng.uniform(25, 85))
        azimuth = rng.uniform(0, 2 * np.pi)
        d = np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
                      np.sin(elevation)])
        dim = rng.random() < 0.1
        return cls(direction=d, ambient=rng.uniform(0.2, 0.55),
                   intensity=rng.uniform(0.15, 0.35) if dim else rng.uniform(0.7, 1.3),
                   background=tuple(rng.uniform(0.1, 0.8, 3)))


@dataclass
class RenderResult:
    """What one camera sees; all images (H, W).

    ``depth_ideal_m``: exact z-depth (NaN: nothing hit); ``color``: uint8 RGB;
    ``kind``/``step``/``instance``: the hit triangle's tags (-1 / 0 / 0 where nothing was
    hit); ``surface``: what the sensor model needs.
    """

    depth_ideal_m: np.ndarray
    color: np.ndarray
    kind: np.ndarray
    step: np.ndarray
    instance: np.ndarray
    surface: SurfaceInfo


class Renderer:
    """Ray caster over one scene's meshes (Open3D ``RaycastingScene``, single thread)."""

    def __init__(self, scene: Scene, threads: int = 1):
        o3d = require("open3d", "the simulator", "sim", " and Debian's libusb-1.0-0")
        arrays = scene.mesh.arrays()
        # Per-triangle tags (kind, step, instance) and materials, plus one sentinel entry
        # for rays that hit nothing.
        self._tags = np.vstack([np.column_stack([arrays["kind"], arrays["step"],
                                                 arrays["instance"]]),
                                [(-1, 0, 0)]]).astype(np.int32)
        self._material = np.append(arrays["material"], 0).astype(np.intp)
        self._threads = threads
        self._scene = o3d.t.geometry.RaycastingScene(nthreads=threads)
        self._scene.add_triangles(o3d.core.Tensor(arrays["vertices"]),
                                  o3d.core.Tensor(arrays["triangles"]))
        self._o3d = o3d
        triangles = arrays["triangles"].astype(np.int64)
        self._tri_vertices = arrays["vertices"].astype(np.float64)[triangles]  # (T, 3, 3)
        normals = triangle_normals(arrays["vertices"].astype(np.float64), triangles)
        self._planes = np.column_stack([normals, np.einsum("ij,ij->i", normals,
                                                           self._tri_vertices[:, 0])])
        self._miss = len(triangles)  # the triangle id of rays that hit nothing
        # Per triangle plus the miss sentinel, as the shading kernel takes them.
        self._hit_normals = np.vstack([normals, np.zeros((1, 3))]).astype(np.float32)
        textures, periods, shininess, wet = scene.materials.atlas()
        self._texels = textures.reshape(-1, 3)
        # The channel mean, summed as numpy's mean does it (faster over a 3-long axis).
        self._grey = (self._texels[:, 0] + self._texels[:, 1] + self._texels[:, 2]) / np.float32(3)
        self._texel_per_m = (TEXTURE_SIZE / periods).astype(np.float32)
        self._shininess = shininess
        self._wet = wet

    def cast_down(self, xy, z_from: float) -> float:
        """Height of the first surface straight below (x, y, z_from); NaN if none."""
        ray = np.array([[xy[0], xy[1], z_from, 0.0, 0.0, -1.0]], dtype=np.float32)
        t = self._scene.cast_rays(self._o3d.core.Tensor(ray), nthreads=1)["t_hit"].numpy()[0]
        return float(z_from - t) if np.isfinite(t) else float("nan")

    def cast_rays(self, origin, directions) -> tuple[np.ndarray, np.ndarray]:
        """First hits of rays from ``origin`` ((3,), or (N, 3): one per ray) along the unit
        ``directions`` (N, 3), world frame: (N,) distances (inf: no hit) and (N, 3) unit
        normals of the triangles hit (zero where nothing was)."""
        rays = np.empty((len(directions), 6), np.float32)
        rays[:, :3] = origin
        rays[:, 3:] = directions
        t_hit, prim = self._first_hits(rays)
        return t_hit, self._hit_normals[prim]

    def render(self, pose: CameraPose, intrinsics: CameraIntrinsics, lighting: Lighting,
               rng: np.random.Generator) -> RenderResult:
        h, w = intrinsics.height, intrinsics.width
        origin = np.asarray(pose.position_m, dtype=np.float32)
        x, y = normalized_coordinates(intrinsics)
        world_from_camera = pose.world_from_camera()
        rotation = world_from_camera.astype(np.float32)
        t_hit, prim = self._cast_sparse(rotation, origin, x, y, world_from_camera, intrinsics)
        n = h * w
        depth = np.empty(n, dtype=np.float32)
        color = np.empty((n, 3), dtype=np.uint8)
        cos_inc = np.empty(n, dtype=np.float32)
        grey = np.empty(n, dtype=np.float32)
        shininess = np.empty(n, dtype=np.float32)
        wet = np.empty(n, dtype=bool)
        tags = np.empty((3, n), dtype=np.int32).T  # column-major: each tag contiguous
        light = np.asarray(lighting.direction, np.float32)
        n_dot_l_tri, shade_tri = self._triangle_shading(origin, light, lighting)
        background = (np.asarray(lighting.background, np.float32)
                      * np.float32(lighting.intensity ** (1 / 2.2)))
        shade_pixels(t_hit, prim, self._hit_normals, rotation, x, y, origin,
                     self._material, self._tags, shade_tri, n_dot_l_tri, self._texel_per_m,
                     self._shininess, self._wet, self._texels, self._grey, TEXTURE_SIZE,
                     background, light, np.float32(0.6 * lighting.intensity),
                     np.uint64(rng.integers(2**63)), depth, color, cos_inc, grey, shininess,
                     wet, tags)
        surface = SurfaceInfo(cos_incidence=cos_inc.reshape(h, w), albedo=grey.reshape(h, w),
                              shininess=shininess.reshape(h, w), wet=wet.reshape(h, w))
        kind, step, instance = (tags[:, k].reshape(h, w) for k in range(3))
        return RenderResult(depth_ideal_m=depth.reshape(h, w), color=color.reshape(h, w, 3),
                            kind=kind, step=step, instance=instance, surface=surface)

    def _cast(self, pixels, rotation, origin, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Open3D cast through ``pixels`` (flat indices): z-depths (inf: miss) and triangle
        ids (T: miss). ``rotation`` (float32 world from camera), ``origin``, ``x``, ``y`` as
        in :func:`~stairsense.sim._kernels.world_rays`."""
        rays = np.empty((len(pixels), 6), np.float32)
        world_rays(rotation, origin, x, y, pixels, rays)
        return self._first_hits(rays)

    def _first_hits(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Open3D's cast of the (N, 6) float32 rays (origin, direction): hit distances in
        units of the direction's length (inf: miss) and triangle ids (T: miss)."""
        hits = self._scene.cast_rays(self._o3d.core.Tensor.from_numpy(rays),
                                     nthreads=self._threads)
        t_hit = hits["t_hit"].numpy()
        prim = np.where(np.isfinite(t_hit), hits["primitive_ids"].numpy(), self._miss)
        return t_hit, prim.astype(np.int64)

    def _cast_sparse(self, rotation, origin, x, y, world_from_camera, intrinsics):
        """First hits through every pixel, (H*W,) z-depths and triangle ids as
        :meth:`_cast`: a cast of the grid of every fourth row and column, then grids twice
        and four times as fine filled from it where they follow and cast where they do not
        (module docstring)."""
        h, w = len(y), len(x)
        t_hit = np.empty(h * w, np.float32)
        prim = np.empty(h * w, np.int64)
        coarse = (np.arange(0, h, 4)[:, None] * w + np.arange(0, w, 4)).ravel()
        t_hit[coarse], prim[coarse] = self._cast(coarse, rotation, origin, x, y)
        camera_vertices = (self._tri_vertices - origin.astype(np.float64)) @ world_from_camera
        for step in (2, 1):
            bands = np.zeros((h, w), bool)
            edge_bands(camera_vertices, intrinsics.fx, intrinsics.fy, intrinsics.cx,
                       intrinsics.cy, 1e-4, float(step), bands)
            todo = fill_between_grid(step, bands, rotation, origin, x, y, self._planes,
                                     self._miss, t_hit, prim)
            t_hit[todo], prim[todo] = self._cast(todo, rotation, origin, x, y)
        return t_hit, prim

    def _triangle_shading(self, origin, light, lighting: Lighting):
        """Per triangle (plus the miss sentinel): n.l with the normal turned towards the
        camera (faces are flat and double-sided), and the gamma-encoded Lambert shade."""
        normals = self._hit_normals[:-1]
        towards = np.sign(np.einsum("ij,ij->i", normals, origin - self._tri_vertices[:, 0]))
        n_dot_l = np.append((normals @ light) * towards, 0.0).astype(np.float32)
        shade = ((lighting.ambient + (1.0 - lighting.ambient) * np.clip(n_dot_l, 0.0, None))
                 * lighting.intensity) ** (1 / 2.2)
        return n_dot_l, shade.astype(np.float32)

"""Ray casting of a scene into ideal depth, registered colour and per-pixel tags.

Rays leave the optical centre through pixel centres with direction
``R_world_from_camera @ ((u - cx) / fx, (v - cy) / fy, 1)``; since that direction has unit
camera-frame z, Open3D's hit distance *is* the z-depth. Colour is Lambert shading of the
materials' albedo textures under a directional light plus ambient, with a Blinn-Phong
highlight on shiny materials; textures are display-space albedo and the shading is
gamma-encoded (1 / 2.2) before it multiplies them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stairsense.geometry import rotation_from_pitch_roll
from stairsense.sim._kernels import shade_pixels
from stairsense.sim.materials import TEXTURE_SIZE
from stairsense.sim.mesh import rotation_z, triangle_normals
from stairsense.sim.scenes import Scene
from stairsense.sim.sensor import SurfaceInfo
from stairsense.types import CameraIntrinsics


def _open3d():
    try:
        import open3d
    except ImportError as err:  # the optional `sim` extra
        raise ImportError("the simulator needs Open3D: pip install 'stairsense[sim]' "
                          f"(and Debian's libusb-1.0-0): {err}") from None
    return open3d


def _world_rays(intrinsics: CameraIntrinsics, world_from_camera: np.ndarray,
                out: np.ndarray) -> np.ndarray:
    """Write (H*W, 3) world-frame pixel rays with unit camera z into ``out``; return their
    (H*W,) inverse lengths. Built from per-column and per-row terms (no (H, W, 3) temp)."""
    h, w = intrinsics.height, intrinsics.width
    x = (np.arange(w, dtype=np.float32) - np.float32(intrinsics.cx)) / np.float32(intrinsics.fx)
    y = (np.arange(h, dtype=np.float32) - np.float32(intrinsics.cy)) / np.float32(intrinsics.fy)
    r = world_from_camera.astype(np.float32)
    grid = out.reshape(h, w, 3)
    for k in range(3):
        np.add.outer(y * r[k, 1] + r[k, 2], x * r[k, 0], out=grid[..., k])
    return (1.0 / np.sqrt(np.add.outer(y * y + 1.0, x * x))).reshape(-1)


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
        o3d = _open3d()
        arrays = scene.mesh.arrays()
        self._num_triangles = len(arrays["triangles"])
        # Per-triangle tags plus one sentinel entry for rays that hit nothing.
        self._kind = np.append(arrays["kind"], -1).astype(np.int16)
        self._step = np.append(arrays["step"], 0).astype(np.int16)
        self._instance = np.append(arrays["instance"], 0).astype(np.int32)
        self._material = np.append(arrays["material"], 0).astype(np.intp)
        self._threads = threads
        self._scene = o3d.t.geometry.RaycastingScene(nthreads=threads)
        self._scene.add_triangles(o3d.core.Tensor(arrays["vertices"]),
                                  o3d.core.Tensor(arrays["triangles"]))
        self._o3d = o3d
        self._tri_v0 = arrays["vertices"][arrays["triangles"][:, 0]]
        self._tri_normals = triangle_normals(arrays["vertices"],
                                             arrays["triangles"].astype(np.int64)).astype(
            np.float32)
        textures, periods, shininess, wet = scene.materials.atlas()
        self._texels = textures.reshape(-1, 3)
        self._grey = self._texels.mean(axis=1)
        self._texel_per_m = (TEXTURE_SIZE / periods).astype(np.float32)
        self._shininess = shininess
        self._wet = wet

    def cast_down(self, xy, z_from: float) -> float:
        """Height of the first surface straight below (x, y, z_from); NaN if none."""
        ray = np.array([[xy[0], xy[1], z_from, 0.0, 0.0, -1.0]], dtype=np.float32)
        t = self._scene.cast_rays(self._o3d.core.Tensor(ray), nthreads=1)["t_hit"].numpy()[0]
        return float(z_from - t) if np.isfinite(t) else float("nan")

    def render(self, pose: CameraPose, intrinsics: CameraIntrinsics, lighting: Lighting,
               rng: np.random.Generator) -> RenderResult:
        h, w = intrinsics.height, intrinsics.width
        origin = np.asarray(pose.position_m, dtype=np.float32)
        rays = np.empty((h * w, 6), dtype=np.float32)
        rays[:, :3] = origin
        d = rays[:, 3:]
        inv_len = _world_rays(intrinsics, pose.world_from_camera(), d)
        hits = self._scene.cast_rays(self._o3d.core.Tensor.from_numpy(rays),
                                     nthreads=self._threads)
        t_hit = hits["t_hit"].numpy()
        n = h * w
        color = np.empty((n, 3), dtype=np.uint8)
        cos_inc = np.empty(n, dtype=np.float32)
        grey = np.empty(n, dtype=np.float32)
        tri = np.empty(n, dtype=np.intp)
        light = np.asarray(lighting.direction, np.float32)
        n_dot_l_tri, shade_tri = self._triangle_shading(origin, light, lighting)
        noise = rng.integers(-2, 3, size=(n, 3), dtype=np.int8)
        background = (np.asarray(lighting.background, np.float32)
                      * np.float32(lighting.intensity ** (1 / 2.2)))
        shade_pixels(t_hit, hits["primitive_ids"].numpy(), hits["primitive_normals"].numpy(),
                     d, inv_len, origin, self._num_triangles, self._material, shade_tri,
                     n_dot_l_tri, self._texel_per_m, self._shininess, self._texels, self._grey,
                     TEXTURE_SIZE, background, light, np.float32(0.6 * lighting.intensity),
                     noise, color, cos_inc, grey, tri)
        hit = tri < self._num_triangles
        material = self._material[tri]
        surface = SurfaceInfo(cos_incidence=cos_inc.reshape(h, w), albedo=grey.reshape(h, w),
                              shininess=self._shininess[material].reshape(h, w),
                              wet=self._wet[material].reshape(h, w))
        return RenderResult(depth_ideal_m=np.where(hit, t_hit, np.float32(np.nan)).reshape(h, w),
                            color=color.reshape(h, w, 3), kind=self._kind[tri].reshape(h, w),
                            step=self._step[tri].reshape(h, w),
                            instance=self._instance[tri].reshape(h, w), surface=surface)

    def _triangle_shading(self, origin, light, lighting: Lighting):
        """Per triangle (plus the miss sentinel): n.l with the normal turned towards the
        camera (faces are flat and double-sided), and the gamma-encoded Lambert shade."""
        towards = np.sign(np.einsum("ij,ij->i", self._tri_normals, origin - self._tri_v0))
        n_dot_l = np.append((self._tri_normals @ light) * towards, 0.0).astype(np.float32)
        shade = ((lighting.ambient + (1.0 - lighting.ambient) * np.clip(n_dot_l, 0.0, None))
                 * lighting.intensity) ** (1 / 2.2)
        return n_dot_l, shade.astype(np.float32)

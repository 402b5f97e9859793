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

from stairsense.geometry import pixel_rays, rotation_from_pitch_roll
from stairsense.sim.materials import TEXTURE_SIZE
from stairsense.sim.mesh import rotation_z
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
    def sample(cls, rng: np.random.Generator) -> "Lighting":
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
    hit); ``points_world_m``: (H, W, 3) hit points; ``surface``: what the sensor model needs.
    """

    depth_ideal_m: np.ndarray
    color: np.ndarray
    kind: np.ndarray
    step: np.ndarray
    instance: np.ndarray
    points_world_m: np.ndarray
    surface: SurfaceInfo


class Renderer:
    """Ray caster over one scene's meshes (Open3D ``RaycastingScene``, single thread)."""

    def __init__(self, scene: Scene, threads: int = 1):
        o3d = _open3d()
        arrays = scene.mesh.arrays()
        self._tags = arrays
        self._threads = threads
        self._scene = o3d.t.geometry.RaycastingScene(nthreads=threads)
        self._scene.add_triangles(o3d.core.Tensor(arrays["vertices"]),
                                  o3d.core.Tensor(arrays["triangles"]))
        self._o3d = o3d
        textures, periods, shininess, wet = scene.materials.atlas()
        self._texels = textures.reshape(-1, 3)
        self._texel_per_m = (TEXTURE_SIZE / periods).astype(np.float32)
        self._shininess = shininess
        self._wet = wet
        self._rays_cache: dict = {}

    def cast_down(self, xy, z_from: float) -> float:
        """Height of the first surface straight below (x, y, z_from); NaN if none."""
        ray = np.array([[xy[0], xy[1], z_from, 0.0, 0.0, -1.0]], dtype=np.float32)
        t = self._scene.cast_rays(self._o3d.core.Tensor(ray), nthreads=1)["t_hit"].numpy()[0]
        return float(z_from - t) if np.isfinite(t) else float("nan")

    def _camera_rays(self, intrinsics: CameraIntrinsics) -> tuple[np.ndarray, np.ndarray]:
        """Cached (H*W, 3) camera-frame rays and their (H*W,) inverse lengths."""
        key = (intrinsics.width, intrinsics.height, intrinsics.fx, intrinsics.fy,
               intrinsics.cx, intrinsics.cy)
        if key not in self._rays_cache:
            rays = pixel_rays(intrinsics).reshape(-1, 3)
            self._rays_cache = {key: (rays, 1.0 / np.linalg.norm(rays, axis=1))}
        return self._rays_cache[key]

    def render(self, pose: CameraPose, intrinsics: CameraIntrinsics, lighting: Lighting,
               rng: np.random.Generator) -> RenderResult:
        h, w = intrinsics.height, intrinsics.width
        cam_rays, inv_len_all = self._camera_rays(intrinsics)
        rot = pose.world_from_camera().astype(np.float32)
        origin = np.asarray(pose.position_m, dtype=np.float32)
        rays = np.empty((h * w, 6), dtype=np.float32)
        rays[:, :3] = origin
        np.matmul(cam_rays, rot.T, out=rays[:, 3:])
        hits = self._scene.cast_rays(self._o3d.core.Tensor.from_numpy(rays),
                                     nthreads=self._threads)
        t_hit = hits["t_hit"].numpy()
        hit = np.isfinite(t_hit)
        idx = np.flatnonzero(hit)
        tri = hits["primitive_ids"].numpy()[idx].astype(np.int64)
        normals = hits["primitive_normals"].numpy()[idx]
        d = rays[idx, 3:]
        points = d * t_hit[idx, None]
        points += origin

        # Double-sided surfaces: normals face the camera.
        facing = np.einsum("ij,ij->i", normals, d)
        normals[facing > 0] *= -1.0
        inv_len = inv_len_all[idx]
        cos_inc = np.abs(facing) * inv_len

        material = self._tags["material"][tri]
        albedo = self._sample_textures(material, points, normals)
        color = np.empty((h * w, 3), dtype=np.float32)
        color[:] = np.asarray(lighting.background, np.float32) * lighting.intensity ** (1 / 2.2)
        color[idx] = self._shade(albedo, normals, d, inv_len, material, lighting)
        noise = rng.integers(-2, 3, size=color.shape, dtype=np.int8)
        color_u8 = np.clip(color * 255.0 + noise, 0, 255).astype(np.uint8).reshape(h, w, 3)

        def image(values, fill, dtype):
            out = np.full(h * w, fill, dtype=dtype)
            out[idx] = values
            return out.reshape(h, w)

        depth = np.where(hit, t_hit, np.float32(np.nan)).reshape(h, w)
        pts = np.full((h * w, 3), np.nan, dtype=np.float32)
        pts[idx] = points
        surface = SurfaceInfo(
            cos_incidence=image(cos_inc, 1.0, np.float32),
            albedo=image(albedo.mean(axis=1), 1.0, np.float32),
            shininess=image(self._shininess[material], 0.0, np.float32),
            wet=image(self._wet[material], False, bool))
        return RenderResult(depth_ideal_m=depth, color=color_u8,
                            kind=image(self._tags["kind"][tri], -1, np.int16),
                            step=image(self._tags["step"][tri], 0, np.int16),
                            instance=image(self._tags["instance"][tri], 0, np.int32),
                            points_world_m=pts.reshape(h, w, 3), surface=surface)

    def _sample_textures(self, material, points, normals) -> np.ndarray:
        """(N, 3) albedo: horizontal faces map (x, y), others (along-face, z), in metres."""
        vertical = np.abs(normals[:, 2]) <= 0.7
        u = points[:, 0].copy()
        v = points[:, 1].copy()
        nv = normals[vertical]
        norm = np.sqrt(nv[:, 0] ** 2 + nv[:, 1] ** 2) + 1e-6
        pv = points[vertical]
        u[vertical] = (nv[:, 0] * pv[:, 1] - nv[:, 1] * pv[:, 0]) / norm
        v[vertical] = pv[:, 2]
        scale = self._texel_per_m[material]
        iu = (u * scale).astype(np.int64) % TEXTURE_SIZE
        iv = (v * scale).astype(np.int64) % TEXTURE_SIZE
        return self._texels[(material * TEXTURE_SIZE + iv) * TEXTURE_SIZE + iu]

    def _shade(self, albedo, normals, dirs, inv_len, material, lighting: Lighting) -> np.ndarray:
        """Display-space colour (N, 3) in [0, 1]: albedo x gamma-encoded Lambert + highlight."""
        light = np.asarray(lighting.direction, np.float32)
        lambert = np.clip(normals @ light, 0.0, None)
        shade = (lighting.ambient + (1.0 - lighting.ambient) * lambert) * lighting.intensity
        out = albedo * (shade ** np.float32(1 / 2.2))[:, None]
        shiny = np.flatnonzero(self._shininess[material] > 0)
        if len(shiny):
            half = light[None, :] - dirs[shiny] * inv_len[shiny, None]
            half /= np.linalg.norm(half, axis=1, keepdims=True)
            spec = np.clip(np.einsum("ij,ij->i", normals[shiny], half), 0.0, 1.0) ** 24
            out[shiny] += (0.6 * lighting.intensity * self._shininess[material[shiny]]
                           * spec)[:, None]
        return np.clip(out, 0.0, 1.0)

"""Per-pixel loops of the renderer and the sensor model, compiled with numba (one pass each,
no temporaries).

Numpy needs about twenty whole-image passes for the same arithmetic; fused, the colour or the
sensor model of a 640x480 frame costs a few milliseconds, which keeps the simulator fast on
one core.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, inline="always")
def _dither(seed, i, c):
    """A uniform integer in -2..2 from (seed, pixel, channel): splitmix64 of the counter."""
    x = np.uint64(seed) + np.uint64(3 * i + c + 1) * np.uint64(0x9E3779B97F4A7C15)
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    x = x ^ (x >> np.uint64(31))
    return float(x % np.uint64(5)) - 2.0


@njit(cache=True, nogil=True)
def world_rays(world_from_camera, origin, x, y, out_rays, out_inv_len):
    """Rays through pixel centres with unit camera-frame z: ``x`` (W,) and ``y`` (H,) are
    the normalised image coordinates, ``world_from_camera`` (3, 3) and ``origin`` (3,)
    the pose. Writes ``out_rays`` (H*W, 6) Open3D rays (origin, direction in the world)
    and ``out_inv_len`` (H*W,) the inverse direction lengths."""
    r = world_from_camera
    i = 0
    for v in range(y.shape[0]):
        for u in range(x.shape[0]):
            for k in range(3):
                out_rays[i, k] = origin[k]
                out_rays[i, 3 + k] = r[k, 0] * x[u] + r[k, 1] * y[v] + r[k, 2]
            out_inv_len[i] = 1.0 / math.sqrt(x[u] * x[u] + y[v] * y[v] + 1.0)
            i += 1


@njit(cache=True, nogil=True)
def shade_pixels(t_hit, prim, normals, dirs, inv_len, origin, tri_material, tri_tags,
                 shade_tri, n_dot_l_tri, texel_per_m, shininess, wet, texels, grey,
                 texture_size, background, light, spec_gain, noise_seed, out_depth, out_color,
                 out_cos, out_grey, out_shininess, out_wet, out_tags):
    """Shade N rays (module docstring of ``render`` gives the model) and gather their tags.

    Per ray: ``t_hit`` (N,) z-depth (inf: miss), ``prim`` (N,) triangle ids,
    ``normals``/``dirs`` (N, 3), ``inv_len`` (N,) inverse ray lengths. Per triangle (T + 1,
    the miss sentinel last): ``tri_material``, ``tri_tags`` (T + 1, 3) int32 (kind, step,
    instance), ``shade_tri`` (gamma-encoded Lambert), ``n_dot_l_tri``. Per material:
    ``texel_per_m``, ``shininess``, ``wet``. ``texels`` (K, 3) and ``grey`` (K,) are the
    flattened texture atlas. ``noise_seed`` (uint64) seeds the sensor's colour noise, -2..2
    grey levels per channel from a counter hash. Writes, per ray, ``out_depth`` (NaN:
    miss), ``out_color`` (N, 3) uint8, ``out_cos`` |cos incidence|, ``out_grey`` albedo,
    the material's ``out_shininess`` and ``out_wet``, and ``out_tags`` (N, 3).
    """
    mask = texture_size - 1
    miss = tri_material.shape[0] - 1
    for i in range(t_hit.shape[0]):
        t = t_hit[i]
        if not math.isfinite(t):
            out_depth[i] = np.nan
            out_cos[i] = 1.0
            out_grey[i] = 1.0
            out_shininess[i] = 0.0
            out_wet[i] = False
            for c in range(3):
                out_tags[i, c] = tri_tags[miss, c]
                out_color[i, c] = min(max(background[c] * 255.0 + _dither(noise_seed, i, c),
                                          0.0), 255.0)
            continue
        out_depth[i] = t
        tri = prim[i]
        m = tri_material[tri]
        out_shininess[i] = shininess[m]
        out_wet[i] = wet[m]
        dx, dy, dz = dirs[i, 0], dirs[i, 1], dirs[i, 2]
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        px, py, pz = origin[0] + dx * t, origin[1] + dy * t, origin[2] + dz * t
        cos_inc = abs(nx * dx + ny * dy + nz * dz) * inv_len[i]
        out_cos[i] = cos_inc
        if abs(nz) > 0.7:
            u, v = px, py
        else:
            u = (nx * py - ny * px) / (math.sqrt(nx * nx + ny * ny) + 1e-6)
            v = pz
        scale = texel_per_m[m]
        k = (m * texture_size + (int(v * scale) & mask)) * texture_size + (int(u * scale) & mask)
        out_grey[i] = grey[k]
        e_dot_l = -(dx * light[0] + dy * light[1] + dz * light[2]) * inv_len[i]
        n_dot_h = (n_dot_l_tri[tri] + cos_inc) / math.sqrt(max(2.0 + 2.0 * e_dot_l, 1e-6))
        spec = min(max(n_dot_h, 0.0), 1.0) ** 24 * spec_gain * shininess[m]
        shade = shade_tri[tri]
        for c in range(3):
            out_tags[i, c] = tri_tags[tri, c]
            value = (min(max(texels[k, c] * shade + spec, 0.0), 1.0) * 255.0
                     + _dither(noise_seed, i, c))
            out_color[i, c] = min(max(value, 0.0), 255.0)


@njit(cache=True, nogil=True)
def d435_pixels(z_ideal, near, back, draw, noise_white, noise_smooth, white_gain, smooth_gain, warp,
                dropout_field, albedo, cos_incidence, shininess, wet, fb, params, out):
    """The per-pixel part of :class:`~stairsense.sim.sensor.D435Sensor` in one pass.

    All images (H, W) float32 (``wet`` bool). ``z_ideal``: exact z-depth, NaN for no hit;
    ``near``/``back``: the 3x3 minimum / maximum of ``z_ideal`` with no hit as ``far``;
    ``draw``: uniform [0, 1) deviates for the edge effects; ``noise_white`` and
    ``noise_smooth``: a white Gaussian image and its blur, mixed with the two gains into
    subpixel disparity noise; ``warp``: disparity bias (px); ``dropout_field``: uniform
    deviates correlated in blobs; ``fb``: fx * baseline (m px). ``params`` (float32): edge
    relative jump, fattening and flying-pixel probabilities, shadow tolerance (px), min z,
    max z (m), base dropout, dark albedo, grazing cos, falloff start (m), depth scale (m),
    far (m).
    Writes the measured depth (NaN: invalid) into ``out``.
    """
    edge_jump, p_fatten, p_flying, shadow_tol = params[0], params[1], params[2], params[3]
    min_z, max_z, base_dropout, dark_albedo = params[4], params[5], params[6], params[7]
    grazing_cos, falloff_start, depth_scale, far = params[8], params[9], params[10], params[11]
    h, w = z_ideal.shape
    for r in range(h):
        # Stereo shadow: pixel u maps to u - d[u] in the right image and is hidden when a
        # pixel to its right maps at or left of it, max_{u'>u}(d[u'] - u') > d[u] - u.
        right_max = -np.inf
        for c in range(w - 1, -1, -1):
            z = z_ideal[r, c]
            if not math.isfinite(z):
                out[r, c] = np.nan
                continue
            e = fb / z - c
            shadowed = right_max > e + shadow_tol
            right_max = max(right_max, e)
            if shadowed:
                out[r, c] = np.nan
                continue
            # Edges: flying pixels and foreground fattening where the 3x3 range jumps.
            lo, hi = near[r, c], back[r, c]
            if hi - lo > edge_jump * lo:
                u = draw[r, c]
                if u < p_fatten:
                    z = lo
                elif u < p_fatten + p_flying and hi < far:
                    z = lo + (0.15 + 0.7 * (u - p_fatten) / p_flying) * (hi - lo)
            d = fb / z + white_gain * noise_white[r, c] + smooth_gain * noise_smooth[r, c] \
                + warp[r, c]
            if d <= 0.0:
                out[r, c] = np.nan
                continue
            z = fb / d
            if z < min_z or z > max_z:
                out[r, c] = np.nan
                continue
            # Dropout probability from the surface: dark, glare, grazing, far, wet.
            cos_inc = cos_incidence[r, c]
            p = base_dropout + 0.8 * min(max(1.0 - albedo[r, c] / dark_albedo, 0.0), 1.0)
            p += 0.7 * shininess[r, c] * min(max((cos_inc - 0.96) / 0.04, 0.0), 1.0)
            p += min(max((grazing_cos - cos_inc) / 0.07, 0.0), 1.0)
            p += 0.6 * min(max((z - falloff_start) / (max_z - falloff_start), 0.0), 1.0)
            if wet[r, c] or dropout_field[r, c] < p:
                out[r, c] = np.nan
                continue
            out[r, c] = round(z / depth_scale) * depth_scale

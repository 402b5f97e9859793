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


@njit(cache=True, nogil=True, inline="always")
def _direction(r, x, y, u, v):
    """World direction (unit camera-frame z) of the ray through pixel (u, v), float32."""
    return (r[0, 0] * x[u] + r[0, 1] * y[v] + r[0, 2],
            r[1, 0] * x[u] + r[1, 1] * y[v] + r[1, 2],
            r[2, 0] * x[u] + r[2, 1] * y[v] + r[2, 2])


@njit(cache=True, nogil=True)
def world_rays(world_from_camera, origin, x, y, pixels, out_rays):
    """Open3D rays (origin, direction in the world) through the centres of ``pixels``
    (flat indices, row-major over (H, W)) into ``out_rays`` (len(pixels), 6): ``x`` (W,)
    and ``y`` (H,) are the normalised image coordinates, ``world_from_camera`` (3, 3) and
    ``origin`` (3,) the pose, all float32."""
    w = x.shape[0]
    for i in range(pixels.shape[0]):
        dx, dy, dz = _direction(world_from_camera, x, y, pixels[i] % w, pixels[i] // w)
        out_rays[i, 0], out_rays[i, 1], out_rays[i, 2] = origin[0], origin[1], origin[2]
        out_rays[i, 3], out_rays[i, 4], out_rays[i, 5] = dx, dy, dz


@njit(cache=True, nogil=True)
def shade_pixels(t_hit, prim, tri_normals, world_from_camera, x, y, origin, tri_material, tri_tags,
                 shade_tri, n_dot_l_tri, texel_per_m, shininess, wet, texels, grey,
                 texture_size, background, light, spec_gain, noise_seed, out_depth, out_color,
                 out_cos, out_grey, out_shininess, out_wet, out_tags):
    """Shade N rays (module docstring of ``render`` gives the model) and gather their tags.

    Per ray, N = H * W row-major: ``t_hit`` (N,) z-depth (inf: miss), ``prim`` (N,)
    triangle ids; their directions from ``world_from_camera``, ``x`` (W,), ``y`` (H,) as in
    :func:`world_rays`. Per triangle (T + 1, the miss sentinel
    last): ``tri_normals`` (T + 1, 3), ``tri_material``, ``tri_tags`` (T + 1, 3) int32
    (kind, step, instance), ``shade_tri`` (gamma-encoded Lambert), ``n_dot_l_tri``. Per material:
    ``texel_per_m``, ``shininess``, ``wet``. ``texels`` (K, 3) and ``grey`` (K,) are the
    flattened texture atlas. ``noise_seed`` (uint64) seeds the sensor's colour noise, -2..2
    grey levels per channel from a counter hash. Writes, per ray, ``out_depth`` (NaN:
    miss), ``out_color`` (N, 3) uint8, ``out_cos`` |cos incidence|, ``out_grey`` albedo,
    the material's ``out_shininess`` and ``out_wet``, and ``out_tags`` (N, 3).
    """
    mask = texture_size - 1
    miss = tri_material.shape[0] - 1
    w = x.shape[0]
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
        col, row = i % w, i // w
        dx, dy, dz = _direction(world_from_camera, x, y, col, row)
        inv_len = np.float32(1.0 / math.sqrt(x[col] * x[col] + y[row] * y[row] + 1.0))
        nx, ny, nz = tri_normals[tri, 0], tri_normals[tri, 1], tri_normals[tri, 2]
        px, py, pz = origin[0] + dx * t, origin[1] + dy * t, origin[2] + dz * t
        cos_inc = abs(nx * dx + ny * dy + nz * dz) * inv_len
        out_cos[i] = cos_inc
        if abs(nz) > 0.7:
            u, v = px, py
        else:
            u = (nx * py - ny * px) / (math.sqrt(nx * nx + ny * ny) + 1e-6)
            v = pz
        scale = texel_per_m[m]
        k = (m * texture_size + (int(v * scale) & mask)) * texture_size + (int(u * scale) & mask)
        out_grey[i] = grey[k]
        spec = 0.0
        if shininess[m] > 0.0:
            e_dot_l = -(dx * light[0] + dy * light[1] + dz * light[2]) * inv_len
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


@njit(cache=True, nogil=True, inline="always")
def _mark_segment(u0, v0, u1, v1, reach, mask):
    """Mark every pixel (U, V) of ``mask`` whose square [U - reach, U + reach] x
    [V - reach, V + reach] meets the segment (u0, v0)-(u1, v1), given in pixel coordinates
    (pixel centres at integers)."""
    h, w = mask.shape
    # Clip to the image grown by the square's reach (Liang-Barsky): edges of big triangles
    # project far outside the image.
    du, dv = u1 - u0, v1 - v0
    ta, tb = 0.0, 1.0
    grow = reach + 0.5
    for p, q in ((-du, u0 + grow), (du, w - 1 + grow - u0), (-dv, v0 + grow),
                 (dv, h - 1 + grow - v0)):
        if p == 0.0:
            if q < 0.0:
                return
        elif p < 0.0:
            ta = max(ta, q / p)
        else:
            tb = min(tb, q / p)
    if ta > tb:
        return
    u0, v0, u1, v1 = u0 + ta * du, v0 + ta * dv, u0 + tb * du, v0 + tb * dv
    if abs(u1 - u0) < abs(v1 - v0):  # walk along the longer axis
        mask = mask.T
        u0, v0, u1, v1 = v0, u0, v1, u1
        h, w = w, h
    if u1 < u0:
        u0, v0, u1, v1 = u1, v1, u0, v0
    slope = (v1 - v0) / (u1 - u0) if u1 > u0 else 0.0
    reach = reach + 1e-3  # margin for rounding
    for uu in range(max(math.ceil(u0 - reach), 0), min(math.floor(u1 + reach), w - 1) + 1):
        ua, ub = max(uu - reach, u0), min(uu + reach, u1)
        va, vb = v0 + slope * (ua - u0), v0 + slope * (ub - u0)
        for vv in range(max(math.ceil(min(va, vb) - reach), 0),
                        min(math.floor(max(va, vb) + reach), h - 1) + 1):
            mask[vv, uu] = True


@njit(cache=True, nogil=True)
def edge_bands(camera_vertices, fx, fy, cx, cy, z_near, reach, mask):
    """Mark in ``mask`` (H, W) bool the pixels within ``reach`` pixels (Chebyshev) of a
    projected triangle edge: ``camera_vertices`` (T, 3, 3) in the camera frame (z forward,
    m), each triangle clipped to ``z >= z_near`` first. Away from every mark, all rays of a
    pixel's (2 reach)-pixel square meet the same triangles, so their first hits are on one."""
    poly = np.empty((4, 3))
    for t in range(camera_vertices.shape[0]):
        n = 0
        for k in range(3):
            a, b = camera_vertices[t, k], camera_vertices[t, (k + 1) % 3]
            if a[2] >= z_near:
                poly[n] = a
                n += 1
            if (a[2] >= z_near) != (b[2] >= z_near):
                s = (z_near - a[2]) / (b[2] - a[2])
                poly[n] = a + s * (b - a)
                n += 1
        for k in range(n):
            a, b = poly[k], poly[(k + 1) % n]
            _mark_segment(fx * a[0] / a[2] + cx, fy * a[1] / a[2] + cy,
                          fx * b[0] / b[2] + cx, fy * b[1] / b[2] + cy, reach, mask)


@njit(cache=True, nogil=True)
def fill_between_grid(step, bands, world_from_camera, origin, x, y, planes, miss, t_hit,
                      prim):
    """Hits of the pixels on the grid of every ``step``-th row and column that are not on
    the grid of every (2 step)-th, where they follow from that coarser grid's.

    ``t_hit`` (H*W,) z-depths (inf: miss) and ``prim`` triangle ids (``miss``: none) hold
    the coarser grid's hits. A pixel off ``bands`` (:func:`edge_bands` with reach
    ``step``) whose two or four neighbours on the coarser grid hit one triangle hits it too,
    at the depth of its plane (``planes`` (T, 4): unit normal, offset); where they all
    miss, it misses. Rays as in :func:`world_rays`. Writes those pixels into ``t_hit`` and
    ``prim`` and returns the flat indices of the pixels still to cast.
    """
    h, w = bands.shape
    todo = np.empty(h * w, np.int64)
    n_todo = 0
    span = 2 * step
    for r in range(0, h, step):
        r0 = r - r % span
        r1 = r0 + span if r % span else r0
        for c in range(0, w, step):
            if r == r0 and c % span == 0:
                continue
            i = r * w + c
            c0 = c - c % span
            c1 = c0 + span if c % span else c0
            if bands[r, c] or r1 >= h or c1 >= w:
                todo[n_todo] = i
                n_todo += 1
                continue
            tri = prim[r0 * w + c0]
            if prim[r1 * w + c0] != tri or prim[r0 * w + c1] != tri or prim[r1 * w + c1] != tri:
                todo[n_todo] = i
                n_todo += 1
            elif tri == miss:
                t_hit[i] = np.inf
                prim[i] = tri
            else:
                p = planes[tri]
                dx, dy, dz = _direction(world_from_camera, x, y, c, r)
                t_hit[i] = ((p[3] - p[0] * origin[0] - p[1] * origin[1] - p[2] * origin[2])
                            / (p[0] * dx + p[1] * dy + p[2] * dz))
                prim[i] = tri
    return todo[:n_todo]

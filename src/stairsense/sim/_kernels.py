"""Per-pixel shading loop of the renderer, compiled with numba (one pass, no temporaries).

Numpy needs about twenty whole-image passes for the same arithmetic; fused, the colour of a
640x480 frame costs a few milliseconds, which keeps the simulator fast on one core.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, nogil=True)
def shade_pixels(t_hit, prim, normals, dirs, inv_len, origin, num_triangles, tri_material,
                 shade_tri, n_dot_l_tri, texel_per_m, shininess, texels, grey, texture_size,
                 background, light, spec_gain, noise, out_color, out_cos, out_grey, out_tri):
    """Shade N rays (module docstring of ``render`` gives the model).

    Inputs per ray: ``t_hit`` (N,) z-depth (inf: miss), ``prim`` (N,) triangle ids,
    ``normals``/``dirs`` (N, 3), ``inv_len`` (N,) inverse ray lengths, ``noise`` (N, 3)
    int8. Per triangle (T + 1 with the miss sentinel last): ``tri_material``,
    ``shade_tri`` (gamma-encoded Lambert), ``n_dot_l_tri``. Per material: ``texel_per_m``,
    ``shininess``. ``texels`` (K, 3) and ``grey`` (K,) are the flattened texture atlas.
    Writes ``out_color`` (N, 3) uint8, ``out_cos`` |cos incidence|, ``out_grey`` albedo and
    ``out_tri`` the triangle (``num_triangles`` for misses).
    """
    mask = texture_size - 1
    for i in range(t_hit.shape[0]):
        t = t_hit[i]
        if not math.isfinite(t):
            out_tri[i] = num_triangles
            out_cos[i] = 1.0
            out_grey[i] = 1.0
            for c in range(3):
                out_color[i, c] = min(max(background[c] * 255.0 + noise[i, c], 0.0), 255.0)
            continue
        tri = prim[i]
        out_tri[i] = tri
        m = tri_material[tri]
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
            value = min(max(texels[k, c] * shade + spec, 0.0), 1.0) * 255.0 + noise[i, c]
            out_color[i, c] = min(max(value, 0.0), 255.0)


"""The frame kernel: every pixel through ray generation, traversal, shading and the write.

Models: ALGORITHMS.md 1 and 7 for primary rays: generate, find the closest hit, shade with
every light slot, write the pixel (6.13: negative -> 0, >= 1 -> 0.99999, byte = floor(256 c)).
Does not model yet: shadow rays, textures, secondary rays (reflection, refraction).
Choices: the screen is cut into 16x16 tiles processed in parallel (``prange``); each tile
keeps its own counters so the parallel loop shares nothing but the framebuffer.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from .units.raygen import primary_direction, reciprocal
from .units.shading import M_AMB, M_DIFF, distance_attenuation, light_terms, light_vector, \
    shading_normal, spot_factor, L_TYPE, TYPE_SPOT
from .units.traversal import STACK, closest_hit

TILE = 16
T_MIN = 2.0 ** -26
T_MAX = 3.689e19
N_COUNTERS = 4  # node visits, triangle tests, primary rays, error code (max)


@njit(cache=True, inline="always")
def to_byte(c):
    if c < 0 or c != c:
        return 0
    if c >= 1.0:
        c = 0.99999237
    return int(c * 256.0)


@njit(cache=True, parallel=True)
def render_frame(width, height, cam, background, groups, node_split, node_index, node_axis,
                 lists, tri, tri_axis, tri_mat, info_n, materials, lights, watchdog,
                 fb, fb_stride, shifts, tile_counters):
    """Render into ``fb`` (uint32 words of the framebuffer, row stride ``fb_stride``)."""
    tiles_x = (width + TILE - 1) // TILE
    tiles_y = (height + TILE - 1) // TILE
    for tile in prange(tiles_x * tiles_y):
        tx = tile % tiles_x
        ty = tile // tiles_x
        d = np.empty(3, dtype=np.float32)
        inv_d = np.empty(3, dtype=np.float32)
        o = np.empty(3, dtype=np.float32)
        p = np.empty(3, dtype=np.float32)
        n = np.empty(3, dtype=np.float32)
        lv = np.empty(3, dtype=np.float32)
        ad = np.empty(3, dtype=np.float32)
        s = np.empty(3, dtype=np.float32)
        tau = np.ones(3, dtype=np.float32)
        col = np.empty(3, dtype=np.float32)
        stack_node = np.empty(STACK, dtype=np.int64)
        stack_t0 = np.empty(STACK, dtype=np.float32)
        stack_t1 = np.empty(STACK, dtype=np.float32)
        counters = tile_counters[tile]
        for yy in range(TILE):
            y = ty * TILE + yy
            if y >= height:
                break
            for xx in range(TILE):
                x = tx * TILE + xx
                if x >= width:
                    break
                for i in range(3):
                    o[i] = cam[i]
                primary_direction(cam, x, y, d)
                reciprocal(d, inv_d)
                counters[2] += 1
                prim, t, beta, gamma, err = closest_hit(
                    o, d, inv_d, T_MIN, T_MAX, -1, groups, node_split, node_index, node_axis,
                    lists, tri, tri_axis, watchdog, stack_node, stack_t0, stack_t1, counters)
                if err > counters[3]:
                    counters[3] = err
                if prim < 0:
                    for c in range(3):
                        col[c] = background[c]
                else:
                    for i in range(3):
                        p[i] = o[i] + t * d[i]
                    shading_normal(info_n[prim], beta, gamma, d, n)
                    mat = materials[tri_mat[prim]]
                    for c in range(3):
                        ad[c] = 0.0
                        s[c] = 0.0
                    for li in range(lights.shape[0]):
                        light = lights[li]
                        dist = light_vector(light, p, lv)
                        ln = np.sqrt(lv[0] * lv[0] + lv[1] * lv[1] + lv[2] * lv[2])
                        if ln > 0:
                            for i in range(3):
                                lv[i] /= ln
                        factor = distance_attenuation(light, dist)
                        if light[L_TYPE] == TYPE_SPOT:
                            sf, _inside = spot_factor(light, lv)
                            factor *= sf
                        light_terms(mat, mat[M_AMB:M_AMB + 3], mat[M_DIFF:M_DIFF + 3], light, n,
                                    lv, d, tau, factor, ad, s)
                    for c in range(3):
                        col[c] = ad[c] + s[c]
                r = to_byte(col[0])
                g = to_byte(col[1])
                b = to_byte(col[2])
                fb[y * fb_stride + x] = (np.uint32(r) << shifts[0]) | (np.uint32(g) << shifts[1]) \
                    | (np.uint32(b) << shifts[2])

"""Procedural surface materials: tiled albedo textures plus what the depth sensor sees.

Textures are (S, S, 3) float32 linear RGB in [0, 1] covering ``period_m`` x ``period_m`` of
surface; the renderer samples them by surface coordinates in metres. Each material also has
a ``shininess`` (specular highlight, and depth dropouts near the mirror direction) and a
``wet`` flag (liquid: no stereo match at all, the depth is lost).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

TEXTURE_SIZE = 128


@dataclass(frozen=True)
class Material:
    name: str
    texture: np.ndarray
    period_m: float
    shininess: float = 0.0
    wet: bool = False


def _smooth_noise(rng: np.random.Generator, size: int, cells: int) -> np.ndarray:
    """(size, size) tileable noise in [0, 1] with about ``cells`` blobs across."""
    coarse = rng.random((cells, cells)).astype(np.float32)
    # Bicubic upsampling (pixel-centre aligned) of the coarse grid with two cells of
    # wrap-around padding, so that the kernel reaches across the tile's seams.
    s = cells / size
    to_source = np.array([[s, 0.0, 0.5 * s - 0.5 + 2], [0.0, s, 0.5 * s - 0.5 + 2]])
    fine = cv2.warpAffine(np.pad(coarse, 2, mode="wrap"), to_source, (size, size),
                          flags=cv2.INTER_CUBIC | cv2.WARP_INVERSE_MAP)
    return np.clip(fine, 0.0, 1.0)


def _colour(rng: np.random.Generator, lo: float, hi: float, tint: float = 0.15) -> np.ndarray:
    base = rng.uniform(lo, hi)
    return np.clip(base * (1.0 + rng.uniform(-tint, tint, 3)), 0.0, 1.0).astype(np.float32)


def _fill(colour: np.ndarray, shade: np.ndarray) -> np.ndarray:
    out = np.asarray(shade, np.float32)[..., None] * np.asarray(colour, np.float32)
    return np.clip(out, 0.0, 1.0, out=out)


def tile(rng, size=TEXTURE_SIZE):
    """Square tiles with darker grout lines; one tile per texture period."""
    shade = 0.92 + 0.08 * _smooth_noise(rng, size, 6)
    grout = max(1, size // 60)
    shade[:grout, :] *= 0.45
    shade[:, :grout] *= 0.45
    return _fill(_colour(rng, 0.45, 0.9), shade), rng.uniform(0.2, 0.6), 0.4


def marble(rng, size=TEXTURE_SIZE):
    x = np.linspace(0.0, 2 * np.pi, size, endpoint=False, dtype=np.float32)
    turbulence = 6.0 * _smooth_noise(rng, size, 5) + 3.0 * _smooth_noise(rng, size, 11)
    veins = np.abs(np.sin(x[None, :] * 2 + turbulence)) ** 0.3
    return _fill(_colour(rng, 0.6, 0.95, 0.05), 0.75 + 0.25 * veins), rng.uniform(0.6, 1.2), 0.8


def wood(rng, size=TEXTURE_SIZE):
    y = np.linspace(0.0, 1.0, size, endpoint=False, dtype=np.float32)
    planks = int(rng.integers(3, 7))
    grain = 0.85 + 0.15 * np.sin(2 * np.pi * (y[:, None] * 40 + 3 * _smooth_noise(rng, size, 4)))
    plank_shade = 0.85 + 0.3 * rng.random(planks).astype(np.float32)
    shade = grain * plank_shade[(y * planks).astype(int)][:, None]
    shade[(np.arange(size) % (size // planks)) == 0, :] *= 0.5
    colour = np.array([0.55, 0.35, 0.18], np.float32) * rng.uniform(0.6, 1.3)
    return _fill(colour, shade), rng.uniform(0.8, 1.5), 0.3


def carpet(rng, size=TEXTURE_SIZE):
    shade = 0.8 + 0.2 * rng.random((size, size)).astype(np.float32) * _smooth_noise(rng, size, 8)
    return _fill(_colour(rng, 0.1, 0.6, 0.5), shade), rng.uniform(0.3, 0.6), 0.0


def concrete(rng, size=TEXTURE_SIZE):
    shade = (0.75 + 0.2 * _smooth_noise(rng, size, 7) + 0.05 * rng.random((size, size))
             ).astype(np.float32)
    return _fill(_colour(rng, 0.35, 0.65, 0.05), shade), rng.uniform(0.8, 2.0), 0.05


def paint(rng, size=TEXTURE_SIZE):
    shade = 0.97 + 0.03 * _smooth_noise(rng, size, 4)
    return _fill(_colour(rng, 0.3, 0.95, 0.3), shade), 1.0, 0.1


def stripes(rng, size=TEXTURE_SIZE):
    """Horizontal bands (along the texture's v axis): a hard negative for line detectors."""
    bands = int(rng.integers(2, 6))
    rows = (np.arange(size) * bands // size) % 2
    dark, light = rng.uniform(0.1, 0.4), rng.uniform(0.6, 0.95)
    shade = np.where(rows[:, None] == 0, light, dark) * np.ones((1, size), np.float32)
    return _fill(_colour(rng, 0.9, 1.0), shade.astype(np.float32)), rng.uniform(0.3, 1.2), 0.1


def flat(colour, shininess=0.0):
    """A material generator of one flat colour (clothes, skin, nosing strips, spills)."""
    def make(rng, size=TEXTURE_SIZE):
        shade = 0.95 + 0.05 * _smooth_noise(rng, size, 3)
        c = np.clip(np.asarray(colour, np.float32) * rng.uniform(0.85, 1.15), 0.0, 1.0)
        return _fill(c, shade), 1.0, shininess
    return make


def foliage(rng, size=TEXTURE_SIZE):
    shade = 0.5 + 0.5 * _smooth_noise(rng, size, 16)
    return _fill(np.array([0.15, 0.45, 0.12], np.float32), shade), 0.3, 0.0


# Surfaces a floor, tread or riser may be made of, and distractor-rich ones for walls.
STRUCTURAL = {"tile": tile, "marble": marble, "wood": wood, "carpet": carpet,
              "concrete": concrete, "paint": paint}
WALLS = {"paint": paint, "tile": tile, "stripes": stripes, "concrete": concrete}
OBJECTS = {
    "terracotta": flat((0.65, 0.32, 0.2)), "foliage": foliage,
    "cloth_dark": flat((0.12, 0.12, 0.15)), "cloth_blue": flat((0.2, 0.3, 0.6)),
    "cloth_red": flat((0.6, 0.15, 0.12)), "skin": flat((0.8, 0.6, 0.5)),
    "stain": flat((0.25, 0.17, 0.1)), "spill": flat((0.35, 0.4, 0.45), shininess=1.0),
    "nosing_yellow": flat((0.95, 0.8, 0.1)), "nosing_white": flat((0.95, 0.95, 0.92)),
    "nosing_black": flat((0.05, 0.05, 0.05)), "metal": flat((0.6, 0.6, 0.62), shininess=0.9),
}


class MaterialSet:
    """The materials of one scene, indexed by the ids stored on the mesh's triangles."""

    def __init__(self, rng: np.random.Generator):
        self._rng = rng
        self.materials: list[Material] = []

    def add(self, name: str, family: dict | None = None) -> int:
        """Create a new material named ``name`` from ``family`` (default: every family)."""
        generators = family if family is not None else {**STRUCTURAL, **WALLS, **OBJECTS}
        texture, period, shininess = generators[name](self._rng)
        self.materials.append(Material(name, texture, float(period), float(shininess),
                                       wet=(name == "spill")))
        return len(self.materials) - 1

    def random(self, family: dict) -> int:
        return self.add(str(self._rng.choice(sorted(family))), family)

    def atlas(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(M, S, S, 3) textures, (M,) periods, (M,) shininess, (M,) wet flags."""
        return (np.stack([m.texture for m in self.materials]),
                np.array([m.period_m for m in self.materials], np.float32),
                np.array([m.shininess for m in self.materials], np.float32),
                np.array([m.wet for m in self.materials], bool))

"""The programming guide's "Translate" sample (section 3.2 a) in Python on rcapi.

A yellow triangle moved by (1, 1, 0), seen from (0, 0, 4) with a 60 degree perspective, on
the guide's red background; the static scene is drawn once, then three frames are
rendered as the vendor framework's test mode does. Writes out/guide_translate.png.

    python -m examples.guide_translate [--size 800x480] [--out out/guide_translate.png]
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

from rcapi import *  # noqa: F401,F403
from rcapi import Context

TRIANGLE_POS = np.array([[0.0, 1.0, 0.0], [-1.0, -1.0, 0.0], [1.0, -1.0, 0.0]], dtype=np.float32)
TRIANGLE_INDICES = np.array([0, 1, 2], dtype=np.uint8)


def static_scene_draw() -> None:
    rcStaticSceneBegin()
    rcMatrixMode(RC_MODELVIEW)
    rcLoadIdentity()
    rcTranslatef(1.0, 1.0, 0.0)
    rcEnableClientState(RC_VERTEX_ARRAY)
    color = [1.0, 1.0, 0.0, 0.0]
    rcDisable(RC_TEXTURE_2D)
    rcVertexPointer(3, RC_FLOAT, 0, TRIANGLE_POS)
    rcBindMaterial(1)
    rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT_AND_DIFFUSE, color)
    rcDrawElements(RC_TRIANGLE_FAN, 3, RC_UNSIGNED_BYTE, TRIANGLE_INDICES)
    rcStaticSceneEnd()


def on_initialize(width: int, height: int) -> None:
    rcSceneAllInit()
    rcClearColor(0.73, 0.2, 0.23, 1.0)
    rcViewport(0, 0, width, height)
    rcMatrixMode(RC_PROJECTION)
    rcLoadIdentity()
    rcuPerspective(60.0, width / height, 0.1, 100.0)
    rcuLookAt(0, 0, 4, 0, 0, 0, 0, 1, 0)
    static_scene_draw()


def main(argv=None) -> np.ndarray:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", default="800x480", help="WIDTHxHEIGHT (default 800x480)")
    p.add_argument("--out", default=os.path.join("out", "guide_translate.png"))
    p.add_argument("--device", default=None, help="device URL (default RC_DEVICE or inproc://)")
    a = p.parse_args(argv)
    width, height = (int(v) for v in a.size.lower().split("x"))
    with Context(width, height, device=a.device):
        on_initialize(width, height)
        for frame in range(3):
            t0 = time.perf_counter()
            rcFinish()
            dt = time.perf_counter() - t0
            print(f"frame {frame}: {dt * 1000:.1f} ms")
        err = rcGetError()
        if err != RC_NO_ERROR:
            raise SystemExit(f"API error {err:#x}")
        img = rcReadPixels(0, 0, width, height, RC_RGB, RC_UNSIGNED_BYTE)
    from PIL import Image
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    Image.fromarray(img).save(a.out)
    print(f"wrote {a.out} ({width}x{height})")
    return img


if __name__ == "__main__":
    main()

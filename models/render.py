"""Offscreen picture of a generated scene at one of its keyframes (``mujoco.Renderer``).

``MUJOCO_GL=egl python -m models.render paper-7disc models/paper-7disc.png`` (``osmesa``
where EGL is missing) renders ``models/<robot>/scene.xml`` at the keyframe
``load_500g_cable1`` through the scene's camera ``side``.
"""

from __future__ import annotations

import argparse
import struct
import sys
import zlib
from pathlib import Path

import numpy as np

__all__ = ["render", "write_png", "main"]


def render(robot: str, *, key: str = "load_500g_cable1", camera: str = "side",
           width: int = 640, height: int = 480) -> np.ndarray:
    """(height, width, 3) uint8 RGB of ``models/<robot>/scene.xml`` at keyframe ``key``.

    Raises:
        ValueError: unknown keyframe or camera (the message lists the model's).
    """
    import mujoco

    from .mjcf import model_dir

    model = mujoco.MjModel.from_xml_path(str(model_dir(robot) / "scene.xml"))
    keys = [model.key(i).name for i in range(model.nkey)]
    cams = [model.camera(i).name for i in range(model.ncam)]
    if key not in keys:
        raise ValueError(f"key = {key!r}: the model's keyframes are {keys}")
    if camera not in cams:
        raise ValueError(f"camera = {camera!r}: the model's cameras are {cams}")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(key).id)
    mujoco.mj_forward(model, data)
    with mujoco.Renderer(model, height, width) as renderer:
        renderer.update_scene(data, camera=camera)
        return renderer.render().copy()


def write_png(path: str | Path, rgb: np.ndarray) -> None:
    """8-bit RGB PNG (zlib, no filter) of an (H, W, 3) uint8 array."""
    rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[i].tobytes() for i in range(h))

    def chunk(tag: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + tag + body + struct.pack(">I", zlib.crc32(tag + body))

    Path(path).write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                           + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m models.render", description=__doc__.strip().splitlines()[0])
    parser.add_argument("robot", help="preset name with a generated models/<robot>/scene.xml")
    parser.add_argument("png", help="output PNG path")
    parser.add_argument("--key", default="load_500g_cable1", help="keyframe (default load_500g_cable1)")
    parser.add_argument("--size", nargs=2, type=int, default=(640, 480), metavar=("W", "H"))
    args = parser.parse_args(argv)
    try:
        write_png(args.png, render(args.robot, key=args.key, width=args.size[0], height=args.size[1]))
    except ValueError as err:
        print(f"models.render: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

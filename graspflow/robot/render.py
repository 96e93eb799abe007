"""Offscreen images of MuJoCo models: a headless OpenGL context (EGL, else OSMesa) and a camera placed
from a palm frame, so that every hand is seen from the same side of its palm."""

from __future__ import annotations

import os

import mujoco
import numpy as np


class Offscreen:
    """One OpenGL context for rendering any number of models at ``width`` x ``height``."""

    def __init__(self, width: int, height: int):
        self.width, self.height = width, height
        self._context = _headless_context(width, height)
        self._context.make_current()

    def render(
        self, model: mujoco.MjModel, data: mujoco.MjData, target, forward, up_hint, distance: float
    ) -> np.ndarray:
        """An RGB image (height, width, 3) of posed ``data``, looking along ``forward`` at ``target`` from
        ``distance``; turned half round when the camera's up points against ``up_hint``."""
        self._context.make_current()  # another context may have become current in this thread since
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        model.vis.headlight.ambient[:] = 0.45  # dark robot materials stay readable without a scene light
        model.vis.headlight.diffuse[:] = 0.7
        forward = np.asarray(forward, dtype=float) / np.linalg.norm(forward)
        camera = mujoco.MjvCamera()
        camera.lookat[:] = target
        camera.distance = distance
        camera.azimuth = float(np.degrees(np.arctan2(forward[1], forward[0])))
        camera.elevation = float(np.degrees(np.arcsin(np.clip(forward[2], -1.0, 1.0))))
        scene = mujoco.MjvScene(model, maxgeom=4000)
        context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, context)
        mujoco.mjv_updateScene(model, data, mujoco.MjvOption(), None, camera, mujoco.mjtCatBit.mjCAT_ALL, scene)
        viewport = mujoco.MjrRect(0, 0, self.width, self.height)
        mujoco.mjr_render(viewport, scene, context)
        image = np.empty((self.height, self.width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(image, None, viewport, context)
        image = np.flipud(image)
        up = np.asarray(scene.camera[0].up, dtype=float)  # MuJoCo's free camera keeps world z up
        hint = np.asarray(up_hint, dtype=float)
        hint = hint - (hint @ forward) * forward
        return image[::-1, ::-1].copy() if up @ hint < 0 else image.copy()

    def close(self) -> None:
        self._context.free()


def _headless_context(width: int, height: int):
    """EGL, else OSMesa; RuntimeError with both reasons when neither works."""
    errors = []
    for backend in ("egl", "osmesa"):
        try:
            if backend == "egl":
                from mujoco.egl import GLContext
            else:
                if os.environ.get("PYOPENGL_PLATFORM", "osmesa") != "osmesa":
                    raise RuntimeError("PyOpenGL is already set to another platform")
                from mujoco.osmesa import GLContext
            return GLContext(width, height)
        except Exception as exc:  # a missing library or driver: try the next backend
            errors.append(f"{backend}: {type(exc).__name__}: {exc}")
    raise RuntimeError("no headless OpenGL (" + "; ".join(errors) + ")")


def palm_view(rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(forward, up hint) in the model frame for a palm frame ``rotation`` (columns x distal, y radial,
    z dorsal): from the thumb side and a little palmar, the back of the hand up."""
    x, y, z = rotation.T
    forward = -y + 0.6 * z + 0.3 * x  # the camera sits radial, palmar and a little proximal
    return forward / np.linalg.norm(forward), z

"""Cameras: a fixed overview like the paper's Figure 5, a top view with region labels, GIFs.

Headless rendering uses PyBullet's ``ER_TINY_RENDERER`` (CPU); images come back as
(h, w, 3) uint8 arrays. GIFs are written with Pillow, whose ``duration`` is in ms.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: eye and target points (m, world), up vector, vertical FOV (deg)."""

    eye: tuple
    target: tuple
    up: tuple = (0.0, 0.0, 1.0)
    fov: float = 45.0
    near: float = 0.05
    far: float = 8.0

    def view(self):
        """PyBullet view matrix (column-major 16-list)."""
        return p.computeViewMatrix(self.eye, self.target, self.up)

    def projection(self, aspect: float):
        """PyBullet projection matrix for the image aspect ratio ``w / h``."""
        return p.computeProjectionMatrixFOV(self.fov, aspect, self.near, self.far)

    def project(self, points, width: int, height: int) -> np.ndarray:
        """Pixel coordinates (u right, v down) of world points, shape (k, 2)."""
        V = np.reshape(self.view(), (4, 4)).T
        P = np.reshape(self.projection(width / height), (4, 4)).T
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        clip = (P @ V @ np.c_[pts, np.ones(len(pts))].T).T
        ndc = clip[:, :2] / clip[:, 3:4]
        return np.c_[(ndc[:, 0] + 1) / 2 * width, (1 - ndc[:, 1]) / 2 * height]


def overview_camera(scene) -> Camera:
    """The fixed overview camera of Figure 5: from the person's side, above the table's corner."""
    top = scene.table.top
    return Camera(eye=(1.30, -1.30, top + 1.05), target=(-0.05, 0.02, top + 0.08), fov=40.0)


def top_camera(scene) -> Camera:
    """A camera looking straight down at the table (near-orthographic: far and narrow)."""
    top = scene.table.top
    cx, cy = scene.table.centre[0], scene.table.centre[1]
    return Camera(eye=(cx, cy - 1e-3, top + 6.0), target=(cx, cy, top), up=(0.0, 1.0, 0.0),
                  fov=16.0, near=3.0, far=7.0)


def render(client: int, camera: Camera, width: int = 640, height: int = 480) -> np.ndarray:
    """One RGB frame (h, w, 3) uint8 from ``camera`` with the tiny (CPU) renderer."""
    _, _, rgba, _, _ = p.getCameraImage(
        width, height, camera.view(), camera.projection(width / height),
        renderer=p.ER_TINY_RENDERER, lightDirection=(0.6, -0.8, 2.0), shadow=0,
        flags=p.ER_NO_SEGMENTATION_MASK, physicsClientId=client)
    return np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3].copy()


def label(image: np.ndarray, texts) -> np.ndarray:
    """Draw ``(text, (u, v))`` labels centred at pixel positions, white on a dark box."""
    from PIL import Image, ImageDraw

    img = Image.fromarray(image)
    draw = ImageDraw.Draw(img)
    for text, (u, v) in texts:
        box = draw.textbbox((0, 0), text)
        w, h = box[2] - box[0], box[3] - box[1]
        x0, y0 = u - w / 2, v - h / 2
        draw.rectangle((x0 - 2, y0 - 2, x0 + w + 2, y0 + h + 3), fill=(20, 20, 20))
        draw.text((x0, y0 - box[1]), text, fill=(255, 255, 255))
    return np.asarray(img)


def write_gif(frames, path, frame_ms: int = 100) -> Path:
    """Write RGB frames as a looping animated GIF; ``frame_ms`` is each frame's duration (ms).

    One 255-colour palette is made from a strip of the first, middle and last frames
    and applied to every frame without dithering: consistent colours, and about ten
    times faster than letting Pillow quantise each frame on its own.
    """
    from PIL import Image

    frames = [np.asarray(f, dtype=np.uint8) for f in frames]
    if not frames:
        raise ValueError("write_gif: no frames")
    strip = np.vstack([frames[0], frames[len(frames) // 2], frames[-1]])
    palette = Image.fromarray(strip).quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(frame_ms), loop=0)
    return path


def snapshot(world, view: str = "overview", width: int = 640, height: int = 480) -> np.ndarray:
    """One frame of a built world: ``"overview"`` (Figure 5's camera) or ``"top"`` (regions labelled)."""
    scene = world.scene
    if view == "overview":
        return render(world.client, overview_camera(scene), width, height)
    if view != "top":
        raise ValueError(f"unknown view {view!r}; use 'overview' or 'top'")
    cam = top_camera(scene)
    image = render(world.client, cam, width, height)
    top = scene.table.top
    texts = []
    for loc in scene.locations:
        u, v = cam.project([(loc.centre[0], loc.centre[1] - loc.extents[1] - 0.025, top)], width, height)[0]
        texts.append((loc.name, (u, v)))
    u, v = cam.project([scene.inter], width, height)[0]
    texts.append(("inter", (u, v)))
    return label(image, texts)

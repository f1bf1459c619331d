"""Cameras: a fixed overview like the paper's Figure 5, a top view with region labels, GIFs and videos.

Headless rendering uses PyBullet's ``ER_TINY_RENDERER`` (CPU); images come back as
(h, w, 3) uint8 arrays of any size from 16x16 up to :data:`MAX_SIZE` (even sides, for
H.264). GIFs are written with Pillow, whose ``duration`` is in ms; MP4 videos (H.264,
yuv420p) with the ffmpeg binary that the ``imageio-ffmpeg`` wheel ships. A video plays in
simulated time: a frame every ``N`` control steps of 10 ms is shown for ``N`` x 10 ms, i.e.
at ``100 / N`` frames per second (:func:`frame_rate`).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np
import pybullet as p

from labkit.errors import LabkitError

#: The largest frame (width, height) in pixels that ``--size`` accepts.
MAX_SIZE = (1280, 960)
MIN_SIDE = 16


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


def closeup_camera(T_hand, centre, distance: float = 0.24) -> Camera:
    """A camera near the hand, looking at a grasped object's ``centre`` (3,) along the hand's y
    axis (``T_hand``, the end effector's world pose): the fingers, which close along the
    hand's x axis, touch the object's faces at the left and right of the picture.
    It looks slightly down, from ``distance`` m away."""
    T_hand, centre = np.asarray(T_hand, float), np.asarray(centre, float)
    side = T_hand[:3, 1] * (1.0, 1.0, 0.0)
    side /= max(float(np.linalg.norm(side)), 1e-9)
    eye = centre + distance * (0.94 * side + np.array([0.0, 0.0, 0.34]))
    return Camera(eye=tuple(eye), target=tuple(centre + (0.0, 0.0, 0.01)), fov=40.0, near=0.02, far=3.0)


def render(client: int, camera: Camera, width: int = 640, height: int = 480, layered: bool = True) -> np.ndarray:
    """One RGB frame (h, w, 3) uint8 from ``camera`` with the tiny (CPU) renderer.

    With ``layered``, a world of :func:`~labkit.sim.world.build_world` filmed again by the
    same camera (a second frame of one camera and size) is drawn in two layers
    (:class:`Layers`): the still bodies once, the moving ones every frame, about six
    times faster and the same picture.
    """
    if layered:
        from labkit.sim.world import OPEN

        world = OPEN.get(client)
        if world is not None:
            layers = world.extras.get("layers")
            if layers is None:
                layers = world.extras["layers"] = Layers(world)
            frame = layers.render(camera, width, height)
            if frame is not None:
                return frame
    return _image(client, camera, width, height)[0][:, :, :3].copy()


def _image(client: int, camera: Camera, width: int, height: int) -> tuple:
    """``(rgba (h, w, 4) uint8, depth (h, w))`` of one tiny-renderer frame."""
    _, _, rgba, depth, _ = p.getCameraImage(
        width, height, camera.view(), camera.projection(width / height),
        renderer=p.ER_TINY_RENDERER, lightDirection=(0.6, -0.8, 2.0), shadow=0,
        flags=p.ER_NO_SEGMENTATION_MASK, physicsClientId=client)
    return np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4)), np.reshape(np.asarray(depth, dtype=np.float32), (height, width))


#: Bodies are hidden from a layer this far below the floor (m), out of every camera's view.
_AWAY = (0.0, 0.0, -100.0)


class Layers:
    """A world filmed in two layers: the still bodies (table, walls, person, region patches)
    rendered once per camera and size, the moving ones (the robot and the objects) every
    frame, and the two merged by depth.

    The moving layer is drawn in a copy of the world (a second PyBullet client, no
    physics run there) that holds the source world's joint angles and object poses at
    each frame; the source world is only read. Without shadows each body is lit alone,
    so a pixel of the merged frame is the nearer layer's, as in one frame of the whole
    world (pixels where a moving and a still surface are at exactly the same depth may
    differ). A camera's first frame is rendered whole (:meth:`render` returns None), and
    so is every frame of a world that has gained or lost a body since it was built (the
    copy would miss it); from its second frame on, a camera's still layer is kept (for
    the :data:`KEEP` cameras used last).
    """

    KEEP = 4

    def __init__(self, world):
        from labkit.sim.world import build_world

        self.source, self.copy, self._home = world, None, {}  # _home: each body of the copy -> its pose
        self._build = lambda: build_world(world.scene)
        self._seen, self._still = [], {}   # cameras asked for so far; (camera, w, h) -> (rgb, depth)

    def render(self, camera: Camera, width: int, height: int):
        """The merged frame, or None for a camera's first frame (render it whole), and always
        when bodies were added to the world or removed since it was built."""
        key = (camera, width, height)
        if key not in self._still:
            if key not in self._seen:
                self._seen = (self._seen + [key])[-self.KEEP:]
                return None
            if self.copy is None:
                self.copy = self._build()
                ids = [p.getBodyUniqueId(i, physicsClientId=self.copy.client)
                       for i in range(p.getNumBodies(physicsClientId=self.copy.client))]
                self._home = {b: p.getBasePositionAndOrientation(b, physicsClientId=self.copy.client) for b in ids}
            self._show(moving=False)
            rgba, depth = _image(self.copy.client, camera, width, height)
            self._still[key] = rgba[:, :, :3].copy(), depth
            while len(self._still) > self.KEEP:
                self._still.pop(next(iter(self._still)))
            self._show(moving=True)
        if p.getNumBodies(physicsClientId=self.source.client) != len(self._home):
            return None  # a body added or removed since the world was built: not in the copy
        self._still[key] = self._still.pop(key)  # the most recently used last
        self._sync()
        rgba, depth = _image(self.copy.client, camera, width, height)
        still_rgb, still_depth = self._still[key]
        return np.where((depth < still_depth)[:, :, None], rgba[:, :, :3], still_rgb)

    def _moving(self) -> list:
        return [self.copy.robot, *self.copy.bodies.values()]

    def _show(self, moving: bool) -> None:
        """Show the moving bodies and hide the still ones (``moving``), or the other way round."""
        client, movers = self.copy.client, set(self._moving())
        for body, pose in self._home.items():
            shown = (body in movers) == moving
            p.resetBasePositionAndOrientation(body, *(pose if shown else (_AWAY, (0.0, 0.0, 0.0, 1.0))),
                                              physicsClientId=client)

    def _sync(self) -> None:
        """The copy's robot joints and object poses set to the source world's now."""
        src, dst = self.source, self.copy
        joints = list(src.arm_joints + src.finger_joints)
        angles = [s[0] for s in p.getJointStates(src.robot, joints, physicsClientId=src.client)]
        p.resetJointStatesMultiDof(dst.robot, joints, [[a] for a in angles], physicsClientId=dst.client)
        for name, body in src.bodies.items():
            p.resetBasePositionAndOrientation(dst.bodies[name], *p.getBasePositionAndOrientation(
                body, physicsClientId=src.client), physicsClientId=dst.client)

    def close(self) -> None:
        """Disconnect the copy."""
        if self.copy is not None:
            self.copy.close()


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


def parse_size(text) -> tuple[int, int]:
    """``"WxH"`` as ``(W, H)`` pixels: even sides, at least 16, at most :data:`MAX_SIZE`.

    >>> parse_size("640x480")
    (640, 480)

    Raises
    ------
    LabkitError
        malformed text, an odd side (H.264's 4:2:0 colour needs even sides) or a frame
        outside 16x16 ... 1280x960.
    """
    m = re.fullmatch(r"\s*(\d{1,5})\s*[xX\u00d7]\s*(\d{1,5})\s*", str(text))
    if m is None:
        raise LabkitError(f"--size {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 640x480")
    size = (int(m.group(1)), int(m.group(2)))
    (w, h), (w_max, h_max) = size, MAX_SIZE
    if not (MIN_SIDE <= w <= w_max and MIN_SIDE <= h <= h_max):
        raise LabkitError(f"--size {text!r}: frames go from {MIN_SIDE}x{MIN_SIDE} up to {w_max}x{h_max} pixels")
    if w % 2 or h % 2:
        raise LabkitError(f"--size {text!r}: width and height must be even (H.264 video)")
    return size


def frame_rate(frame_every: int, period: float = 0.01) -> Fraction:
    """Frames per second that play a run in simulated time: a frame every ``frame_every``
    control steps of ``period`` seconds.

    >>> frame_rate(4), frame_rate(3)
    (Fraction(25, 1), Fraction(100, 3))
    """
    if int(frame_every) != frame_every or frame_every < 1:
        raise LabkitError(f"a frame every {frame_every!r} control steps: expected a whole number >= 1")
    return 1 / (int(frame_every) * Fraction(period).limit_denominator(10 ** 6))


def write_video(frames, path, fps) -> Path:
    """Write RGB frames (all of one size, even sides) as an H.264 MP4 at ``fps`` frames per second.

    The encoder is libx264 in the ffmpeg binary of ``imageio-ffmpeg`` (no system ffmpeg
    needed); yuv420p colour and the index at the front (``+faststart``), so slides,
    browsers and phones play it. ``fps`` may be a Fraction (see :func:`frame_rate`).
    """
    import imageio_ffmpeg

    frames = iter(frames)
    first = next(frames, None)
    if first is None:
        raise ValueError("write_video: no frames")
    first = np.ascontiguousarray(first[:, :, :3], dtype=np.uint8)
    h, w = first.shape[:2]
    if w % 2 or h % 2:
        raise ValueError(f"write_video: frames of {w}x{h} pixels; H.264 needs even sides")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = imageio_ffmpeg.write_frames(
        str(path), (w, h), fps=Fraction(fps), codec="libx264", quality=None, macro_block_size=1,
        output_params=["-crf", "18", "-preset", "medium", "-movflags", "+faststart"])
    writer.send(None)  # start ffmpeg
    try:
        writer.send(first)
        for frame in frames:
            frame = np.ascontiguousarray(frame[:, :, :3], dtype=np.uint8)
            if frame.shape[:2] != (h, w):
                raise ValueError(f"write_video: a frame of {frame.shape[1]}x{frame.shape[0]} among {w}x{h} frames")
            writer.send(frame)
    except BaseException:
        writer.close()
        path.unlink(missing_ok=True)  # no half-written video
        raise
    writer.close()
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
        u, v = cam.project([(loc.centre[0], loc.centre[1] - loc.half_size[1] - 0.025, top)], width, height)[0]
        texts.append((loc.name, (u, v)))
    u, v = cam.project([scene.inter], width, height)[0]
    texts.append(("inter", (u, v)))
    return label(image, texts)

"""The files of a run: ``run.json``, ``trajectory.npz``, and with ``gif`` the animation and the plots.

``labkit run --out DIR [--gif]`` writes, through :func:`write_run`:

- ``DIR/run.json`` — the run's report (:attr:`labkit.sim.run.Run.report`), strict JSON;
- ``DIR/trajectory.npz`` — every control step, for replaying, plotting or checking a run
  outside labkit (:data:`TRAJECTORY_COLUMNS`, :func:`write_trajectory`);
- ``DIR/run.gif`` — the overview frames, 100 ms each (the run must have rendered frames);
- ``DIR/ee_path.png`` and ``DIR/clearance.png`` — :func:`labkit.sim.viz.plot_ee_path`
  and :func:`labkit.sim.viz.plot_clearance`;
- with ``video``, an H.264 MP4 of the frames in simulated time: one frame every ``N``
  control steps of 10 ms plays at ``100 / N`` frames per second
  (:func:`labkit.sim.camera.frame_rate`); ``labkit run --video`` renders a frame every
  :func:`video_frame_every` steps, i.e. 10 fps (2 fps under ``LABKIT_FAST``).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

TRAJECTORY_COLUMNS = {
    "t": "(N,) time at the end of each control step, s",
    "step": "(N,) the plan step each control step belongs to (1 = the first step after v0)",
    "q": "(N, 6) joint angles of the JACO at t, rad (labkit's q: the DH table's joint variables)",
    "qd": "(N, 6) joint velocities commanded during the step, rad/s",
    "fingers": "(N, 3) proximal finger joint angles, rad (0 = open)",
    "ee": "(N, 3) end-effector position (DH frame 6), m, world frame",
    "objects": "(k,) object names, the order of the object columns",
    "object_pose": "(N, k, 7) each object's pose: position x, y, z (m, world) and quaternion qx, qy, qz, qw",
    "link_groups": "(g,) names of the robot's link groups, the order of link_clearance",
    "link_clearance": "(N, g) smallest clearance of each link group to any body, m (exact below 5 cm)",
    "penetration": "(N,) deepest any robot link is inside any body, m",
}
"""The arrays of ``trajectory.npz`` (``numpy.load``), name -> shape and meaning."""

GIF_FRAME_MS = 100
"""Duration of one GIF frame (ms)."""


def gif_frame_every() -> int:
    """Control steps between two GIF frames: 20 (0.2 s simulated), 50 under ``LABKIT_FAST``."""
    from labkit import fast_mode

    return 50 if fast_mode() else 20


def video_frame_every() -> int:
    """Control steps between two video frames: 10 (0.1 s simulated: 10 fps), 50 under ``LABKIT_FAST``."""
    from labkit import fast_mode

    return 50 if fast_mode() else 10


def video_path(text) -> Path:
    """The ``--video`` file, which must end in ``.mp4`` (checked before a run starts)."""
    from labkit.errors import LabkitError

    path = Path(text)
    if path.suffix.lower() != ".mp4" or not path.stem:
        raise LabkitError(f"--video {text!r}: expected a file name ending in .mp4 (an H.264 video)")
    return path


def write_run(run, out, gif: bool = False, video=None, frame_every: int | None = None) -> list:
    """Write the files of ``run`` into the folder ``out`` (created); return their paths.

    ``video`` (a path ending in ``.mp4``) also writes the run's frames as a video at
    ``100 / frame_every`` fps, ``frame_every`` being the cadence the run rendered them at;
    the GIF then takes every frame that falls on its own cadence (:func:`gif_frame_every`).
    The paths are also listed in ``run.report["files"]`` (``run.json`` first).
    """
    from labkit.execution import CONTROL_PERIOD

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "run.json", write_trajectory(run.execution, out / "trajectory.npz")]
    frames = run.execution.frames
    if gif and frames:
        from labkit.sim import viz
        from labkit.sim.camera import write_gif

        skip = max(1, gif_frame_every() // frame_every) if frame_every else 1
        paths.append(write_gif(frames[::skip], out / "run.gif", frame_ms=GIF_FRAME_MS))
        paths += viz.save_run_plots(run.execution, run.scene, out, title=run.report["task"])
    if video is not None and frames:
        from labkit.sim.camera import frame_rate, write_video

        fps = frame_rate(frame_every, CONTROL_PERIOD)
        paths.append(write_video(frames, video_path(video), fps))
        run.report["video"] = {"path": str(video), "frame_every": frame_every, "fps": float(fps),
                               "frames": len(frames), "seconds": float(len(frames) / fps),
                               "size": [int(frames[0].shape[1]), int(frames[0].shape[0])]}
    run.report["files"] = [str(p) for p in paths]
    (out / "run.json").write_text(json.dumps(run.report, indent=2) + "\n")
    return paths


def write_trajectory(ex, path) -> Path:
    """Write the per-control-step log ``ex`` (:class:`~labkit.sim.record.Execution`) as a
    compressed ``.npz`` with the arrays of :data:`TRAJECTORY_COLUMNS`; return the path."""
    path = Path(path)
    np.savez_compressed(path, t=ex.t, step=ex.step_of, q=ex.q, qd=ex.qd, fingers=ex.fingers, ee=ex.ee,
                        objects=np.array(ex.object_names, dtype=str),
                        object_pose=np.concatenate([ex.objects, ex.object_quats], axis=2),
                        link_groups=np.array(ex.link_names, dtype=str), link_clearance=ex.link_clearance,
                        penetration=ex.penetration)
    return path

"""The files of a run: ``run.json``, ``trajectory.npz``, and with ``gif`` the animation and the plots.

``labkit run --out DIR [--gif]`` writes, through :func:`write_run`:

- ``DIR/run.json`` — the run's report (:attr:`labkit.sim.run.Run.report`), strict JSON;
- ``DIR/trajectory.npz`` — every control step, for replaying, plotting or checking a run
  outside labkit (:data:`TRAJECTORY_COLUMNS`, :func:`write_trajectory`);
- ``DIR/run.gif`` — the overview frames, 100 ms each (the run must have rendered frames);
- ``DIR/ee_path.png`` and ``DIR/clearance.png`` — :func:`labkit.sim.viz.plot_ee_path`
  and :func:`labkit.sim.viz.plot_clearance`.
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


def write_run(run, out, gif: bool = False) -> list:
    """Write the files of ``run`` into the folder ``out`` (created); return their paths.

    The paths are also listed in ``run.report["files"]`` (``run.json`` first).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "run.json", write_trajectory(run.execution, out / "trajectory.npz")]
    if gif and run.execution.frames:
        from labkit.sim import viz
        from labkit.sim.camera import write_gif

        paths.append(write_gif(run.execution.frames, out / "run.gif", frame_ms=GIF_FRAME_MS))
        paths += viz.save_run_plots(run.execution, run.scene, out, title=run.report["task"])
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

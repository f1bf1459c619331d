"""Course figures of stage 7 (the simulated JACO), registered for ``labkit render``.

Scene snapshots (Figure 5's overview camera, a top view with the regions labelled), the
last frames of both paper tasks, and the plots of a run: the end-effector path and the
clearances over time. Under ``LABKIT_FAST`` the images are smaller.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _size():
    from labkit import fast_mode

    return (320, 240) if fast_mode() else (640, 480)


def scene_snapshot(view: str = "overview", scene=None, size=None) -> np.ndarray:
    """A frame of the scene in its initial arrangement (``"overview"`` or ``"top"``)."""
    from labkit.planning import load_scene
    from labkit.sim.camera import snapshot
    from labkit.sim.world import build_world

    world = build_world(load_scene(scene) if not hasattr(scene, "objects") else scene)
    try:
        for _ in range(20):  # let the objects settle on the table
            world.step()
        return snapshot(world, view, *(size or _size()))
    finally:
        world.close()


@lru_cache(maxsize=4)
def _task_run(task: str):
    from labkit.sim.run import execute_task

    return execute_task(None, task, frame_every=10 ** 9, frame_size=_size(), progress=False)


def last_frame(task: str) -> np.ndarray:
    """The overview frame at the end of a paper task, executed headless, with its verdict."""
    from labkit.sim.camera import label

    run = _task_run(task)
    image = run.execution.frames[-1]
    final = run.report["final_arrangement"]
    text = f"{task}: {'success' if run.report['success'] else 'FAILED'} - " + \
        ", ".join(f"{o} in {final[o]}" for o in final)
    return label(image, [(text, (image.shape[1] / 2, 10))])


def plot_ee_path(ex, scene, title: str = ""):
    """End-effector path: top view over the regions (left) and height over time (right)."""
    fig, (ax, az) = plt.subplots(1, 2, figsize=(10, 4.2), gridspec_kw={"width_ratios": [1.15, 1]})
    for loc in scene.locations:
        (x0, y0, _), (x1, y1, _) = loc.box()
        ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, color=loc.rgba[:3], alpha=0.45, lw=0))
        ax.text((x0 + x1) / 2, y0 - 0.012, loc.name, ha="center", va="top", fontsize=7)
    ax.plot(*np.asarray(scene.inter)[:2], "k+", ms=10)
    ax.text(scene.inter[0] + 0.015, scene.inter[1], "inter", fontsize=7, va="center")
    if len(ex.ee):
        sc = ax.scatter(ex.ee[:, 0], ex.ee[:, 1], c=ex.t, s=2, cmap="viridis")
        fig.colorbar(sc, ax=ax, label="time (s)", shrink=0.8)
        az.plot(ex.t, ex.ee[:, 2] - scene.table.top, lw=1.2)
        for s in ex.steps:
            az.axvline(s.start, color="0.85", lw=0.6, zorder=0)
    ax.plot(*np.asarray(scene.robot.base)[:2], "ks", ms=6)
    t = scene.table
    ax.set_xlim(t.centre[0] - t.size[0] / 2, t.centre[0] + t.size[0] / 2)
    ax.set_ylim(t.centre[1] - t.size[1] / 2, t.centre[1] + t.size[1] / 2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"end-effector path {title}".strip())
    az.set_xlabel("time (s)")
    az.set_ylabel("height above the table (m)")
    az.set_title("end-effector height (grey: plan steps)")
    fig.tight_layout()
    return fig


def plot_clearance(ex, title: str = ""):
    """Clearance (fcl) of the gripper + held object to each obstacle over time, and the minimum."""
    fig, ax = plt.subplots(figsize=(9, 4))
    if len(ex.t):
        for j, name in enumerate(ex.clearance_names):
            col = ex.clearance[:, j]
            if np.isfinite(col).any():
                ax.plot(ex.t, np.where(np.isfinite(col), col, np.nan), lw=1, label=name)
        low = np.min(np.where(np.isfinite(ex.clearance), ex.clearance, np.inf), axis=1)
        ax.plot(ex.t, low, "k", lw=1.6, label="minimum")
        k = int(np.argmin(low))
        ax.annotate(f"min {low[k] * 1000:.1f} mm", (ex.t[k], low[k]), xytext=(10, 25),
                    textcoords="offset points", arrowprops={"arrowstyle": "->"}, fontsize=8)
    ax.axhline(0.0, color="r", lw=0.8, ls="--")
    ax.set_yscale("symlog", linthresh=0.01)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("clearance (m, symlog)")
    ax.set_title(f"clearance of gripper and held object {title}".strip())
    ax.legend(fontsize=7, ncol=4, loc="upper right")
    fig.tight_layout()
    return fig


def save_run_plots(ex, scene, out, title: str = "") -> list:
    """Write ``ee_path.png`` and ``clearance.png`` of a run into ``out``; return the paths."""
    from labkit.figures import save

    out = Path(out)
    return [save(plot_ee_path(ex, scene, title), out / "ee_path.png"),
            save(plot_clearance(ex, title), out / "clearance.png")]


def sim_scene_overview():
    """The assistive scene in PyBullet from the overview camera (cf. the paper's Figure 5)."""
    return scene_snapshot("overview")


def sim_scene_top():
    """Top view of the scene with the eight regions of interest and loc_inter labelled."""
    return scene_snapshot("top")


def sim_task1_last_frame():
    """Task 1 (eq. 7) executed on the simulated JACO: the last frame."""
    return last_frame("task1")


def sim_task2_last_frame():
    """Task 2 (eq. 8) executed on the simulated JACO: the last frame."""
    return last_frame("task2")


def sim_task2_clearance():
    """Task 2: clearance of the gripper (and held object) to every obstacle, per control step."""
    return plot_clearance(_task_run("task2").execution, "(task2)")


FIGURES = {
    "sim_scene_overview": sim_scene_overview,
    "sim_scene_top": sim_scene_top,
    "sim_task1_last_frame": sim_task1_last_frame,
    "sim_task2_last_frame": sim_task2_last_frame,
    "sim_task2_clearance": sim_task2_clearance,
}

"""Course figures of stage 7 (the simulated JACO), registered for ``labkit render``.

Scene snapshots (Figure 5's overview camera, a top view with the regions labelled), the
last frames of both paper tasks, close-ups of every grasp of both, and the plots of a
run: the end-effector path and the clearances over time. Under ``LABKIT_FAST`` the images are smaller.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from labkit import fast_mode
from labkit.planning import load_scene
from labkit.registry import Figure
from labkit.sim.camera import label, snapshot
from labkit.sim.clearance import CUTOFF
from labkit.sim.run import run_task
from labkit.sim.world import build_world


def _size():
    return (320, 240) if fast_mode() else (640, 480)


def scene_snapshot(view: str = "overview", scene=None, size=None):
    """A frame of the scene in its initial arrangement (``"overview"`` or ``"top"``), as a PIL image."""
    from PIL import Image

    world = build_world(load_scene(scene))
    try:
        for _ in range(20):  # let the objects settle on the table
            world.step()
        return Image.fromarray(snapshot(world, view, *(size or _size())))
    finally:
        world.close()


@lru_cache(maxsize=4)
def _task_run(task: str):
    return run_task(None, task, frame_every=10 ** 9, frame_size=_size(), progress=False, closeups=True)


def run_image(run):
    """The last overview frame of a run (rendered with ``frame_every > 0``) with its verdict (PIL)."""
    from PIL import Image

    if not run.execution.frames:
        raise ValueError("this run rendered no frames: execute it with frame_every > 0")
    image = run.execution.frames[-1]
    final = run.report["final_arrangement"]
    task = run.report["task"] if len(run.report["task"]) <= 34 else run.report["task"][:31] + "..."
    verdict = f"{task}: {'success' if run.report['success'] else 'FAILED'}"
    where = "  ".join(f"{o}:{final[o]}" for o in final)
    h, w = image.shape[:2]
    return Image.fromarray(label(image, [(verdict, (w / 2, 10)), (where, (w / 2, h - 10))]))


def grasp_closeups(run, columns: int = 2):
    """Every grasp of a run seen from beside the hand as the fingers have closed (the run
    rendered with ``closeups=True``), in a grid, each labelled with its plan step, the
    finger contacts PyBullet counts and the deepest penetration of the step (PIL)."""
    from PIL import Image

    shots = run.execution.closeups
    if not shots:
        raise ValueError("this run rendered no close-ups: execute it with closeups=True")
    grasps = {s["index"]: s["grasp"] for s in run.report["steps"] if s.get("grasp")}
    h, w = shots[0][2].shape[:2]
    rows = -(-len(shots) // columns)
    sheet = np.full((rows * h, columns * w, 3), 255, dtype=np.uint8)
    for i, (index, obj, image) in enumerate(shots):
        g = grasps.get(index, {})
        text = (f"step {index}: GRASP {obj}, {g.get('finger_contacts', '?')} finger contacts, "
                f"deepest {g.get('max_penetration_m', float('nan')) * 1000:.2f} mm")
        r, c = divmod(i, columns)
        sheet[r * h:(r + 1) * h, c * w:(c + 1) * w] = label(image, [(text, (w / 2, h - 10))])
    return Image.fromarray(sheet)


def last_frame(task: str):
    """The overview frame at the end of a paper task, executed headless, with its verdict."""
    return run_image(_task_run(task))


#: The reactivity demo: the salad pushed 4 cm in x and y while the arm is on its way to it.
REACTIVITY_TASK, REACTIVITY_DISPLACE = "E salad@pers", "salad:-0.04,0.04@200"


@lru_cache(maxsize=1)
def _reactivity_run():
    return run_task(None, REACTIVITY_TASK, displace=REACTIVITY_DISPLACE, frame_every=10 ** 9,
                        frame_size=_size(), progress=False)


def plot_reactivity(run, scene=None):
    """Top view around the displaced object: where the plan put it, where it was pushed,
    the end-effector path and the point where the fingers closed."""
    scene = run.scene if scene is None else scene
    ex, d = run.execution, run.report["displace"]
    j = ex.object_names.index(d["object"])
    obj = scene.object(d["object"])
    start, moved = ex.objects[0, j], ex.objects[min(d["step"] + 5, len(ex.t) - 1), j]
    closing = np.flatnonzero(np.diff(ex.fingers[:, 0]) > 0)
    fig, ax = plt.subplots(figsize=(5.6, 5))
    loc = scene.location(scene.initial[d["object"]])
    (x0, y0, _), (x1, y1, _) = loc.box()
    ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, color=loc.rgba[:3], alpha=0.35, lw=0,
                               label=f"location {loc.name} (label {scene.label_of(loc.name)})"))
    w, h = obj.size[:2]
    ax.add_patch(plt.Rectangle((start[0] - w / 2, start[1] - h / 2), w, h, fill=False, ls="--", ec="0.3",
                               label=f"{d['object']} where the plan put it"))
    ax.add_patch(plt.Rectangle((moved[0] - w / 2, moved[1] - h / 2), w, h, color=obj.rgba[:3], alpha=0.8,
                               label=f"{d['object']} after the push (step {d['step']})"))
    ax.plot(ex.ee[:, 0], ex.ee[:, 1], "k-", lw=1, label="end-effector path")
    if closing.size:
        g = ex.ee[closing[0]]
        ax.plot(g[0], g[1], "r*", ms=14, label="fingers close here")
    ax.set_xlim(loc.centre[0] - 0.2, loc.centre[0] + 0.2)
    ax.set_ylim(loc.centre[1] - 0.2, loc.centre[1] + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"reactivity: {run.report['task']} ({'success' if run.report['success'] else 'failed'})")
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig


#: The replanning demo (notebook 08): Task 1, the heated meat put back on the preparation area.
REPLAN_TASK, REPLAN_MOVES = "task1", ("meat:prep@4200",)

_ACTION_COLOURS = {"MOVE": "#9ecae1", "GRASP": "#fdae6b", "HOLD": "#a1d99b", "PLACE": "#bcbddc"}


@lru_cache(maxsize=1)
def _replan_run():
    return run_task(None, REPLAN_TASK, moves=REPLAN_MOVES, progress=False)


def plot_replans(run):
    """The original plan and every replanned one, one row each, step by step: executed steps
    solid (an interrupted one edged red), the steps a replan dropped faded, each event a
    dashed line where the robot noticed it."""
    records, plans = run.execution.steps, [run.plan] + [r.plan for r in run.replans if r.found]
    starts = [1]
    for k in range(1, len(plans)):
        starts.append(next(s.index for s in records if s.plan == k))
    width = max(st + len(p) for st, p in zip(starts, plans))
    fig, ax = plt.subplots(figsize=(max(7.0, 0.36 * width), 1.1 + 0.75 * len(plans)))
    for row, (plan, first) in enumerate(zip(plans, starts)):
        done = {s.index: s for s in records if s.plan == row}
        y = len(plans) - 1 - row
        for j, step in enumerate(plan.steps[1:]):
            x = first + j
            rec = done.get(x)
            ax.add_patch(plt.Rectangle((x - 0.45, y - 0.32), 0.9, 0.64, color=_ACTION_COLOURS[step.action],
                                       alpha=1.0 if rec else 0.25, lw=0))
            if rec is not None and rec.status != "done":
                ax.add_patch(plt.Rectangle((x - 0.45, y - 0.32), 0.9, 0.64, fill=False, ec="#d62728", lw=2))
            what = step.target or step.ee
            ax.text(x, y, f"{step.action[0]}\n{what}", ha="center", va="center", fontsize=6,
                    alpha=1.0 if rec else 0.4)
    for r in run.replans:
        x = next((s.index for s in records if s.start >= r.time - 1e-9), width) - 0.5
        ax.axvline(x, color="#d62728", ls="--", lw=1)
        what = "; ".join(e.text() for e in r.events)
        ax.text(x + 0.1, len(plans) - 0.45, f"{r.time:.1f} s: {what} (DFA state {r.dfa_state})", fontsize=7,
                color="#d62728", va="bottom")
    ax.set_yticks(range(len(plans)))
    ax.set_yticklabels([f"replan {k} ({len(p)} actions)" if k else f"original ({len(p)} actions)"
                        for k, p in reversed(list(enumerate(plans)))])
    ax.set_xlim(0.3, width + 0.7)
    ax.set_ylim(-0.6, len(plans) + 0.1)
    ax.set_xlabel("step of the run (M = MOVE, G = GRASP, H = HOLD, P = PLACE; faded: dropped by a replan)")
    ax.set_title(f"{run.report['task']}: the original plan and the replanned one "
                 f"({'success' if run.report['success'] else 'failed'})", fontsize=10)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    fig.tight_layout()
    return fig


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
    """Clearance (fcl) of the robot to each body over time (left) and of each link group to any
    body (right), with the minimum. Values below the monitor's cutoff (5 cm, dotted) are exact;
    above it a value may be a lower bound (:mod:`labkit.sim.clearance`)."""
    fig, (ax, ag) = plt.subplots(1, 2, figsize=(12, 4), sharey=True)
    for axis, data, names in ((ax, ex.clearance, ex.clearance_names), (ag, ex.link_clearance, ex.link_names)):
        if not len(ex.t):
            axis.text(0.5, 0.5, "nothing measured: the plan had no motion", ha="center", transform=axis.transAxes)
            continue
        for j, name in enumerate(names):
            col = data[:, j]
            if np.isfinite(col).any():
                axis.plot(ex.t, np.where(np.isfinite(col), col, np.nan), lw=1, label=name.replace("_", " "))
        low = np.min(np.where(np.isfinite(data), data, np.inf), axis=1)
        axis.plot(ex.t, low, "k", lw=1.6, label="minimum")
        k = int(np.argmin(low))
        axis.annotate(f"min {low[k] * 1000:.1f} mm", (ex.t[k], low[k]), xytext=(10, 25),
                      textcoords="offset points", arrowprops={"arrowstyle": "->"}, fontsize=8)
        axis.axhline(0.0, color="r", lw=0.8, ls="--")
        axis.axhline(CUTOFF, color="0.4", lw=0.8, ls=":",
                     label=f"{CUTOFF * 100:g} cm, the monitor's cutoff:\nexact below, a lower bound above")
        axis.set_yscale("symlog", linthresh=0.01)
        axis.set_xlabel("time (s)")
        axis.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_ylabel("clearance (m, symlog)")
    ax.set_title(f"robot to each body {title}".strip())
    ag.set_title(f"each link group to any body {title}".strip())
    fig.tight_layout()
    return fig


def save_run_plots(ex, scene, out, title: str = "") -> list:
    """Write ``ee_path.png`` and ``clearance.png`` of a run into ``out``; return the paths.

    (Saved here rather than with :func:`labkit.figures.save`, which switches matplotlib
    to Agg on import and would stop a notebook from showing figures inline.)
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for fig, name in ((plot_ee_path(ex, scene, title), "ee_path.png"), (plot_clearance(ex, title), "clearance.png")):
        fig.savefig(out / name, dpi=110, bbox_inches="tight")
        plt.close(fig)
        paths.append(out / name)
    return paths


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


def sim_task1_grasps():
    """Task 1: every GRASP from beside the hand, the fingers closed on the object's faces."""
    return grasp_closeups(_task_run("task1"))


def sim_task2_grasps():
    """Task 2: every GRASP from beside the hand (the book across its narrow side)."""
    return grasp_closeups(_task_run("task2"))


def sim_task2_ee_path():
    """Task 2: the end-effector path over the regions and its height over time."""
    run = _task_run("task2")
    return plot_ee_path(run.execution, run.scene, "(task2)")


def sim_reactivity():
    """Reactivity: the salad is pushed mid-run and the gripper closes on it where it now is."""
    return plot_reactivity(_reactivity_run())


def sim_replanning():
    """Replanning: Task 1 with the heated meat put back on the preparation area; the original
    plan and the replanned one."""
    return plot_replans(_replan_run())


def sim_task2_clearance():
    """Task 2: clearance of every robot link (and the held object) to every body, per control step."""
    return plot_clearance(_task_run("task2").execution, "(task2)")


FIGURES = {
    "sim_scene_overview": Figure(sim_scene_overview, "07_pick_and_place"),
    "sim_scene_top": Figure(sim_scene_top, "00_tour"),
    "sim_task1_last_frame": Figure(sim_task1_last_frame, "07_pick_and_place"),
    "sim_task2_last_frame": Figure(sim_task2_last_frame, "07_pick_and_place"),
    "sim_task1_grasps": Figure(sim_task1_grasps, "07_pick_and_place"),
    "sim_task2_grasps": Figure(sim_task2_grasps, "07_pick_and_place"),
    "sim_task2_ee_path": Figure(sim_task2_ee_path, "07_pick_and_place"),
    "sim_task2_clearance": Figure(sim_task2_clearance, "07_pick_and_place"),
    "sim_reactivity": Figure(sim_reactivity, "07_pick_and_place"),
    "sim_replanning": Figure(sim_replanning, "08_replanning"),
}

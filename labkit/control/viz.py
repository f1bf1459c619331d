"""Course figures of stages 5-6, registered for `labkit render` (see labkit.figures).

Plotting functions take data (an arm and primitives, or a :func:`simulate` log) and
return a matplotlib Figure; the notebooks call them with their own runs (and with slider
values), while the zero-argument functions in :data:`FIGURES` draw the default runs
offline. The default runs use small hand-made scenes (this module does not import the
planning layer): the planar arm in the x-z plane, and the JACO at the origin above a
table with a wall, two objects and a target region.
"""
from __future__ import annotations

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from labkit.control.controller import Controller, Goal, simulate
from labkit.control.distances import point_line_distance, point_plane_distance, point_point_distance
from labkit.control.geometry import Cylinder, Plane, Region
from labkit.control.vfi import semi_cylinder_rows
from labkit.registry import Figure
from labkit.robot import jaco, planar

# ----------------------------------------------------------------------------- teaching scenes
#: Planar arm (x-z plane): a wall at x = 1.05, an object at x = 0.62 (top 0.3 m), a region beyond it.
PLANAR_WALL = Plane([-1.0, 0.0, 0.0], -1.05, "wall")
PLANAR_FLOOR = Plane.horizontal(-0.15, "floor")
PLANAR_CYLINDER = Cylinder.vertical([0.62, 0.0], radius=0.08, top_height=0.30, name="object")
PLANAR_REGION = Region([0.88, 0.0, 0.2], [0.24, 0.6, 0.3], name="region")
PLANAR_Q0 = np.array([1.9, -1.1, -1.1])


def planar_goal(height: float = 0.12) -> Goal:
    """The planar teaching goal: reach the region behind the object at ``height``."""
    return Goal(PLANAR_REGION, height, (PLANAR_WALL, PLANAR_FLOOR), (PLANAR_CYLINDER,))


#: JACO at the origin; table top at z = 0, a wall at y = -0.55, two objects, target region.
JACO_Q0 = np.radians([180.0, 180.0, 60.0, 180.0, -60.0, 75.0])


def jaco_goal(height: float = 0.12) -> Goal:
    """The JACO teaching goal: a region in front of the robot between two objects."""
    keep_out = (Plane.horizontal(0.0, "table"), Plane([0.0, 1.0, 0.0], -0.55, "wall"))
    cylinders = (Cylinder.vertical([0.12, -0.38], 0.07, 0.09, "salad"),
                 Cylinder.vertical([-0.2, -0.42], 0.07, 0.08, "book"))
    return Goal(Region([-0.05, -0.42, 0.1], [0.14, 0.14, 0.2], name="target"), height, keep_out, cylinders)


def planar_run(eta: float = 2.0, lam: float = 0.01, d_safe: float = 0.02, duration: float = 6.0,
               backend: str = "daqp", links: bool = True) -> dict:
    """A closed-loop run of the planar arm to :func:`planar_goal` (kinematic, dt = 10 ms); with
    ``links`` its control points keep every link out of the cylinder, not only the end effector."""
    arm = planar()
    ctl = Controller(arm, eta=eta, lam=lam, d_safe=d_safe, point_down=False, max_approach=0.3,
                     backend=backend, points=arm.points if links else ())
    return simulate(ctl, PLANAR_Q0, planar_goal(), duration, dt=0.01)


def jaco_run(eta: float = 2.0, lam: float = 0.01, d_safe: float = 0.02, duration: float = 8.0,
             backend: str = "osqp") -> dict:
    """A closed-loop run of the kinematic JACO to :func:`jaco_goal` (dt = 10 ms)."""
    ctl = Controller(jaco(), eta=eta, lam=lam, d_safe=d_safe, backend=backend)
    return simulate(ctl, JACO_Q0, jaco_goal(), duration, dt=0.01)


# ----------------------------------------------------------------------------- drawing helpers
def draw_planar_scene(ax, arm, q, goal: Goal, distances: bool = True):
    """Draw the arm (x-z plane), the goal's planes, cylinder sections, region and distances."""
    ax.set_aspect("equal")
    lo, hi = np.array([-0.3, -0.2]), np.array([1.3, 1.3])
    box = goal.region
    (cx, _, cz), (ex, _, ez) = box.centre, box.size
    ax.add_patch(plt.Rectangle((cx - ex / 2, lo[1]), ex, hi[1] - lo[1], color="tab:green", alpha=0.12,
                               label="region (lateral faces)"))
    ax.axhline(goal.height, color="tab:green", ls="--", lw=1, label="target height")
    for plane in goal.keep_out:
        n, c = plane.normal, plane.offset
        if abs(n[0]) > 0.5:  # vertical plane x = c / n_x
            x = c / n[0]
            ax.axvspan(x, hi[0] if n[0] < 0 else lo[0], color="0.5", alpha=0.35)
            ax.axvline(x, color="0.3", lw=1.5)
        else:
            z = c / n[2]
            ax.axhspan(lo[1], z, color="0.5", alpha=0.35)
            ax.axhline(z, color="0.3", lw=1.5)
    for cyl in goal.cylinders:
        x, top = cyl.axis.point[0], cyl.top.offset
        ax.add_patch(plt.Rectangle((x - cyl.radius, lo[1]), 2 * cyl.radius, top - lo[1], color="tab:purple",
                                   alpha=0.3, label="semi-infinite cylinder"))
        ax.plot([x - 1.6 * cyl.radius, x + 1.6 * cyl.radius], [top, top], color="tab:purple", lw=1)
        ax.plot([x, x], [lo[1], top + 0.05], color="tab:pink", lw=1)
    frames = arm.frames(q)
    pts = np.vstack([frames[:, [0, 2], 3]])
    ax.plot(pts[:, 0], pts[:, 1], "-o", color="k", lw=3, ms=5, label="planar arm")
    p = pts[-1]
    if distances:
        for cyl in goal.cylinders:
            x = cyl.axis.point[0]
            ax.annotate("", (x + np.sign(p[0] - x) * cyl.radius, p[1]), (p[0], p[1]),
                        arrowprops=dict(arrowstyle="<->", color="tab:purple"))
        for plane in goal.keep_out:
            n = plane.normal[[0, 2]]
            d = plane.distance([p[0], 0.0, p[1]])
            ax.annotate("", p - d * n, p, arrowprops=dict(arrowstyle="<->", color="0.2"))
    ax.set(xlim=lo[0:1].tolist() + hi[0:1].tolist(), ylim=(lo[1], hi[1]), xlabel="x (m)", ylabel="z (m)")
    return ax


def _row_groups(names) -> tuple:
    """The end effector's rows one by one, and the control points' rows merged per primitive.

    A control point's row is named ``point:row`` after an end-effector row; the merged
    row ``links:row`` is the closest point (clearance) and active when any point's is.
    Returns ``(labels, columns)``.
    """
    names = list(names)
    own = set(names)
    merged = {}
    for j, name in enumerate(names):
        rest = name.partition(":")[2]
        if rest in own:
            merged.setdefault(rest, []).append(j)
    point_rows = {j for cols in merged.values() for j in cols}
    labels = [n for j, n in enumerate(names) if j not in point_rows] + [f"links:{rest}" for rest in merged]
    columns = [[j] for j in range(len(names)) if j not in point_rows] + list(merged.values())
    return labels, columns


def plot_response(log: dict, eta: float, title: str = "", show_down: bool = True):
    """Task error, clearances of the switched-on rows, and active rows over time (3 panels); the
    control points' rows are merged per primitive (``links:table``: the closest point), drawn
    dashed in the colour of the end effector's row of the same primitive."""
    t = log["t"]
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.5), sharex=True)
    ax = axes[0]
    ax.plot(t, log["task_error"], label=r"$\tilde x$ = height error (m)")
    if show_down:
        ax.plot(t, log["down_error"] / 10, label="gripper-down error / 10 (rad)")
    ax.plot(t, log["task_error"][0] * np.exp(-eta * t), "k:", lw=1, label=r"$\tilde x_0 e^{-\eta t}$")
    ax.axhline(0, color="0.7", lw=0.8)
    ax.set(ylabel="task error")
    ax.legend(fontsize=8, loc="upper right")
    ax = axes[1]
    names, columns = _row_groups(log["names"])
    clearance = np.where(log["on"], log["clearance"], np.inf)
    clearance = np.stack([clearance[:, cols].min(axis=1) for cols in columns], axis=1)
    clearance[~np.isfinite(clearance)] = np.nan
    primitives = list(dict.fromkeys(name.removeprefix("links:") for name in names))
    colours = plt.get_cmap("tab10" if len(primitives) <= 10 else "tab20").colors
    for j, name in enumerate(names):   # one colour per primitive, its control points' row dashed
        if np.any(np.isfinite(clearance[:, j])):
            links = name.startswith("links:")
            ax.plot(t, clearance[:, j], label=name, lw=1.2, ls="--" if links else "-",
                    color=colours[primitives.index(name.removeprefix("links:")) % len(colours)])
    ax.axhline(0, color="k", lw=0.8)
    ax.set(ylabel="clearance (m)\n(d - d_safe, sqrt(D) - R)", ylim=(-0.5, 1.0))
    ax.legend(fontsize=7, ncol=3, loc="upper right")
    ax = axes[2]
    active = np.stack([log["active"][:, cols].any(axis=1) for cols in columns], axis=1).astype(float)
    ax.imshow(active.T, aspect="auto", interpolation="nearest", cmap="Greys",
              extent=(t[0], t[-1] + log["dt"], len(names) - 0.5, -0.5))
    ax.set_yticks(range(len(names)), names, fontsize=7)
    ax.set(xlabel="t (s)", ylabel="active rows")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_approach(logs, eta: float, names=("table", "wall"), title: str = "", runs=None):
    """Clearance to keep-out planes on a log scale, each with its VFI bound c0 exp(-eta t) (dotted);
    ``runs`` names each log in the legend (default ``run 1``, ``run 2``, ...)."""
    runs = [f"run {i + 1}" for i in range(len(logs))] if runs is None else runs
    fig, ax = plt.subplots(figsize=(7, 4))
    for run, log in zip(runs, logs):
        t = log["t"]
        for j, name in enumerate(log["names"]):
            c = log["clearance"][:, j]
            if name not in names or c[0] <= 0 or c.min() > 0.5 * c[0]:
                continue  # violated from the start, or never approached: nothing to show
            line, = ax.semilogy(t, np.maximum(c, 1e-6), lw=1.5, label=f"{run}: {name}")
            ax.semilogy(t, c[0] * np.exp(-eta * t), ":", color=line.get_color(), lw=1.2)
    ax.set(xlabel="t (s)", ylabel="d - d_safe (m)", ylim=(1e-4, 1.0),
           title=title or rf"keep-out planes: approach no faster than $e^{{-\eta t}}$ (dotted), $\eta$ = {eta:g}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def jacobian_check_data(arm=None, q=None, h: float = 1e-6):
    """Analytic vs central-difference Jacobians of a plane, line and point distance (planar arm)."""
    arm = planar() if arm is None else arm
    q = PLANAR_Q0 if q is None else np.asarray(q, dtype=float)
    cases = {
        "plane (wall)": lambda p, J: point_plane_distance(p, J, PLANAR_WALL.normal, PLANAR_WALL.offset),
        "line (cylinder axis)": lambda p, J: point_line_distance(p, J, PLANAR_CYLINDER.axis.point,
                                                                 PLANAR_CYLINDER.axis.direction),
        "point": lambda p, J: point_point_distance(p, J, [0.9, 0.0, 0.1]),
    }
    out = {}
    for name, fn in cases.items():
        pose, jac = arm.kinematics(q)
        _, J = fn(pose[:3, 3], jac[:3])
        fd = np.array([(fn(arm.ee_pose(q + h * e)[:3, 3], jac[:3])[0] - fn(arm.ee_pose(q - h * e)[:3, 3], jac[:3])[0])
                       / (2 * h) for e in np.eye(arm.n)])
        out[name] = (np.asarray(J, dtype=float), fd)
    return out


# ----------------------------------------------------------------------------- figures
def fig_planar_distances():
    """Stage 5: the planar arm with a wall, a semi-infinite cylinder (section) and a target region."""
    fig, ax = plt.subplots(figsize=(6.5, 6))
    draw_planar_scene(ax, planar(), PLANAR_Q0, planar_goal())
    handles, labels = ax.get_legend_handles_labels()
    ax.legend(dict(zip(labels, handles)).values(), dict(zip(labels, handles)).keys(), fontsize=8, loc="upper left")
    ax.set_title("distances of the end effector (arrows)")
    return fig


def fig_jacobian_check():
    """Stage 5: distance Jacobians (analytic) against central finite differences, planar arm."""
    data = jacobian_check_data()
    fig, axes = plt.subplots(1, len(data), figsize=(10, 3.2))
    for ax, (name, (J, fd)) in zip(axes, data.items()):
        idx = np.arange(len(J))
        ax.bar(idx - 0.18, J, 0.36, label="analytic")
        ax.bar(idx + 0.18, fd, 0.36, label="finite diff.")
        ax.set(title=f"{name}\nmax |diff| = {np.abs(J - fd).max():.1e}", xticks=idx,
               xticklabels=[f"q{i + 1}" for i in idx])
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig_semi_infinite_cylinder():
    """Stage 5 (Figure 4): semi-infinite cylinders cut by planes around the non-manipulated objects."""
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)

    goal = jaco_goal()
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    theta = np.linspace(0, 2 * np.pi, 40)
    for cyl in goal.cylinders:
        x0, y0, _ = cyl.axis.point
        z = np.linspace(0.0, cyl.top.offset, 2)
        T, Z = np.meshgrid(theta, z)
        ax.plot_surface(x0 + cyl.radius * np.cos(T), y0 + cyl.radius * np.sin(T), Z, color="tab:purple", alpha=0.25)
        ax.plot([x0, x0], [y0, y0], [0, cyl.top.offset + 0.08], color="tab:pink", lw=2)
        g = np.linspace(-1.6, 1.6, 2) * cyl.radius
        X, Y = np.meshgrid(x0 + g, y0 + g)
        ax.plot_surface(X, Y, np.full_like(X, cyl.top.offset), color="0.6", alpha=0.4, edgecolor="0.35", shade=False)
        ax.bar3d(x0 - 0.03, y0 - 0.03, 0, 0.06, 0.06, cyl.top.offset - 0.03, color="tab:green", alpha=0.9)
    c, e = goal.region.centre, goal.region.size
    ax.bar3d(c[0] - 0.03, c[1] - 0.03, 0, 0.06, 0.06, 0.05, color="tab:red")
    xs = [c[0] - e[0] / 2, c[0] + e[0] / 2]
    ys = [c[1] - e[1] / 2, c[1] + e[1] / 2]
    for x in xs:
        ax.plot([x, x], ys, [0.001, 0.001], color="tab:red", lw=1)
    for y in ys:
        ax.plot(xs, [y, y], [0.001, 0.001], color="tab:red", lw=1)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color="tab:purple", alpha=0.35, label="forbidden zone: within the radius, below the cut"),
                       Patch(fc="0.6", ec="0.35", alpha=0.4, label="cutting plane (the object's top + margin)"),
                       Line2D([], [], color="tab:pink", lw=2, label="cylinder axis (a vertical line)"),
                       Patch(color="tab:green", label="objects not manipulated"),
                       Patch(color="tab:red", label="the manipulated object"),
                       Line2D([], [], color="tab:red", lw=1, label="target region (its lateral faces)")],
              loc="upper left", fontsize=7, framealpha=0.9)
    ax.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)", xlim=(-0.35, 0.25), ylim=(-0.6, -0.2), zlim=(0, 0.3),
           title="forbidden: within the radius AND below the cutting plane")
    ax.view_init(elev=22, azim=-60)
    return fig


def fig_cylinder_switch():
    """Stage 5: which rows of a semi-infinite cylinder are on (eq. 6), over the x-z plane."""
    cyl = PLANAR_CYLINDER
    x, z = np.meshgrid(np.linspace(0.3, 0.95, 131), np.linspace(-0.1, 0.6, 141))
    pts = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], axis=1)
    code = np.empty(len(pts))
    eye = np.eye(3)
    for i, p in enumerate(pts):
        W, _ = semi_cylinder_rows(*point_line_distance(p, eye, cyl.axis.point, cyl.axis.direction),
                                  cyl.radius**2, *point_plane_distance(p, eye, cyl.top.normal, cyl.top.offset), 1.0)
        code[i] = np.any(W[0] != 0) + 2 * np.any(W[1] != 0)
    fig, ax = plt.subplots(figsize=(6, 5))
    cmap = matplotlib.colors.ListedColormap(["white", "tab:purple", "tab:orange", "tab:red"])
    ax.pcolormesh(x, z, code.reshape(x.shape), cmap=cmap, vmin=-0.5, vmax=3.5, shading="auto", alpha=0.55)
    ax.add_patch(plt.Rectangle((cyl.axis.point[0] - cyl.radius, -0.1), 2 * cyl.radius, cyl.top.offset + 0.1,
                               fill=False, lw=2, ec="k"))
    handles = [plt.Rectangle((0, 0), 1, 1, color=c, alpha=0.55) for c in cmap.colors]
    ax.legend(handles, ["no row", "side row on (below top)", "top row on (within radius)", "both (inside)"],
              fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    ax.set(aspect="equal", xlabel="x (m)", ylabel="z (m)", title="semi-infinite cylinder: the switch of eq. (6)")
    fig.subplots_adjust(left=0.1, right=0.6)   # room for the legend beside the axes
    return fig


def fig_planar_response():
    """Stage 6: eq. (2) on the planar arm: task error, clearances and active rows (eta 2, lambda 0.01, d_safe 0.02)."""
    return plot_response(planar_run(), eta=2.0, title="planar arm, eq. (2)", show_down=False)


def fig_planar_path():
    """Stage 6: the planar arm's path over the object into the region (every 0.4 s)."""
    log, arm = planar_run(), planar()
    fig, ax = plt.subplots(figsize=(6.5, 6))
    draw_planar_scene(ax, arm, log["q"][-1], planar_goal(), distances=False)
    for q in log["q"][::40]:
        pts = arm.frames(q)[:, [0, 2], 3]
        ax.plot(pts[:, 0], pts[:, 1], "-", color="0.6", lw=1)
    ax.plot(log["position"][:, 0], log["position"][:, 2], color="tab:blue", lw=2, label="end effector")
    ax.set_title("over the object and into the region; the links' points keep the arm out of it", fontsize=10)
    return fig


def fig_jaco_response():
    """Stage 6: eq. (2) on the kinematic JACO with the gripper-down and joint-limit terms: errors, clearances, active rows."""
    return plot_response(jaco_run(), eta=2.0, title="kinematic JACO, eq. (2) + gripper down + joint limits")


def fig_exponential_approach():
    """Stage 6: VFI in action: the distance to each keep-out plane shrinks no faster than exp(-eta t)."""
    eta, ctl = 2.0, Controller(jaco(), eta=2.0)
    logs, runs = [], []
    # The task asks for heights at or below the table's margin: only the table row stops it.
    for k, height in enumerate((-0.05, 0.0, 0.015)):
        q0 = JACO_Q0 + np.radians([8.0 * k, -6.0 * k, 4.0 * k, 0, 0, 0])
        logs.append(simulate(ctl, q0, jaco_goal(height), 5.0, dt=0.01))
        runs.append(f"start {k + 1}, goal z = {100 * height:+.1f} cm")
    return plot_approach(logs, eta, names=("table",), runs=runs,
                         title=r"table row: $d - d_{safe}$ (solid) never below $c_0 e^{-\eta t}$ (dotted), $\eta$ = 2")


FIGURES = {
    "vfi_planar_distances": Figure(fig_planar_distances, "05_vfi_geometry"),
    "vfi_jacobian_check": Figure(fig_jacobian_check, "05_vfi_geometry"),
    "vfi_semi_infinite_cylinder": Figure(fig_semi_infinite_cylinder, "05_vfi_geometry"),
    "vfi_cylinder_switch": Figure(fig_cylinder_switch, "05_vfi_geometry"),
    "controller_planar_response": Figure(fig_planar_response, "06_constrained_controller"),
    "controller_planar_path": Figure(fig_planar_path, "06_constrained_controller"),
    "controller_jaco_response": Figure(fig_jaco_response, "06_constrained_controller"),
    "vfi_exponential_approach": Figure(fig_exponential_approach, "06_constrained_controller"),
}

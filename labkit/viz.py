"""The course-wide figure: the pipeline of the paper's Figure 1, drawn.

Figure 1 of the paper ("Adapted manipulation framework") has two layers: the high-level
planner of He et al. (2015) in four steps (the LTL task specification, the manipulation
abstraction, the DFA, the product graph searched by Dijkstra) and, instead of a motion
planner, the constrained motion controller of Marinho et al. (2019) that executes the plan.
:func:`pipeline_figure` draws it with the notebook and the labkit module of every box.
"""
from __future__ import annotations

import matplotlib.pyplot as plt
from matplotlib.patches import FancyBboxPatch

from labkit.registry import Figure

#: The boxes: name -> (x, y, title, detail, notebook), in axes units of a 16 x 9 canvas.
BOXES = {
    "spec": (0.3, 6.2, "task specification φ", "co-safe LTL over obj@label", "01 · labkit.ltl"),
    "dfa": (4.3, 6.2, "DFA A_φ", "states, letters, guards", "02 · labkit.ltl"),
    "scene": (0.3, 3.6, "scene", "objects O, locations L, labels", "03 · labkit.planning"),
    "abstraction": (4.3, 3.6, "abstraction R", "GRASP / PLACE / HOLD / MOVE", "03 · labkit.planning"),
    "product": (8.3, 4.9, "product P = R × A_φ", "Dijkstra / A*: shortest\naccepting path", "04 · labkit.planning"),
    "plan": (12.3, 4.9, "task plan", "v0, v1, …, vF", "04 · labkit.planning"),
    "controller": (12.3, 0.7, "constrained controller", "QP of eq. (2), VFI rows (3)–(6)", "05–06 · labkit.control"),
    "robot": (8.3, 0.7, "JACO in PyBullet", "executes; judged by A_φ", "07 · labkit.sim"),
}
ARROWS = [("spec", "dfa"), ("scene", "abstraction"), ("dfa", "product"), ("abstraction", "product"),
          ("product", "plan"), ("plan", "controller"), ("controller", "robot")]
W, H = 3.4, 1.7


def _centre(name, side):
    x, y = BOXES[name][:2]
    return {"left": (x, y + H / 2), "right": (x + W, y + H / 2), "top": (x + W / 2, y + H),
            "bottom": (x + W / 2, y)}[side]


def pipeline_figure():
    """The paper's Figure 1: task specification → DFA; scene → abstraction; their product searched for the task plan; the plan executed by the VFI-constrained controller on the JACO."""
    fig, ax = plt.subplots(figsize=(11, 6.2))
    ax.set_xlim(0, 16)
    ax.set_ylim(-0.6, 9.2)
    ax.axis("off")
    # each frame's title sits where no arrow runs: the planner's above its frame, the
    # execution's to the left of its frame (the plan's arrow enters that frame from above)
    for (x0, y0, x1, y1), text, colour, (tx, ty, ha, va) in [
            ((0.05, 3.35, 15.95, 8.45), "high-level planner (He et al. 2015), §3.2", "#3b6ea5",
             (0.2, 8.57, "left", "bottom")),
            ((8.05, 0.45, 15.95, 2.75), "execution:\nthe constrained controller of\nMarinho et al. 2019, §2.2, §3.3",
             "#a5563b", (7.8, 1.6, "right", "center"))]:
        ax.add_patch(FancyBboxPatch((x0, y0), x1 - x0, y1 - y0, boxstyle="round,pad=0.05", fill=False,
                                    ls="--", lw=1.2, ec=colour))
        ax.text(tx, ty, text, color=colour, fontsize=9, ha=ha, va=va, multialignment=ha)
    for name, (x, y, title, detail, where) in BOXES.items():
        ax.add_patch(FancyBboxPatch((x, y), W, H, boxstyle="round,pad=0.06", fc="#f4f6f8", ec="0.35", lw=1.0))
        ax.text(x + W / 2, y + H - 0.35, title, ha="center", va="center", fontsize=9.5, weight="bold")
        ax.text(x + W / 2, y + H / 2 - 0.05, detail, ha="center", va="center", fontsize=8)
        ax.text(x + W / 2, y + 0.25, where, ha="center", va="center", fontsize=7.5, color="0.35", style="italic")
    sides = {("spec", "dfa"): ("right", "left"), ("scene", "abstraction"): ("right", "left"),
             ("dfa", "product"): ("right", "left"), ("abstraction", "product"): ("right", "left"),
             ("product", "plan"): ("right", "left"), ("plan", "controller"): ("bottom", "top"),
             ("controller", "robot"): ("left", "right")}
    for a, b in ARROWS:
        start, end = _centre(a, sides[(a, b)][0]), _centre(b, sides[(a, b)][1])
        ax.annotate("", xy=end, xytext=start, arrowprops=dict(arrowstyle="-|>", lw=1.3, color="0.2",
                                                               shrinkA=2, shrinkB=4))
    # the reactive loop: the controller reads the geometry back from the simulator at every step
    ax.annotate("", xy=_centre("controller", "bottom"), xytext=_centre("robot", "bottom"),
                arrowprops=dict(arrowstyle="-|>", lw=1.1, color="#a5563b", connectionstyle="arc3,rad=0.35",
                                shrinkA=2, shrinkB=2))
    ax.text(12.0, -0.5, "object positions read back every 10 ms (reactive)", ha="center", fontsize=7.5,
            color="#a5563b")
    ax.text(8.0, 9.05, "Figure 1 of Pereira & Adorno, rebuilt in labkit: each box with its notebook and module",
            ha="center", fontsize=10)
    return fig


FIGURES = {"pipeline": Figure(pipeline_figure, "00_tour",
                              "The paper's Figure 1 rebuilt: specification and scene become a DFA and the "
                              "abstraction, their product is searched for the task plan, the constrained "
                              "controller executes it on the JACO.")}

"""The files of a run: ``run.json``, and with ``gif`` the animation and the two plots.

``labkit run --out DIR [--gif]`` writes, through :func:`write_run`:

- ``DIR/run.json`` — the run's report (:attr:`labkit.sim.run.Run.report`), strict JSON;
- ``DIR/run.gif`` — the overview frames, 100 ms each (the run must have rendered frames);
- ``DIR/ee_path.png`` and ``DIR/clearance.png`` — :func:`labkit.sim.viz.plot_ee_path`
  and :func:`labkit.sim.viz.plot_clearance`.
"""
from __future__ import annotations

import json
from pathlib import Path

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
    paths = [out / "run.json"]
    if gif and run.execution.frames:
        from labkit.sim import viz
        from labkit.sim.camera import write_gif

        paths.append(write_gif(run.execution.frames, out / "run.gif", frame_ms=GIF_FRAME_MS))
        paths += viz.save_run_plots(run.execution, run.scene, out, title=run.report["task"])
    run.report["files"] = [str(p) for p in paths]
    (out / "run.json").write_text(json.dumps(run.report, indent=2) + "\n")
    return paths

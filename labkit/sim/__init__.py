"""Stage 7: the paper's tasks executed on a simulated JACO in PyBullet (§3.2, §3.3, §4).

- :mod:`~labkit.sim.urdf` — the JACO URDF generated from ``labkit.robot.jaco.DH_TABLE``.
- :mod:`~labkit.sim.world` — the PyBullet world built from a scene.
- :mod:`~labkit.sim.executor` — a plan executed step by step in that world: the reach
  phases by the VFI controller, GRASP/PLACE by the fingers (:class:`Executor`).
- :mod:`~labkit.sim.grip` — fingers that close until they touch; contacts counted by PyBullet.
- :mod:`~labkit.sim.clearance` — the python-fcl clearance monitor: every robot link against
  every body (table, walls, objects, the person), every control step.
- :mod:`~labkit.sim.background` — that monitor in a second process, beside the control loop.
- :mod:`~labkit.sim.record` — the per-control-step log of a run (:class:`Execution`).
- :mod:`~labkit.sim.run` — :func:`execute_plan` (execute and judge a plan),
  :func:`run_task` (plan, then execute).
- :mod:`~labkit.sim.camera` — overview, top and close-up cameras, GIFs and videos.
- :mod:`~labkit.sim.files` — ``run.json``, ``trajectory.npz``, the GIF, video and plots of a
  run (:func:`write_run`).
- :mod:`~labkit.sim.viz` — the figures (imports matplotlib; not imported here).

What a step *means* to the controller (phases, goals, parameters, the verdict) is the
pure-Python layer :mod:`labkit.execution`. The only labkit package that imports pybullet.
"""
import os as _os


def _import_pybullet_quietly():
    """Import pybullet with file descriptor 2 silenced: it prints its build time on import,
    which would otherwise land in every CLI error message and ``--json`` run."""
    try:
        saved, null = _os.dup(2), _os.open(_os.devnull, _os.O_WRONLY)
    except OSError:  # no real stderr (some notebook front ends): import as is
        import pybullet  # noqa: F401
        return
    try:
        _os.dup2(null, 2)
        import pybullet  # noqa: F401
    finally:
        _os.dup2(saved, 2)
        _os.close(saved)
        _os.close(null)


_import_pybullet_quietly()
from labkit.sim.executor import Executor, execute  # noqa: E402
from labkit.sim.files import write_run  # noqa: E402
from labkit.sim.record import Execution  # noqa: E402
from labkit.sim.run import Run, execute_plan, run_task  # noqa: E402

__all__ = ["Execution", "Executor", "Run", "execute", "execute_plan", "run_task", "write_run"]

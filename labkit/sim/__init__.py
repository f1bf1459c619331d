"""Stage 7: the paper's tasks executed on a simulated JACO in PyBullet (§3.2, §3.3, §4).

- :mod:`~labkit.sim.urdf` — the JACO URDF generated from ``labkit.robot.jaco.DH_TABLE``.
- :mod:`~labkit.sim.world` — the PyBullet world built from a scene.
- :mod:`~labkit.sim.executor` — a plan executed step by step: HOLD/MOVE by the VFI
  controller, GRASP/PLACE by the fingers (:func:`motion_phases`, :func:`execute`).
- :mod:`~labkit.sim.clearance` — the python-fcl clearance monitor.
- :mod:`~labkit.sim.camera` — overview and top cameras, GIFs.
- :mod:`~labkit.sim.run` — :func:`run_task`: plan, execute, judge from the simulator.
- :mod:`~labkit.sim.viz` — the figures (imports matplotlib; not imported here).

The only labkit package that imports pybullet.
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
from labkit.sim.executor import CONTROL_PERIOD, Displacement, Execution, Params, execute, motion_phases  # noqa: E402
from labkit.sim.run import TaskRun, execute_task, parse_displace, run_task  # noqa: E402

__all__ = ["CONTROL_PERIOD", "Displacement", "Execution", "Params", "TaskRun", "execute", "execute_task",
           "motion_phases", "parse_displace", "run_task"]

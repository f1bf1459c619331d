"""robot and control import neither pybullet nor the planning layer (the layers of the README's package section)."""
import subprocess
import sys


def test_robot_and_control_stay_below_planning_and_sim():
    code = ("import sys, labkit.robot, labkit.control, labkit.control.viz; "
            "bad = [m for m in sys.modules if m == 'pybullet' or m.startswith(('labkit.planning', 'labkit.sim', "
            "'labkit.ltl'))]; print(bad); sys.exit(1 if bad else 0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr

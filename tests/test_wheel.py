"""A non-editable install works: the built wheel, installed in a fresh virtual environment,
finds its package data (the scene, the URDF) through importlib.resources."""
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel_venv(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                    "--wheel-dir", str(tmp / "dist"), str(ROOT)], check=True, capture_output=True)
    wheel = next((tmp / "dist").glob("labkit-*.whl"))
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
                    "--no-index", str(wheel)], check=True, capture_output=True)
    # the dependencies come from this environment's site-packages (a plain path: its .pth
    # files, labkit's editable finder among them, are not run)
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return wheel, venv, tmp


def test_the_wheel_holds_the_package_data(wheel_venv):
    names = zipfile.ZipFile(wheel_venv[0]).namelist()
    assert "labkit/assets/scenes/assistive.toml" in names
    assert "labkit/assets/jaco/jaco2_j2n6s300.urdf" in names
    assert not any(n.startswith(("notebooks/", "tests/", "assets/")) for n in names)


def test_the_installed_wheel_plans_and_builds_a_dfa_outside_the_checkout(wheel_venv):
    _, venv, tmp = wheel_venv
    where = subprocess.run([str(venv / "bin" / "python"), "-c", "import labkit; print(labkit.__file__)"],
                           capture_output=True, text=True, cwd=tmp, check=True).stdout
    assert where.startswith(str(venv))
    r = subprocess.run([str(venv / "bin" / "labkit"), "plan", "--task", "task1"], capture_output=True, text=True,
                       cwd=tmp)
    assert r.returncode == 0, r.stderr
    assert "plan: 23 actions" in r.stdout
    r = subprocess.run([str(venv / "bin" / "labkit"), "dfa", "E(meat@heat & X E meat@pers)"], capture_output=True,
                       text=True, cwd=tmp)
    assert r.returncode == 0 and "3 states" in r.stdout, r.stdout + r.stderr
    code = "from labkit.sim.urdf import URDF_PATH; print(URDF_PATH.is_file(), URDF_PATH)"
    r = subprocess.run([str(venv / "bin" / "python"), "-c", code], capture_output=True, text=True, cwd=tmp)
    assert r.stdout.startswith(f"True {venv}"), r.stdout + r.stderr

"""The package as a user gets it: a wheel, installed (not editable) into a fresh venv, finds its data."""

import importlib.util
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow  # builds and installs a wheel


def test_the_wheel_installs_and_runs_the_demo_with_its_bundled_data(tmp_path):
    dist = tmp_path / "dist"
    # with this environment's setuptools if it has one (no download), else pip fetches it for the build
    isolation = ["--no-build-isolation"] if importlib.util.find_spec("setuptools") else []
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", *isolation, "-q",
                            "-w", str(dist), str(ROOT)], capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stderr
    (wheel,) = dist.glob("exo2d-*.whl")
    env = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(env)
    python = env / ("Scripts/python.exe" if sys.platform == "win32" else "bin/python")
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    # exo2d from the wheel only; its dependencies (torch is a 750 MB install) from this test's environment
    install = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site),
                              str(wheel)], capture_output=True, text=True, timeout=600)
    assert install.returncode == 0, install.stderr
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    code = ("import exo2d, sys; from exo2d.cli import main; print(exo2d.__file__); "
            "sys.exit(main(['demo', '--seconds', '1', '--out', 'demo.gif']))")
    demo = subprocess.run([str(python), "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert demo.returncode == 0, demo.stderr
    assert demo.stdout.splitlines()[0].startswith(str(site))  # the installed wheel, not this repository
    assert (tmp_path / "demo.gif").stat().st_size > 10_000
    code = ("from exo2d import har; from exo2d.policies import BUNDLED, HAR_MODELS, bundled_har_model, load_policy; "
            "[load_policy(name) for name in BUNDLED]; [har.HARModel.load(bundled_har_model(n)) for n in HAR_MODELS]; "
            "model = har.HARModel.load(bundled_har_model()); "
            "print(len(har.load_recordings(['sample'], rate_hz=model.windows.rate_hz)))")
    data = subprocess.run([str(python), "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert data.returncode == 0, data.stderr
    assert int(data.stdout) > 0  # every bundled policy, the HAR models and the sample recordings came with the wheel

"""Every example runs with its defaults and writes what it says it writes."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("[0-9][0-9]_*.py"))

pytestmark = pytest.mark.slow  # the examples train and render


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script, tmp_path):
    result = subprocess.run([sys.executable, str(script), "--out-dir", str(tmp_path)],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    written = [line.split("wrote ")[-1].strip() for line in result.stdout.splitlines() if "wrote " in line]
    assert written, result.stdout
    for path in written:
        assert Path(path).is_file() and Path(path).stat().st_size > 0

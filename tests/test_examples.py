"""Every example runs and writes what it says it writes.

The two that train run a smaller budget than their default (``--steps``): the
same code path, checkpoints and files, without the minute of PPO a user waits
for (their defaults are what the docs quote)."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("[0-9][0-9]_*.py"))

pytestmark = pytest.mark.slow  # the examples train and render


SMALLER = {"04_watch_ppo_learn.py": ["--steps", "12288"], "06_another_body.py": ["--steps", "4096"]}
"""Budgets the tests run instead of an example's default."""


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script, tmp_path):
    result = subprocess.run([sys.executable, str(script), "--out-dir", str(tmp_path), *SMALLER.get(script.name, [])],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    written = [line.split("wrote ")[-1].strip() for line in result.stdout.splitlines() if "wrote " in line]
    assert written, result.stdout
    for path in written:
        assert Path(path).is_file() and Path(path).stat().st_size > 0

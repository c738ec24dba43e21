"""Every example runs and writes what it says it writes.

The two that train run a smaller budget than their default (``--steps``): the
same code path, checkpoints and files, without the minute of PPO a user waits
for (their defaults are what the docs quote). Each runs as ``python SCRIPT`` runs it
(``runpy``, as ``__main__``, its arguments in ``sys.argv``), in the test's own
process: the torch import is paid once, not once a script."""

import runpy
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("[0-9][0-9]_*.py"))

pytestmark = pytest.mark.slow  # the examples train and render


SMALLER = {"04_watch_ppo_learn.py": ["--steps", "12288"], "06_another_body.py": ["--steps", "4096"]}
"""Budgets the tests run instead of an example's default."""


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", [str(script), "--out-dir", str(tmp_path), *SMALLER.get(script.name, [])])
    monkeypatch.syspath_prepend(str(script.parent))  # as python puts the script's folder first
    try:
        runpy.run_path(str(script), run_name="__main__")
    except SystemExit as exc:  # a script that ends with sys.exit(status)
        assert exc.code in (None, 0), capsys.readouterr().err
    stdout = capsys.readouterr().out
    written = [line.split("wrote ")[-1].strip() for line in stdout.splitlines() if "wrote " in line]
    assert written, stdout
    for path in written:
        assert Path(path).is_file() and Path(path).stat().st_size > 0

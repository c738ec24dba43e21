"""Every Python code block in the README and the reference pages runs, so the docs cannot rot.

The blocks of one page run in order in one namespace, like a notebook, in a
temporary folder (so files a page writes land there). The tutorials run as
their notebooks, shell commands and all (``tests/test_notebooks.py``).
"""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def blocks(page: Path):
    return re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)


PAGES_WITH_CODE = [page for page in PAGES if blocks(page) and page.parent.name != "tutorials"]
"""The tutorials' code runs as their notebooks, shell commands included (tests/test_notebooks.py)."""


@pytest.mark.slow
@pytest.mark.parametrize("page", PAGES_WITH_CODE, ids=[str(p.relative_to(ROOT)) for p in PAGES_WITH_CODE])
def test_code_blocks_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__docs__"}
    for i, code in enumerate(blocks(page)):
        exec(compile(code, f"{page.name}[{i}]", "exec"), namespace)


def test_every_tutorial_has_code_to_run():
    tutorials = sorted((ROOT / "docs" / "tutorials").glob("*.md"))
    assert len(tutorials) == 6
    assert all(blocks(page) for page in tutorials)


def test_every_image_the_docs_show_exists():
    for page in PAGES:
        for target in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", page.read_text()):
            assert (page.parent / target).is_file(), f"{page.relative_to(ROOT)} shows {target}, which is missing"


@pytest.mark.slow
def test_the_site_builds_strictly(tmp_path):
    """`mkdocs build --strict` (the docs extra): no broken links, no page missing from the nav."""
    import importlib.util
    import subprocess
    import sys

    if importlib.util.find_spec("mkdocs") is None or importlib.util.find_spec("material") is None:
        pytest.skip("mkdocs and its material theme are not installed (pip install '.[docs]')")
    result = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
                            cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr


def solutions(page: Path):
    """The code of the collapsed solutions (``??? success "Solution"``): indented ```python blocks."""
    import textwrap

    return [textwrap.dedent(code) for code in re.findall(r"^    ```python\n(.*?)^   "
                                                         r" ```", page.read_text(), flags=re.S | re.M)]


PAGES_WITH_SOLUTIONS = [page for page in PAGES if solutions(page)]


def _solutions_param(page: Path):
    """A page's solutions as a test; slow when they roll a trained policy out (torch, SB3 and episodes)."""
    rolls_out = any("load_policy" in code or "roll_out" in code for code in solutions(page))
    return pytest.param(page, id=str(page.relative_to(ROOT)), marks=[pytest.mark.slow] if rolls_out else [])


@pytest.mark.parametrize("page", [_solutions_param(page) for page in PAGES_WITH_SOLUTIONS])
def test_the_exercises_solutions_run_and_give_their_expected_results(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for i, code in enumerate(solutions(page)):
        exec(compile(code, f"{page.name}[solution {i}]", "exec"), {"__name__": "__docs__"})

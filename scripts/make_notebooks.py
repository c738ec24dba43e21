"""Make each tutorial's Jupyter notebook from its docs page (one source: the page), with Jupytext.

Run from the repository root after editing a tutorial::

    python scripts/make_notebooks.py            # writes notebooks/NN-name.ipynb
    python scripts/make_notebooks.py --check    # exit 1 if a notebook is not what its page makes

Jupytext turns the page's ```python blocks into code cells, its ```bash blocks into %%bash cells
and the text into Markdown cells. The notebook gets one more cell at the top, which installs
exo2d where it is missing (a fresh machine, Colab). The tests run every notebook top to bottom
(``tests/test_notebooks.py``), with ``EXO2D_FAST=1``: a long training is replaced by the bundled
result of that training (``exo2d train`` says so).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

import jupytext
import nbformat

ROOT = Path(__file__).resolve().parents[1]
TUTORIALS = ROOT / "docs" / "tutorials"
NOTEBOOKS = ROOT / "notebooks"

INSTALL_CELL = '''\
# Run this cell first on a machine (or Colab) without exo2d; where exo2d is installed it does nothing.
# It installs a CPU build of torch, then exo2d from the repository this notebook is in (a clone).
import importlib.util
import subprocess
import sys

if importlib.util.find_spec("exo2d") is None:
    subprocess.check_call([sys.executable, "-m", "pip", "install", "torch==2.13.0",
                           "--index-url", "https://download.pytorch.org/whl/cpu"])
    subprocess.check_call([sys.executable, "-m", "pip", "install", "-e", ".."])
# For a class on slow machines: uncomment to replace each long training by its bundled result.
# import os; os.environ["EXO2D_FAST"] = "1"'''


def _links_from_notebooks(text: str) -> str:
    """Relative links and images of a docs page, pointed at the same files from ``notebooks/``."""
    def moved(match: "re.Match[str]") -> str:
        target = match.group(2)
        if re.match(r"[a-z]+:|#|/", target):
            return match.group(0)
        return f"{match.group(1)}({os.path.relpath(TUTORIALS / target, NOTEBOOKS)})"

    return re.sub(r"(!?\[[^\]]*\])\(([^)\s]+)\)", moved, text)


def notebook_of(page: Path) -> nbformat.NotebookNode:
    """The notebook of a tutorial page: an install cell, then the page as Jupytext reads it."""
    notebook = jupytext.reads(_links_from_notebooks(page.read_text()), fmt="md")
    notebook.cells.insert(0, nbformat.v4.new_code_cell(INSTALL_CELL))
    notebook.metadata = {"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"},
                         "language_info": {"name": "python"}}
    for index, cell in enumerate(notebook.cells):
        cell.id = f"cell-{index}"  # stable ids: the same page makes the same file
        cell.metadata = {}
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    return notebook


def text_of(notebook: nbformat.NotebookNode) -> str:
    return nbformat.writes(notebook) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check that every notebook is up to date")
    args = parser.parse_args()
    stale = []
    for page in sorted(TUTORIALS.glob("*.md")):
        path = NOTEBOOKS / f"{page.stem}.ipynb"
        text = text_of(notebook_of(page))
        if args.check:
            if not path.is_file() or path.read_text() != text:
                stale.append(path)
            continue
        NOTEBOOKS.mkdir(exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_text(text)
        tmp.replace(path)
        print(f"wrote {path.relative_to(ROOT)}")
    if stale:
        print("out of date (run python scripts/make_notebooks.py): "
              "" + ", ".join(str(p.relative_to(ROOT)) for p in stale))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

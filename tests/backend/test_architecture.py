"""The layers contract of ``pyproject.toml`` holds, and breaks when an upward import appears.

import-linter runs on a copy of the backend and the workers, once as they are and once with
one line added that makes a lower layer (annotations) import a higher one (surveys).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import REPO_ROOT

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

LINT = Path(sys.executable).with_name("lint-imports")


def _copy_tree(tmp_path: Path) -> Path:
    ignore = shutil.ignore_patterns("__pycache__", "*.so", ".grimp_cache", "migrations")
    for part in ("backend", "workers"):
        shutil.copytree(REPO_ROOT / part, tmp_path / part, ignore=ignore)
    shutil.copy(REPO_ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def _lint(root: Path) -> subprocess.CompletedProcess[str]:
    env = {
        **os.environ,
        # The copy first on the path, so that the linter reads its modules, not the install's.
        "PYTHONPATH": os.pathsep.join([str(root / "backend"), str(root / "workers")]),
    }
    return subprocess.run(
        [str(LINT), "--no-logo", "--no-cache", "pyproject.toml"],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.fixture
def tree(tmp_path: Path) -> Path:
    if not LINT.exists():
        pytest.skip("import-linter is not installed (pip install -e '.[dev]')")
    return _copy_tree(tmp_path)


def test_the_backend_keeps_its_layers(tree):
    run = _lint(tree)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "backend layers" in run.stdout and "KEPT" in run.stdout


def test_an_upward_import_breaks_the_layers_contract(tree):
    selectors = tree / "backend" / "laban" / "selectors.py"
    selectors.write_text(
        selectors.read_text() + "\nfrom surveys import models as _upward  # noqa: E402,F401\n"
    )
    run = _lint(tree)
    assert run.returncode != 0
    assert "BROKEN" in run.stdout
    assert "laban.selectors -> surveys.models" in run.stdout

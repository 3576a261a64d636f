"""The README's Python quick start runs as printed and uses only the public API, and so do
the notebooks: every ``from X import Y`` names a package whose ``__all__`` holds ``Y``."""

from __future__ import annotations

import ast
import importlib
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PUBLIC = (
    "rotto_dyn",
    "rotto_dyn.testing",
    "ballistic",
    "walking",
    "walking.walkers",
    "walking.walkers.sagittal",
    "walking.walkers.spatial",
    "walking.viz",
)


def readme_python() -> str:
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert len(blocks) == 1
    return blocks[0]


def private_imports(source: str) -> list[str]:
    """``module: name`` for every import of the project that is not in a public ``__all__``."""
    bad = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.module:
            top = node.module.split(".")[0]
            if top not in ("rotto_dyn", "ballistic", "walking"):
                continue
            if node.module not in PUBLIC:
                bad.append(f"{node.module}: {', '.join(a.name for a in node.names)}")
                continue
            exported = set(importlib.import_module(node.module).__all__)
            bad += [f"{node.module}: {a.name}" for a in node.names if a.name not in exported]
        elif isinstance(node, ast.Import):
            bad += [
                a.name
                for a in node.names
                if a.name.split(".")[0] in ("rotto_dyn", "ballistic", "walking")
            ]
    return bad


def test_the_readme_quick_start_uses_only_the_public_api() -> None:
    code = readme_python()
    assert len(code.strip().splitlines()) <= 15
    assert private_imports(code) == []


def test_the_readme_quick_start_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    exec(compile(readme_python(), "README.md", "exec"), {})  # noqa: S102
    assert (tmp_path / "step.html").stat().st_size > 500_000


@pytest.mark.parametrize("path", sorted((ROOT / "notebooks").glob("*.ipynb")), ids=lambda p: p.name)
def test_notebooks_use_only_the_public_api(path: Path) -> None:
    cells = json.loads(path.read_text())["cells"]
    code = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
    code = "\n".join(line for line in code.splitlines() if not line.lstrip().startswith(("%", "!")))
    assert private_imports(code) == []


def test_the_check_can_fail() -> None:
    assert private_imports("from walking.cli.simulate import figure") != []
    assert private_imports("from rotto_dyn import not_a_name") == ["rotto_dyn: not_a_name"]
    assert private_imports("from rotto_dyn import load_model") == []

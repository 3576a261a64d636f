"""The layers of DESIGN.md hold: data flows one way, and no module imports itself back.

Ranks, lowest first: ``rotto_dyn`` (models on Pinocchio), ``ballistic`` (ballistic steps),
``walking`` (the oscillators of chapters 2-4 and what they share with the walkers),
``walking.walkers`` (chapter 5's walkers and their engines, built on the oscillators' laws),
``walking.viz`` (motion, plots, viewer), ``walking.cli`` (the command line). A module may
import its own rank or lower ones, never a higher one, whether the import is at the top,
inside a function or only for type checking.

Cycles are looked for among the imports that run (type-checking-only imports never
execute); ``from pkg import name`` counts as importing ``pkg.name`` when that is a module.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("rotto_dyn", "ballistic", "walking")
RANKS = (
    ("walking.cli", 5),
    ("walking.viz", 4),
    ("walking.walkers", 3),
    ("walking", 2),
    ("ballistic", 1),
    ("rotto_dyn", 0),
)


def rank(module: str) -> int | None:
    for prefix, r in RANKS:
        if module == prefix or module.startswith(prefix + "."):
            return r
    return None


def modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _type_checking_lines(tree: ast.Module) -> set[int]:
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If):
            test = node.test
            name = test.id if isinstance(test, ast.Name) else getattr(test, "attr", "")
            if name == "TYPE_CHECKING":
                for child in node.body:
                    lines.update(range(child.lineno, (child.end_lineno or child.lineno) + 1))
    return lines


def imports(path: Path, known: set[str]) -> list[tuple[str, int, bool]]:
    """(imported project module, line, runs at import/call time) for every import."""
    tree = ast.parse(path.read_text())
    typing_only = _type_checking_lines(tree)
    out = []
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                targets.append(sub if sub in known else node.module)
        for t in targets:
            if t.split(".")[0] in PACKAGES:
                out.append((t, node.lineno, node.lineno not in typing_only))
    return out


def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    return {
        m: {t for t, _, runs in imports(p, known) if runs and t in known and t != m}
        for m, p in mods.items()
    }


def find_cycle(g: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for n in sorted(g.get(m, ())):
            if state.get(n) == 1:
                return stack[stack.index(n) :] + [n]
            if n not in state:
                found = visit(n)
                if found:
                    return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(g):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def test_every_module_is_ranked() -> None:
    mods = modules()
    assert len(mods) > 40
    assert all(rank(m) is not None for m in mods)


def test_no_module_imports_a_higher_layer() -> None:
    mods = modules()
    known = set(mods)
    upward = [
        f"{path.relative_to(ROOT)}:{line} ({m}, layer {rank(m)}) imports {t} (layer {rank(t)})"
        for m, path in mods.items()
        for t, line, _ in imports(path, known)
        if (rank(t) or 0) > (rank(m) or 0)
    ]
    assert not upward, "\n".join(upward)


def test_no_import_cycle() -> None:
    cycle = find_cycle(graph())
    assert cycle is None, " -> ".join(cycle or [])


def test_the_checks_can_fail() -> None:
    """The two checks catch what they look for: an upward edge and a cycle."""
    assert rank("walking.viz.plots") == 4 > rank("ballistic.gait") == 1
    assert rank("walking.walkers.spatial.walk") == 3 > rank("walking.oscillators.vlp") == 2
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None

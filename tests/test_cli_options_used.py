"""Silent acceptance is a bug: every option a command takes is read by that command.

The parser meta-test. For each command of ``rotto`` (each leaf of the parser tree) the
options it accepts are listed from its parser, and the ``args.NAME`` it reads are found in
the source of its function and of every function of the package it hands ``args`` to
(followed through the call graph by reading the code, not by running it). An option
accepted but never read is one the command ignores: ``walk rotto --amplitude 10`` once
walked exactly as without it. Such an option must go from that command's parser (argparse
then calls it a usage error, exit 2) or be used.

Mutations it catches: an option added to a command and not used; an option whose only use
is removed (e.g. ``--direction`` of ``walk five-mass`` not passed to the walk); a command
that takes a shared option family (``add_force`` on a command that writes nothing).
"""

from __future__ import annotations

import argparse
import ast
import inspect
import textwrap
from collections.abc import Callable
from types import FunctionType
from typing import Any

import pytest

from walking.cli import build_parser, leaves, main

PACKAGES = ("walking", "ballistic", "rotto_dyn")


def _source_tree(fn: FunctionType) -> ast.AST | None:
    try:
        return ast.parse(textwrap.dedent(inspect.getsource(fn)))
    except (OSError, TypeError):
        return None


def _resolve(name: ast.expr, fn: FunctionType) -> Any:
    """The object a called name refers to in ``fn``'s module (or a local import)."""
    if isinstance(name, ast.Name):
        found = fn.__globals__.get(name.id)
        if found is not None:
            return found
        # a local import inside the function: from walking.x import name
        tree = _source_tree(fn)
        for node in ast.walk(tree) if tree else ():
            if isinstance(node, ast.ImportFrom) and node.module:
                for alias in node.names:
                    if (alias.asname or alias.name) == name.id:
                        import importlib

                        mod = importlib.import_module(node.module)
                        return getattr(mod, alias.name, None)
    if isinstance(name, ast.Attribute):
        base = _resolve(name.value, fn)
        return getattr(base, name.attr, None) if base is not None else None
    return None


def _is(node: ast.AST | None, names: set[str]) -> bool:
    return isinstance(node, ast.Name) and node.id in names


def _copies(value: ast.expr, names: set[str]) -> bool:
    """``value`` is the namespace again: ``args``, ``args or default``, or
    ``argparse.Namespace(**vars(args))``."""
    if _is(value, names):
        return True
    if isinstance(value, ast.BoolOp):
        return any(_is(v, names) for v in value.values)
    if isinstance(value, ast.Call) and len(value.keywords) == 1 and not value.args:
        inner = value.keywords[0]
        return (
            inner.arg is None
            and isinstance(inner.value, ast.Call)
            and _is(inner.value.func, {"vars"})
            and len(inner.value.args) == 1
            and _is(inner.value.args[0], names)
        )
    return False


def reads(
    fn: Callable[..., Any], param: str = "args", seen: set[Any] | None = None, root: bool = True
) -> set[str]:
    """The attributes of the namespace ``param`` that ``fn`` reads, directly, through its
    copies (``spec = args or Namespace()``) or through the package functions it passes the
    namespace to; ``{"*"}`` if it hands the whole namespace to something that may read any
    (``vars(args)`` other than to copy it)."""
    seen = set() if seen is None else seen
    if not isinstance(fn, FunctionType) or (fn, param) in seen:
        return set()
    if not root and not fn.__module__.startswith(PACKAGES):
        return set()
    seen.add((fn, param))
    tree = _source_tree(fn)
    if tree is None:
        return set()
    names = {param}
    copying: set[int] = set()
    for _ in range(3):  # copies of copies
        for node in ast.walk(tree):
            if isinstance(node, ast.Assign) and len(node.targets) == 1:
                target = node.targets[0]
                if isinstance(target, ast.Name) and _copies(node.value, names):
                    names.add(target.id)
                    copying |= {id(n) for n in ast.walk(node.value)}
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _is(node.value, names):
            if not isinstance(node.ctx, ast.Store):
                out.add(node.attr)
        elif isinstance(node, ast.Call):
            is_name = [_is(a, names) for a in node.args]
            kw = [k for k in node.keywords if _is(k.value, names)]
            if _is(node.func, {"getattr", "hasattr"}):
                if is_name[:1] == [True] and isinstance(node.args[1], ast.Constant):
                    out.add(str(node.args[1].value))
                continue
            if _is(node.func, {"vars"}) and any(is_name):
                if id(node) not in copying:
                    out.add("*")
                continue
            if not (any(is_name) or kw):
                continue
            callee = _resolve(node.func, fn)  # type: ignore[arg-type]
            if callee is None:
                continue
            try:
                params = list(inspect.signature(callee).parameters)
            except (TypeError, ValueError):
                continue
            for pos, flag in enumerate(is_name):
                if flag and pos < len(params):
                    out |= reads(callee, params[pos], seen, root=False)
            for k in kw:
                if k.arg:
                    out |= reads(callee, k.arg, seen, root=False)
    return out


def _commands() -> list[tuple[str, argparse.ArgumentParser]]:
    return [(p.prog, p) for p in leaves(build_parser())]


COMMANDS = _commands()


def test_every_command_is_found() -> None:
    progs = {name for name, _ in COMMANDS}
    assert {"rotto walk five-mass", "rotto walk rotto", "rotto library build"} <= progs
    assert len(progs) >= 24, sorted(progs)


@pytest.mark.parametrize(("prog", "parser"), COMMANDS, ids=[n for n, _ in COMMANDS])
def test_every_option_is_read(prog: str, parser: argparse.ArgumentParser) -> None:
    func = parser.get_default("func")
    assert func is not None, f"{prog} runs nothing"
    used = reads(func)
    assert "*" not in used, f"{prog} hands its whole namespace on: this test cannot see it"
    options = {
        a.dest: "/".join(a.option_strings) or a.dest
        for a in parser._actions
        if not isinstance(a, argparse._HelpAction) and a.dest != argparse.SUPPRESS
    }
    ignored = {flag for dest, flag in options.items() if dest not in used}
    assert not ignored, f"{prog} accepts and never reads {sorted(ignored)}"


def test_the_reader_sees_a_planted_unused_option() -> None:
    """The meta-test's own check: an option added and not read is seen as ignored."""

    def planted(args: argparse.Namespace) -> int:
        return int(args.used)

    assert reads(planted) == {"used"}


@pytest.mark.parametrize(
    ("argv", "hint"),
    [
        (["walk", "rotto", "--amplitude", "10"], "--amplitude: an option of rotto walk five-mass"),
        (["walk", "rotto", "--knee-max", "30"], "an option of rotto walk five-mass"),
        (["walk", "rotto", "--direction", "backward"], "an option of rotto walk five-mass"),
        (["walk", "five-mass", "--engine", "mujoco"], "--engine: an option of rotto walk rotto"),
        (["models", "--frobnicate"], "unrecognized arguments: --frobnicate"),
    ],
)
def test_an_option_the_command_does_not_take_is_a_usage_error(
    argv: list[str], hint: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert hint in err and "Traceback" not in err

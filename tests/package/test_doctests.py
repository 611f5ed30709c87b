"""Every docstring example of the package runs: examples are documentation that must stay true.

The modules are found, not listed: every module of ``explorer`` whose docstrings (the module's,
its classes', its functions' and methods') hold a ``>>>`` example is one test, read from the source
with ``ast`` so that collecting imports nothing.  The test imports the module, runs its examples
with doctest (``...`` matches anything) and fails if one fails, or if doctest finds none where
the source has some (an example doctest never reaches is one nobody checks).
"""

from __future__ import annotations

import ast
import doctest
import importlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "explorer"


def _docstrings(node: ast.AST) -> list[str]:
    """The docstrings doctest reads: ``node``'s own, and those of the classes, functions and methods in it."""
    own = ast.get_docstring(node, clean=False) if isinstance(
        node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) else None
    inner = [] if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) else [
        text for child in ast.iter_child_nodes(node)
        if isinstance(child, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
        for text in _docstrings(child)]
    return ([own] if own else []) + inner


def module_name(path: Path) -> str:
    """explorer/core/shading.py → explorer.core.shading; explorer/__init__.py → explorer."""
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def documented_modules() -> list[str]:
    """Every module of the package with at least one ``>>>`` example in its docstrings."""
    return sorted(module_name(path) for path in PACKAGE.rglob("*.py")
                  if any(">>>" in text for text in _docstrings(ast.parse(path.read_text(encoding="utf-8")))))


DOCUMENTED = documented_modules()


def test_the_examples_are_found_in_every_layer():
    """The search itself: it finds the package's examples, in the core and in the rooms above it."""
    assert "explorer" in DOCUMENTED and "explorer.core.shading" in DOCUMENTED
    layers = {name.split(".")[1] for name in DOCUMENTED if name != "explorer"}
    assert layers >= {"core", "io", "renderer", "insight", "export", "lessons", "study", "web"}


@pytest.mark.parametrize("name", DOCUMENTED)
def test_docstring_examples(name: str) -> None:
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0, f"{name}'s docstrings hold examples that doctest does not find"
    assert result.failed == 0, f"{result.failed} of {name}'s {result.attempted} examples failed (see above)"

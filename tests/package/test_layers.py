"""The package's structure: no import cycles, and each layer imports only the layers below it.

Every ``import`` in every module counts, the ones inside functions too (a lazy import is still a
dependency: it only moves the cycle to run time).
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "explorer"
#: What each layer may import besides itself (explorer's own top level may import anything).
ALLOWED = {
    "core": set(),
    "io": {"core"},
    "renderer": {"core", "io"},
    "insight": {"core", "io", "renderer"},
    "export": {"core", "io", "renderer"},
    "lessons": {"core", "io", "renderer", "insight", "export"},
    "study": {"core", "io", "renderer", "benchmarks"},
    "web": {"core", "io", "renderer", "insight", "export", "lessons", "study"},
    "benchmarks": {"core", "io", "renderer", "insight", "export", "lessons", "study", "web"},
}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in PACKAGE.rglob("*.py")}


def imports_of(name: str, path: Path, known: set[str]) -> set[str]:
    """The explorer modules ``name`` imports (``from pkg import mod`` counts as ``pkg.mod``)."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.add(target)
            found.update(f"{target}.{alias.name}" for alias in node.names)
    out = set()
    for target in found:
        while target and target not in known:          # a name inside a module: that module
            target = target.rpartition(".")[0]
        if target and target != name and target != "explorer":
            out.add(target)
    return out


def graph() -> dict[str, set[str]]:
    mods = modules()
    return {name: imports_of(name, path, set(mods)) for name, path in mods.items()}


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def layer(name: str) -> str | None:
    parts = name.split(".")
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in ALLOWED) else None


def test_there_are_no_import_cycles():
    assert cycles(graph()) == []


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_each_layer_imports_only_the_layers_below_it():
    wrong = []
    for name, targets in graph().items():
        here = layer(name)
        if here is None:
            continue
        for target in targets:
            there = layer(target)
            if there is not None and there != here and there not in ALLOWED[here]:
                wrong.append(f"{name} imports {target}")
    assert wrong == []


def test_at_most_six_modules_sit_directly_in_the_package():
    assert len(list(PACKAGE.glob("*.py"))) <= 6


def test_architecture_md_names_only_modules_that_exist():
    """ARCHITECTURE.md says where things live: every ``layer/module.py`` it names must exist."""
    import re

    text = (PACKAGE.parent / "ARCHITECTURE.md").read_text()
    layer_names = "|".join(ALLOWED)
    named = set(re.findall(rf"`((?:{layer_names})/[\w/]+\.py)", text))
    assert len(named) > 15
    assert sorted(p for p in named if not (PACKAGE / p).is_file()) == []
    layers = {d.name for d in PACKAGE.iterdir() if d.is_dir() and (d / "__init__.py").is_file()}
    assert layers <= set(ALLOWED) | {"scenes", "course"}, "a layer the table does not know"


#: One concept a module, one formula or step a function: the sizes the architecture keeps to.
MAX_MODULE_LINES, MAX_FUNCTION_LINES = 400, 60


def test_no_module_or_function_grows_past_its_size():
    too_long = []
    for path in sorted(PACKAGE.rglob("*.py")):
        text = path.read_text()
        if text.count("\n") > MAX_MODULE_LINES:
            too_long.append(f"{path.relative_to(PACKAGE)}: {text.count(chr(10))} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                if length > MAX_FUNCTION_LINES:
                    too_long.append(f"{path.relative_to(PACKAGE)}: {node.name}() {length} lines")
    assert too_long == []


#: The web layer's three rooms and what each may import of the others (``web/__init__`` none).
WEB_ROOMS = {"session": set(), "page": {"session"}, "server": {"session", "page"}}
#: Packages only the page and the server may import: the session is plain Python, so its whole
#: behaviour can be tested without a browser or a socket.
TRANSPORT = ("trame", "trame_server", "trame_client", "trame_vuetify", "aiohttp", "wslink")
#: Widgets belong to the page.
WIDGETS = ("trame.widgets", "trame.ui")


def third_party_imports(path: Path) -> set[str]:
    """Every absolute module name ``path`` imports (the ones inside functions too)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            found.add(node.module)
    return found


def room(name: str) -> str | None:
    parts = name.split(".")
    return parts[2] if len(parts) > 3 and parts[1] == "web" else None


def test_the_web_layer_is_three_rooms():
    web = PACKAGE / "web"
    assert sorted(p.name for p in web.glob("*.py")) == ["__init__.py"]
    assert {d.name for d in web.iterdir() if (d / "__init__.py").is_file()} == set(WEB_ROOMS)


def test_each_web_room_imports_only_the_rooms_it_may():
    wrong = []
    for name, targets in graph().items():
        here = room(name)
        for target in targets:
            there = room(target)
            if here is not None and there is not None and there != here and there not in WEB_ROOMS[here]:
                wrong.append(f"{name} imports {target}")
            if here is None and there is not None and layer(name) not in (None, "web", "benchmarks"):
                wrong.append(f"{name} imports {target}")
    assert wrong == []


def test_the_session_imports_no_transport_and_only_the_page_builds_widgets():
    wrong = []
    for name, path in modules().items():
        for target in third_party_imports(path):
            top = target.split(".")[0]
            if room(name) == "session" and top in TRANSPORT:
                wrong.append(f"{name} imports {target}")
            if room(name) != "page" and target.startswith(WIDGETS):
                wrong.append(f"{name} builds widgets ({target})")
    assert wrong == []


def test_the_room_checks_see_a_wrong_import():
    """The checks above read the imports they should: a session module importing trame is seen."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        bad = Path(tmp) / "bad.py"
        bad.write_text("def f():\n    from trame.widgets import html\n    import aiohttp\n")
        assert third_party_imports(bad) == {"trame.widgets", "aiohttp"}
    assert room("explorer.web.session.state") == "session" and room("explorer.web") is None

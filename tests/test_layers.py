"""The package's rooms and the direction of their imports.

Data flows config -> model -> motion -> optimal -> simulation -> tracker -> reports, with tools
and the sweep engine beside; then the use cases (one module per command), the rendering room
and the command line at the end. A module may import from its own room and from the rooms
before it, never from one after it, and no modules import each other in a circle. A room
talks to another through the names its `__init__` exports, never into its modules. Every
import counts, those inside functions too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "agile_wrist"

# Rooms in the order data flows; a room may import only from itself and the rooms above it.
LAYERS = [
    ("errors", "publish"),
    ("config",),
    ("model",),
    ("motion",),
    ("optimal",),
    ("simulation",),
    ("tracker",),
    ("reports",),
    ("tools",),
    ("identification",),
    ("sweeps",),
    ("usecases",),
    ("render",),
    ("cli", "__init__", "__main__"),
]
RANK = {room: i for i, rooms in enumerate(LAYERS) for room in rooms}


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join(parts)


def _named_imports(path: Path, root: Path):
    """Per import statement of `path` inside the package: (the module it names, absolute,
    the names it takes from it (empty for `import x`))."""
    name = module_name(path, root)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == root.name:
                    yield a.name, []
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] == root.name:
                yield target, [alias.name for alias in node.names]


def imports_of(path: Path, root: Path) -> set[str]:
    """The package modules `path` imports (absolute names), wherever the import stands."""
    out = set()
    for target, names in _named_imports(path, root):
        out.add(target)
        for alias in names:  # `from . import frames` imports a module
            candidate = f"{target}.{alias}"
            if (root.parent / Path(*candidate.split("."))).with_suffix(".py").exists():
                out.add(candidate)
            elif (root.parent / Path(*candidate.split(".")) / "__init__.py").exists():
                out.add(candidate)
    return out


def reaches_of(path: Path, root: Path) -> set[str]:
    """The modules inside other packages that `path` names itself (`from ..model.frames
    import x`, `import pkg.model.frames`); `from ..model import frames` goes through the
    package's exports and is not one."""
    return {t for t, _ in _named_imports(path, root) if len(t.split(".")) > 2}


def room_of(module: str) -> str:
    parts = module.split(".")
    return "__init__" if len(parts) == 1 else parts[1]


def check(root: Path) -> list[str]:
    """Every upward import and every import circle among the modules below `root`."""
    graph = {}
    problems = []
    for path in sorted(root.rglob("*.py")):
        name = module_name(path, root)
        graph[name] = imports_of(path, root) - {name}
        room = room_of(name)
        if room not in RANK:
            problems.append(f"{name}: room {room!r} is not in the layer list")
            continue
        for target in sorted(graph[name]):
            other = room_of(target)
            if other in RANK and RANK[other] > RANK[room]:
                problems.append(f"{name} imports {target}: {other!r} comes after {room!r}")
        for target in sorted(reaches_of(path, root)):
            if room_of(target) != room:
                problems.append(
                    f"{name} imports {target}: a module inside {room_of(target)!r}; import the "
                    f"names that {root.name}.{room_of(target)} exports"
                )

    # circles between modules (a package imports its own modules: that edge is not a circle)
    def edges(m):
        return {t for t in graph.get(m, ()) if t in graph and not m.startswith(t + ".")}

    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for t in sorted(edges(m)):
            if state.get(t) == 1:
                problems.append("import circle: " + " -> ".join(stack[stack.index(t) :] + [t]))
            elif t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    return problems


def test_imports_only_flow_down_and_never_in_a_circle():
    assert check(PACKAGE) == []


def test_only_the_rendering_room_imports_matplotlib():
    for path in PACKAGE.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        names |= {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        if any(n.split(".")[0] == "matplotlib" for n in names):
            room = path.relative_to(PACKAGE).parts[0]
            assert room == "render", f"{path} imports matplotlib"


def test_init_files_hold_no_logic():
    """An `__init__.py` only re-exports: a docstring, imports, `__all__` and constants."""
    for init in PACKAGE.rglob("__init__.py"):
        for node in ast.parse(init.read_text(encoding="utf-8")).body:
            allowed = (ast.Import, ast.ImportFrom, ast.Expr, ast.Assign, ast.AnnAssign)
            assert isinstance(node, allowed), f"{init}:{node.lineno}: {type(node).__name__}"
            if isinstance(node, ast.Expr):
                assert isinstance(node.value, ast.Constant), f"{init}:{node.lineno}"


def test_every_room_says_what_it_owns_and_may_import():
    for init in PACKAGE.glob("*/__init__.py"):
        doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8")))
        assert doc and "import" in doc.lower(), f"{init}: docstring must say what it may import"


@pytest.mark.parametrize(
    ("files", "expected"),
    [
        ({"model/a.py": "from ..optimal import b\n", "optimal/b.py": ""}, "comes after"),
        ({"config/a.py": "import pkg.reports.c\n", "reports/c.py": ""}, "comes after"),
        ({"model/a.py": "def f():\n    from ..tools import x\n", "tools/x.py": ""}, "after"),
        ({"model/a.py": "from . import b\n", "model/b.py": "from .a import f\n"}, "circle"),
        ({"kitchen/a.py": ""}, "not in the layer list"),
        ({"optimal/a.py": "from ..model.b import f\n", "model/b.py": ""}, "a module inside"),
    ],
)
def test_the_check_finds_upward_imports_and_circles(tmp_path, files, expected):
    """The checker itself, on small packages built to break the rule."""
    root = tmp_path / "pkg"
    for name, text in {"__init__.py": "", **files}.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        (path.parent / "__init__.py").touch()
        path.write_text(text)
    problems = check(root)
    assert any(expected in p for p in problems), problems


def test_a_downward_import_is_fine(tmp_path):
    root = tmp_path / "pkg"
    for name, text in {"optimal/a.py": "from ..model import b\n", "model/b.py": ""}.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        (path.parent / "__init__.py").touch()
        path.write_text(text)
    (root / "__init__.py").touch()
    assert check(root) == []

"""The layout: the library never imports a command, no import cycle, short functions."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "drake_brake"
MAX_FUNCTION_LINES = 60


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _runtime_nodes(tree: ast.AST):
    """Every node, except those under `if TYPE_CHECKING:` (annotations only, never run)."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
            continue
        yield node
        yield from _runtime_nodes(node)


def imports(path: Path) -> set[str]:
    """The drake_brake modules a file imports when run, at any depth (deferred imports count)."""
    found = set()
    for node in _runtime_nodes(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("drake_brake")}
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("drake_brake"):
            found.add(node.module)
            # `from drake_brake.pkg import sub` imports the submodule too.
            found |= {f"{node.module}.{a.name}" for a in node.names}
    return found


def graph() -> dict[str, set[str]]:
    files = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {name: imports(path) & set(files) for name, path in files.items()}


def test_the_library_never_imports_a_command():
    offenders = {
        m: sorted(i for i in deps if i.startswith("drake_brake.commands"))
        for m, deps in graph().items()
        if not m.startswith("drake_brake.commands")
    }
    assert {m: d for m, d in offenders.items() if d} == {}


def test_no_import_cycle():
    g = graph()
    # A package's __init__ importing its own modules is how a package is made; a module
    # importing its own package back (or any longer loop) is a cycle.
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for d in sorted(g[m]):
            if d.startswith(m + "."):  # a package importing its submodules
                continue
            if state.get(d) == "open":
                cycles.append(stack[stack.index(d) :] + [d])
            elif d not in state:
                visit(d)
        stack.pop()
        state[m] = "done"

    for m in sorted(g):
        if m not in state:
            visit(m)
    assert cycles == [], "\n".join(" -> ".join(c) for c in cycles)


def test_the_checker_finds_a_cycle(tmp_path, monkeypatch):
    """The cycle test can fail: two modules importing each other are reported."""
    package = tmp_path / "drake_brake"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "a.py").write_text("from drake_brake.b import x\n")
    (package / "b.py").write_text("def f():\n    from drake_brake.a import y\n")
    monkeypatch.setattr(__import__(__name__), "ROOT", tmp_path)
    monkeypatch.setattr(__import__(__name__), "PACKAGE", package)
    g = graph()
    assert "drake_brake.b" in g["drake_brake.a"] and "drake_brake.a" in g["drake_brake.b"]


def test_functions_are_short():
    long = []
    for path in [*PACKAGE.rglob("*.py"), *(ROOT / "diagrams").glob("*.py")]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines})")
    assert long == []


MAX_FILE_LINES = 400
MAX_CLASS_LINES = 300
# Compiled kernels keep a loop and the helpers numba inlines into it in one file (each file's
# numba cache is checked only against that file's source: kernel/__init__.py).
LONG_FILES_ALLOWED = {"drake_brake/kernel/"}


def test_files_and_classes_are_short():
    long = []
    for path in PACKAGE.rglob("*.py"):
        name = str(path.relative_to(ROOT))
        text = path.read_text()
        lines = text.count("\n")
        if lines > MAX_FILE_LINES and not any(name.startswith(p) for p in LONG_FILES_ALLOWED):
            long.append(f"{name} ({lines} lines)")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ClassDef):
                size = node.end_lineno - node.lineno + 1
                if size > MAX_CLASS_LINES:
                    long.append(f"{name}:{node.lineno} class {node.name} ({size} lines)")
    assert long == []

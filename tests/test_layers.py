"""The package's rooms import only downwards along the pipeline, and no module imports in a
cycle (read from the source, function-level imports included)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "wpsynth"

# bottom to top: spec -> NLP -> solve -> verify -> store -> plan -> replay -> view/export,
# then the tools
ROOMS = (
    "_version",
    "deprecation",
    "errors",
    "files",
    "model",
    "motion",
    "synthesis",
    "check",
    "library",
    "walk",
    "replay",
    "view",
    "baselines",
    "compare",
    "bench_plans",
    "bench",
    "cli",
    "__main__",
    "__init__",
)


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _room(module: str) -> str:
    parts = module.split(".")
    return "__init__" if len(parts) == 1 else parts[1]


def _imports(path: Path) -> set[str]:
    """Modules of this package that ``path`` imports (resolved; ``from . import x`` of a
    submodule counts as that submodule)."""
    me = _module_name(path)
    pkg = me if path.name == "__init__.py" else me.rsplit(".", 1)[0]
    known = {_module_name(p) for p in PACKAGE.rglob("*.py")}
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not target.startswith("wpsynth"):
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                out.add(sub if sub in known else target)
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("wpsynth")}
    out.discard(me)
    return out


def _graph() -> dict[str, set[str]]:
    return {_module_name(p): _imports(p) for p in PACKAGE.rglob("*.py")}


def test_every_module_is_in_a_room():
    for module in _graph():
        assert _room(module) in ROOMS, f"{module}: not in a room of {ROOMS}"


def test_rooms_import_only_downwards():
    bad = []
    for module, deps in _graph().items():
        for dep in deps:
            if ROOMS.index(_room(dep)) > ROOMS.index(_room(module)):
                bad.append(f"{module} -> {dep}")
    assert not bad, "upward imports: " + ", ".join(sorted(bad))


def test_no_import_cycles():
    graph = _graph()
    state: dict[str, int] = {}
    cycles = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph.get(node, ())):
            if dep not in graph:
                continue
            if state.get(dep) == 1:
                cycles.append(" -> ".join(stack[stack.index(dep) :] + [dep]))
            elif dep not in state:
                visit(dep, stack)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [])
    assert not cycles, "import cycles: " + "; ".join(cycles)

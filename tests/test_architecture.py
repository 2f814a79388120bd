"""The package's shape: layers that only point down, no import cycles, small modules.

Every module of ``flapjax/`` is parsed with :mod:`ast`; its imports (at module
level and inside functions, absolute and relative) are resolved to modules of
the package and each module is mapped to a layer (:data:`LAYERS`, lowest
first; the longest matching module prefix decides).  An import may point to
the same layer or below, never above.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "flapjax"
MAX_LINES = 400

#: Layers, lowest first.  A module belongs to the layer of its longest matching prefix.
LAYERS = (
    ("flapjax.config", "flapjax.arrays", "flapjax.frames", "flapjax.text", "flapjax.status"),
    ("flapjax.geometry",),
    ("flapjax.kinematics", "flapjax.actuators"),
    ("flapjax.aero",),
    ("flapjax.metadata", "flapjax.controls", "flapjax.vehicle"),  # vehicle parts
    ("flapjax.dynamics",),
    ("flapjax.analysis",),
    ("flapjax.control",),
    ("flapjax.flight", "flapjax.simulate"),
    # the one figure style (presets draw their own figures with it); files, progress and
    # command options as data (a preset's command-line section is built from them)
    ("flapjax.figures", "flapjax.outputs", "flapjax.progress"),
    ("flapjax.vehicles",),
    ("flapjax.report",),
    ("flapjax.study",),  # studies rebuild vehicles through the preset registry
    ("flapjax.cli",),
    ("flapjax",),  # the package's __init__: the public API on top of everything
)

#: Modules over MAX_LINES left whole for now (none).  Delete an entry when split.
OVERSIZE_PENDING: set[str] = set()

#: Upward imports tolerated for now, each with its reason.  (importer, imported prefix)
KNOWN_UPWARD: set[tuple[str, str]] = set()


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _resolve(name: str) -> str | None:
    """The package module that ``import name`` loads last (``a.b.c`` → ``a.b`` if c is no module)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imports_of(module: str) -> set[str]:
    """Modules of the package that ``module`` imports anywhere in its source."""
    tree = ast.parse(MODULES[module].read_text(), filename=str(MODULES[module]))
    package = module if _is_package(module) else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "flapjax":
                    out.add(_resolve(alias.name))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            if source.split(".")[0] != "flapjax":
                continue
            for alias in node.names:
                full = f"{source}.{alias.name}"
                # ``from pkg import submodule`` imports the submodule; otherwise the name is
                # an attribute of ``source``
                out.add(full if full in MODULES else _resolve(source))
    out.discard(None)
    out.discard(module)
    return out


def layer_of(module: str) -> int:
    best, layer = -1, None
    for k, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, layer = len(prefix), k
    assert layer is not None, f"{module} is on no layer; add it to LAYERS"
    return layer


GRAPH = {m: imports_of(m) for m in MODULES}


def _known(importer: str, imported: str) -> bool:
    return any(importer == a and (imported == b or imported.startswith(b + "."))
               for a, b in KNOWN_UPWARD)


def test_every_module_has_a_layer():
    for m in MODULES:
        layer_of(m)


def test_imports_point_down():
    bad = []
    for m, targets in GRAPH.items():
        for t in sorted(targets):
            if layer_of(t) > layer_of(m) and not _known(m, t):
                bad.append(f"{m} (layer {layer_of(m)}) imports {t} (layer {layer_of(t)})")
    assert not bad, "upward imports:\n" + "\n".join(bad)


def test_known_exceptions_still_exist():
    """Delete an entry of KNOWN_UPWARD once its import is gone."""
    for importer, prefix in KNOWN_UPWARD:
        assert any(t == prefix or t.startswith(prefix + ".") for t in GRAPH.get(importer, ())), (
            f"{importer} no longer imports {prefix}: remove it from KNOWN_UPWARD")


def _cycles(graph):
    """Strongly connected components with more than one module (Tarjan), each as a cycle path."""
    index, low, stack, on, comps = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(comp)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    paths = []
    for comp in comps:
        members = set(comp)
        start = min(comp)
        # shortest way back to the start inside the component
        prev, frontier, seen = {}, [start], {start}
        found = None
        while frontier and found is None:
            nxt = []
            for v in frontier:
                for w in sorted(graph[v] & members):
                    if w == start:
                        found = v
                        break
                    if w not in seen:
                        seen.add(w)
                        prev[w] = v
                        nxt.append(w)
                if found is not None:
                    break
            frontier = nxt
        path = [found]
        while path[-1] != start:
            path.append(prev[path[-1]])
        paths.append(" -> ".join([*reversed(path), start]))
    return paths


def test_no_import_cycles():
    cycles = _cycles(GRAPH)
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_cycle_finder_reports_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a -> b -> c -> a"]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def _lines(module: str) -> int:
    return len(MODULES[module].read_text().splitlines())


@pytest.mark.parametrize("module", sorted(set(MODULES) - OVERSIZE_PENDING))
def test_module_size(module):
    n = _lines(module)
    assert n <= MAX_LINES, f"{MODULES[module].relative_to(ROOT.parent)} has {n} lines (> {MAX_LINES})"


def test_oversize_exceptions_still_needed():
    for module in sorted(OVERSIZE_PENDING):
        assert _lines(module) > MAX_LINES, f"{module} fits now: remove it from OVERSIZE_PENDING"


def _dynamic_imports(tree):
    """Calls of importlib.import_module / __import__ whose argument is built at run time."""
    hits = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call) or not node.args:
            continue
        f = node.func
        name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
        if name not in ("import_module", "__import__"):
            continue
        arg = node.args[0]
        built = isinstance(arg, (ast.JoinedStr, ast.BinOp)) or (
            isinstance(arg, ast.Call) and isinstance(arg.func, ast.Attribute)
            and arg.func.attr in ("format", "join", "replace"))
        if built:
            hits.append(node.lineno)
    return hits


def test_no_module_imported_by_a_computed_name():
    """Presets are found through the registry, never by importing a module named after them."""
    bad = []
    for path in MODULES.values():
        for line in _dynamic_imports(ast.parse(path.read_text())):
            bad.append(f"{path.relative_to(ROOT.parent)}:{line}")
    assert not bad, "imports by a computed module name:\n" + "\n".join(bad)


def test_dynamic_import_finder():
    src = 'import importlib\nimportlib.import_module(f"flapjax.vehicles.{name}")\n'
    assert _dynamic_imports(ast.parse(src)) == [2]
    assert _dynamic_imports(ast.parse('__import__("a." + b)')) == [1]
    assert _dynamic_imports(ast.parse('importlib.import_module("flapjax.cli.core")')) == []


#: the solvers a vehicle package reaches only through the library's parts (fly, periodic_map)
SOLVER_CALLS = ("diffeqsolve", "root_find", "least_squares", "minimise")


def _solver_calls(tree) -> list[tuple[int, str]]:
    hits = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
            if name in SOLVER_CALLS:
                hits.append((node.lineno, name))
    return hits


def test_no_vehicle_package_calls_an_ode_or_root_solver():
    """Flights go through ``flapjax.fly`` / ``dynamics.stepping``, equilibria and periodic motions
    through ``analysis.periodic_map``: a vehicle never grows its own loop beside them."""
    bad = [f"{path.relative_to(ROOT.parent)}:{line} calls {name}"
           for mod, path in MODULES.items() if mod.startswith("flapjax.vehicles")
           for line, name in _solver_calls(ast.parse(path.read_text()))]
    assert not bad, "\n".join(bad)
    assert _solver_calls(ast.parse("diffrax.diffeqsolve(t, s, 0, 1, 0.1, y)")) == [(1, "diffeqsolve")]

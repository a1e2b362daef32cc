"""The package layering: no module imports one above it, and there are no import cycles.

The table is the project's design table of packages ("may import"); a module may import what
its package may import and, through them, everything below (the closure). Every import of
``trainsim3d`` modules is read from the source with ``ast`` (top-level and inside functions).
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "trainsim3d"

# package (first name below trainsim3d) -> what it may import directly
MAY_IMPORT = {
    "errors": set(),
    "units": {"errors"},
    "outputs": {"errors"},
    "provenance": set(),
    "reference": {"errors", "units"},
    "references": {"errors", "units"},
    "data": {"errors", "units"},
    "params": {"units", "errors", "references", "reference", "data"},
    "track": {"params"},
    "forces": {"params"},
    "longitudinal": {"forces", "params", "track"},
    "contact": {"params"},
    "mbs": {"forces", "contact", "track", "params"},
    "metrics": {"units", "errors"},
    "validation": {"longitudinal", "params"},
    # mixed.py and window.py are one row of the design table: mixed reads the window rule
    "mixed": {"longitudinal", "mbs", "window"},
    "window": {"longitudinal", "mbs"},
    "run3d": {"params", "track", "mbs", "metrics"},
    # the mixed run's runner sits beside run3d: 1-D pass, window, mixed solve, metrics
    "run_mixed": {"params", "track", "longitudinal", "mbs", "metrics", "mixed", "window",
                  "run3d"},
    "scenario": {"params", "track", "longitudinal", "mbs", "mixed", "window", "run3d",
                 "run_mixed"},
    # batch, report, cli are one top layer ("everything above, nothing imports them"): among
    # themselves, a batch writes each run's report with report's writers
    "batch": {"scenario", "validation", "metrics", "contact", "report"},
    "report": {"scenario", "validation", "metrics", "contact", "longitudinal", "track"},
    "commands": {"scenario", "validation", "report", "batch", "metrics", "contact"},
    "cli": {"commands", "report", "batch", "scenario", "validation", "contact", "track"},
    "__main__": {"cli"},
}
# the top package (its __version__), errors, units and the output writers may be imported by
# anyone
EVERYWHERE = {"", "errors", "units", "outputs", "provenance"}
# scenario.run_scenario(output_dir=..., plots=...) writes the results folder with the report
# writers: the one import of a module above, made inside the writing function only
EXCEPTIONS = {("trainsim3d.scenario", "report"), ("trainsim3d.run3d", "report"),
              ("trainsim3d.run_mixed", "report")}
# packages of the table whose modules must not be imported by any other package
TOP = {"batch", "report", "cli", "commands", "__main__"}


def _closure(package: str, seen=None) -> set:
    seen = set() if seen is None else seen
    for dep in MAY_IMPORT.get(package, set()):
        if dep not in seen:
            seen.add(dep)
            _closure(dep, seen)
    return seen


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _package_of(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _imports() -> dict[str, set[tuple[str, bool]]]:
    """module -> {(imported trainsim3d module, at top level)}."""
    out: dict[str, set[tuple[str, bool]]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        module = _module_name(path)
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        top_level = {id(node) for node in tree.body}
        found = set()
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
                # "from trainsim3d.x import y" may import the submodule y
                names += [f"{node.module}.{alias.name}" for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level > 0:
                raise AssertionError(f"{module}: relative import; use absolute imports")
            for name in names:
                if name == "trainsim3d" or name.startswith("trainsim3d."):
                    found.add((name, id(node) in top_level))
        out[module] = found
    modules = set(out)
    # keep the names that are modules ("from trainsim3d.x import func" names x)
    return {m: {(n, top) for n, top in deps if n in modules} for m, deps in out.items()}


def test_every_package_is_in_the_layering_table():
    packages = {_package_of(_module_name(p)) for p in PACKAGE.rglob("*.py")} - {""}
    missing = sorted(packages - set(MAY_IMPORT))
    assert not missing, f"packages not in the layering table: {missing}"


def test_no_module_imports_one_above_it():
    bad = []
    for module, deps in _imports().items():
        own = _package_of(module)
        allowed = _closure(own) | {own} | EVERYWHERE
        for dep, _ in deps:
            target = _package_of(dep)
            if target in allowed or (module, target) in EXCEPTIONS:
                continue
            bad.append(f"{module} imports {dep} ({target} is not below {own})")
    assert not bad, "\n".join(sorted(bad))


def test_nothing_imports_the_top_packages():
    bad = [f"{m} imports {d}" for m, deps in _imports().items() for d, _ in deps
           if _package_of(d) in TOP and _package_of(m) not in TOP
           and (m, _package_of(d)) not in EXCEPTIONS]
    assert not bad, "\n".join(sorted(bad))


def test_no_import_cycles():
    graph = {m: {d for d, _ in deps if d != m} for m, deps in _imports().items()}
    # a package's __init__ importing its own submodules is not a cycle of the layering
    for m in graph:
        graph[m] = {d for d in graph[m] if not (m.startswith(d + ".") and d in graph)}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                return stack[stack.index(dep):] + [dep]
            if dep not in state:
                found = visit(dep)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for module in sorted(graph):
        if module not in state:
            cycle = visit(module)
            assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_checks_can_fail():
    # the closure is what the checks stand on: params may not reach forces, forces may
    # reach params, longitudinal may not reach scenario
    assert "forces" not in _closure("params")
    assert "params" in _closure("forces")
    assert "scenario" not in _closure("longitudinal")
    assert "units" in _closure("longitudinal")

"""The installed package's import graph: no cycle between modules, counting every import a module makes (at module
level and inside its functions); the engine and the formats below the studies and the commands; qauv.cosim below
qauv.studies."""
import ast
import importlib
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

from qauv.cosim import engine, formats


def modules():
    """{dotted name: source file} of every Python module of the installed qauv, walking its packages from qauv and
    from the subpackages it maps from folders of their own (qauv.plant, qauv.cosim, ...)."""
    found = {}
    todo = ["qauv"] + [f"qauv.{name}" for name in ("plant", "controller", "ocean", "sensors", "navigation", "fmus",
                                                   "cosim", "studies")]
    while todo:
        package = importlib.import_module(todo.pop())
        found[package.__name__] = Path(package.__file__)
        for info in pkgutil.iter_modules(package.__path__, f"{package.__name__}."):
            if info.ispkg:
                todo.append(info.name)
            else:  # the source, also where the compiled copy of the model code is what an import loads
                source = Path(info.module_finder.path) / f"{info.name.rpartition('.')[2]}.py"  # type: ignore
                if source.is_file():
                    found[info.name] = source
    return found


MODULES = modules()


def imports(name, path):
    """The package's modules that module `name` (file `path`) imports anywhere in its source."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets |= {a.name for a in node.names if a.name in MODULES}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            for alias in node.names:
                target = f"{base}.{alias.name}"
                targets.add(target if target in MODULES else base)
    return {t for t in targets if t in MODULES} - {name}


GRAPH = {name: imports(name, path) for name, path in MODULES.items()}


def cycles(graph):
    """The strongly connected components of more than one node (Tarjan), each sorted."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while not component or component[-1] != v:
                component.append(stack.pop())
                on_stack.discard(component[-1])
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_walk_finds_the_whole_package():
    assert {"qauv", "qauv.errors", "qauv.plant.dynamics", "qauv.fmus.packaging.build", "qauv.fmus.slaves.qauv_plant",
            "qauv.cosim.engine.master", "qauv.cosim.formats.ssp", "qauv.studies.scenario",
            "qauv.cosim.commands.run"} <= set(MODULES)
    assert "qauv.cosim.engine.plan" in GRAPH["qauv.cosim.engine.master"]
    assert "qauv.fmus.packaging.sources" in GRAPH["qauv.fmus.packaging.compile"], "an import inside a function counts"


def test_the_cycle_finder_finds_a_planted_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert cycles(graph) == [["a", "b", "c"]]
    assert cycles({**graph, "c": set()}) == []


def test_no_module_imports_itself_back():
    found = cycles(GRAPH)
    assert not found, f"import cycles: {found}"


@pytest.mark.parametrize("layer", [engine, formats], ids=lambda p: p.__name__)
def test_the_engine_and_the_formats_import_no_study_and_no_command(layer):
    above = ("qauv.studies", "qauv.cosim.commands", "qauv.cosim.cli")
    offending = {name: sorted(t for t in targets if t.startswith(above))
                 for name, targets in GRAPH.items() if name.startswith(layer.__name__)}
    assert not {k: v for k, v in offending.items() if v}


@pytest.mark.parametrize("layer", [engine, formats], ids=lambda p: p.__name__)
def test_the_engine_and_the_formats_import_nothing_from_the_fmu_builder(layer):
    offending = {name: sorted(t for t in targets if t.startswith("qauv.fmus.packaging"))
                 for name, targets in GRAPH.items() if name.startswith(layer.__name__)}
    assert not {k: v for k, v in offending.items() if v}


def test_each_engine_module_reads_in_one_sitting():
    """docs/architecture.md: no module of the engine over 350 lines (split it along what it holds instead)."""
    lengths = {name: len(path.read_text().splitlines()) for name, path in MODULES.items()
               if name.startswith(engine.__name__)}
    assert len(lengths) > 15
    assert not {name: n for name, n in lengths.items() if n > 350}


def test_the_cosim_package_imports_nothing_from_the_studies():
    offending = {name: sorted(t for t in targets if t.startswith("qauv.studies"))
                 for name, targets in GRAPH.items() if name.startswith("qauv.cosim")}
    assert not {k: v for k, v in offending.items() if v}


def test_importing_every_cosim_module_loads_no_study():
    """The same at run time, a second route: a fresh interpreter imports every qauv.cosim module."""
    names = sorted(name for name in MODULES if name.startswith("qauv.cosim"))
    assert len(names) > 30
    code = f"import importlib, sys\nfor n in {names!r}: importlib.import_module(n)\n" \
           "print(sorted(m for m in sys.modules if m.startswith('qauv.studies')))"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert loaded.strip() == "[]"


def test_the_walk_sees_a_planted_study_import(tmp_path):
    module = tmp_path / "planted.py"
    module.write_text("def f():\n    from qauv.studies.scenario import paper_system\n")
    assert imports("qauv.cosim.planted", module) == {"qauv.studies.scenario"}


def layer(module):
    """The architecture layer of a module (docs/architecture.md): its folder's package, two levels down where
    the folder has sublayers (qauv.cosim.engine, qauv.fmus.slaves, qauv.studies.commands), qauv.cli and qauv.errors
    apart."""
    parts = module.split(".")
    if module in ("qauv.cli", "qauv.errors", "qauv.api", "qauv._version"):
        return module
    if len(parts) > 2 and parts[1] in ("fmus", "cosim", "studies") and f"{'.'.join(parts[:3])}" in PACKAGES:
        return ".".join(parts[:3])
    return ".".join(parts[:2])


PACKAGES = {name for name, path in MODULES.items() if path.name == "__init__.py"}


def layer_edges():
    """The (importer, imported) pairs of layers, leaving out qauv.errors (every layer raises its errors),
    qauv._version (every layer may record it) and qauv itself (its __init__ only loads the compiled model code and
    hands out qauv.api's calls)."""
    skip = {"qauv", "qauv.errors", "qauv._version"}
    return sorted({(layer(a), layer(b)) for a, targets in GRAPH.items() for b in targets
                   if layer(a) != layer(b) and not {layer(a), layer(b)} & skip})


def mermaid():
    """The layer graph as the mermaid block of docs/architecture.md: the layers, then who imports whom."""
    def node(name):
        return name.removeprefix("qauv.").replace(".", "_")
    edges = layer_edges()
    layers = sorted({name for edge in edges for name in edge})
    lines = ["```mermaid", "graph TD"]
    lines += [f"    {node(name)}[{name.removeprefix('qauv.')}]" for name in layers]
    lines += [f"    {node(a)} --> {node(b)}" for a, b in edges]
    return "\n".join(lines + ["```"])


def test_the_architecture_page_draws_the_imports_the_code_has():
    page = (Path(__file__).parents[2] / "docs" / "architecture.md").read_text()
    start = page.index("```mermaid")
    drawn = page[start:page.index("```", start + 3) + 3]
    assert drawn == mermaid(), \
        "docs/architecture.md: the diagram is stale; python tests/project/test_import_graph.py prints it"


if __name__ == "__main__":
    print(mermaid())

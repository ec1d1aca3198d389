"""The package's import graph (every import, at module level or inside a function) goes one way
(docs/design.md "Layers"), as the packages of cqp_env/ show it:

core → sources → perception → crf → scenarios → online → oracle, signal_quality, wrappers → runs → testing, reproduce
→ commands → experiments → cli; the crf imports nothing of perception and `learners` nothing of cqp_env.
Run this file (`python tests/test_import_graph.py`) to print the modules layer by layer.
"""
import ast
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

# The order of docs/design.md "Layers", bottom first, one package per layer (a module belongs to the longest prefix that names it):
# core (classes, problem, storage, metrics, palette, workers), the crf with its named losses (crf.loss_file), online (the
# env, the scenario's frames, run keys), runs (runner, report and its plots' style, the tuning searches, learner specs), reproduce
# (the thesis's tables and figures, by chapter), experiments (the studies of docs/ by name, which run the commands).
LAYERS = (
    ("cqp_env", "cqp_env.core"),
    ("cqp_env.sources",),
    ("cqp_env.perception",),
    ("cqp_env.crf",),
    ("cqp_env.scenarios",),
    ("cqp_env.online",),
    ("cqp_env.oracle", "cqp_env.signal_quality", "cqp_env.wrappers"),
    ("cqp_env.runs",),
    ("cqp_env.testing", "cqp_env.reproduce"),
    ("cqp_env.commands",),
    ("cqp_env.experiments",),
    ("cqp_env.cli",),
)


def module_name(path: Path) -> str:
    parts = path.relative_to(REPO).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules(package: str) -> dict:
    """Module name -> source path of every .py file of a top-level package."""
    return {module_name(path): path for path in sorted((REPO / package).rglob("*.py"))}


def imported(path: Path, name: str, known) -> set:
    """First-party modules a file imports anywhere in it (a `from package import submodule` names the submodule)."""
    targets = imported_from(ast.parse(path.read_text(), str(path)), path, name, known)
    return {target for target in targets if target in known or target.split(".")[0] in ("cqp_env", "learners")}


def graph(package: str = "cqp_env") -> dict:
    """Module -> the first-party modules it imports (itself left out)."""
    known = modules("cqp_env") | modules("learners")
    return {name: imported(path, name, known) - {name} for name, path in modules(package).items()}


def layer(name: str) -> int:
    """Index in LAYERS of the longest prefix naming `name`."""
    best, depth = None, -1
    for index, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            matches = name == prefix or (prefix != "cqp_env" and name.startswith(prefix + "."))
            if matches and prefix.count(".") > depth:
                best, depth = index, prefix.count(".")
    if best is None:
        raise AssertionError(f"{name}: no layer in docs/design.md 'Layers' (tests/test_import_graph.py LAYERS); place it")
    return best


def cycles(edges: dict) -> list:
    """Strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, stack, on_stack, found, counter = {}, {}, [], set(), [], [0]

    def visit(node):
        index[node] = low[node] = counter[0]
        counter[0] += 1
        stack.append(node)
        on_stack.add(node)
        for target in edges.get(node, ()):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(edges):
        if node not in index:
            visit(node)
    return found


def test_no_import_cycle():
    edges = graph()
    assert cycles(edges) == []


def test_every_import_goes_down_designs_layer_order():
    against = [f"{source} (layer {layer(source)}) imports {target} (layer {layer(target)})"
               for source, targets in graph().items() for target in sorted(targets)
               if target.startswith("cqp_env") and layer(target) > layer(source)]
    assert against == []


def test_the_crf_knows_nothing_of_perception():
    assert {source: targets for source, targets in graph().items()
            if source.startswith("cqp_env.crf") and any(t.startswith("cqp_env.perception") for t in targets)} == {}


def test_learners_import_nothing_of_cqp_env():
    assert {source: targets for source, targets in graph("learners").items()
            if any(target.startswith("cqp_env") for target in targets)} == {}
    assert cycles(graph("learners")) == []


def test_the_checks_see_a_planted_back_edge_and_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert layer("cqp_env.crf.solve") > layer("cqp_env.perception.pipeline") > layer("cqp_env.core.problem")
    edges = graph()
    assert "cqp_env.crf.cqp" in edges["cqp_env.crf.solve"] and "cqp_env.core.problem" in edges["cqp_env.perception.pipeline"]


# Imports sit at the top of a module (docs/layering.md). One stays inside a function only so that a heavy library
# does not load at `import cqp_env` or `cqp-env --help`: the library itself, or a module of ours that imports
# one at its top (each checked below to really load it).
HEAVY = ("torch", "torchvision", "matplotlib", "optuna", "ray", "open3d", "sklearn", "scipy.stats", "numba")
HEAVY_MODULES = {"cqp_env.perception.fcn": "torch", "cqp_env.perception.training": "torch",
                 "cqp_env.perception.slic_kernel": "numba", "cqp_env.perception.pixel_sums": "numba",
                 "cqp_env.perception.radius_graph": "numba", "cqp_env.perception.bhattacharyya": "numba",
                 "cqp_env.perception.neighbour_covariance": "numba", "cqp_env.perception.neighbour_pairs": "numba",
                 "cqp_env.perception.closed_form_shape": "numba",
                 "cqp_env.sources.synthetic": "open3d", "cqp_env.sources.synthetic.writer": "open3d",
                 "cqp_env.sources.synthetic.overlays": "open3d"}


def inner_imports(path: Path, name: str, known) -> list:
    """(line, first-party modules or libraries) of every import inside a function of a file."""
    found = []
    for function in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(function):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    wrapper = ast.Module(body=[node], type_ignores=[])
                    targets = imported_from(wrapper, path, name, known)
                    found.append((node.lineno, targets))
    return found


def imported_from(tree, path: Path, name: str, known) -> set:
    """The modules one import statement names (first-party ones resolved as `imported` does)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            targets.update(f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names)
    return targets


def heavy(target: str) -> bool:
    return target in HEAVY_MODULES or any(target == lib or target.startswith(lib + ".") for lib in HEAVY)


def test_imports_inside_functions_only_defer_heavy_libraries():
    known = modules("cqp_env") | modules("learners")
    found = [f"{path.relative_to(REPO)}:{line} imports {', '.join(sorted(targets))} inside a function"
             for package in ("cqp_env", "learners") for name, path in modules(package).items()
             for line, targets in inner_imports(path, name, known) if not any(heavy(t) for t in targets)]
    assert found == [], "move these imports to the top of their modules (or add a heavy library to HEAVY)"


def test_a_module_deferring_imports_says_why_once_near_its_top_imports():
    known = modules("cqp_env") | modules("learners")
    silent = [str(path.relative_to(REPO)) for package in ("cqp_env", "learners") for name, path in modules(package).items()
              if inner_imports(path, name, known)
              and sum(line.startswith("# ") and "imported inside" in line for line in path.read_text().splitlines()) != 1]
    assert silent == [], "say once, in a comment beside the top imports, what is imported inside functions and why"


def test_the_modules_deferred_as_heavy_do_load_a_heavy_library():
    for module, library in HEAVY_MODULES.items():
        code = f"import sys, {module}; sys.exit(0 if {library!r} in sys.modules else 1)"
        assert subprocess.run([sys.executable, "-c", code], cwd=REPO).returncode == 0, f"{module} does not load {library}"


def test_the_inner_import_check_sees_a_planted_one(tmp_path):
    planted = tmp_path / "planted.py"
    planted.write_text("def f():\n    import json\n    import torch\n    from cqp_env.crf import solve\n")
    found = inner_imports(planted, "planted", modules("cqp_env"))
    assert [(line, heavy(next(iter(t)))) for line, t in found] == [(2, False), (3, True), (4, False)]


def summary() -> str:
    """The modules layer by layer (bottom first), with how many imports each layer makes."""
    edges = graph()
    lines = []
    for index, prefixes in enumerate(LAYERS):
        members = sorted(name for name in edges if layer(name) == index)
        n_edges = sum(len([t for t in edges[name] if t.startswith("cqp_env")]) for name in members)
        lines.append(f"{index}  {', '.join(prefixes)}: {len(members)} modules, {n_edges} imports within cqp_env")
    total = sum(len(targets) for targets in edges.values())
    lines.append(f"{len(edges)} modules, {total} first-party imports, cycles: {cycles(edges) or 'none'}")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(print(summary()))

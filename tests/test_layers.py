"""The layering of docs/design.md, read from the source: who may import what.

Each rule is checked on the syntax trees of the package (imports inside
functions included; the cycle rule reads module-level imports only), so a new
module that breaks one fails here with its name.  The matplotlib rule and the import cost of ``import terrainnav`` are
checked in ``tests/plot/test_plot_package.py`` and ``tests/test_terrain.py``.
"""

from __future__ import annotations

import ast
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "terrainnav"


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def package_of(path: Path) -> str:
    name = module_name(path)
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


def resolve(node: ast.ImportFrom, pkg: str):
    """``(module, name)`` per name of a ``from ... import``; ``(pkg.sub, None)`` when it imports a module."""
    if node.level:
        base = pkg.split(".")
        base = base[:len(base) - (node.level - 1)]
        mod = ".".join(base + ([node.module] if node.module else []))
    else:
        mod = node.module or ""
    for a in node.names:
        sub = f"{mod}.{a.name}"
        yield (sub, None) if sub in MODULES else (mod, a.name)


def imports(path: Path, *, top_level_only: bool = False):
    """``(module, name)`` for every import in ``path``; ``name`` is None for a whole module.

    Imports inside functions count unless ``top_level_only``.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nodes = tree.body if top_level_only else ast.walk(tree)
    pkg = package_of(path) if PACKAGE in path.parents else ""
    out = []
    for node in nodes:
        if isinstance(node, ast.Import):
            out += [(a.name, None) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            out += list(resolve(node, pkg))
    return out


def top_names(path: Path) -> set:
    return {mod.split(".")[0] for mod, _ in imports(path) if mod}


def offenders(allowed, where):
    """Modules under ``where`` importing a top-level package outside ``allowed``."""
    out = {}
    for name, path in MODULES.items():
        if name == where or name.startswith(where + "."):
            bad = sorted(top_names(path) - set(allowed) - {"__future__", "terrainnav"})
            if bad:
                out[name] = bad
    return out


def test_kernels_import_only_numpy_numba_and_math():
    assert offenders({"numpy", "numba", "math"}, "terrainnav._kernels") == {}
    kernels = [n for n in MODULES if n.startswith("terrainnav._kernels")]
    for name in kernels:
        for mod, _ in imports(MODULES[name]):
            if mod.startswith("terrainnav"):
                assert mod.startswith("terrainnav._kernels"), f"{name} imports {mod}"


@pytest.mark.parametrize("package, homes", [
    ("rasterio", {"terrainnav.dem", "terrainnav._dem_read", "terrainnav.georef", "terrainnav.regrid",
                  "terrainnav.remote", "terrainnav.fetch", "terrainnav.dem_summary"}),
    ("click", None),                                   # only terrainnav.cli
    ("networkx", {"terrainnav.graph"}),
])
def test_third_party_packages_have_one_home(package, homes):
    users = {name for name, path in MODULES.items() if package in top_names(path)}
    if homes is None:
        assert all(n.startswith("terrainnav.cli") for n in users), sorted(users)
    else:
        assert users <= homes, sorted(users - homes)


#: The layers of docs/design.md, lowest first, by module prefix (the longest prefix wins);
#: a module no prefix names is a stage function.
LAYERS = (
    ("kernels", ("terrainnav._kernels",)),
    ("foundations", ("terrainnav.errors", "terrainnav._validation", "terrainnav._io", "terrainnav._fields",
                     "terrainnav.units", "terrainnav.progress", "terrainnav.georef", "terrainnav.costs")),
    ("containers", ("terrainnav.terrain", "terrainnav.graph", "terrainnav.visibility.container",
                    "terrainnav.visibility.options", "terrainnav.planning.base", "terrainnav.records")),
    ("stage functions", ()),
    ("reports", ("terrainnav.plot", "terrainnav.export", "terrainnav.gpx")),
    ("command jobs", ("terrainnav.pipeline", "terrainnav.sources", "terrainnav.route", "terrainnav.route_files",
                      "terrainnav.route_tour",
                      "terrainnav.summary", "terrainnav.dem_summary", "terrainnav.layers", "terrainnav.simulate_files",
                      "terrainnav.tuning_files",
                      "terrainnav.experiments")),
    ("cli", ("terrainnav.cli",)),
)
STAGES = 3


def layer(name: str) -> int:
    best, rank = "", STAGES
    for i, (_, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if (name == p or name.startswith(p + ".")) and len(p) > len(best):
                best, rank = p, i
    return rank


def provider(package: str, name: str) -> str:
    """The submodule a package's ``__init__`` takes ``name`` from (the package itself if none)."""
    for mod, n in imports(MODULES[package], top_level_only=True):
        if n == name and mod in MODULES:
            return mod
    return package


def test_imports_point_down_the_layers():
    found = []
    for name, path in MODULES.items():
        if path.name == "__init__.py":  # re-exports; their names are traced to the module that defines them
            continue
        for mod, imported in imports(path):
            if mod not in MODULES:
                continue
            if imported and MODULES[mod].name == "__init__.py":
                mod = provider(mod, imported)
            if layer(mod) > layer(name):
                found.append(f"{name} ({LAYERS[layer(name)][0]}) imports {mod} ({LAYERS[layer(mod)][0]})")
    assert sorted(set(found)) == []


def test_commands_import_options_and_the_library_not_each_other():
    from terrainnav.cli.main import COMMANDS

    commands = {f"terrainnav.cli.{m}" for m in COMMANDS.values()}
    assert commands <= set(MODULES)
    for name in sorted(commands):
        used = {mod for mod, _ in imports(MODULES[name]) if mod.startswith("terrainnav.cli")}
        assert used <= {"terrainnav.cli.options", "terrainnav.cli"}, f"{name} imports {sorted(used)}"


def test_module_level_imports_have_no_cycle():
    graph = {name: {mod for mod, _ in imports(path, top_level_only=True) if mod in MODULES and mod != name}
             for name, path in MODULES.items()}
    state, cycles = {}, []

    def visit(u, stack):
        state[u] = "open"
        stack.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == "open":
                cycles.append(stack[stack.index(v):] + [v])
            elif v not in state:
                visit(v, stack)
        stack.pop()
        state[u] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name, [])
    assert cycles == []


def _private_uses(path: Path):
    """``(line, module, name)`` of private names of terrainnav modules that ``path`` uses."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    pkg = package_of(path) if PACKAGE in path.parents else None
    aliases, out = {}, []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name in MODULES:
                    aliases[a.asname or a.name] = a.name
        elif isinstance(node, ast.ImportFrom):
            for mod, name in resolve(node, pkg or ""):
                if name is None:
                    aliases[mod.rpartition(".")[2]] = mod
                elif mod in MODULES and name.startswith("_") and not name.startswith("__"):
                    out.append((node.lineno, mod, name))
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                and node.attr.startswith("_") and not node.attr.startswith("__")):
            out.append((node.lineno, aliases[node.value.id], node.attr))
    return out


def test_private_names_stay_in_their_package():
    """A ``_name`` is used only by modules of the package that defines it; benchmarks and examples use none."""
    found = []
    files = [p for d in ("terrainnav", "benchmarks", "examples") for p in sorted((ROOT / d).rglob("*.py"))]
    for path in files:
        where = package_of(path) if PACKAGE in path.parents else str(path.relative_to(ROOT))
        for line, mod, name in _private_uses(path):
            owner = mod.rpartition(".")[0] if mod in MODULES and MODULES[mod].name != "__init__.py" else mod
            if owner != where:
                found.append(f"{path.relative_to(ROOT)}:{line} uses {mod}.{name}")
    assert found == []


def test_no_module_is_over_about_400_lines():
    sizes = {name: len(path.read_text(encoding="utf-8").splitlines()) for name, path in MODULES.items()}
    assert {n: s for n, s in sizes.items() if s > 450} == {}


#: A design file or an issue tracker outside the repository, cited.
CITATION = re.compile(r"(?<![\"'])\b(DESIGN|STYLE)(\.md)?\b|[Ff]ounding design|(^|[^\w&#])#[0-9]{1,2}\b"
                      r"|\b[Ii]ssues? #?[0-9]+\b|\bthe issue\b|\bissue's\b")


def test_nothing_cites_a_file_outside_the_repository():
    listed = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if listed.returncode != 0:
        pytest.skip("not a git checkout")
    here = Path(__file__).resolve()
    found = []
    for rel in listed.stdout.split():
        path = ROOT / rel
        if path.suffix not in {".py", ".md", ".toml", ".txt", ".cfg"} and path.name != "Makefile":
            continue
        if path.resolve() == here or not path.is_file():
            continue
        for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if CITATION.search(line):
                found.append(f"{rel}:{i}: {line.strip()[:80]}")
    assert found == []

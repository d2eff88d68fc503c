"""The package layout: no import cycles between modules (imports inside
functions included), private modules and names used only inside their own
package directory, and at most 16 modules directly in any package folder."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("rigidity", "granular")
MAX_MODULES = 16


def _modules():
    mods = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            is_pkg = parts[-1] == "__init__"
            if is_pkg:
                parts = parts[:-1]
            mods[".".join(parts)] = (path, is_pkg)
    return mods


MODULES = _modules()


def _imports(name):
    """(imported module, imported name or None, line) of every import in ``name``."""
    path, is_pkg = MODULES[name]
    tree = ast.parse(path.read_text(), str(path))
    pkg = name if is_pkg else name.rsplit(".", 1)[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, None, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            for a in node.names:
                sub = f"{mod}.{a.name}"
                out.append((sub, None, node.lineno) if sub in MODULES
                           else (mod, a.name, node.lineno))
    return [(m, n, line) for m, n, line in out if m.split(".")[0] in PACKAGES]


def _graph():
    return {name: {m for m, _, _ in _imports(name) if m in MODULES and m != name}
            for name in MODULES}


def test_no_import_cycles():
    graph = _graph()
    # strongly connected components (Tarjan)
    index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            # a package's __init__ re-exporting its submodules is not a cycle
            # through the submodule's own imports of siblings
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
                comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert comps == [], f"import cycles: {comps}"


def _private(dotted):
    return any(p.startswith("_") and not p.startswith("__") for p in dotted.split("."))


def _owner(dotted):
    """The package directory that owns a private module or name."""
    parts = dotted.split(".")
    for k, p in enumerate(parts):
        if p.startswith("_") and not p.startswith("__"):
            owner = ".".join(parts[:k])
            break
    if owner in MODULES and not MODULES[owner][1]:      # a module: its package owns it
        owner = owner.rsplit(".", 1)[0]
    return owner


@pytest.mark.parametrize("name", sorted(MODULES))
def test_private_names_stay_in_their_package(name):
    path, is_pkg = MODULES[name]
    here = name if is_pkg else name.rsplit(".", 1)[0]
    bad = []
    for mod, imported, line in _imports(name):
        target = mod if imported is None else f"{mod}.{imported}"
        if not _private(target):
            continue
        owner = _owner(target)
        if not (here == owner or here.startswith(owner + ".")):
            bad.append(f"line {line}: {target}")
    assert not bad, f"{name} uses private names of another package: {bad}"


def test_package_folders_are_small():
    for pkg in {n for n, (_, is_pkg) in MODULES.items() if is_pkg}:
        folder = ROOT / Path(*pkg.split("."))
        n = len(list(folder.glob("*.py")))
        assert n <= MAX_MODULES, f"{pkg} holds {n} modules directly (at most {MAX_MODULES})"


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_name_existing_modules(name):
    """Every import of the packages names a module that exists (lazy ones too)."""
    missing = [f"line {line}: {mod}" for mod, _, line in _imports(name) if mod not in MODULES]
    assert not missing, f"{name} imports modules that do not exist: {missing}"

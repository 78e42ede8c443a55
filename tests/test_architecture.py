"""The shape of the package: no import circle, small modules, MPI behind one seam, and
``import psph`` cheap.

Given the source of ``psph/``, when every import statement (at module level or inside a
function) is read, then the graph of psph modules has no cycle, no module is longer
than 450 lines, only the communicator and the HDF5 writer import mpi4py or h5py, and a
fresh ``import psph`` loads no MPI.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "psph"
MAX_LINES = 450


def modules(root: Path = ROOT) -> dict[str, Path]:
    """Dotted name -> file of every module of the ``psph`` package under ``root``."""
    out = {}
    for path in sorted((root / "psph").rglob("*.py")):
        parts = path.relative_to(root).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def imports(path: Path, name: str, known) -> set[str]:
    """psph modules that ``path`` imports: ``import a.b`` -> a.b; ``from a import b`` ->
    a.b if that is a module, else a (the package's own ``__init__`` runs anyway)."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1]
                                + ([base] if base else []))
            for alias in node.names:
                full = f"{base}.{alias.name}"
                out.add(full if full in known else base)
    return {m for m in out if m in known and m != name}


def graph(root: Path = ROOT):
    known = modules(root)
    return {name: imports(path, name, known) for name, path in known.items()}


def cycles(edges) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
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
                out.append(sorted(comp))

    sys.setrecursionlimit(10_000)
    for v in edges:
        if v not in index:
            visit(v)
    return out


def test_no_import_circle():
    edges = graph()
    assert len(edges) > 40  # the whole package was read
    assert cycles(edges) == []


def test_a_circle_would_be_found():
    """The detector itself: a two-module circle is reported."""
    assert cycles({"a": {"b"}, "b": {"a"}, "c": {"a"}}) == [["a", "b"]]


def test_at_most_eight_modules_at_the_top_of_the_package():
    top = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert "__init__.py" in top and "__main__.py" in top
    assert len(top) <= 8, top


def test_no_module_is_longer_than_450_lines():
    long = {name: len(path.read_text().splitlines()) for name, path in modules().items()}
    assert {k: v for k, v in long.items() if v > MAX_LINES} == {}


def test_mpi_and_hdf5_stay_behind_their_seam():
    users = {}
    for name, path in modules().items():
        text = path.read_text()
        tree = ast.parse(text)
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            for n in names:
                if n.split(".")[0] in ("mpi4py", "h5py"):
                    users.setdefault(n.split(".")[0], set()).add(name)
    assert users["mpi4py"] == {"psph.parallel.comm"}
    assert users["h5py"] <= {"psph.io.hdf5"}


def test_import_psph_starts_no_mpi():
    code = ("import psph, sys; import psph.config.scene, psph.config, psph.numerics.schemes, psph.numerics.integrate; "
            "assert 'mpi4py.MPI' not in sys.modules and 'mpi4py' not in sys.modules; "
            "assert 'h5py' not in sys.modules")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr

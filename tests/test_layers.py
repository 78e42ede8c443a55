"""The package's layers: a module imports only from its own layer and the layers below.

Given the layers of ``docs/architecture.md``, lowest first, when every import of every
psph module is read (at module level or inside a function), then no import goes up a
layer, every module belongs to a layer, and configuration reads the effects' schemas,
never their models; and only the numerics read the operator's storage. An upward import planted in a copy of the package (the kernels
importing the cases, inside a function) is caught.
"""

from __future__ import annotations

import ast
import shutil

from test_architecture import ROOT, graph, modules

LAYERS = (
    ("ground", ("psph.errors", "psph.log", "psph.require")),
    ("numerics", ("psph.numerics",)),
    ("geometry", ("psph.geometry",)),
    ("parallel", ("psph.parallel",)),
    ("io", ("psph.io",)),
    ("config", ("psph.config", "psph.materials")),
    ("physics", ("psph.physics",)),
    ("stepping", ("psph.stepping",)),
    ("cases", ("psph.cases",)),
    ("studies", ("psph.studies",)),
    ("entry points", ("psph.api", "psph.__main__", "psph")),
)


def layer_of(module: str) -> int:
    """The rank of the layer whose longest prefix names ``module`` (-1: none)."""
    best, rank = -1, -1
    for r, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, rank = len(prefix), r
    return rank


def upward_imports(edges) -> list[str]:
    return sorted(f"{a} ({LAYERS[layer_of(a)][0]}) imports {b} ({LAYERS[layer_of(b)][0]})"
                  for a, targets in edges.items() for b in targets
                  if layer_of(b) > layer_of(a))


def test_every_module_is_in_a_layer():
    edges = graph()
    assert len(edges) > 60
    assert [m for m in edges if layer_of(m) < 0] == []


def test_no_module_imports_a_higher_layer():
    assert upward_imports(graph()) == []


def test_configuration_reads_the_schemas_not_the_effects_models():
    edges = graph()
    models = [f"{a} -> {b}" for a, targets in edges.items() if a.startswith("psph.config")
              for b in targets if b.startswith("psph.physics")]
    assert models == []


def test_an_upward_import_is_caught(tmp_path):
    """The kernels importing the cases inside a function fail the check."""
    shutil.copytree(ROOT / "psph", tmp_path / "psph",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    kernels = tmp_path / "psph" / "numerics" / "kernels.py"
    kernels.write_text(kernels.read_text() + "\n\ndef planted():\n"
                       "    from psph.cases import base\n    return base\n")
    found = upward_imports(graph(tmp_path))
    assert found == ["psph.numerics.kernels (numerics) imports psph.cases.base (cases)"]


STORAGE = {"ptr", "col", "column_set", "own", "vptr", "val"}
"""The operator's storage: outside the numerics a case asks the operator through its
methods (``columns``, ``rows_with_column``, ``sets_of``, ``assign_sets``, ...)."""


def test_only_the_numerics_reach_into_the_operators_storage():
    reach = sorted(f"{name}:{node.lineno} .{node.attr}" for name, path in modules().items()
                   if not name.startswith("psph.numerics")
                   for node in ast.walk(ast.parse(path.read_text()))
                   if isinstance(node, ast.Attribute) and node.attr in STORAGE)
    assert reach == []

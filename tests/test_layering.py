"""The import graph of ``src/geardyn`` obeys the layering rule of docs/architecture.md.

Layers, lowest first (a module may import its own layer and the layers below, never above):

0. ``kernels``, ``_version``                               compiled kernels, the version
1. ``_checks``, ``limits``, ``storage``, ``scaleout``       argument checks, resource limits,
                                                           atomic files, dask helpers
2. ``models``, ``flow``, ``stroboscopic``, ``trajectory``, ``reference``, ``floquet``
                                                           models and their exact flow
3. ``shooting``, ``lyapunov``, ``runup``, ``continuation``, ``hb``, ``plots``
                                                           analyses of one orbit / one branch
4. ``diagram``, ``basins``, ``identify``, ``nvh``, ``gears``
                                                           global analyses and the gear front end
5. ``study``, ``report``                                   studies and their reports
6. ``cli``                                                 the command line
7. ``demo``                                                ``make demo``

The package root (``geardyn/__init__.py``, the lazy front door) is above every layer: no module
of the package imports it.  Between files there are no import circles (function-level imports
count: grimp reads every import statement; imports under ``TYPE_CHECKING`` do not run and are
left out).
"""

from __future__ import annotations

import sys

import grimp
import pytest

PACKAGE = "geardyn"

LAYERS = (
    ("kernels", "_version"),
    ("_checks", "limits", "storage", "scaleout"),
    ("models", "flow", "stroboscopic", "trajectory", "reference", "floquet"),
    ("shooting", "lyapunov", "runup", "continuation", "hb", "plots"),
    ("diagram", "basins", "identify", "nvh", "gears"),
    ("study", "report"),
    ("cli",),
    ("demo",),
)

LAYER_OF = {entry: i for i, layer in enumerate(LAYERS) for entry in layer}


def _entry(module: str) -> str:
    """The top-level entry of a module name (``geardyn.basins.core`` -> ``basins``)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


@pytest.fixture(scope="module")
def graph():
    return grimp.build_graph(PACKAGE, exclude_type_checking_imports=True)


def upward_imports(graph) -> list[str]:
    """Every direct import from a lower layer into a higher one, or into the package root."""
    bad = []
    for importer in sorted(graph.modules):
        for imported in sorted(graph.find_modules_directly_imported_by(importer)):
            a, b = _entry(importer), _entry(imported)
            if b == "":
                if importer != PACKAGE:
                    bad.append(f"{importer} imports the package root {imported}")
            elif a and b != a and LAYER_OF[a] < LAYER_OF[b]:
                bad.append(f"{importer} (layer {LAYER_OF[a]}) imports {imported} "
                           f"(layer {LAYER_OF[b]})")
    return bad


def import_cycles(graph) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    adj = {m: sorted(graph.find_modules_directly_imported_by(m)) for m in sorted(graph.modules)}
    index, low, stack, on, comps = {}, {}, [], set(), []
    counter = [0]
    sys.setrecursionlimit(max(10_000, sys.getrecursionlimit()))

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in adj[v]:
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

    for m in adj:
        if m not in index:
            visit(m)
    return sorted(comps)


def test_every_entry_has_a_layer(graph):
    entries = {_entry(m) for m in graph.modules} - {""}
    assert entries <= set(LAYER_OF), f"entries without a layer: {sorted(entries - set(LAYER_OF))}"


def test_no_upward_import(graph):
    assert upward_imports(graph) == []


def test_no_import_circle(graph):
    assert import_cycles(graph) == []


def test_a_planted_upward_import_and_circle_are_caught(graph):
    """The checks fail on a planted import: the kernels' layout importing the gear model
    (upward, and a circle: ``models.gear`` imports ``kernels.layout``)."""
    low, high = "geardyn.kernels.layout", "geardyn.models.gear"
    graph.add_import(importer=low, imported=high)
    try:
        assert any(line.startswith(f"{low} (layer 0) imports {high} (layer 2)")
                   for line in upward_imports(graph))
        assert any(low in comp and high in comp for comp in import_cycles(graph))
    finally:
        graph.remove_import(importer=low, imported=high)
    assert not any(line.startswith(low) for line in upward_imports(graph))

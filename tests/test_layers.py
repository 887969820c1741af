"""Imports run one way: the layer list in docs/architecture.md, checked against every module's imports."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FOLDERS = ("graspprim", "sim_collect", "dataset", "features", "models", "planners", "service")


def read_layers(text: str) -> list[tuple[str, tuple[str, ...]]]:
    """``[(layer name, module prefixes)]`` from the fenced ``layers`` block, top (importable by all) first."""
    block = re.search(r"```layers\n(.*?)```", text, re.S)
    if block is None:
        raise ValueError("docs/architecture.md has no ```layers block")
    rows = [line.split() for line in block.group(1).splitlines() if line.strip()]
    return [(row[0], tuple(row[1:])) for row in rows]


def module_name(path: Path) -> str:
    """Dotted name of a source file under one of the package folders."""
    rel = path.relative_to(REPO)
    parts = list(rel.with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts) if parts[0] == "graspprim" else ".".join(["graspprim", *parts])


def imported_modules(source: str, known: set[str]) -> set[str]:
    """The project modules a source imports (``from pkg import mod`` counts as ``pkg.mod`` when it is one)."""
    out = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("graspprim"):
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names if f"{node.module}.{a.name}" in known)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("graspprim"))
    return out


def layer_of(module: str, layers: list[tuple[str, tuple[str, ...]]]) -> int:
    """Index of the layer whose longest prefix matches ``module``."""
    best, best_len = None, -1
    for index, (_, prefixes) in enumerate(layers):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best_len:
                best, best_len = index, len(prefix)
    if best is None:
        raise ValueError(f"{module} is in no layer of docs/architecture.md")
    return best


def upward_imports(sources: dict[str, str], layers: list[tuple[str, tuple[str, ...]]]) -> list[str]:
    """Every ``module -> imported`` pair where the imported module sits in a layer below the importer's."""
    known = set(sources)
    bad = []
    for module, source in sorted(sources.items()):
        own = layer_of(module, layers)
        for dep in sorted(imported_modules(source, known)):
            if layer_of(dep, layers) > own:
                bad.append(f"{module} ({layers[own][0]}) imports {dep} ({layers[layer_of(dep, layers)][0]})")
    return bad


@pytest.fixture(scope="module")
def layers():
    return read_layers((REPO / "docs" / "architecture.md").read_text())


@pytest.fixture(scope="module")
def sources():
    return {module_name(p): p.read_text() for f in FOLDERS for p in (REPO / f).rglob("*.py")}


def test_no_module_imports_from_a_layer_below_it(layers, sources):
    assert upward_imports(sources, layers) == []


def test_every_listed_prefix_is_a_real_module(layers, sources):
    """No stale entry in the layer list (a renamed package must be renamed there too)."""
    listed = [prefix for _, prefixes in layers for prefix in prefixes]
    assert [p for p in listed if p not in sources] == []
    assert len(listed) == len(set(listed))


def test_an_import_that_runs_back_up_is_caught(layers, sources):
    """The check itself: a world module importing the executor, or an estimator importing the report, fails."""
    fake = dict(sources)
    fake["graspprim.sim_collect.world.env"] += "\nfrom graspprim.sim_collect.execute.executor import run_trial\n"
    fake["graspprim.models.compiled"] += "\nfrom graspprim.models.evaluation import cv\n"
    bad = upward_imports(fake, layers)
    world_up = "graspprim.sim_collect.world.env (world) imports graspprim.sim_collect.execute"
    assert any(b.startswith(world_up) for b in bad)
    assert any(b.startswith("graspprim.models.compiled (models) imports graspprim.models.evaluation.cv") for b in bad)

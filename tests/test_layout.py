"""Imports run one way (``docs/architecture.md``): ``eda`` below everything, then ``model``,
``hdl``, ``flow``, and ``sim``, ``formal`` and ``host`` on top, and the LSI flow
(``flow.asic``, which runs the cosimulation on its netlists) above ``sim``; inside ``hdl`` the core below
the world, and both below the multi-learner loop and the link; inside ``model`` the golden
model and its engines below the studies, and those below the command line. Every module's
imports are read (``ast``, function-level imports too) and none may run back up."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: package: the project's packages it may import (besides itself)
ALLOWED = {
    "eda": set(),
    "model": {"eda"},
    "hdl": {"model", "eda"},
    "flow": {"hdl", "model", "eda"},
    # the core as IP: the wrapper, the FuseSoC core, the datasheet (below sim, which runs
    # the wrapper's cocotb testbench)
    "flow.ip": {"flow", "hdl", "model", "eda"},
    "host": {"hdl", "model", "eda"},
    "sim": {"flow", "flow.ip", "hdl", "model", "eda", "host"},
    "formal": {"flow", "hdl", "model", "eda"},
    # a flow that simulates its netlists with sim's testbench: a layer of its own on top
    "flow.asic": {"flow", "flow.ip", "sim", "hdl", "model", "eda", "host"},
}

#: subpackage: the subpackages of the same package it must not import
FORBIDDEN_INSIDE = {
    "hdl.core": {"hdl.world", "hdl.multi", "hdl.link"},
    "hdl.world": {"hdl.multi", "hdl.link"},
    "hdl.multi": {"hdl.link"},
    # the board link carries the one-learner builds and the many-learner build: above both
    "hdl.link": set(),
    # the golden model (model's top modules) and the engines
    "model": {"model.studies", "model.cli"},
    "model.engine": {"model.studies", "model.cli"},
    # the maze sets and the Dask scale-out: beside the engines, below the studies
    "model.mazeset": {"model.studies", "model.cli", "model.cluster"},
    "model.cluster": {"model.studies", "model.cli", "model.mazeset"},
    # the studies may use the command lines' shared option types, not the commands
    "model.studies": {"model.cli.commands", "model.cli.parser"},
    "model.cli": set(),
}

#: modules that belong with a subpackage other than their folder's: the entry point of
#: ``python -m model`` is the command line's
LAYER_OF = {"model.__main__": "model.cli"}


def module_name(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(source, module, is_package=False):
    """Every module ``source`` (the text of ``module``) imports, absolute, at any depth of
    the code; ``from X import Y`` counts as ``X.Y`` (Y may be a module) and as ``X``."""
    package = module if is_package else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                base = ".".join(base + ([node.module] if node.module else []))
            else:
                base = node.module
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return found


def _within(name, prefix):
    return name == prefix or name.startswith(prefix + ".")


def unit(name):
    """The entry of :data:`ALLOWED` a module belongs to: its package, or a subpackage that
    the rules place apart (``flow.asic``)."""
    return max((u for u in ALLOWED if _within(name, u)), key=len, default=name.split(".")[0])


def back_up(module, imports):
    """The imports of ``module`` that run back up: ``(import, rule)`` pairs."""
    top = unit(module)
    wrong = []
    for name in sorted(imports):
        other = unit(name)
        if other in ALLOWED and other != top and other not in ALLOWED.get(top, set()):
            wrong.append((name, f"{top} may not import {other}"))
    # the module's layer: the longest subpackage of the rules it is in
    layer = LAYER_OF.get(module) or max((p for p in FORBIDDEN_INSIDE if _within(module, p)),
                                        key=len, default=None)
    for name in sorted(imports):
        for below in FORBIDDEN_INSIDE.get(layer, ()):
            if _within(name, below) and not _within(module, below):
                wrong.append((name, f"{layer} may not import {below}"))
    return wrong


def project_modules():
    for package in (p for p in ALLOWED if "." not in p):
        for path in sorted((ROOT / package).rglob("*.py")):
            yield path


def test_no_import_runs_back_up():
    wrong = []
    for path in project_modules():
        module = module_name(path)
        imports = imported_modules(path.read_text(encoding="utf-8"), module,
                                   path.name == "__init__.py")
        wrong += [f"{module} imports {name}: {rule}" for name, rule in back_up(module, imports)]
    assert not wrong, "\n".join(wrong)


def test_every_package_is_covered():
    """Every folder of Python code at the top is a package the rules name (or the tests,
    the benchmarks), so a new one cannot slip past them."""
    folders = {p.parent.relative_to(ROOT).parts[0] for p in ROOT.glob("*/*.py")}
    assert folders - {"tests", "benchmarks"} <= {p for p in ALLOWED if "." not in p}, folders


@pytest.mark.parametrize("module, source, rule", [
    ("hdl.core.qtable", "from flow.generate import build", "hdl may not import flow"),
    ("model.learner", "def f():\n    import hdl.core.learner_core", "model may not import hdl"),
    ("eda.lock", "from model import params", "eda may not import model"),
    ("hdl.core.step", "from ..world.maze_world import NC_BITS",
     "hdl.core may not import hdl.world"),
    ("hdl.world.closed_loop", "from hdl.link import brain", "hdl.world may not import hdl.link"),
    ("hdl.multi.loop", "from hdl.link import framing", "hdl.multi may not import hdl.link"),
    ("model.run", "from .studies.experiments import fig4",
     "model may not import model.studies"),
    ("model.engine.batch", "from model.cli.options import positive",
     "model.engine may not import model.cli"),
    ("model.studies.sweep", "from model.cli import commands",
     "model.studies may not import model.cli.commands"),
    ("model.cluster.tasks", "from model.studies.sweep import run_jobs",
     "model.cluster may not import model.studies"),
    ("flow.synth", "from sim.runner import cosimulate", "flow may not import sim"),
    ("flow.ip.build", "from sim.codec import Codec", "flow.ip may not import sim"),
    ("sim.runner", "from flow.asic.run import run", "sim may not import flow.asic"),
])
def test_an_import_that_runs_back_up_is_caught(module, source, rule):
    imports = imported_modules(source, module)
    assert rule in {r for _, r in back_up(module, imports)}


@pytest.mark.parametrize("module, source", [
    ("sim.cosim", "from flow.generate import build"),
    ("hdl.multi.loop", "from hdl.world.closed_loop import loop_mazes"),
    ("hdl.link.brain", "from ..core.learner_core import LearnerCore"),
    ("hdl.link.sweep_link", "from hdl.multi.lanes import MultiLanes"),
    ("model.studies.random_source", "from model.cli.options import Parser"),
    ("model.__main__", "from .cli.parser import main"),
    ("model.mmrl", "from model.engine.batch import WorldBatch"),
    ("sim.regress", "from model.cluster import pool"),
    ("flow.asic.gate_level_runs", "from sim.runner import cosimulate_many"),
    ("flow.asic.designs", "from flow.generate import build"),
    ("sim.axis_run", "from flow.ip.axis import axis_wrapper"),
])
def test_an_import_that_runs_down_is_allowed(module, source):
    assert back_up(module, imported_modules(source, module)) == []

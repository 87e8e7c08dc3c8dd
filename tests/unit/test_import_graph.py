"""The import graph of ros2_ws/src holds the rules of docs/design.md §2.

(a) which modules may import rclpy, and which the ROS message packages; (b) which package
may import which (and each package.xml says so); (c) no import cycle between modules.
Every import counts: module-level and function-level (an import inside a function is
still a dependency, and one placed there to dodge a cycle is still a cycle). The graph is
read from the source with ``ast``; nothing is imported, except by the last test, which
imports in a fresh interpreter what the graph says loads no rclpy and checks that it does
not.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, field
from functools import cache

from helpers import REPO_ROOT

SRC = os.path.join(REPO_ROOT, 'ros2_ws', 'src')
PACKAGES = ('rlv_common', 'rlv_plant', 'rlv_guidance', 'rlv_controller', 'rlv_recording',
            'rlv_analysis', 'rlv_sil', 'rlv_experiments')

# (a) The modules that import rclpy, and why; nothing else may (design.md §2, the
# "imports rclpy" column). The nodes, and the few pure-looking uses with a reason.
RCLPY_IMPORTERS = {
    'rlv_common.peer': "the lockstep peer's clocks, durations and parameters",
    'rlv_common.node_runtime': "a node process's init, executor and signals",
    'rlv_common.ros_qos': "the rclpy profile of a contract Qos (a node's endpoints)",
    'rlv_common.controller_seat': "the QoS compatibility of a contract-only controller's "
                                  'endpoints, read from the graph by the plant and replay',
    'rlv_common.params': "declare_and_read: the exceptions a node's declare raises "
                         '(at the call: the schema itself is rclpy-free)',
    'rlv_plant.plant_node': 'a node',
    'rlv_guidance.guidance_node': 'a node',
    'rlv_controller.controller_node': 'a node',
    'rlv_recording.recorder_node': 'a node',
    'rlv_recording.replay_node': 'a node',
    'rlv_sil.composed': 'the four nodes in one process',
    'rlv_sil.engines.in_process': 'the four nodes under an in-process executor',
    'rlv_experiments.bench_floors': "the bench's graph probes",
}

# The modules that import a ROS message package (``*_msgs``, ``*_interfaces``): the
# contract's types, and the translators of messages.
MESSAGE_TYPE_IMPORTERS = {
    'rlv_common.contract': "the contract's message types",
    'rlv_common.messages': 'array <-> message translation of the contract types',
    'rlv_common.peer': 'readiness and plant status',
    'rlv_common.params': "declare_and_read: a node's parameter descriptors",
    'rlv_plant.plant_node': 'a node',
    'rlv_recording.recorder_node': 'a node',
    'rlv_recording.replay_node': 'a node',
    'rlv_plant.plant_messages': 'the messages of a step that have no CDR codec',
}

# (b) Dependencies point one way (design.md §2): rlv_experiments -> rlv_sil ->
# rlv_analysis -> rlv_recording -> rlv_common; the plant, the guidance and the laws import
# rlv_common only and serve the analysis and everything above it; the recording knows
# the bag, not the physics.
ALLOWED_IMPORTS = {
    'rlv_common': set(),
    'rlv_plant': {'rlv_common'},
    'rlv_guidance': {'rlv_common'},
    'rlv_controller': {'rlv_common'},
    'rlv_recording': {'rlv_common'},
    'rlv_analysis': {'rlv_common', 'rlv_plant', 'rlv_guidance', 'rlv_controller',
                     'rlv_recording'},
    'rlv_sil': {'rlv_common', 'rlv_plant', 'rlv_guidance', 'rlv_controller', 'rlv_recording',
                'rlv_analysis'},
    'rlv_experiments': {'rlv_common', 'rlv_plant', 'rlv_guidance', 'rlv_controller',
                        'rlv_recording', 'rlv_analysis', 'rlv_sil'},
}

@dataclass
class Module:
    name: str
    path: str
    imports: set = field(default_factory=set)           # bench modules, every import
    module_level: set = field(default_factory=set)      # bench modules, run at import
    external: dict = field(default_factory=dict)        # top-level name -> at import time?


def _runs_at_import(parents: tuple) -> bool:
    """Not inside a function, nor under ``if TYPE_CHECKING:`` (an import for the type
    checker only: still a dependency, never run)."""
    return not any(isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
                   or isinstance(node, ast.If) and 'TYPE_CHECKING' in ast.unparse(node.test)
                   for node in parents)


def _walk(node, parents=()):
    """Every node with its ancestors."""
    for child in ast.iter_child_nodes(node):
        yield child, parents
        yield from _walk(child, (*parents, child))


@cache
def graph() -> dict[str, Module]:
    """Every module of the bench's packages with what it imports."""
    modules = {}
    for package in PACKAGES:
        root = os.path.join(SRC, package)
        for directory, _, files in os.walk(os.path.join(root, package)):
            for file_name in sorted(files):
                if file_name.endswith('.py'):
                    path = os.path.join(directory, file_name)
                    parts = os.path.relpath(path, root)[:-3].split(os.sep)
                    if parts[-1] == '__init__':
                        parts = parts[:-1]
                    modules['.'.join(parts)] = Module('.'.join(parts), path)
    for module in modules.values():
        with open(module.path, encoding='utf-8') as handle:
            tree = ast.parse(handle.read(), module.path)
        for node, parents in _walk(tree):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                assert node.level == 0, f'{module.name}: relative import'
                targets = [f'{node.module}.{alias.name}' for alias in node.names]
            else:
                continue
            at_import = _runs_at_import(parents)
            for target in targets:
                top = target.split('.')[0]
                if top not in PACKAGES:
                    module.external[top] = module.external.get(top, False) or at_import
                    continue
                for imported in _resolved(target, module.name, modules):
                    module.imports.add(imported)
                    if at_import:
                        module.module_level.add(imported)
    return modules


def _resolved(target: str, importer: str, modules) -> list[str]:
    """The bench modules ``import target`` / ``from a import b`` (as ``a.b``) runs: the
    longest known module and the packages above it (not the importer's own packages:
    those are already running)."""
    parts = target.split('.')
    while '.'.join(parts) not in modules:
        parts.pop()
    found = ['.'.join(parts[:end]) for end in range(1, len(parts) + 1)]
    return [name for name in found if name in modules and name != importer
            and not importer.startswith(name + '.')]


def importers_of(predicate) -> set[str]:
    return {name for name, module in graph().items()
            if any(predicate(top) for top in module.external)}


def is_message_package(top: str) -> bool:
    return top.endswith(('_msgs', '_interfaces'))


def test_the_graph_holds_every_module():
    modules = graph()
    assert 'rlv_recording.bag_reader' in modules and 'rlv_sil.scenario' in modules
    assert modules['rlv_sil.scenario'].imports, 'imports were read'


def test_only_the_listed_modules_import_rclpy():
    assert importers_of(lambda top: top == 'rclpy') == set(RCLPY_IMPORTERS)


def test_only_the_listed_modules_import_ros_message_packages():
    assert importers_of(is_message_package) == set(MESSAGE_TYPE_IMPORTERS)


def package_imports() -> dict[str, dict[str, set[str]]]:
    """package -> imported package -> the importing modules."""
    found: dict[str, dict[str, set[str]]] = {package: {} for package in PACKAGES}
    for name, module in graph().items():
        package = name.split('.')[0]
        for imported in module.imports:
            other = imported.split('.')[0]
            if other != package:
                found[package].setdefault(other, set()).add(f'{name} -> {imported}')
    return found


def test_packages_import_only_the_packages_below_them():
    wrong = {package: {other: sorted(edges) for other, edges in imported.items()
                       if other not in ALLOWED_IMPORTS[package]}
             for package, imported in package_imports().items()}
    assert {package: edges for package, edges in wrong.items() if edges} == {}


def reach(name: str, edges: str = 'imports') -> set[str]:
    """The bench modules ``name`` imports, directly or through others."""
    seen, todo = set(), [name]
    while todo:
        for imported in getattr(graph()[todo.pop()], edges):
            if imported not in seen:
                seen.add(imported)
                todo.append(imported)
    return seen


def test_the_analysis_reads_the_bag_through_the_recordings_ros_free_modules():
    """rlv_analysis imports rlv_recording's bag modules (layout, reader), never a node: what
    it imports of rlv_recording reaches no module that imports rclpy or a message type."""
    ros = set(RCLPY_IMPORTERS) | set(MESSAGE_TYPE_IMPORTERS)
    used = {imported for name, module in graph().items() if name.startswith('rlv_analysis')
            for imported in module.imports if imported.startswith('rlv_recording.')}
    assert 'rlv_recording.bag_reader' in used
    assert {name: sorted(reach(name) & ros) for name in used if (reach(name) | {name}) & ros
            } == {}


def test_every_package_xml_depends_on_the_bench_packages_its_code_imports():
    for package, imported in package_imports().items():
        manifest = ElementTree.parse(os.path.join(SRC, package, 'package.xml')).getroot()
        declared = {element.text for element in manifest.iter('exec_depend')
                    if element.text.startswith('rlv_')}
        assert declared == set(imported), package


def cycles() -> set[frozenset]:
    """The strongly connected components of more than one module (Tarjan), every import
    counted."""
    modules = graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: set[frozenset] = set()

    def visit(name: str) -> None:
        index[name] = low[name] = len(index)
        stack.append(name)
        on_stack.add(name)
        for imported in sorted(modules[name].imports):
            if imported not in index:
                visit(imported)
                low[name] = min(low[name], low[imported])
            elif imported in on_stack:
                low[name] = min(low[name], index[imported])
        if low[name] == index[name]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == name:
                    break
            if len(component) > 1:
                found.add(frozenset(component))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(modules)))
    try:
        for name in sorted(modules):
            if name not in index:
                visit(name)
    finally:
        sys.setrecursionlimit(limit)
    return found


def test_the_cycle_finder_finds_a_cycle():
    """Two modules importing each other, one of them inside a function, are a cycle."""
    modules = graph()
    saved = {name: set(modules[name].imports) for name in ('rlv_common.cdr', 'rlv_common.files')}
    try:
        modules['rlv_common.cdr'].imports.add('rlv_common.files')
        modules['rlv_common.files'].imports.add('rlv_common.cdr')
        assert frozenset({'rlv_common.cdr', 'rlv_common.files'}) in cycles()
    finally:
        for name, imports in saved.items():
            modules[name].imports = imports


def test_no_import_cycle():
    assert {tuple(sorted(cycle)) for cycle in cycles()} == set()


def loads_rclpy_at_import() -> set[str]:
    """The modules whose import (its module-level imports, through others) imports rclpy."""
    modules = graph()
    loading = {name for name, module in modules.items() if module.external.get('rclpy')}
    while True:     # importing a.b.c also runs the packages a and a.b first
        more = {name for name, module in modules.items() if name not in loading and (
            (module.module_level | _packages_above(name, modules)) & loading)}
        if not more:
            return loading
        loading |= more


def _packages_above(name: str, modules) -> set[str]:
    parts = name.split('.')
    return {'.'.join(parts[:end]) for end in range(1, len(parts))} & set(modules)


# What the unit tier uses and must keep free of rclpy, at import and in these calls.
UNIT_TIER = ('rlv_sil.scenario', 'rlv_recording.bag_reader', 'rlv_recording.run_layout',
             'rlv_recording.bag_writer', 'rlv_recording.bag_format', 'rlv_analysis.metrics',
             'rlv_analysis.criteria', 'rlv_analysis.golden', 'rlv_analysis.reproduction.plan',
             'rlv_analysis.reproduction.conditions', 'rlv_plant.plant_parameters',
             'rlv_guidance.guidance_parameters', 'rlv_controller.controller_parameters',
             'rlv_recording.recorder_parameters', 'rlv_common.peer_parameters')
UNIT_TIER_CALLS = '''
import sys, tempfile
from rlv_controller.laws import law_names
from rlv_sil import scenario
for law in law_names():
    scenario.node_tables(law)
scenario.resolve_run(scenario.load_scenario('case2'), tempfile.mkdtemp())
loaded = sorted(name for name in sys.modules if name.split('.')[0] == 'rclpy')
assert not loaded, loaded[:5]
'''


def test_what_the_graph_says_is_rclpy_free_loads_no_rclpy():
    """In a fresh interpreter: every module whose imports reach no rclpy importer, then the
    scenario's node tables for every law and a resolved run: rclpy is not loaded."""
    free = sorted(set(graph()) - loads_rclpy_at_import())
    assert set(UNIT_TIER) <= set(free), sorted(set(UNIT_TIER) - set(free))
    code = ''.join(f'import {name}\n' for name in free) + UNIT_TIER_CALLS
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]

"""The layers import downwards only (docs/ARCHITECTURE.md), read from every import statement in the tree,
function-level imports included:

- numerical cores import no ROS (rclpy, messages, bvi_ros) and nothing of the system layer (bvi_cli);
- nodes (the ROS adapters) import the cores and bvi_ros, never bvi_cli;
- bvi_ros imports no core and no node;
- the system layer (bvi_cli) starts nodes as processes: it never imports a node module.
"""
import ast

import pytest

from tests.conftest import ROOT

SRC = ROOT / "src"
CORE_PACKAGES = ("bvi_rotor_sim", "bvi_acoustics", "bvi_atr_controller")
# The ROS adapters of each package: everything else in it is core.
NODE_MODULES = {"bvi_rotor_sim.node", "bvi_acoustics.node", "bvi_atr_controller.node",
                "bvi_atr_controller.worker_node", "bvi_atr_controller.farm_client"}
ROS_ROOTS = {"rclpy", "rcl_interfaces", "rosgraph_msgs", "std_msgs", "builtin_interfaces", "bvi_msgs", "bvi_ros"}


def imports_of(path, package: str):
    """Absolute names of every module imported anywhere in the file (relative imports resolved)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            names.add(mod)
            names.update(f"{mod}.{alias.name}" for alias in node.names)  # `from pkg import node`
    return names


def _files(package_dir):
    return sorted(p for p in package_dir.rglob("*.py") if "__pycache__" not in p.parts)


def _src_modules():
    for pkg in (*CORE_PACKAGES, "bvi_ros"):
        for path in _files(SRC / pkg / pkg):
            rel = path.relative_to(SRC / pkg).with_suffix("")
            name = ".".join(p for p in rel.parts if p != "__init__")
            yield name, path


def _roots(names):
    return {n.split(".")[0] for n in names}


@pytest.mark.parametrize("name,path", list(_src_modules()), ids=lambda v: v if isinstance(v, str) else "")
def test_module_imports_only_its_layers(name, path):
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    imported = imports_of(path, package)
    assert "bvi_cli" not in _roots(imported), f"{name} imports the system layer bvi_cli"
    top = name.split(".")[0]
    if top == "bvi_ros":
        assert not _roots(imported) & set(CORE_PACKAGES), f"bvi_ros module {name} imports a core"
    elif name not in NODE_MODULES:
        ros = _roots(imported) & ROS_ROOTS
        assert not ros, f"core module {name} imports ROS ({sorted(ros)})"
        nodes = imported & NODE_MODULES
        assert not nodes, f"core module {name} imports node module(s) {sorted(nodes)}"


def test_system_layer_starts_nodes_only_as_processes():
    for path in _files(ROOT / "bvi_cli") + [ROOT / "bvi.py"]:
        package = "bvi_cli" if path.parent.name == "bvi_cli" else ""
        nodes = imports_of(path, package) & NODE_MODULES
        assert not nodes, f"{path.relative_to(ROOT)} imports node module(s) {sorted(nodes)}"


def test_the_scan_sees_imports():
    """The checks above would pass on a scanner that finds nothing: it finds the known ones."""
    rotor_node = imports_of(SRC / "bvi_rotor_sim/bvi_rotor_sim/node.py", "bvi_rotor_sim")
    assert "bvi_ros.wire" in rotor_node and "bvi_rotor_sim.response" in rotor_node
    plant = imports_of(SRC / "bvi_atr_controller/bvi_atr_controller/plant.py", "bvi_atr_controller")
    assert "bvi_rotor_sim.response" in plant  # a function-level import

"""Architecture rules: the numerical cores import neither rclpy nor the messages."""
import ast

import pytest

from tests.conftest import ROOT

NODE_MODULES = {"node.py", "worker_node.py", "farm_client.py"}
PACKAGES = ("bvi_rotor_sim", "bvi_acoustics", "bvi_atr_controller")


def _core_modules():
    for package in PACKAGES:
        for path in sorted((ROOT / "src" / package / package).rglob("*.py")):
            if path.name not in NODE_MODULES:
                yield path


def _imported_roots(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module.split(".")[0]


@pytest.mark.parametrize("path", list(_core_modules()), ids=lambda p: str(p.relative_to(ROOT)))
def test_core_module_has_no_ros_imports(path):
    forbidden = {"rclpy", "bvi_msgs", "rosidl_runtime_py", "std_msgs", "rosgraph_msgs"}
    assert not forbidden & set(_imported_roots(path))


@pytest.mark.parametrize("package", PACKAGES)
def test_ament_python_package_files(package):
    base = ROOT / "src" / package
    assert (base / "package.xml").read_text().count('<package format="3">') == 1
    assert (base / "setup.py").is_file() and (base / "setup.cfg").is_file()
    assert (base / "resource" / package).is_file()

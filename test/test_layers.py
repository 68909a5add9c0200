"""The package's layers, checked on every module's imports (module level and inside functions).

- nothing under ``src/tiago_routine`` imports ``sim_bridge`` (the routine would run against
  another simulator or the real robot);
- ``sim_bridge`` imports neither ``tiago_routine.operations`` nor ``tiago_routine.nodes`` (the
  simulator does not depend on the robot's software);
- ``operations``, ``models`` and ``util`` import no node module, no ROS client library and no
  adapter (their logic is testable without a master; the ROS side is ``adapters``, which the
  nodes wire to the operations);
- ``adapters`` import no node module (nodes wire them, not the reverse);
- ``models`` and ``util`` import nothing from ``operations``; ``util`` nothing from ``models``;
- neither package imports ``test_support`` (the tests' oracles and doubles, which may import
  both).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROS_CLIENT_LIBRARIES = {"rospy", "actionlib", "tf2_ros", "rosgraph", "roslaunch", "rostest"}
PURE_LAYERS = ("operations", "models", "util")


def modules() -> dict[str, Path]:
    """Every module of the two packages, by its dotted name."""
    found = {}
    for package, base in (("tiago_routine", ROOT / "src"), ("sim_bridge", ROOT)):
        for path in (base / package).rglob("*.py"):
            found[".".join(path.relative_to(base).with_suffix("").parts)] = path
    return found


def imports(path: Path) -> set[str]:
    """The absolute imports anywhere in ``path``."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def broken_rule(module: str, imported: str) -> str | None:
    """The rule ``module`` importing ``imported`` breaks, or None."""
    parts = module.split(".")
    layer = parts[1] if parts[0] == "tiago_routine" and len(parts) > 2 else None
    top = imported.split(".")[0]
    if parts[0] == "tiago_routine" and top == "sim_bridge":
        return "the routine imports the simulator"
    if top == "test_support":
        return "a package imports the tests' support"
    if parts[0] == "sim_bridge" and imported.startswith(
        ("tiago_routine.operations", "tiago_routine.nodes")
    ):
        return "the simulator imports the robot's software"
    if layer in PURE_LAYERS:
        if top in ROS_CLIENT_LIBRARIES:
            return f"{layer} imports a ROS client library"
        if imported.startswith("tiago_routine.nodes"):
            return f"{layer} imports a node"
        if imported.startswith("tiago_routine.adapters"):
            return f"{layer} imports a ROS adapter"
    if layer == "adapters" and imported.startswith("tiago_routine.nodes"):
        return "an adapter imports a node"
    if layer in ("models", "util") and imported.startswith("tiago_routine.operations"):
        return f"{layer} imports operations"
    if layer == "util" and imported.startswith("tiago_routine.models"):
        return "util imports models"
    return None


def test_the_layers_hold() -> None:
    breaks = {
        (module, imported): rule
        for module, path in modules().items()
        for imported in imports(path)
        if (rule := broken_rule(module, imported))
    }
    assert not breaks, "imports that break a layer rule:\n" + "\n".join(
        f"{m} imports {i}: {rule}" for (m, i), rule in sorted(breaks.items())
    )


def test_the_rules_catch_each_kind_of_break() -> None:
    assert broken_rule("tiago_routine.operations.grasps", "sim_bridge.world")
    assert broken_rule("sim_bridge.world", "tiago_routine.operations.grasps")
    assert broken_rule("sim_bridge.world", "tiago_routine.nodes.node_a")
    assert broken_rule("sim_bridge.world", "test_support.oracles")
    assert broken_rule("tiago_routine.operations.grasps", "test_support.direct_arm")
    assert broken_rule("tiago_routine.models.object_catalog", "rospy")
    assert broken_rule("tiago_routine.util.circle", "tiago_routine.models.planning_scene")
    assert broken_rule("tiago_routine.models.planning_scene", "tiago_routine.operations.grasps")
    assert broken_rule("tiago_routine.operations.grasps", "tiago_routine.nodes.node_c")
    assert broken_rule("tiago_routine.operations.grasps", "tiago_routine.adapters.tf_lookup")
    assert broken_rule("tiago_routine.adapters.tf_lookup", "tiago_routine.nodes.node_a")
    assert broken_rule("tiago_routine.adapters.tf_lookup", "rospy") is None
    assert broken_rule("tiago_routine.nodes.node_a", "rospy") is None
    assert broken_rule("sim_bridge.world", "tiago_routine.models.object_catalog") is None
    assert (
        broken_rule("tiago_routine.operations.grasps", "tiago_routine.models.planning_scene")
        is None
    )


def test_every_first_party_import_resolves() -> None:
    """Each ``from <first-party module> import name`` anywhere in the project finds the name
    (a module split must move its users' imports too; ruff checks one file at a time)."""
    import importlib

    first_party = ("tiago_routine", "sim_bridge", "test_support")
    missing = []
    for path in sorted(ROOT.glob("**/*.py")):
        if any(part.startswith(".") for part in path.relative_to(ROOT).parts):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if not (isinstance(node, ast.ImportFrom) and node.level == 0 and node.module):
                continue
            if node.module.split(".")[0] not in first_party:
                continue
            module = importlib.import_module(node.module)
            for alias in node.names:
                if not hasattr(module, alias.name):
                    try:
                        importlib.import_module(f"{node.module}.{alias.name}")
                    except ImportError:
                        missing.append(f"{path.relative_to(ROOT)}: {node.module}.{alias.name}")
    assert not missing, "imports of names that do not exist:\n" + "\n".join(missing)

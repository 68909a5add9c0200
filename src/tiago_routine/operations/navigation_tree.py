"""The navigation tree of the routine (the original's NodeA tree): built from the human's
order, and grown while it is visited by the crossing poses the visit passes. No ROS."""

from __future__ import annotations

from tiago_routine.models.navigation_models import Heading, NavigationStep, PoseKind
from tiago_routine.models.object_catalog import ObjectCatalog
from tiago_routine.operations.routine_settings import RoutineConfig
from tiago_routine.util.tree import Tree


def build_tree(
    order: list[int], catalog: ObjectCatalog, config: RoutineConfig, extra_points: bool
) -> Tree[NavigationStep]:
    """S → *C → one branch per object: P_i → (*O_1 → *O_2 when extra) → D_i."""
    root = Tree(NavigationStep("S", PoseKind.CROSSING))
    x, y, yaw = config.corridor_exit
    corridor = root.add(NavigationStep("C", PoseKind.CROSSING, x, y, yaw, Heading.FIXED))
    for index, tag_id in enumerate(order, start=1):
        spec = catalog[tag_id]
        branch = [NavigationStep(f"P{index}", PoseKind.PICKUP, target=tag_id, colour=spec.colour)]
        if extra_points:
            branch += [
                NavigationStep(f"O{k}", PoseKind.OBSERVATION, ox, oy, oyaw, Heading.FIXED)
                for k, (ox, oy, oyaw) in enumerate(config.observation, start=1)
            ]
        branch.append(
            NavigationStep(f"D{index}", PoseKind.DELIVERY, target=tag_id, colour=spec.colour)
        )
        corridor.add_chain(branch)
    return root


class VisitPosition:
    """Where the depth-first visit stands: the node being visited, the node above it, and
    where its label stands in ``steps`` (the labels visited so far, in depth-first order). A
    crossing passed while the step runs goes in between: above the step in the tree, before
    it in ``steps``, numbered N1, N2, ... in the order passed."""

    def __init__(self, steps: list[str]) -> None:
        self.steps = steps
        self._node: Tree[NavigationStep] | None = None
        self._above: Tree[NavigationStep] | None = None
        self._label_index = 0
        self._crossings = 0

    def enter(self, node: Tree[NavigationStep], above: Tree[NavigationStep] | None) -> None:
        """The visit reaches ``node`` (below ``above``); its label is listed next."""
        self._node, self._above, self._label_index = node, above, len(self.steps)

    def crossing(self, x: float, y: float, where: str) -> NavigationStep:
        """The next crossing step (an ``N`` node at (x, y), the table's corner ``where``), put
        above the step being visited and listed before it."""
        self._crossings += 1
        step = NavigationStep(
            f"N{self._crossings}", PoseKind.CROSSING, x, y, heading=Heading.TOWARDS_NEXT,
            where=where,
        )  # fmt: skip
        self._above = self._above.interpose(self._node, step)
        self.steps.insert(self._label_index, step.label)
        self._label_index += 1
        return step

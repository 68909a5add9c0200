"""Tree (the original's util Tree): a generic ordered tree and its depth-first visit."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Generic, TypeVar

T = TypeVar("T")


@dataclass
class Tree(Generic[T]):
    """A node holding ``value`` and its ordered children."""

    value: T
    children: list[Tree[T]] = field(default_factory=list)

    def add(self, value: T) -> Tree[T]:
        """Append a child holding ``value``; returns the child (to chain a branch)."""
        child = Tree(value)
        self.children.append(child)
        return child

    def interpose(self, child: Tree[T], value: T) -> Tree[T]:
        """A node holding ``value`` between this node and its ``child`` (in the child's place,
        the child below it); returns the new node."""
        index = next(k for k, c in enumerate(self.children) if c is child)
        node = Tree(value, [child])
        self.children[index] = node
        return node

    def add_chain(self, values: list[T]) -> Tree[T]:
        """A branch of ``values`` below this node, each the child of the one before; returns
        the last (or this node when ``values`` is empty)."""
        node = self
        for value in values:
            node = node.add(value)
        return node


def depth_first(root: Tree[T]) -> Iterator[T]:
    """Pre-order depth-first search: a node, then each child's subtree in order (iterative,
    so deep branches cannot overflow the stack)."""
    stack = [root]
    while stack:
        node = stack.pop()
        yield node.value
        stack.extend(reversed(node.children))

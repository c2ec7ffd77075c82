"""The one registry of behavior-tree node types a mission may use, with their parameters.

Each entry says what the node is (composite, decorator, action, condition), how many children it
takes, its parameters (live_bt.mission.fields.Param) and how to build it. The YAML loader validates
against it, and the docs (``live-bt docs``) and the JSON Schema (``live-bt schema``) are generated
from it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import py_trees

from ..mission.fields import Param

CATEGORIES = ("composite", "decorator", "action", "condition", "reference")

# Builder: (name, params, children, ctx) -> Behaviour; children already built.
Builder = Callable[[str, dict[str, Any], list[py_trees.behaviour.Behaviour], Any], py_trees.behaviour.Behaviour]


@dataclass(frozen=True)
class NodeSpec:
    """A node type: ``children`` is 'none', 'one' (key ``child``), 'many' or an exact count (key ``children``)."""

    type: str
    category: str
    doc: str
    builder: Builder
    params: dict[str, Param] = field(default_factory=dict)
    children: str | int = "none"

    @property
    def child_key(self) -> str | None:
        if self.children == "none":
            return None
        return "child" if self.children == "one" else "children"


REGISTRY: dict[str, NodeSpec] = {}


def register(type_name: str, category: str, doc: str, params: dict[str, Param] | None = None,
             children: str | int = "none") -> Callable[[Builder], Builder]:
    """Decorator registering a builder function under ``type_name``."""
    if category not in CATEGORIES:
        raise ValueError(f"unknown category {category}")

    def deco(builder: Builder) -> Builder:
        if type_name in REGISTRY:
            raise ValueError(f"node type {type_name} registered twice")
        REGISTRY[type_name] = NodeSpec(type_name, category, doc, builder, dict(params or {}), children)
        return builder

    return deco


def node_types() -> dict[str, NodeSpec]:
    """Every registered node type (importing the node modules registers them)."""
    from . import actions, composites, conditions, coverage_nodes, decorators, recovery  # noqa: F401

    return REGISTRY


def _subtree(name, params, children, ctx):
    raise RuntimeError("Subtree references are expanded by live_bt.mission.tree_spec before building")


SUBTREE = "Subtree"
register(SUBTREE, "reference", "Insert the named subtree (from the tree file's `subtrees`, or an included tree "
         "file) here; each use builds its own copy.", {"tree": Param("str", doc="name of the subtree")})(_subtree)

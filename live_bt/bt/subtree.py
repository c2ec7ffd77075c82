"""The Subtree reference: a node type that stands for a named subtree and is expanded before building."""

from __future__ import annotations

from typing import Any

from ..fields import Param
from .node_spec import register

SUBTREE = "Subtree"


@register(SUBTREE, "reference")
class Subtree:
    """Insert the named subtree (from the tree file's `subtrees`, or an included tree file) here; each use builds
    its own copy."""

    PARAMS = {"tree": Param("str", doc="name of the subtree")}

    def __init__(self, name: str, ctx: Any, tree: str):
        raise RuntimeError("Subtree references are expanded by live_bt.mission.tree_spec before building")

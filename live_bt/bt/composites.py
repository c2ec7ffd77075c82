"""py_trees' own composites, registered for mission YAML: sequence, selector, parallel."""

from __future__ import annotations

from typing import Any

import py_trees

from ..fields import Param
from .node_spec import register

Children = list[py_trees.behaviour.Behaviour]


@register("Sequence", "composite")
class Sequence(py_trees.composites.Sequence):
    """Ticks children in order; fails at the first failure, succeeds when all succeed. With memory a running
    child is resumed instead of restarting from the first."""

    PARAMS = {"memory": Param("bool", True, "resume from the running child instead of re-ticking earlier ones")}

    def __init__(self, name: str, ctx: Any, children: Children, memory: bool = True):
        super().__init__(name, memory=memory, children=children)


@register("Selector", "composite")
class Selector(py_trees.composites.Selector):
    """Priority fallback: ticks children in order until one succeeds or runs. Without memory a higher-priority
    child that starts running preempts (halts) a lower one."""

    PARAMS = {"memory": Param("bool", False, "resume from the running child instead of re-checking higher "
                                             "priorities")}

    def __init__(self, name: str, ctx: Any, children: Children, memory: bool = False):
        super().__init__(name, memory=memory, children=children)


@register("Parallel", "composite")
class Parallel(py_trees.composites.Parallel):
    """Ticks every child each tick. Policy success_on_all succeeds when all have succeeded, success_on_one when
    one has; any failure fails it."""

    PARAMS = {"policy": Param("choice", "success_on_all", "when the parallel succeeds",
                              choices=("success_on_all", "success_on_one")),
              "synchronise": Param("bool", True, "success_on_all: do not re-tick children that already succeeded")}

    def __init__(self, name: str, ctx: Any, children: Children, policy: str = "success_on_all",
                 synchronise: bool = True):
        if policy == "success_on_all":
            chosen = py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=synchronise)
        else:
            chosen = py_trees.common.ParallelPolicy.SuccessOnOne()
        super().__init__(name, policy=chosen, children=children)

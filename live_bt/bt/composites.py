"""py_trees' own composites, registered for mission YAML: sequence, selector, parallel."""

from __future__ import annotations

import py_trees

from ..mission.fields import Param
from .registry import register


@register("Sequence", "composite", "Ticks children in order; fails at the first failure, succeeds when all "
          "succeed. With memory a running child is resumed instead of restarting from the first.",
          {"memory": Param("bool", True, "resume from the running child instead of re-ticking earlier ones")},
          children="many")
def _sequence(name, params, children, ctx):
    return py_trees.composites.Sequence(name, memory=params["memory"], children=children)


@register("Selector", "composite", "Priority fallback: ticks children in order until one succeeds or runs. "
          "Without memory a higher-priority child that starts running preempts (halts) a lower one.",
          {"memory": Param("bool", False, "resume from the running child instead of re-checking higher priorities")},
          children="many")
def _selector(name, params, children, ctx):
    return py_trees.composites.Selector(name, memory=params["memory"], children=children)


@register("Parallel", "composite", "Ticks every child each tick. Policy success_on_all succeeds when all have "
          "succeeded, success_on_one when one has; any failure fails it.",
          {"policy": Param("choice", "success_on_all", "when the parallel succeeds",
                           choices=("success_on_all", "success_on_one")),
           "synchronise": Param("bool", True, "success_on_all: do not re-tick children that already succeeded")},
          children="many")
def _parallel(name, params, children, ctx):
    if params["policy"] == "success_on_all":
        policy = py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=params["synchronise"])
    else:
        policy = py_trees.common.ParallelPolicy.SuccessOnOne()
    return py_trees.composites.Parallel(name, policy=policy, children=children)

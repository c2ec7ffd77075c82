"""Global planning for the team: Lidar CPP, Heuristic Visual CPP, replanning, the oracle and a baseline.

Entry points: ``plan_coverage``, ``replan_coverage``, ``oracle_plan``, ``baseline_plan``; the team is a
list of ``RobotSpec`` and every planner returns a ``TeamPlan`` of per-robot ``RobotPlan``s.
"""

from .baseline import baseline_plan
from .oracle import oracle_plan
from .planner import SETTINGS, PlannerOptions, plan_coverage, replan_coverage
from .routing import RoutingOptions
from .team import RobotPlan, RobotSpec, TeamPlan

__all__ = ["SETTINGS", "PlannerOptions", "RobotPlan", "RobotSpec", "RoutingOptions", "TeamPlan",
           "baseline_plan", "oracle_plan", "plan_coverage", "replan_coverage"]

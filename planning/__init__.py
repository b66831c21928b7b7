"""Planners for the shortest path under an outage limit, and the exact path checker.

``planning`` imports only ``scenarios.model``/``scenarios.errors``; it knows nothing of
``flightsim`` or ``telemetry``.
"""

from planning.api import PLANNERS, PlanOptions, plan
from planning.checker import PathCheck, check_path
from planning.records import Plan

__all__ = ["PLANNERS", "Plan", "PlanOptions", "PathCheck", "check_path", "plan"]

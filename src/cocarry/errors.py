"""Exceptions cocarry raises on bad input; each message names what was wrong."""

from __future__ import annotations


class CocarryError(Exception):
    """Base of every error cocarry raises on purpose."""


class ParameterError(CocarryError, ValueError):
    """A parameter is out of range or of the wrong kind."""


class InvalidInputError(CocarryError, ValueError):
    """An input (a vector, a map, a perception) is malformed or not finite."""


class PlanningError(CocarryError):
    """The global planner cannot produce a route."""


class GoalBlockedError(PlanningError):
    """The goal lies inside an obstacle, or too close to one for the pair to stand there."""


class StartBlockedError(PlanningError):
    """The start lies inside an obstacle, with no free cell near it."""


class UnreachableGoalError(PlanningError):
    """No collision-free route joins the start and the goal."""

"""Obstacle map, occupancy grid, global planner and routes."""

from cocarry.planning.grid import OccupancyGrid, rasterise
from cocarry.planning.obstacles import ObstacleMap, box, disc
from cocarry.planning.route import Route
from cocarry.planning.search import CostField, GridPlanner

__all__ = [
    "CostField",
    "GridPlanner",
    "ObstacleMap",
    "OccupancyGrid",
    "Route",
    "box",
    "disc",
    "rasterise",
]

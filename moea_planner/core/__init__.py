"""The ROS-free planning core: world model, objectives, repository, operators, MOEA.

Pure Python + NumPy/SciPy/Shapely; never imports rclpy (a test proves it).
"""
from .algorithm import Planner, plan
from .config import OPERATOR_NAMES, PlannerConfig
from .errors import (ConfigError, EndpointError, EndpointInvalidError, EndpointOccupiedError,
                     EndpointOutsideError, GoalOccupiedError, GoalOutsideError, InvalidMapError,
                     NoValidPathError, PlannerError, StartOccupiedError, StartOutsideError)
from .objectives import evaluate_path, path_length, path_safety, path_smoothness
from .pareto import best_compromise, nondominated_mask
from .preprocessing import Preparation, prepare_world
from .result import OBJECTIVE_NAMES, PlanResult, Progress
from .seeding import safest_path, shortest_path
from .termination import AnyOf, Cancellation, MaxGenerations, MaxTime, Termination
from .world import MapWarning, World

__all__ = [
    "plan", "Planner", "prepare_world", "Preparation", "Termination", "MaxGenerations", "MaxTime", "Cancellation", "AnyOf",
    "PlannerConfig", "OPERATOR_NAMES", "World", "MapWarning", "PlanResult", "Progress",
    "OBJECTIVE_NAMES", "evaluate_path", "path_length", "path_safety", "path_smoothness",
    "best_compromise", "nondominated_mask", "shortest_path", "safest_path",
    "PlannerError", "InvalidMapError", "ConfigError", "EndpointError", "EndpointInvalidError",
    "EndpointOutsideError", "EndpointOccupiedError", "StartOutsideError", "GoalOutsideError",
    "StartOccupiedError", "GoalOccupiedError", "NoValidPathError",
]

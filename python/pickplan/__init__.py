"""pickplan: plans robot picks from CAD models.

The C++ library's meshes, robots, collision checks, hands and grasp evaluation as Python objects and functions
(numpy arrays in and out). Bad input raises ``pickplan.InputError`` (a ``ValueError``) with
the library's message; a budget that ends before a result raises ``pickplan.BudgetExceeded``
(a ``TimeoutError``). See docs/python.md.
"""
from ._pickplan import (  # noqa: F401
    BudgetExceeded,
    CollisionChecker,
    GraspDatabase,
    GraspObject,
    GraspSimulator,
    Hand,
    InputError,
    Mesh,
    RayCaster,
    Robot,
    evaluate_grasp,
    hand_names,
    load_mesh,
    mesh_info,
    pick,
    motion_planner_names,
    plan_motion,
    plan_grasps,
    planner_names,
    repair_mesh,
    sample_surface,
)

__all__ = [
    "BudgetExceeded",
    "CollisionChecker",
    "GraspDatabase",
    "GraspObject",
    "GraspSimulator",
    "Hand",
    "InputError",
    "Mesh",
    "RayCaster",
    "Robot",
    "evaluate_grasp",
    "hand_names",
    "load_mesh",
    "mesh_info",
    "pick",
    "motion_planner_names",
    "plan_motion",
    "plan_grasps",
    "planner_names",
    "repair_mesh",
    "sample_surface",
]

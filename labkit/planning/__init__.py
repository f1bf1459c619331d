"""labkit.planning: the scene, the manipulation abstraction R, the product with the DFA, plans.

Paper §3.1–3.2: scene → :func:`load_scene`; a task's formula and DFA (:mod:`.task`);
abstraction graph R (:mod:`.abstraction`); labeling L(v), Π (:mod:`.labeling`);
independent replay validator (:mod:`.validate`); product P = R × A_φ (:mod:`.product`);
Dijkstra / A* (:mod:`.search`); the task plan (:mod:`.plan`, :func:`plan_task`).
Imports ``labkit.ltl`` and ``labkit.errors`` only.
"""
from labkit.planning.abstraction import (ACTIONS, GRASP, HOLD, MOVE, PLACE, Abstraction, Node,
                                         abstraction, initial_node, is_valid, location_graph,
                                         motion_graph, successors)
from labkit.planning.labeling import labeling, letter, letter_function
from labkit.planning.plan import HEURISTICS, METHODS, Plan, PlanResult, Step, narrate, plan_task
from labkit.planning.product import COSTS, Product, explicit_product, explicit_search
from labkit.planning.scene import (INTER, Location, Scene, SceneObject, load_scene, make_scene,
                                   parse_scene)
from labkit.planning.search import SearchResult, best_first
from labkit.planning.task import Task, capacity_groups, task_of
from labkit.planning.validate import is_physical, replay

__all__ = [
    "ACTIONS", "COSTS", "GRASP", "HEURISTICS", "HOLD", "INTER", "METHODS", "MOVE", "PLACE", "Abstraction",
    "Location", "Node", "Plan", "PlanResult", "Product", "Scene", "SceneObject", "SearchResult", "Step",
    "Task", "abstraction", "best_first", "capacity_groups", "explicit_product", "explicit_search", "initial_node",
    "is_physical", "is_valid", "labeling", "letter", "letter_function", "load_scene", "location_graph",
    "make_scene", "motion_graph", "narrate", "parse_scene", "plan_task", "replay", "successors", "task_of",
]

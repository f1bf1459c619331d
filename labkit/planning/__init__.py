"""labkit.planning: the scene, the manipulation abstraction R, the product with the DFA, plans.

Paper §3.1–3.2: scene → :func:`load_scene`; abstraction graph R (:mod:`.abstraction`);
labeling L(v), Π (:mod:`.labeling`); product P = R × A_φ (:mod:`.product`); search
(:mod:`.search`); the task plan (:mod:`.plan`). Imports ``labkit.ltl`` only.
"""
from labkit.planning.scene import INTER, Location, Scene, SceneObject, load_scene, parse_scene

__all__ = ["INTER", "Location", "Scene", "SceneObject", "load_scene", "parse_scene"]

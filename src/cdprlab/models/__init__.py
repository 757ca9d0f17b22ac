"""Robot models: what the closed loop needs to know about a robot's degrees of freedom.

A model names n (degrees of freedom), the pose and twist layouts, the plant state size and
the compiled steps for the plant (derivative, cable tensions, divergence check, post-step
hook), the pose error and the controller's nominal model. :mod:`cdprlab.models.planar` is the
planar 3-DOF model of the paper; :mod:`cdprlab.models.spatial` holds the spatial 6-DOF kernels;
docs/extending.md describes the protocol.
"""

from typing import Any

from cdprlab.registry import LazyRegistry

#: model name -> model (imported when first looked up: a planar run does not import the spatial kernels)
MODELS = LazyRegistry({"planar": "cdprlab.models.planar:PLANAR", "spatial": "cdprlab.models.spatial_model:SPATIAL"})
_CLASSES = {"PlanarModel": "cdprlab.models.planar", "SpatialModel": "cdprlab.models.spatial_model"}


def model_for(robot) -> Any:
    """The model of a robot: ``robot.model`` names it, else its ``kind`` ("spatial" for a SpatialRobot),
    else the planar model."""
    return MODELS[getattr(robot, "model", getattr(robot, "kind", "planar"))]


def __getattr__(name: str) -> Any:
    """PLANAR, SPATIAL and their classes, imported on use."""
    if name in _CLASSES:
        import importlib

        return getattr(importlib.import_module(_CLASSES[name]), name)
    return MODELS.attribute(name)


__all__ = ["MODELS", "PLANAR", "SPATIAL", "PlanarModel", "SpatialModel", "model_for"]

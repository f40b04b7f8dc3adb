"""flexbody.dynamics — large-motion simulation of flexible bodies with motion stiffness.

Light: numpy, scipy, h5py (and matplotlib for plots).  Never imports dolfinx,
petsc4py or gmsh.
"""

from .errors import FlexbodyError, ModelFileError, SceneError
from .model import FlexibleBodyModel, Units, read_model, write_model
from .motion import ConstantRates, FrameState, SpinUp, TabulatedMotion

__all__ = [
    "FlexbodyError",
    "ModelFileError",
    "SceneError",
    "FlexibleBodyModel",
    "Units",
    "read_model",
    "write_model",
    "FrameState",
    "SpinUp",
    "ConstantRates",
    "TabulatedMotion",
]

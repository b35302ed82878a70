"""porl from Python: a Gymnasium environment from any ``.dom`` file, with
porl's fast sampler behind it, the exact model and the discovered
hierarchy beside it.

>>> import porl
>>> env = porl.make("domains/taxi.dom")                # doctest: +SKIP
>>> import gymnasium as gym
>>> env = gym.make("porl/taxi-v0")                    # the bundled domains

See ``docs/python.md``.
"""

from __future__ import annotations

from ._errors import ModelTooLarge, PorlError, PorlWarning  # first: the extension raises them
from . import _porl
from ._env import PorlEnv, make
from ._hierarchy import (
    AbstractState,
    Exit,
    Hierarchy,
    MultiTaskingAction,
    Region,
    Stats,
    Subtask,
    Variable,
    compile,
)
from ._load import load
from ._solve import Solution, solve
from ._vector import VectorEnv
from .envs import bundled_domains, bundled_source, register_envs

__version__: str = _porl.VERSION

register_envs()

__all__ = [
    "AbstractState",
    "Exit",
    "Hierarchy",
    "ModelTooLarge",
    "MultiTaskingAction",
    "PorlEnv",
    "PorlError",
    "PorlWarning",
    "Region",
    "Solution",
    "Stats",
    "Subtask",
    "Variable",
    "VectorEnv",
    "bundled_domains",
    "bundled_source",
    "compile",
    "load",
    "make",
    "register_envs",
    "solve",
]

"""The bundled domains as Gymnasium environments ``porl/NAME-v0``."""

from __future__ import annotations

import gymnasium as gym
from gymnasium.envs import registration

from . import _porl


def bundled_domains() -> list[str]:
    """The names of the domains built into the package (the repository's
    ``domains/*.dom``)."""
    return list(_porl.bundled_names())


def bundled_source(name: str) -> str:
    """The ``.dom`` text of a bundled domain, to read or to edit."""
    return _porl.bundled_text(name)


def register_envs() -> None:
    """Register ``porl/NAME-v0`` for every bundled domain (importing
    ``porl`` does it). Nothing is compiled until an environment is made."""
    # A plugin loader registers inside `namespace("porl")`, which adds the
    # namespace itself; `import porl` registers outside any.
    inside = getattr(registration, "current_namespace", None) == "porl"
    for name in _porl.bundled_names():
        if f"porl/{name}-v0" in gym.registry:
            continue
        gym.register(
            id=f"{name}-v0" if inside else f"porl/{name}-v0",
            entry_point="porl._env:PorlEnv",
            vector_entry_point="porl._vector:VectorEnv",
            kwargs={"domain": name},
        )

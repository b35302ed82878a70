"""Many environments of one domain, stepped together in Rust."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from . import _porl
from ._load import DomainLike, load


class VectorEnv(gym.vector.VectorEnv):
    """``num_envs`` environments of one domain, stepped together in Rust
    over NumPy arrays: a ``gymnasium.vector.VectorEnv``.

    Environment ``i`` is exactly :class:`PorlEnv` reset with seed
    ``seed + i`` and stepped with the same actions (as
    ``gymnasium.vector.SyncVectorEnv`` seeds its environments). Autoreset
    follows Gymnasium's default, ``AutoresetMode.NEXT_STEP``: the step
    after an environment's episode ends resets it, ignoring its action,
    with reward 0 and neither terminated nor truncated. With
    ``autoreset_mode=AutoresetMode.DISABLED`` the caller resets ended
    environments through ``reset(options={"reset_mask": mask})``.

    Observations are ``int64`` arrays: ``(num_envs,)`` state indices, or
    ``(num_envs, variables)`` values with ``observation="values"``.
    """

    def __init__(
        self,
        path: DomainLike | None = None,
        num_envs: int = 1,
        seed: int | None = None,
        *,
        domain: str | None = None,
        set: Mapping[str, float] | None = None,
        max_episode_steps: int | None = None,
        observation: Literal["index", "values"] = "index",
        render_mode: str | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
    ) -> None:
        if observation not in ("index", "values"):
            raise ValueError(f"observation is 'index' or 'values', not {observation!r}")
        if render_mode not in (None, "ansi"):
            raise ValueError(f"render_mode is None or 'ansi', not {render_mode!r}")
        mode = AutoresetMode(autoreset_mode)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED):
            raise ValueError("autoreset_mode is NEXT_STEP or DISABLED")
        if max_episode_steps is not None and max_episode_steps < 1:
            raise ValueError("max_episode_steps is at least 1")
        self.domain: _porl.Domain = load(path, domain=domain, set=set, stacklevel=4)
        self.num_envs = int(num_envs)
        self.metadata = {"autoreset_mode": mode, "render_modes": ["ansi"]}
        self.render_mode = render_mode
        self.observation_mode = observation
        self._batch = self.domain.batch(
            self.num_envs, max_episode_steps, observation == "values", mode == AutoresetMode.NEXT_STEP
        )
        self._seed = seed
        self._seeded = False
        self.action_names: tuple[str, ...] = tuple(self.domain.action_names)
        self.variable_names: tuple[str, ...] = tuple(self.domain.variable_names)
        self.single_action_space = spaces.Discrete(self.domain.num_actions)
        if observation == "values":
            self.single_observation_space = spaces.MultiDiscrete(
                np.array(self.domain.radix, dtype=np.int64), dtype=np.int64
            )
        else:
            n = self.domain.num_states
            if n >= 2**63:
                raise ValueError(f"{n} states do not fit a Discrete space: use observation='values'")
            self.single_observation_space = spaces.Discrete(n)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the environments: ``seed`` an int (environment ``i`` gets
        ``seed + i``), a list of one seed (or ``None``) per environment, or
        ``None`` to go on with each stream (the first reset uses the
        constructor's ``seed``, or else one from ``np_random``).
        ``options={"reset_mask": mask}`` resets only the environments of a
        boolean mask."""
        super().reset(seed=seed if isinstance(seed, int) else None)
        n = self.num_envs
        if seed is None and not self._seeded:
            seed = self._seed if self._seed is not None else int(self.np_random.integers(2**62))
        if seed is None:
            seeds = None
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = [None if s is None else int(s) for s in seed]
            if len(seeds) != n:
                raise ValueError(f"{len(seeds)} seeds for {n} environments")
        mask = None
        if options is not None and "reset_mask" in options:
            m = options["reset_mask"]
            if not isinstance(m, np.ndarray) or m.dtype != np.bool_ or m.shape != (n,):
                raise TypeError(f"options['reset_mask'] is a boolean array of shape ({n},)")
            mask = m.tolist()
        obs = self._batch.reset(seeds, mask)
        self._seeded = True
        return obs, {}

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every environment: ``(observations, rewards, terminations,
        truncations, infos)``."""
        if not (isinstance(actions, np.ndarray) and actions.dtype == np.int64):
            actions = np.asarray(actions, dtype=np.int64)
        obs, rewards, terminations, truncations = self._batch.step(np.ravel(actions))
        return obs, rewards, terminations, truncations, {}

    def sample_actions(self) -> np.ndarray:
        """Uniformly random actions, each from its environment's porl
        generator (as :meth:`PorlEnv.sample_action`)."""
        return self._batch.sample_actions()

    @property
    def states(self) -> np.ndarray:
        """The current state index of every environment."""
        return self._batch.states

    def render(self) -> tuple[str, ...] | None:
        """With ``render_mode="ansi"``: each environment's state drawn."""
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: use render_mode='ansi'")
            return None
        return tuple(self.domain.draw(int(s)) for s in self._batch.states)

    def __repr__(self) -> str:
        return f"porl.VectorEnv({self.domain.name}, num_envs={self.num_envs})"

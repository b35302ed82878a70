"""A Gymnasium environment over a porl domain."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _porl
from ._load import DomainLike, load

ObsType = Union[int, np.ndarray]

#: The largest ``P`` that is built: state-action pairs of the product.
P_LIMIT = 1_000_000


class PorlEnv(gym.Env[ObsType, int]):
    """A porl domain as a Gymnasium environment, with porl's seeded sampler
    behind it.

    * Actions: ``Discrete(n)``, named as in the domain (:attr:`action_names`).
    * Observations: the state index, ``Discrete(|product|)`` (the
      mixed-radix index of porl, first variable most significant), or with
      ``observation="values"`` the value index of each variable, a
      ``MultiDiscrete`` over :attr:`variable_names`.
    * An episode starts from the domain's ``start`` distribution. A step
      that satisfies a goal, takes a ``terminate`` effect or leaves through
      a door is ``terminated``; after ``max_episode_steps`` steps (the
      domain's ``limit N steps`` by default, else never) it is
      ``truncated``.
    * The generator is porl's (ChaCha8): ``reset(seed=S)`` followed by
      :meth:`sample_action` steps walks the same episodes as
      ``porl simulate --seed S``.
    * :attr:`P` is the exact model as toy_text gives it.
    """

    metadata = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(
        self,
        path: DomainLike | None = None,
        *,
        domain: str | None = None,
        set: Mapping[str, float] | None = None,
        seed: int | None = None,
        max_episode_steps: int | None = None,
        observation: Literal["index", "values"] = "index",
        render_mode: str | None = None,
    ) -> None:
        if observation not in ("index", "values"):
            raise ValueError(f"observation is 'index' or 'values', not {observation!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode is None or 'ansi', not {render_mode!r}")
        if max_episode_steps is not None and max_episode_steps < 1:
            raise ValueError("max_episode_steps is at least 1")
        #: The compiled domain.
        self.domain: _porl.Domain = load(path, domain=domain, set=set, stacklevel=4)
        self.observation_mode = observation
        self.render_mode = render_mode
        self._sim = self.domain.stepper(max_episode_steps, observation == "values")
        self._seed = seed
        self._seeded = False
        self._P: dict[int, dict[int, list[tuple[float, int, float, bool]]]] | None = None
        #: The most state-action pairs (of the product) that :attr:`P` builds.
        self.P_limit = P_LIMIT
        #: The action names, by action index.
        self.action_names: tuple[str, ...] = tuple(self.domain.action_names)
        #: The variable names, in the order of the index (first most significant).
        self.variable_names: tuple[str, ...] = tuple(self.domain.variable_names)
        self.action_space = spaces.Discrete(self.domain.num_actions)
        if observation == "values":
            self.observation_space = spaces.MultiDiscrete(
                np.array(self.domain.radix, dtype=np.int64), dtype=np.int64
            )
        else:
            n = self.domain.num_states
            if n >= 2**63:
                raise ValueError(
                    f"{n} states do not fit a Discrete space: use observation='values'"
                )
            self.observation_space = spaces.Discrete(n)

    # -- Gymnasium --------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        """Start an episode from the start distribution. ``seed`` reseeds
        porl's generator; without one its stream goes on (the first reset
        uses ``make(seed=...)``, or else a seed from Gymnasium's
        ``np_random``)."""
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = self._seed if self._seed is not None else int(self.np_random.integers(2**63))
        if seed is not None:
            self._seeded = True
        return self._sim.reset(seed), {}

    def step(self, action: int) -> tuple[ObsType, float, bool, bool, dict[str, Any]]:
        """One step: ``(observation, reward, terminated, truncated, info)``."""
        return self._sim.step(action)

    def render(self) -> str | None:
        """With ``render_mode="ansi"``: the state drawn on its grids."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() without a render_mode: make the environment with render_mode='ansi'"
            )
            return None
        return self.domain.draw(self._sim.state)

    # -- porl -------------------------------------------------------------

    def sample_action(self) -> int:
        """A uniformly random action from porl's generator, the one the
        steps use (``porl simulate``'s random policy). Unlike
        ``action_space.sample()`` it advances that stream."""
        return self._sim.sample_action()

    @property
    def state(self) -> int:
        """The current state index; settable to any valid state."""
        return self._sim.state

    @state.setter
    def state(self, value: int) -> None:
        self._sim.state = int(value)

    # toy_text's name for the state.
    s = state

    @property
    def max_episode_steps(self) -> int | None:
        """The step at which an episode is truncated (``None``: never)."""
        return self._sim.max_episode_steps

    @property
    def time_limit(self) -> int | None:
        """The domain's ``limit N steps``."""
        return self.domain.time_limit

    def decode(self, state: int | None = None) -> dict[str, int | str]:
        """The values of ``state`` (the current one by default), by variable
        name: integers for range variables, labels otherwise."""
        return self.domain.named(self.state if state is None else int(state))

    def encode(self, values: Mapping[str, Any]) -> int:
        """The index of the state with these values (see :meth:`decode`)."""
        return self.domain.state_of(dict(values))

    @property
    def P(self) -> dict[int, dict[int, list[tuple[float, int, float, bool]]]]:
        """The exact model as toy_text gives it: ``P[s][a]`` is a list of
        ``(p, s', r, terminated)`` for every valid state index ``s``.

        Built on first use, from porl's exact outcomes (the flat export's
        model): a goal state is absorbing, ``[(1.0, s, 0.0, True)]``; an
        outcome that ends the episode in a state names that state; one that
        leaves through a door names ``s`` itself, where the environment
        stays. Refused with :class:`ModelTooLarge` when the product of the
        variables times the actions is above :attr:`P_limit`.
        """
        if self._P is None:
            self._P = self.domain.transitions(self.P_limit)
        return self._P

    def __repr__(self) -> str:
        return f"<PorlEnv {self.domain.name} ({self.domain.file})>"


def make(
    path: DomainLike,
    *,
    set: Mapping[str, float] | None = None,
    seed: int | None = None,
    max_episode_steps: int | None = None,
    observation: Literal["index", "values"] = "index",
    render_mode: str | None = None,
) -> PorlEnv:
    """A Gymnasium environment from the ``.dom`` file at ``path``.

    Args:
        path: the domain file (or an environment porl made, to share its
            compiled domain).
        set: constants to override, as ``porl check --set``: ``{"slip": 0}``.
        seed: the seed of the first :meth:`~PorlEnv.reset` without one.
        max_episode_steps: truncate episodes after this many steps; by
            default the domain's ``limit N steps``, else never.
        observation: ``"index"`` for the state index (``Discrete``),
            ``"values"`` for the value of each variable (``MultiDiscrete``).
        render_mode: ``None`` or ``"ansi"``.

    Raises:
        PorlError: the file has errors; the exception carries the
            ``porl::`` code and the rendered diagnostic.
    """
    return PorlEnv(
        path,
        set=set,
        seed=seed,
        max_episode_steps=max_episode_steps,
        observation=observation,
        render_mode=render_mode,
    )

"""Solving a domain: values and a policy, by state index or named values."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal, Optional, Union

import numpy as np

from . import _porl
from ._load import DomainLike, load

#: A state: its index, or a mapping from every variable name to its value
#: (a label, an integer of a range variable, or ``(x, y)`` of a cell).
StateLike = Union[int, Mapping[str, Any]]


class Solution:
    """Values and a greedy policy of a solved domain.

    ``method`` is ``"hierarchical"`` (the policy of the discovered
    hierarchy, whose value ``porl solve`` reports as the hierarchical
    value) or ``"flat"`` (the optimum by value iteration over every
    state). States are given by index or by named values::

        sol.value(42)
        sol.action({"taxi_row": 0, "taxi_col": 0, "passenger": "Y", "destination": "G"})
    """

    def __init__(self, domain: _porl.Domain, solved: _porl.Solution) -> None:
        self.domain = domain
        self._solved = solved
        #: ``"hierarchical"`` or ``"flat"``.
        self.method: str = solved.method
        #: Where the hierarchy was asked for but does not pay, why porl
        #: used the flat representation instead ("no useful hierarchy: N
        #: factors, falling back to flat (...)"); else ``None``.
        self.fallback: Optional[str] = solved.fallback
        #: Sweeps of value iteration, in all.
        self.sweeps: int = solved.sweeps
        #: The largest final Bellman residual.
        self.residual: float = solved.residual
        self.action_names: tuple[str, ...] = tuple(domain.action_names)

    def index(self, state: StateLike) -> int:
        """The state index of ``state``."""
        if isinstance(state, Mapping):
            return self.domain.state_of(dict(state))
        return int(state)

    def value(self, state: StateLike) -> float:
        """The expected return from ``state``: 0 at a goal, ``-inf`` where
        the policy cannot reach one for sure."""
        return self._solved.value(self.index(state))

    def action(self, state: StateLike) -> int | None:
        """The greedy action at ``state`` (``None`` at a goal). For the
        hierarchy: the first primitive step of the multi-tasking action it
        chooses there."""
        return self._solved.action(self.index(state))

    def action_name(self, state: StateLike) -> str | None:
        """:meth:`action` by name."""
        a = self.action(state)
        return None if a is None else self.action_names[a]

    def values(self, states: Any = None) -> np.ndarray:
        """The value of each state index of ``states`` (by default every
        valid state, ascending); NaN for an invalid index."""
        if states is None:
            states = self.domain.valid_states(_porl.DEFAULT_STATE_LIMIT)
        return self._solved.values(np.asarray(states, dtype=np.uint64))

    def actions(self, states: Any = None) -> np.ndarray:
        """The greedy action of each state index (-1 where there is none)."""
        if states is None:
            states = self.domain.valid_states(_porl.DEFAULT_STATE_LIMIT)
        return self._solved.actions(np.asarray(states, dtype=np.uint64))

    @property
    def start_value(self) -> float:
        """The mean value over the start distribution, as ``porl solve``
        prints it."""
        return self._solved.start_value()

    def __repr__(self) -> str:
        return f"<porl.Solution {self.domain.name} ({self.method}, {self.sweeps} sweeps)>"


def solve(
    path: DomainLike,
    *,
    set: Mapping[str, float] | None = None,
    method: Literal["hierarchical", "flat"] = "hierarchical",
    tolerance: float | None = None,
    max_sweeps: int | None = None,
    max_states: int | None = None,
    max_memory: int | str | None = None,
) -> Solution:
    """Solve the domain at ``path`` as ``porl solve`` does.

    Args:
        path: a ``.dom`` file, or an environment porl made.
        set: constants to override.
        method: ``"hierarchical"`` (the decomposition's policy) or
            ``"flat"`` (value iteration over every state; refused where the
            flat model does not fit).
        tolerance, max_sweeps: value iteration's stopping rule (porl's
            defaults otherwise).
        max_states, max_memory: the limits of the run, as ``--max-states``
            and ``--max-memory`` (bytes or ``"512M"``); by default porl's
            state limit and three quarters of the machine's memory.

    Raises:
        PorlError: the file has errors, the model is too large
            (``porl::state_limit``), or value iteration did not converge
            (``porl::not_converged``).
    """
    d = load(path, set=set, max_states=max_states, max_memory=max_memory)
    return Solution(d, d.solve(method, tolerance, max_sweeps))

"""The task hierarchy porl discovers, as Python objects of the JSON schema
``porl compile --format json`` writes."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, Literal

from ._load import DomainLike, load


@dataclass(frozen=True)
class Exit:
    """An exit ``(v, a, C)``: taking ``action`` where the variable is
    ``value`` may change the variables of ``changed`` (``"ALL"``: ends the
    episode)."""

    value: str
    action: str
    changed: str


@dataclass(frozen=True)
class Region:
    """A region of a variable's values (strongly connected under the
    actions that are not exits) and its number of exits."""

    values: list[str]
    exits: int


@dataclass(frozen=True)
class Variable:
    """One variable's projection: its exits and regions."""

    name: str
    exits: list[Exit]
    regions: list[Region]


@dataclass(frozen=True)
class MultiTaskingAction:
    """Drive every variable to its target (in order), then take ``action``."""

    targets: list[str]
    action: str
    changed: list[str]


@dataclass(frozen=True)
class AbstractState:
    """A tuple of regions (one index per variable) and its actions."""

    regions: list[int]
    multi_tasking_actions: list[MultiTaskingAction]


@dataclass(frozen=True)
class Subtask:
    """Drive ``variable`` to ``target`` inside region ``region``;
    ``entries`` = region size × actions."""

    variable: str
    region: int
    target: str
    entries: int


@dataclass(frozen=True)
class Stats:
    """Table sizes, as in the paper's Table 1."""

    flat_entries: int
    abstract_states: int
    root_entries: int
    mtas_per_state: float
    subtask_entries: int
    total_entries: int
    root_percent: float
    total_percent: float


@dataclass(frozen=True)
class Hierarchy:
    """The partial-order task hierarchy of a domain.

    ``json`` is the document ``porl compile --format json`` writes, parsed
    (``json_text`` as written);
    ``dot`` is the Graphviz drawing of ``porl compile --format dot`` and
    ``text`` the report of ``porl compile``.
    """

    domain: str
    discovery: dict[str, Any]
    variables: list[Variable]
    abstract_states: list[AbstractState]
    subtasks: list[Subtask]
    stats: Stats
    json: dict[str, Any] = field(repr=False)
    json_text: str = field(repr=False)
    dot: str = field(repr=False)
    text: str = field(repr=False)

    @classmethod
    def from_json(cls, json_text: str, dot: str = "", text: str = "") -> Hierarchy:
        """The objects of a ``porl compile --format json`` document."""
        doc = json.loads(json_text)
        return cls(
            domain=doc["domain"],
            discovery=dict(doc["discovery"]),
            variables=[
                Variable(
                    name=v["name"],
                    exits=[Exit(**e) for e in v["exits"]],
                    regions=[Region(**r) for r in v["regions"]],
                )
                for v in doc["variables"]
            ],
            abstract_states=[
                AbstractState(
                    regions=list(a["regions"]),
                    multi_tasking_actions=[
                        MultiTaskingAction(**m) for m in a["multi_tasking_actions"]
                    ],
                )
                for a in doc["abstract_states"]
            ],
            subtasks=[Subtask(**s) for s in doc["subtasks"]],
            stats=Stats(**{f.name: doc["stats"][f.name] for f in fields(Stats)}),
            json=doc,
            json_text=json_text,
            dot=dot,
            text=text,
        )

    def to_json(self) -> str:
        """The JSON text, as ``porl compile --format json`` writes it."""
        return self.json_text


def compile(
    path: DomainLike,
    *,
    set: Mapping[str, float] | None = None,
    discovery: Literal["auto", "structure", "exact", "sample"] = "auto",
    explore_steps: int | None = None,
    seed: int = 0,
    max_states: int | None = None,
    max_memory: int | str | None = None,
) -> Hierarchy:
    """Discover the task hierarchy of the domain at ``path``, as
    ``porl compile`` does.

    Args:
        path: a ``.dom`` file, or an environment porl made.
        set: constants to override (``{"slip": 0}``).
        discovery: ``"auto"`` (from the rules), ``"structure"`` (the same),
            ``"exact"`` (every state-action pair) or ``"sample"`` (random
            exploration of ``explore_steps`` steps from ``seed``).
        max_states, max_memory: the limits of the run, as ``--max-states``
            and ``--max-memory`` (bytes or ``"512M"``); by default porl's
            state limit and three quarters of the machine's memory.

    Raises:
        PorlError: the file has errors, or the discovery cannot finish.
    """
    d = load(path, set=set, max_states=max_states, max_memory=max_memory)
    text_json, dot, text = d.hierarchy(discovery, explore_steps, seed)
    return Hierarchy.from_json(text_json, dot=dot, text=text)

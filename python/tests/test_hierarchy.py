"""`porl.compile` is `porl compile --format json` as objects; `porl.solve`
gives `porl solve`'s values, by index or by named values."""

from __future__ import annotations

import re

import numpy as np
import pytest

import porl
from conftest import DOMAINS, SMALL


@pytest.mark.parametrize("name", SMALL + ["breakfast"])
def test_compile_is_porl_compile_json(name, porl_cli):
    h = porl.compile(DOMAINS / f"{name}.dom")
    assert h.to_json() == porl_cli("compile", DOMAINS / f"{name}.dom", "--format", "json").stdout
    assert h.dot == porl_cli("compile", DOMAINS / f"{name}.dom", "--format", "dot").stdout
    assert h.domain == h.json["domain"]
    assert [v.name for v in h.variables] == [v["name"] for v in h.json["variables"]]
    assert h.stats.abstract_states == len(h.abstract_states)
    assert h.stats.total_entries == h.json["stats"]["total_entries"]


def test_the_hierarchy_of_taxi_reads_as_objects():
    h = porl.compile(DOMAINS / "taxi.dom")
    assert isinstance(h, porl.Hierarchy)
    passenger = next(v for v in h.variables if v.name == "passenger")
    assert all(isinstance(e, porl.Exit) for e in passenger.exits)
    assert all(isinstance(r, porl.Region) for r in passenger.regions)
    mta = h.abstract_states[0].multi_tasking_actions[0]
    assert isinstance(mta, porl.MultiTaskingAction)
    assert len(mta.targets) == len(h.variables)
    assert h.discovery["method"] == "structure"
    assert h.stats.flat_entries == 3000


def test_discovery_paths_agree_on_the_structure():
    exact = porl.compile(DOMAINS / "maze_a.dom", discovery="exact")
    rules = porl.compile(DOMAINS / "maze_a.dom")
    assert exact.stats == rules.stats
    assert exact.discovery["method"] == "exact"
    sampled = porl.compile(DOMAINS / "maze_a.dom", discovery="sample", explore_steps=200_000, seed=1)
    assert sampled.discovery == {"method": "sampled", "steps": 200_000, "seed": 1}
    with pytest.raises(ValueError):
        porl.compile(DOMAINS / "maze_a.dom", discovery="guess")


def certified(stdout: str, key: str) -> tuple[float, float]:
    """The value `porl solve` prints for `key` and how far from it the value
    may be: its certified half-width plus half a unit of its last decimal."""
    m = re.search(rf"^{key}\s+(-?[0-9]+)(\.[0-9]+)? ± ([0-9.e+-]+)", stdout, re.M)
    assert m, stdout
    decimals = len(m.group(2) or ".") - 1
    return float(m.group(1) + (m.group(2) or "")), float(m.group(3)) + 0.5 * 10.0**-decimals


@pytest.mark.parametrize("name", ["taxi", "maze_a", "rooms_4", "doorkey"])
def test_solve_gives_porl_solves_values(name, porl_cli):
    out = porl_cli("solve", DOMAINS / f"{name}.dom").stdout
    flat = porl.solve(DOMAINS / f"{name}.dom", method="flat")
    hier = porl.solve(DOMAINS / f"{name}.dom")
    assert flat.method == "flat" and hier.method == "hierarchical"
    for value, key in [(flat.start_value, "flat optimum"), (hier.start_value, "hierarchical value")]:
        shown, within = certified(out, key)
        assert abs(value - shown) <= within, (key, value, shown, within)


def test_values_and_actions_by_index_and_by_name():
    env = porl.make(DOMAINS / "taxi.dom")
    sol = porl.solve(DOMAINS / "taxi.dom", method="flat")
    named = {"taxi_row": 4, "taxi_col": 0, "passenger": "Y", "destination": "B"}
    s = env.encode(named)
    assert sol.value(s) == sol.value(named)
    # The taxi is on the passenger: pick up.
    assert sol.action_name(named) == "pickup" and sol.action(s) == 4
    states = env.domain.valid_states(10**6)
    v = sol.values()
    assert v.shape == states.shape and np.isfinite(v).all()
    assert sol.values([s]).tolist() == [sol.value(s)]
    assert sol.actions([s]).tolist() == [4]
    # Following the greedy policy earns the value in a deterministic domain.
    env.reset(seed=0)
    env.state = s
    total, done = 0.0, False
    while not done:
        _, r, done, _, _ = env.step(sol.action(env.state))
        total += r
    assert total == pytest.approx(sol.value(s))


def test_the_hierarchical_policy_acts_where_it_has_values():
    sol = porl.solve(DOMAINS / "breakfast.dom", set={"slip": 0})
    env = porl.make(DOMAINS / "breakfast.dom", set={"slip": 0})
    s, _ = env.reset(seed=3)
    assert np.isfinite(sol.value(s))
    total, done = 0.0, False
    while not done:
        a = sol.action(env.state)
        assert a is not None
        _, r, done, _, _ = env.step(a)
        total += r
    assert total == pytest.approx(sol.value(s))


def test_solve_errors_carry_their_codes():
    with pytest.raises(porl.PorlError) as err:
        porl.solve(DOMAINS / "tidy_5.dom", method="flat")
    assert err.value.code in ("porl::state_limit", "porl::memory_budget")
    with pytest.raises(porl.PorlError) as err:
        porl.solve(DOMAINS / "taxi.dom", method="flat", max_sweeps=2)
    assert err.value.code == "porl::not_converged"


def test_the_memory_budget_and_state_limit_reach_the_library():
    # breakfast's flat model needs far more than 1 MiB: refused before any
    # table is built, with the library's diagnostic.
    with pytest.raises(porl.PorlError) as e:
        porl.solve(DOMAINS / "breakfast.dom", method="flat", max_memory="1M")
    assert "porl::memory_budget" in e.value.codes
    with pytest.raises(porl.PorlError) as e:
        porl.solve(DOMAINS / "one_room.dom", method="flat", max_states=10)
    assert "porl::state_limit" in e.value.codes
    # The same domain within its limits solves, and says what they were.
    d = porl.load(DOMAINS / "one_room.dom", max_memory=64 << 20, max_states=1000)
    assert (d.max_memory, d.max_states) == (64 << 20, 1000)
    assert porl.solve(d, method="flat").start_value < 0
    with pytest.raises(ValueError):
        porl.load(DOMAINS / "one_room.dom", max_memory="lots")


def test_a_hierarchy_that_does_not_pay_falls_back_to_flat(porl_cli):
    out = porl_cli("solve", DOMAINS / "frozenlake8x8.dom").stdout
    assert "no useful hierarchy: 2 factors, falling back to flat" in out
    sol = porl.solve(DOMAINS / "frozenlake8x8.dom")
    flat = porl.solve(DOMAINS / "frozenlake8x8.dom", method="flat")
    assert sol.method == "flat" and sol.fallback.startswith("no useful hierarchy: 2 factors")
    assert flat.fallback is None
    assert np.isfinite(sol.start_value) and sol.start_value == flat.start_value

"""`env.unwrapped.P` is porl's exact model: the flat export's outcomes, in
toy_text's form, and for Taxi Gymnasium's own table."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import porl
from conftest import DOMAINS, SMALL


@pytest.mark.parametrize("name", SMALL)
def test_P_is_the_flat_export(name, porl_cli, tmp_path):
    env = porl.make(DOMAINS / f"{name}.dom")
    out = tmp_path / f"{name}.json"
    porl_cli("export", DOMAINS / f"{name}.dom", "--format", "json", "-o", out)
    doc = json.loads(out.read_text())
    radix = [len(v["values"]) for v in doc["variables"]]
    assert radix == env.domain.radix
    assert doc["actions"] == list(env.action_names)
    # Export state k is the valid state whose values are doc["states"][k].
    index = [int(np.ravel_multi_index(v, radix)) for v in doc["states"]]
    P = env.unwrapped.P
    assert sorted(P) == index
    assert all(len(P[s]) == len(doc["actions"]) for s in P)
    for t in doc["transitions"]:
        s = index[t["state"]]
        expected = [
            # `next` is null only through a door, where the environment stays.
            (o["p"], s if o["next"] is None else index[o["next"]], o["reward"], o["terminal"])
            for o in t["outcomes"]
        ]
        assert P[s][t["action"]] == expected, (name, s, t["action"])


def test_goal_states_are_absorbing_and_terminal_outcomes_name_their_state():
    env = porl.make(DOMAINS / "frozenlake8x8.dom")
    P = env.unwrapped.P
    goal = env.encode({"agent_row": 7, "agent_col": 7})
    assert all(P[goal][a] == [(1.0, goal, 0.0, True)] for a in range(4))
    # Stepping east into the goal from (7, 6): a third of the time.
    before = env.encode({"agent_row": 7, "agent_col": 6})
    into = [o for o in P[before][2] if o[1] == goal]
    assert len(into) == 1 and into[0][2] == 1.0 and into[0][3] is True
    assert sum(o[0] for o in P[before][2]) == pytest.approx(1.0)


def test_P_of_taxi_is_gymnasiums_taxi_v4():
    ours = porl.make(DOMAINS / "taxi.dom").unwrapped.P
    theirs = gym.make("Taxi-v4").unwrapped.P
    assert sorted(ours) == sorted(theirs) == list(range(500))
    for s in range(500):
        for a in range(6):
            assert sorted(ours[s][a]) == sorted(theirs[s][a]), (s, a)


def test_P_is_built_once_and_lazily():
    env = porl.make(DOMAINS / "taxi.dom")
    assert env._P is None
    assert env.P is env.P


def test_P_is_refused_above_its_limit():
    env = porl.make(DOMAINS / "breakfast.dom")
    with pytest.raises(porl.ModelTooLarge) as err:
        env.unwrapped.P
    assert err.value.code == "porl::state_limit"
    assert "P_limit" in str(err.value) and "1,010,000 states × 13 actions" in str(err.value)
    small = porl.make(DOMAINS / "taxi.dom")
    small.P_limit = 2999
    with pytest.raises(porl.ModelTooLarge):
        small.P
    small.P_limit = 3000
    assert len(small.P) == 500


def test_outcomes_of_one_pair_without_the_whole_table():
    env = porl.make(DOMAINS / "breakfast.dom")
    s, _ = env.reset(seed=0)
    rows = env.domain.outcomes(s, 0)
    assert sum(p for p, *_ in rows) == pytest.approx(1.0)
    assert all(isinstance(n, int) for _, n, _, _ in rows)

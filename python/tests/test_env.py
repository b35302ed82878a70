"""The single environment: Gymnasium's checker on every bundled domain,
spaces, names, seeding, episodes, rendering and errors."""

from __future__ import annotations

import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import porl
from conftest import BUNDLED, DOMAINS, FIXTURES, REPO


def quiet_make(*args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", porl.PorlWarning)
        return gym.make(*args, **kwargs)


def test_every_domain_is_bundled_and_registered():
    assert porl.bundled_domains() == BUNDLED
    for name in BUNDLED:
        assert f"porl/{name}-v0" in gym.registry
        assert porl.bundled_source(name) == (DOMAINS / f"{name}.dom").read_text()


@pytest.mark.parametrize("observation", ["index", "values"])
@pytest.mark.parametrize("name", BUNDLED)
def test_check_env_passes_for_every_bundled_domain(name, observation):
    env = quiet_make(f"porl/{name}-v0", observation=observation)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
        # Through the wrappers gymnasium.make adds, too.
        env.reset(seed=0)
        for _ in range(5):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset()
    complaints = [str(w.message) for w in caught if not issubclass(w.category, porl.PorlWarning)]
    assert complaints == []


def test_make_taxi_from_a_path():
    env = porl.make(DOMAINS / "taxi.dom")
    assert isinstance(env, gym.Env)
    assert env.action_names == ("south", "north", "east", "west", "pickup", "dropoff")
    assert env.variable_names == ("taxi_row", "taxi_col", "passenger", "destination")
    assert env.action_space == gym.spaces.Discrete(6)
    assert env.observation_space == gym.spaces.Discrete(500)
    assert env.max_episode_steps == env.time_limit == 200


def test_values_observation_is_the_decoded_index():
    index = porl.make(DOMAINS / "taxi.dom")
    values = porl.make(DOMAINS / "taxi.dom", observation="values")
    assert values.observation_space == gym.spaces.MultiDiscrete([5, 5, 5, 4])
    s, _ = index.reset(seed=7)
    v, _ = values.reset(seed=7)
    radix = np.array([5, 5, 5, 4])
    for _ in range(300):
        assert v.dtype == np.int64
        assert int(np.ravel_multi_index(v, radix)) == s
        a = index.sample_action()
        assert values.sample_action() == a
        s, r1, te1, tr1, _ = index.step(a)
        v, r2, te2, tr2, _ = values.step(a)
        assert (r1, te1, tr1) == (r2, te2, tr2)
        if te1 or tr1:
            s, _ = index.reset()
            v, _ = values.reset()


def test_decode_and_encode_name_the_values():
    env = porl.make(DOMAINS / "taxi.dom")
    # Gymnasium's Taxi index: ((row * 5 + col) * 5 + passenger) * 4 + destination.
    s = ((2 * 5 + 3) * 5 + 4) * 4 + 1
    assert env.decode(s) == {"taxi_row": 2, "taxi_col": 3, "passenger": "in_taxi", "destination": "G"}
    assert env.encode(env.decode(s)) == s
    with pytest.raises(ValueError, match="not a value of `passenger`"):
        env.encode({"taxi_row": 2, "taxi_col": 3, "passenger": "X", "destination": "G"})
    with pytest.raises(KeyError, match="destination"):
        env.encode({"taxi_row": 2, "taxi_col": 3, "passenger": "R"})


def test_seeds_repeat_and_differ():
    env = porl.make(DOMAINS / "breakfast.dom")

    def episode(seed):
        out = [env.reset(seed=seed)[0]]
        for _ in range(50):
            out.append(env.step(env.sample_action())[:4])
        return out

    assert episode(3) == episode(3)
    assert episode(3) != episode(4)
    # make(seed=...) seeds the first reset.
    a = porl.make(DOMAINS / "breakfast.dom", seed=11)
    b = porl.make(DOMAINS / "breakfast.dom")
    assert a.reset()[0] == b.reset(seed=11)[0]


def test_truncation_is_not_termination():
    env = porl.make(DOMAINS / "rooms_8.dom", max_episode_steps=3)
    env.reset(seed=1)
    ends = []
    for _ in range(2000):
        _, _, terminated, truncated, _ = env.step(env.sample_action())
        assert not (terminated and truncated)
        if terminated or truncated:
            ends.append((terminated, truncated, env.unwrapped._sim.steps))
            env.reset()
    assert {e[2] for e in ends if e[1]} == {3}
    assert any(e[0] for e in ends) and any(e[1] for e in ends)


def test_a_terminated_episode_is_absorbing():
    env = porl.make(DOMAINS / "one_room.dom", set={"slip": 0})
    env.reset(seed=0)
    while True:
        obs, _, terminated, _, _ = env.step(env.sample_action())
        if terminated:
            break
    assert env.step(0) == (obs, 0.0, True, False, {})


def test_the_time_limit_of_the_domain_truncates():
    env = porl.make(DOMAINS / "frozenlake8x8.dom")
    assert env.max_episode_steps == 200
    longer = porl.make(DOMAINS / "frozenlake8x8.dom", max_episode_steps=1000)
    assert longer.max_episode_steps == 1000
    none = porl.make(DOMAINS / "maze_a.dom")
    assert none.max_episode_steps is None


def test_render_ansi_draws_the_grid_and_the_objects():
    env = porl.make(DOMAINS / "taxi.dom", render_mode="ansi")
    env.reset(seed=0)
    env.state = env.encode({"taxi_row": 0, "taxi_col": 1, "passenger": "Y", "destination": "B"})
    assert env.render() == (
        "+-+-+-+-+-+\n"
        "|R T|. . G|\n"
        "+ + + + + +\n"
        "|. .|. . .|\n"
        "+ + + + + +\n"
        "|. . . . .|\n"
        "+ + + + + +\n"
        "|.|. .|. .|\n"
        "+ + + + + +\n"
        "|Y|. .|B .|\n"
        "+-+-+-+-+-+\n"
        "T taxi at (1,4)\n"
        "passenger = Y, destination = B\n"
    )
    lake = porl.make(DOMAINS / "frozenlake8x8.dom", render_mode="ansi")
    lake.reset(seed=0)
    picture = lake.render()
    assert picture.splitlines()[1] == "|A . . . . . . .|"
    assert "h holes" in picture and "A agent at S" in picture
    assert porl.make(DOMAINS / "taxi.dom").render() is None


def test_state_can_be_set_to_valid_states_only():
    env = porl.make(DOMAINS / "maze_e.dom")
    env.reset(seed=0)
    valid = env.domain.valid_states(10**6)
    invalid = sorted(set(range(env.domain.num_states)) - set(valid.tolist()))
    env.state = int(valid[5])
    assert env.state == env.s == valid[5]
    if invalid:
        with pytest.raises(ValueError):
            env.state = invalid[0]
    with pytest.raises(ValueError):
        env.state = env.domain.num_states


def test_bad_actions_and_early_steps_are_refused():
    env = porl.make(DOMAINS / "taxi.dom")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not one of the 6 actions"):
        env.step(6)
    with pytest.raises(OverflowError):
        env.step(-1)
    env.step(np.int64(2))  # NumPy integers are actions too


def test_constants_are_overridden_with_set():
    det = porl.make(DOMAINS / "breakfast.dom", set={"slip": 0})
    det.reset(seed=0)
    for s in det.domain.valid_states(2_000_000)[:50]:
        for a in range(det.action_space.n):
            assert len(det.domain.outcomes(int(s), a)) == 1
    with pytest.raises(porl.PorlError) as err:
        porl.make(DOMAINS / "breakfast.dom", set={"slipp": 0})
    assert err.value.code is not None and err.value.code.startswith("porl::")


@pytest.mark.parametrize(
    "fixture",
    sorted(p.name for p in (FIXTURES / "invalid").glob("*.dom"))[:12],
)
def test_a_bad_file_raises_the_diagnostic_porl_check_draws(fixture, porl_cli, monkeypatch):
    monkeypatch.chdir(REPO)
    path = Path("tests", "fixtures", "invalid", fixture)
    with pytest.raises(porl.PorlError) as err:
        porl.make(path)
    cli = porl_cli("check", path, check=False)
    assert cli.returncode == 1
    e = err.value
    assert str(e) == e.diagnostic
    assert e.diagnostic.strip() == cli.stderr.strip()
    assert e.code is not None and e.code in cli.stderr
    assert all(code.startswith("porl::") for code in e.codes)


def test_a_missing_file_is_porl_unreadable(tmp_path):
    with pytest.raises(porl.PorlError) as err:
        porl.make(tmp_path / "nowhere.dom")
    assert err.value.code == "porl::unreadable"


def test_a_syntax_error_names_its_line(tmp_path):
    bad = tmp_path / "bad.dom"
    bad.write_text("domain bad\nvar x : 0..3\nmove x : north\nreward -1 per step\nstart x = 9\n")
    with pytest.raises(porl.PorlError) as err:
        porl.make(bad)
    text = err.value.diagnostic
    assert str(bad) in text and "porl::" in text
    assert err.value.codes and err.value.code == err.value.codes[0]


def test_warnings_are_python_warnings():
    fixture = FIXTURES / "warning" / "unsatisfiable_goal.dom"
    with pytest.warns(porl.PorlWarning, match="porl::unsatisfiable_goal"):
        porl.make(fixture)


def test_the_entry_point_registers_the_same_ids_inside_a_plugin_namespace():
    from importlib.metadata import entry_points

    from gymnasium.envs import registration

    (ep,) = [e for e in entry_points(group="gymnasium.envs") if e.name == "porl"]
    assert ep.value == "porl.envs:register_envs"
    ids = [f"porl/{n}-v0" for n in BUNDLED]
    saved = {i: gym.registry.pop(i) for i in ids}
    try:
        with registration.namespace("porl"):
            ep.load()()
        assert all(i in gym.registry for i in ids)
        assert gym.registry["porl/taxi-v0"].kwargs == {"domain": "taxi"}
    finally:
        gym.registry.update(saved)

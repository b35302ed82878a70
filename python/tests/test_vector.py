"""`porl.VectorEnv` is `num_envs` single environments, autoreset as
Gymnasium's SyncVectorEnv does it."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import porl
from conftest import DOMAINS


def assert_same(a, b):
    for x, y in zip(a[:4], b[:4]):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
        assert np.asarray(x).dtype == np.asarray(y).dtype


@pytest.mark.parametrize(
    "name,cap,observation",
    [
        ("taxi", 25, "index"),
        ("frozenlake8x8", None, "index"),
        ("breakfast", 60, "values"),
        ("maze_e", 30, "values"),
        ("cliffwalking", 50, "index"),
    ],
)
def test_the_vector_env_is_num_envs_single_envs(name, cap, observation):
    n, seed = 8, 100
    path = DOMAINS / f"{name}.dom"
    ours = porl.VectorEnv(path, n, seed, max_episode_steps=cap, observation=observation)
    theirs = SyncVectorEnv(
        [lambda: porl.make(path, max_episode_steps=cap, observation=observation)] * n
    )
    assert ours.single_observation_space == theirs.single_observation_space
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space
    o1, _ = ours.reset()
    o2, _ = theirs.reset(seed=seed)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(400):
        actions = rng.integers(0, ours.single_action_space.n, size=n)
        a, b = ours.step(actions), theirs.step(actions)
        assert_same(a, b)
        ended += int(np.sum(a[2] | a[3]))
    assert ended > 0


def test_the_vector_env_is_single_envs_seeded_seed_plus_i():
    n = 4
    vec = porl.VectorEnv(DOMAINS / "taxi.dom", n, seed=5)
    obs, _ = vec.reset()
    singles = [porl.make(DOMAINS / "taxi.dom") for _ in range(n)]
    assert obs.tolist() == [e.reset(seed=5 + i)[0] for i, e in enumerate(singles)]
    # Reseeding with an int, a list, or going on with each stream.
    assert vec.reset(seed=9)[0].tolist() == [e.reset(seed=9 + i)[0] for i, e in enumerate(singles)]
    assert vec.reset()[0].tolist() == [e.reset()[0] for e in singles]
    seeds = [3, None, 4, None]
    got = vec.reset(seed=seeds)[0].tolist()
    assert got == [e.reset(seed=s)[0] for e, s in zip(singles, seeds)]


def test_sample_actions_follow_each_environments_stream():
    n = 3
    vec = porl.VectorEnv(DOMAINS / "breakfast.dom", n, seed=1)
    singles = [porl.make(DOMAINS / "breakfast.dom") for _ in range(n)]
    vec.reset()
    for i, e in enumerate(singles):
        e.reset(seed=1 + i)
    for _ in range(100):
        actions = vec.sample_actions()
        assert actions.tolist() == [e.sample_action() for e in singles]
        r = vec.step(actions)
        for i, e in enumerate(singles):
            assert e.step(int(actions[i]))[:4] == (r[0][i], r[1][i], r[2][i], r[3][i])


def test_reset_mask_and_disabled_autoreset():
    n = 4
    vec = porl.VectorEnv(
        DOMAINS / "taxi.dom", n, seed=0, max_episode_steps=2, autoreset_mode=AutoresetMode.DISABLED
    )
    assert vec.metadata["autoreset_mode"] == AutoresetMode.DISABLED
    vec.reset()
    vec.step(np.zeros(n, dtype=np.int64))
    _, _, te, tr, _ = vec.step(np.zeros(n, dtype=np.int64))
    assert (te | tr).all()
    with pytest.raises(RuntimeError, match="reset_mask"):
        vec.step(np.zeros(n, dtype=np.int64))
    before = vec.states.copy()
    mask = np.array([True, False, True, False])
    vec.reset(options={"reset_mask": mask})
    assert (vec.states[~mask] == before[~mask]).all()
    vec.reset(options={"reset_mask": ~mask})
    vec.step(np.zeros(n, dtype=np.int64))


def test_actions_may_be_lists_and_bad_ones_are_refused():
    vec = porl.VectorEnv(DOMAINS / "taxi.dom", 2, seed=0)
    vec.reset()
    vec.step([0, 1])
    with pytest.raises(ValueError, match="not one of the 6 actions"):
        vec.step([0, 6])
    with pytest.raises(ValueError, match="3 actions for 2"):
        vec.step([0, 1, 2])


def test_make_vec_uses_the_vector_entry_point():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        envs = gym.make_vec("porl/taxi-v0", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(envs.unwrapped, porl.VectorEnv)
    obs, _ = envs.reset(seed=2)
    assert obs.shape == (3,)
    envs.step(envs.action_space.sample())


def test_render_draws_every_environment():
    vec = porl.VectorEnv(DOMAINS / "doorkey.dom", 2, seed=0, render_mode="ansi")
    vec.reset()
    frames = vec.render()
    assert len(frames) == 2 and all("A agent at" in f for f in frames)

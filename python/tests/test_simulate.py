"""A seeded run through Python walks the episodes `porl simulate` walks."""

from __future__ import annotations

import pytest

import porl
from conftest import DOMAINS


def simulate_in_python(env: porl.PorlEnv, steps: int, seed: int) -> dict[str, str]:
    """`porl simulate`'s summary of a random-policy run, from the env."""
    env.reset(seed=seed)
    completed = truncated = 0
    ret, length, sum_ret, sum_len = 0.0, 0, 0.0, 0
    for _ in range(steps):
        _, r, terminated, cut, _ = env.step(env.sample_action())
        ret += r
        length += 1
        if terminated or cut:
            if terminated:
                completed += 1
                sum_ret += ret
                sum_len += length
            else:
                truncated += 1
            ret, length = 0.0, 0
            env.reset()
    out = {"episodes completed": str(completed)}
    if env.max_episode_steps is not None:
        out["episodes truncated"] = str(truncated)
    if completed:
        out["mean return"] = f"{sum_ret / completed:.3f}"
        out["mean length"] = f"{sum_len / completed:.3f}"
    return out


def simulate_summary(stdout: str) -> dict[str, str]:
    rows = {}
    for line in stdout.splitlines():
        key, value = line[:20].strip(), line[20:].strip()
        if key in ("episodes completed", "episodes truncated", "mean return", "mean length"):
            if not value.startswith("n/a"):
                rows[key] = value
    return rows


@pytest.mark.parametrize(
    "name,seed,cap",
    [
        ("taxi", 0, None),
        ("taxi", 3, None),
        ("breakfast", 1, None),
        ("breakfast", 2, 300),
        ("frozenlake8x8", 5, None),
        ("cliffwalking", 6, 100),
        ("doorkey", 7, None),
        ("maze_e", 8, 40),
        ("tidy_5", 9, 500),
    ],
)
def test_python_walks_the_episodes_of_porl_simulate(name, seed, cap, porl_cli, recwarn):
    steps = 20_000
    args = ["simulate", DOMAINS / f"{name}.dom", "--steps", steps, "--seed", seed]
    if cap is not None:
        args += ["--episode-cap", cap]
    cli = simulate_summary(porl_cli(*args).stdout)
    env = porl.make(DOMAINS / f"{name}.dom", max_episode_steps=cap)
    assert simulate_in_python(env, steps, seed) == cli

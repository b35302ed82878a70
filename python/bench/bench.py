#!/usr/bin/env python3
"""porl's Taxi against Gymnasium's Taxi-v4, in one run on one machine.

    python python/bench/bench.py [--repeats 7] [--steps 200000]

1. A Python loop of single ``env.step`` calls (reset when an episode
   ends), through ``gymnasium.make`` for both (``porl/taxi-v0`` is the
   bundled ``domains/taxi.dom``, whose dynamics and state indices are
   Taxi-v4's), and on the unwrapped environments.
2. Batched steps per second of ``porl.VectorEnv`` against
   ``gymnasium.vector.SyncVectorEnv`` of Taxi-v4, at ``num_envs`` = 1, 64
   and 1024 (both autoreset on the next step).

Actions are drawn beforehand, outside the timed loops. Each figure is the
median of ``--repeats`` runs; the table is Markdown, for
``docs/benchmarks.md``.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
import warnings

import gymnasium as gym
import numpy as np
from gymnasium.vector import SyncVectorEnv

import porl


def single_loop(env, actions: np.ndarray) -> float:
    """Steps per second of a plain Python loop over ``actions``."""
    acts = actions.tolist()
    env.reset(seed=0)
    step, reset = env.step, env.reset
    t0 = time.perf_counter()
    for a in acts:
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            reset()
    return len(acts) / (time.perf_counter() - t0)


def vector_loop(envs, actions: np.ndarray) -> float:
    """Environment steps per second over batches of ``actions``
    (shape: batches x num_envs)."""
    envs.reset(seed=0)
    step = envs.step
    t0 = time.perf_counter()
    for batch in actions:
        step(batch)
    return actions.size / (time.perf_counter() - t0)


def median(f, repeats: int) -> float:
    return statistics.median(f() for _ in range(repeats))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--steps", type=int, default=200_000, help="steps of the single loop")
    ap.add_argument(
        "--env-steps", type=int, default=1_000_000, help="environment steps per vector run"
    )
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    rng = np.random.default_rng(0)
    print(f"porl {porl.__version__}, gymnasium {gym.__version__}, numpy {np.__version__}, "
          f"Python {platform.python_version()}, {platform.machine()}")
    print(f"median of {args.repeats} runs\n")

    actions = rng.integers(0, 6, size=args.steps)
    rows = []
    for label, make in [
        ("gymnasium.make", lambda env_id: gym.make(env_id)),
        ("unwrapped", lambda env_id: gym.make(env_id).unwrapped),
    ]:
        ours = median(lambda: single_loop(make("porl/taxi-v0"), actions), args.repeats)
        theirs = median(lambda: single_loop(make("Taxi-v4"), actions), args.repeats)
        rows.append((label, ours, theirs))
    print("| single `env.step` loop | porl/taxi-v0 steps/s | Taxi-v4 steps/s | porl / Taxi-v4 |")
    print("|---|---:|---:|---:|")
    for label, ours, theirs in rows:
        print(f"| {label} | {ours:,.0f} | {theirs:,.0f} | {ours / theirs:.2f}x |")
    print()

    print("| num_envs | porl.VectorEnv steps/s | SyncVectorEnv(Taxi-v4) steps/s | ratio |")
    print("|---:|---:|---:|---:|")
    for n in (1, 64, 1024):
        batches = max(args.env_steps // n, 200)
        acts = rng.integers(0, 6, size=(batches, n))
        # Gymnasium's side is 20-200x slower: a tenth of the batches (at
        # least 100) keeps its runs within seconds.
        slow = acts[: max(batches // 10, 100)]
        ours = median(lambda: vector_loop(porl.VectorEnv(domain="taxi", num_envs=n), acts), args.repeats)
        theirs = median(
            lambda: vector_loop(SyncVectorEnv([lambda: gym.make("Taxi-v4")] * n), slow),
            args.repeats,
        )
        print(f"| {n} | {ours:,.0f} | {theirs:,.0f} | {ours / theirs:,.0f}x |")


if __name__ == "__main__":
    main()

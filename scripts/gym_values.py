#!/usr/bin/env python3
"""Optimal values of a Gymnasium toy_text environment, from its model alone.

    gym_values.py ENV_ID STEPS [KEY=VALUE ...]

Reads `env.unwrapped.P` (for each state and action, the list of
(probability, next state, reward, terminated)) and the start distribution
`env.unwrapped.initial_state_distrib` of `gymnasium.make(ENV_ID, **kwargs)`
(values parsed as Python literals, else kept as strings), and prints one JSON
object:

- `within`: the optimum within STEPS steps, by backward induction:
  V_0 = 0, V_k(s) = max_a sum p (r + [not terminated] V_{k-1}(s')), as the
  mean over the start distribution. This is the expected return of the best
  policy of an episode that TimeLimit truncates after STEPS steps.
- `optimum`: the undiscounted optimum without a time limit, by value
  iteration (Gauss-Seidel) from 0 until a sweep changes no value by more
  than 1e-15, and its sweeps. It is the value of episodes that end only at
  a terminal state.

Nothing of porl is imported: this is the independent side of the check in
tests/gym.rs.
"""

import ast
import json
import sys

import gymnasium


def parse(kv):
    key, value = kv.split("=", 1)
    try:
        return key, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return key, value


def q(model, s, a, value):
    return sum(p * (r + (0.0 if done else value[t])) for p, t, r, done in model[s][a])


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    env_id, steps = sys.argv[1], int(sys.argv[2])
    kwargs = dict(parse(kv) for kv in sys.argv[3:])
    env = gymnasium.make(env_id, **kwargs).unwrapped
    model = env.P
    start = [float(x) for x in env.initial_state_distrib]
    states = sorted(model)

    within = {s: 0.0 for s in states}
    for _ in range(steps):
        within = {s: max(q(model, s, a, within) for a in model[s]) for s in states}

    optimum = {s: 0.0 for s in states}
    sweeps = 0
    while True:
        change = 0.0
        for s in states:
            v = max(q(model, s, a, optimum) for a in model[s])
            change = max(change, abs(v - optimum[s]))
            optimum[s] = v
        sweeps += 1
        if change <= 1e-15 or sweeps >= 1_000_000:
            break

    def mean(v):
        return sum(p * v[s] for s, p in enumerate(start) if p > 0)

    print(
        json.dumps(
            {
                "env": env_id,
                "steps": steps,
                "within": mean(within),
                "optimum": mean(optimum),
                "sweeps": sweeps,
            }
        )
    )


if __name__ == "__main__":
    main()

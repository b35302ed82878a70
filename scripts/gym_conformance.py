#!/usr/bin/env python3
"""Compare a porl flat export with a Gymnasium toy_text environment's model.

    gym_conformance.py EXPORT.json ENV_ID [KEY=VALUE ...]

    gym_conformance.py taxi.json Taxi-v4
    gym_conformance.py lake.json FrozenLake-v1 map_name=8x8 is_slippery=True
    gym_conformance.py cliff.json CliffWalking-v1

EXPORT.json is `porl export D.dom --format json`; KEY=VALUE are keyword
arguments of `gymnasium.make` (Python literals: True, 0.5, "8x8" or 8x8).
The model compared is `env.unwrapped.P` and `env.unwrapped.initial_state_distrib`.

What is compared (docs/interop.md, "Gymnasium"):

- the number of states, and a bijection between porl's states and
  Gymnasium's integers, written below per environment (`MAPPINGS`) from
  porl's variable values to Gymnasium's state;
- the actions, by name (each environment's `actions`), one to one;
- the start distribution, each state within 1e-12;
- every `P[s][a]`: Gymnasium's duplicate entries are merged first (its
  corners list the same outcome twice), then each distinct (next state,
  reward, terminated) must be one of porl's outcomes with the same
  probability within 1e-12 and the same reward within 1e-9, and porl may
  have no other.

Every row is compared, for every world. porl makes a state that satisfies
a goal absorbing: every action has the one outcome (1, itself, 0,
terminal), as Gymnasium does for FrozenLake's holes and goal. Where
Gymnasium's row of a state is not absorbing (CliffWalking's G, whose moves
are ordinary), the domain must not make it a goal: CliffWalking ends the
episode on a step into G (`into G -> terminate`), and Taxi on the dropoff.
States that Gymnasium cannot reach from its start (Taxi's impossible
states, CliffWalking's cliff) are compared like any other; the report
counts them.

A keyword argument `desc=generate_random_map(size=8, seed=42)` is the map
that gymnasium's `generate_random_map` draws with those (literal)
arguments.

Prints each mismatch on its own lines and a summary; exits 1 if there is
any, 2 on bad arguments or an export that the mapping cannot read.
"""

import ast
import json
import sys

P_TOL = 1e-12
R_TOL = 1e-9


class Unmappable(Exception):
    """The export does not have the variables or values a mapping reads."""


def var(values, name):
    """The label of porl variable `name` in a state, e.g. values["row"]."""
    if name not in values:
        raise Unmappable(f"the mapping reads variable `{name}`; the export has {sorted(values)}")
    return values[name]


def integer(values, name):
    label = var(values, name)
    try:
        return int(label)
    except ValueError:
        raise Unmappable(f"variable `{name}` must be a range; it has the value {label!r}")


def named(values, name, table):
    label = var(values, name)
    if label not in table:
        raise Unmappable(f"variable `{name}` has the value {label!r}; the mapping knows {sorted(table)}")
    return table[label]


def row_col(values, nrow, prefix=""):
    """Gymnasium's (row, col) of a grid position, row 0 the top row. porl's
    variables are either `{prefix}row` and `{prefix}col`, Gymnasium's own
    row and column, or `{prefix}x` and `{prefix}y`, porl's coordinates
    (x grows east, y grows north: row = nrow - 1 - y)."""
    if prefix + "row" in values or prefix + "col" in values:
        return integer(values, prefix + "row"), integer(values, prefix + "col")
    if prefix + "x" in values or prefix + "y" in values:
        return nrow - 1 - integer(values, prefix + "y"), integer(values, prefix + "x")
    raise Unmappable(
        f"the position is read from `{prefix}row` and `{prefix}col`, or `{prefix}x` and "
        f"`{prefix}y`; the export has {sorted(values)}"
    )


# ---------------------------------------------------------------- mappings
#
# One per environment class: `state(values, env)` takes a porl state as
# {variable name: value label} and returns Gymnasium's integer state;
# `actions` maps porl's action names to Gymnasium's action numbers (a porl
# domain has one name per action; the direction words' synonyms are listed).

# Taxi: Gymnasium's state is ((taxi_row * 5 + taxi_col) * 5 + passenger) * 4
# + destination, row 0 the top row, read from `taxi_row` and `taxi_col` (or
# `taxi_x` and `taxi_y`); passenger 0-3 is R, G, Y, B (the stands
# at (row, col) (0,0), (0,4), (4,0), (4,3)) and 4 is in the taxi
# (`in_taxi`, or `taxi` in an early file);
# destination 0-3 is R, G, Y, B.
TAXI_PASSENGER = {"R": 0, "G": 1, "Y": 2, "B": 3, "in_taxi": 4, "taxi": 4}
TAXI_DESTINATION = {"R": 0, "G": 1, "Y": 2, "B": 3}


def taxi_state(values, env):
    row, col = row_col(values, 5, prefix="taxi_")
    passenger = named(values, "passenger", TAXI_PASSENGER)
    destination = named(values, "destination", TAXI_DESTINATION)
    return ((row * 5 + col) * 5 + passenger) * 4 + destination


TAXI_ACTIONS = {
    "south": 0, "down": 0,
    "north": 1, "up": 1,
    "east": 2, "right": 2,
    "west": 3, "left": 3,
    "pickup": 4,
    "dropoff": 5,
}


# FrozenLake: Gymnasium's state is row * ncol + col, row 0 the top row (the
# map's first line), read from `agent_row` and `agent_col` (or `agent_x`
# and `agent_y`); the actions are 0 LEFT, 1 DOWN, 2 RIGHT, 3 UP.
def frozenlake_state(values, env):
    nrow, ncol = env.nrow, env.ncol
    row, col = row_col(values, nrow, prefix="agent_")
    return row * ncol + col


FROZENLAKE_ACTIONS = {
    "west": 0, "left": 0,
    "south": 1, "down": 1,
    "east": 2, "right": 2,
    "north": 3, "up": 3,
}


# CliffWalking: a 4 x 12 grid, Gymnasium's state row * 12 + col, row 0 the
# top row, read from `agent_row` and `agent_col` (or `agent_x` and
# `agent_y`); the actions are 0 UP, 1 RIGHT, 2 DOWN, 3 LEFT.
def cliffwalking_state(values, env):
    nrow, ncol = env.shape
    row, col = row_col(values, nrow, prefix="agent_")
    return row * ncol + col


CLIFFWALKING_ACTIONS = {
    "north": 0, "up": 0,
    "east": 1, "right": 1,
    "south": 2, "down": 2,
    "west": 3, "left": 3,
}

MAPPINGS = {
    "TaxiEnv": (taxi_state, TAXI_ACTIONS),
    "FrozenLakeEnv": (frozenlake_state, FROZENLAKE_ACTIONS),
    "CliffWalkingEnv": (cliffwalking_state, CLIFFWALKING_ACTIONS),
}


# ---------------------------------------------------------------- comparison


def merged(outcomes):
    """{(next, reward, terminal): p}, probabilities of equal outcomes summed;
    rewards rounded to R_TOL so that equal ones share a key."""
    out = {}
    for p, nxt, r, t in outcomes:
        key = (nxt, round(float(r) / R_TOL) * R_TOL, bool(t))
        out[key] = out.get(key, 0.0) + float(p)
    return out


def same(a, b):
    return a.keys() == b.keys() and all(abs(a[k] - b[k]) <= P_TOL for k in a)


def random_map(text):
    """The map of `generate_random_map(KEY=LITERAL, ...)`, or None when
    `text` is not such a call."""
    try:
        call = ast.parse(text, mode="eval").body
    except SyntaxError:
        return None
    if not (isinstance(call, ast.Call) and isinstance(call.func, ast.Name)
            and call.func.id == "generate_random_map" and not call.args):
        return None
    from gymnasium.envs.toy_text.frozen_lake import generate_random_map

    return generate_random_map(**{k.arg: ast.literal_eval(k.value) for k in call.keywords})


def parse_kwargs(args):
    kwargs = {}
    for a in args:
        key, eq, text = a.partition("=")
        if not eq:
            sys.exit(f"gym_conformance.py: {a!r} is not KEY=VALUE")
        drawn = random_map(text)
        if drawn is not None:
            kwargs[key] = drawn
            continue
        try:
            kwargs[key] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            kwargs[key] = text
    return kwargs


def parse_kwargs_text(args):
    """(KEY, TEXT) as written, for the report's title."""
    return [a.partition("=")[::2] for a in args]


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__.split("\n\n")[1])
    import gymnasium as gym

    flat = json.load(open(argv[1]))
    env_id, kwargs = argv[2], parse_kwargs(argv[3:])
    env = gym.make(env_id, **kwargs).unwrapped
    kind = type(env).__name__
    if kind not in MAPPINGS:
        sys.exit(f"gym_conformance.py: no mapping for {kind} ({env_id}); there are {sorted(MAPPINGS)}")
    to_gym, action_names = MAPPINGS[kind]
    shown = dict(parse_kwargs_text(argv[3:]))
    title = f"{flat['domain']} against {env_id}" + "".join(f" {k}={v}" for k, v in shown.items())
    problems = []

    # States: a bijection.
    names = [v["name"] for v in flat["variables"]]
    labels = [v["values"] for v in flat["variables"]]
    porl_values = [{n: labels[i][x] for i, (n, x) in enumerate(zip(names, st))} for st in flat["states"]]
    show = lambda k: ", ".join(f"{n}={v}" for n, v in porl_values[k].items())
    try:
        gym_of = [to_gym(v, env) for v in porl_values]
    except Unmappable as e:
        print(f"{title}: the mapping cannot read the export: {e}")
        return 2
    n_gym = len(env.P)
    if len(gym_of) != n_gym:
        problems.append(f"states: porl has {len(gym_of)}, Gymnasium {n_gym}")
    porl_of = {}
    for k, g in enumerate(gym_of):
        if not 0 <= g < n_gym:
            problems.append(f"state {k} ({show(k)}) maps to {g}, outside Gymnasium's 0..{n_gym - 1}")
        elif g in porl_of:
            problems.append(f"states {porl_of[g]} ({show(porl_of[g])}) and {k} ({show(k)}) both map to {g}")
        else:
            porl_of[g] = k
    missing = [g for g in range(n_gym) if g not in porl_of]
    if missing:
        problems.append(f"Gymnasium states no porl state maps to: {missing}")

    # Actions: one to one, by name.
    n_actions = len(env.P[0])
    act_of = {}
    for a, name in enumerate(flat["actions"]):
        if name not in action_names:
            problems.append(f"action `{name}` has no Gymnasium action in the mapping ({sorted(action_names)})")
            continue
        b = action_names[name]
        other = [flat["actions"][x] for x, y in act_of.items() if y == b]
        if other:
            problems.append(f"actions `{other[0]}` and `{name}` both map to Gymnasium's action {b}")
        else:
            act_of[a] = b
    if sorted(act_of.values()) != list(range(n_actions)):
        problems.append(f"actions: porl's {flat['actions']} map to {sorted(act_of.values())}, Gymnasium has 0..{n_actions - 1}")
    if problems:
        for p in problems:
            print(f"{title}: {p}")
        print(f"{title}: FAILED: {len(problems)} mismatches in the states or actions; transitions not compared")
        return 1

    # porl's rows, in Gymnasium's numbering: porl_rows[g][b] for Gymnasium's action b.
    A = len(flat["actions"])
    porl_rows = [[None] * n_actions for _ in range(n_gym)]
    for t in flat["transitions"]:
        k, a = t["state"], t["action"]
        # `next` null: through a door, which no Gymnasium state matches.
        outs = [
            (o["p"], None if o["next"] is None else gym_of[o["next"]], o["reward"], o["terminal"])
            for o in t["outcomes"]
        ]
        porl_rows[gym_of[k]][act_of[a]] = merged(outs)
    assert len(flat["transitions"]) == len(gym_of) * A
    gym_rows = [[merged(env.P[g][b]) for b in range(n_actions)] for g in range(n_gym)]

    def fmt(m):
        items = sorted(m.items(), key=lambda e: (e[0][0] is None, e[0][0] or 0, e[0][1], e[0][2]))
        return "[" + ", ".join(f"({p:.17g}, {n}, {r:g}, {t})" for (n, r, t), p in items) + "]"

    name_of = {b: flat["actions"][a] for a, b in act_of.items()}
    compared = 0
    for g in range(n_gym):
        for b in range(n_actions):
            compared += 1
            mine, theirs = porl_rows[g][b], gym_rows[g][b]
            if not same(mine, theirs):
                problems.append(
                    f"state {g} ({show(porl_of[g])}) action {b} ({name_of[b]}):\n"
                    f"    porl      {fmt(mine)}\n"
                    f"    Gymnasium {fmt(theirs)}"
                )

    # The start distribution.
    start = {gym_of[s]: p for s, p in flat["start"]}
    want = {g: float(p) for g, p in enumerate(env.initial_state_distrib) if p > 0}
    for g in sorted(start.keys() | want.keys()):
        if abs(start.get(g, 0.0) - want.get(g, 0.0)) > P_TOL:
            problems.append(
                f"start: state {g} ({show(porl_of[g])}) has {start.get(g, 0.0)} in porl, "
                f"{want.get(g, 0.0)} in Gymnasium"
            )

    # Gymnasium's states that its start cannot reach: compared, and counted.
    # A state is reached if a step from a reached, not yet ended, state
    # enters it; its own row is used only if that step did not terminate.
    going, stack, entered = set(want), list(want), set(want)
    while stack:
        g = stack.pop()
        for b in range(n_actions):
            for (nxt, _, term), p in gym_rows[g][b].items():
                if p > 0:
                    entered.add(nxt)
                    if not term and nxt not in going:
                        going.add(nxt)
                        stack.append(nxt)
    unreachable = n_gym - len(entered)

    for p in problems:
        print(f"{title}: {p}")
    summary = (
        f"{n_gym} states, {n_actions} actions, {compared} (state, action) pairs compared "
        f"(every row), {unreachable} states Gymnasium never reaches (compared)"
    )
    if problems:
        print(f"{title}: FAILED: {len(problems)} mismatches; {summary}")
        return 1
    print(f"{title}: ok: {summary}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

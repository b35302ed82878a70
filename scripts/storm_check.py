#!/usr/bin/env python3
"""Build a porl export with Storm (stormpy) and print what it finds, as JSON.

    storm_check.py KIND FILE [KIND FILE ...]     KIND: prism (FILE.nm), drn, or
                                                 prism-steps:K (FILE.nm, Rmin=? [C<=K])

Prints one JSON object a line, one per file, in order: the states, choices and initial states of the model
Storm built, and `value`, porl's optimum as Storm computes it: minus the mean
over the initial states of Rmin=? [F "done"] on the reward structure "cost"
(porl's rewards negated; docs/interop.md says why). The mean is the value
from porl's start distribution, which is uniform over the initial states.

Storm's solver runs value iteration to 1e-12 relative. Not one of its sound
methods: interval iteration, sound and optimistic value iteration assume
rewards of one sign, and porl's costs are of both (a step costs, a goal pays),
so on a domain with a goal reward they return wrong values (maze_rooms in
tests/fixtures: 35.19 or 82.92 where value and policy iteration agree on
87.028061224). A value that is infinite (a policy that never ends the episode
is forced) is written as the string "inf" or "-inf".
"""

import json
import math
import sys
import time

import stormpy
import stormpy.environments


def check(kind, path):
    t0 = time.perf_counter()
    if kind == "prism":
        program = stormpy.parse_prism_program(path)
        props = stormpy.parse_properties('Rmin=? [F "done"]', program)
        model = stormpy.build_model(program, props)
    elif kind.startswith("prism-steps:"):
        # The cost within K steps: Rmin=? [C<=K], Storm's step-bounded
        # iteration.
        steps = int(kind.split(":", 1)[1])
        program = stormpy.parse_prism_program(path)
        props = stormpy.parse_properties(f"Rmin=? [C<={steps}]", program)
        model = stormpy.build_model(program, props)
    elif kind == "drn":
        props = stormpy.parse_properties('Rmin=? [F "done"]')
        model = stormpy.build_model_from_drn(path)
    else:
        sys.exit(f"storm_check.py: unknown kind {kind!r}: prism or drn")
    build = time.perf_counter() - t0
    env = stormpy.Environment()
    min_max = env.solver().min_max()
    min_max.method = stormpy.environments.MinMaxMethod.VALUE_ITERATION
    min_max.precision = stormpy.Rational("1/1000000000000")
    min_max.relative_termination_criterion = True
    t1 = time.perf_counter()
    result = stormpy.model_checking(model, props[0], environment=env)
    check_seconds = time.perf_counter() - t1
    initial = list(model.initial_states)
    costs = [result.get_value(s) for s in initial]
    value = -sum(costs) / len(costs)
    if math.isinf(value):
        value = "inf" if value > 0 else "-inf"
    return json.dumps(
        {
            "states": model.nr_states,
            "choices": model.nr_choices,
            "transitions": model.nr_transitions,
            "initial": len(initial),
            "value": value,
            "build_seconds": build,
            "check_seconds": check_seconds,
        }
    )


def main():
    args = sys.argv[1:]
    if not args or len(args) % 2:
        sys.exit(__doc__)
    for kind, path in zip(args[::2], args[1::2]):
        print(check(kind, path), flush=True)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Build a porl export with Storm (stormpy) and print what it finds, as JSON.

    storm_check.py prism FILE.nm   or   storm_check.py drn FILE.drn

Prints one JSON object: the states, choices and initial states of the model
Storm built, and `value`, porl's optimum as Storm computes it: minus the mean
over the initial states of Rmin=? [F "done"] on the reward structure "cost"
(porl's rewards negated; docs/interop.md says why). The mean is the value
from porl's start distribution, which is uniform over the initial states.
Storm's solver runs sound (interval iteration) to 1e-10 relative.
"""

import json
import sys
import time

import stormpy
import stormpy.environments


def main():
    kind, path = sys.argv[1], sys.argv[2]
    t0 = time.perf_counter()
    if kind == "prism":
        program = stormpy.parse_prism_program(path)
        props = stormpy.parse_properties('Rmin=? [F "done"]', program)
        model = stormpy.build_model(program, props)
    elif kind == "drn":
        props = stormpy.parse_properties('Rmin=? [F "done"]')
        model = stormpy.build_model_from_drn(path)
    else:
        sys.exit(f"unknown kind {kind}: prism or drn")
    build = time.perf_counter() - t0
    env = stormpy.environments.sound()
    env.solver().min_max().precision = stormpy.Rational("1/10000000000")
    t1 = time.perf_counter()
    result = stormpy.model_checking(model, props[0], environment=env)
    check = time.perf_counter() - t1
    initial = list(model.initial_states)
    costs = [result.get_value(s) for s in initial]
    value = -sum(costs) / len(costs)
    print(
        json.dumps(
            {
                "states": model.nr_states,
                "choices": model.nr_choices,
                "transitions": model.nr_transitions,
                "initial": len(initial),
                "value": value,
                "build_seconds": build,
                "check_seconds": check,
            }
        )
    )


if __name__ == "__main__":
    main()

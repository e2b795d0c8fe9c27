#!/usr/bin/env python3
"""Plans the chair online from its cache, then re-plans twice: after a box is
put where a robot of the first plan stands, and with one robot unavailable.

    PYTHONPATH=build/python python3 examples/python/plan_online.py out/chair.tgc

(the cache from `bash scripts/demo.sh`; after `cmake --install` the module
imports without PYTHONPATH).
"""
import sys

import teamgrasp


def show(title, result):
    print(f"{title}: {result.status}, {result.termination}")
    if result.has_plan:
        print(f"  {result.regrasps} regrasps, {result.transfers} transfers, {result.seconds * 1e3:.2f} ms")
        for op in result.plan["operations"]:
            who = ", ".join(f"{i['input']} by {i['robot']} (value {i['value']})" for i in op["inputs"])
            print(f"  {op['name']}: {who}")
    else:
        print(f"  {result.reason}")
    changes = result.changes
    if changes["masked_by_obstacles"] or changes["robots_unavailable"]:
        print(f"  changes: {changes['masked_by_obstacles']} of {changes['values']} values masked by obstacles, "
              f"{changes['robots_unavailable']} robots unavailable, {changes['seconds'] * 1e3:.2f} ms")


def main():
    cache = sys.argv[1] if len(sys.argv) > 1 else "out/chair.tgc"
    try:
        planner = teamgrasp.Planner(cache)
    except teamgrasp.Error as e:
        sys.exit(f"plan_online: {e.file}: {e.reason}")
    first = planner.plan(algorithm="exact", time_limit=1.0)
    show("plan", first)
    if not first.has_plan:
        sys.exit(1)
    # A 30 cm box on the floor where the first input's robot stands.
    used = first.plan["operations"][0]["inputs"][0]
    x, y, _ = used["base"]
    box = {"size": [0.3, 0.3, 0.3], "pose": [float(x), float(y), 0.15, 0, 0, 0]}
    print(f"\na box at ({x:.3f}, {y:.3f}), where {used['robot']} stands for {used['variable']}")
    second = planner.plan(algorithm="exact", time_limit=1.0, obstacles=[box])
    show("re-plan with the box", second)
    if second.has_plan:
        assert second.plan["operations"][0]["inputs"][0]["value"] != used["value"]
    robot = planner.robots[-1]
    print(f"\n{robot} unavailable as well")
    third = planner.plan(algorithm="exact", time_limit=1.0, obstacles=[box], unavailable=[robot])
    show(f"re-plan without {robot}", third)


if __name__ == "__main__":
    main()

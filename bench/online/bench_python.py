#!/usr/bin/env python3
"""The Python module's request latency (bench/README.md, "planner"):
    PYTHONPATH=build/python python3 bench/online/bench_python.py CACHE [REQUESTS]
exact requests, the result's plan decoded to Python objects and its plan
file text made (to_json), one thread; then requests/s from 1, 2 and 4 Python
threads on one Planner (the GIL is released while each searches)."""
import sys
import threading
import time

import teamgrasp


def pct(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(q * (len(v) - 1) + 0.5))]


def main():
    cache = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    p = teamgrasp.Planner(cache)
    for _ in range(20):
        p.plan(algorithm="exact", threads=1).to_json()
    lat = []
    for _ in range(n):
        t = time.perf_counter()
        r = p.plan(algorithm="exact", threads=1)
        r.plan
        r.to_json()
        lat.append(time.perf_counter() - t)
    print(f"python module, exact, plan objects and plan file text, 1 thread: p50 {pct(lat, 0.5) * 1e3:.3f} ms, "
          f"p99 {pct(lat, 0.99) * 1e3:.3f} ms (min {min(lat) * 1e3:.3f}, max {max(lat) * 1e3:.3f})")
    for threads in (1, 2, 4):
        def work():
            for _ in range(n // threads):
                p.plan(algorithm="exact", threads=1).to_json()
        ts = [threading.Thread(target=work) for _ in range(threads)]
        t0 = time.perf_counter()
        for t in ts:
            t.start()
        for t in ts:
            t.join()
        print(f"python module throughput, {threads} thread(s): {(n // threads * threads) / (time.perf_counter() - t0):.0f} requests/s")


if __name__ == "__main__":
    main()

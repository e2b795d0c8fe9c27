"""`teamgrasp serve`: many clients with a random mix of valid, cancelled,
timed-out and malformed requests, replies equal to the library's plans,
memory over 10,000 requests, the socket file rules and a clean SIGTERM."""
import json
import os
import random
import signal
import socket
import subprocess
import threading
import time

import pytest

import teamgrasp

from test_teamgrasp import ROOT, chair  # noqa: F401 (the session's coarse chair cache)

CLI = os.environ.get("TEAMGRASP_CLI", os.path.join(ROOT, "build", "bin", "teamgrasp"))


class Client:
    def __init__(self, path):
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.sock.connect(path)
        self.file = self.sock.makefile("rwb")

    def send_raw(self, data):
        self.file.write(data)
        self.file.flush()

    def send(self, obj):
        self.send_raw((json.dumps(obj) + "\n").encode())

    def receive(self):
        line = self.file.readline()
        assert line, "the service closed the connection"
        return json.loads(line)

    def close(self):
        self.file.close()
        self.sock.close()


def start(cache, path, *extra):
    proc = subprocess.Popen([CLI, "serve", cache, "--socket", path, *extra], stderr=subprocess.PIPE)
    for _ in range(500):
        try:  # ready when it answers (a stale socket file exists before it binds)
            c = Client(path)
            c.send({"op": "ping"})
            c.receive()
            c.close()
            return proc
        except (ConnectionRefusedError, FileNotFoundError):
            pass
        if proc.poll() is not None:
            raise AssertionError(proc.stderr.read().decode())
        time.sleep(0.01)
    raise AssertionError("the service did not start")


def rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def decisions(plan):
    return [(i["variable"], i["value"], i.get("robot_name", i.get("robot"))) for o in plan["operations"] for i in o["inputs"]]


BOXES = [None] + [{"size": [0.2, 0.2, 0.3], "pose": [x, y, 0.15, 0, 0, 0.3]} for x, y in
                  ((-0.3, -0.1), (0.4, 0.2), (0.1, -0.5), (-0.6, 0.4))]
MALFORMED = [b"not json\n", b"{\n", b'{"algorithm": 5}\n', b"[1, 2]\n", b'{"op": "explode"}\n', b'{"id": {"a": 1}}\n',
             b'{"changes": {"obstacles": [{"size": [-1, 1, 1], "pose": [0, 0, 0, 0, 0, 0]}]}}\n',
             b'{"changes": {"unavailable": ["nobody"]}}\n', b'{"time_limit": -1}\n', b'{"seed": "x"}\n',
             b"[" * 100000 + b"\n", b'{"reply": "everything"}\n', b"\xff\xfe\n", b'{"cache": "other.tgc"}\n']


def test_four_clients_a_random_mix_and_a_clean_shutdown(chair, tmp_path):  # noqa: F811
    path = str(tmp_path / "s.sock")
    proc = start(chair, path)
    planner = teamgrasp.Planner(chair)
    expected = {}
    for seed in range(1, 4):
        for k, box in enumerate(BOXES):
            r = planner.plan(algorithm="exact", seed=seed, threads=1, obstacles=[box] if box else [])
            expected[(seed, k)] = (r.status, decisions(json.loads(r.to_json())) if r.has_plan else None)
    counts = {"valid": 0, "cancelled": 0, "timed": 0, "malformed": 0}
    errors = []

    def client(n, rng):
        c = Client(path)
        try:
            for i in range(n):
                kind = rng.choice(["valid", "valid", "cancelled", "timed", "malformed"])
                if kind == "valid":
                    seed, k = rng.randint(1, 3), rng.randrange(len(BOXES))
                    req = {"id": i, "algorithm": "exact", "seed": seed}
                    if BOXES[k]:
                        req["changes"] = {"obstacles": [BOXES[k]]}
                    c.send(req)
                    r = c.receive()
                    assert r["ok"] and r["id"] == i, r
                    status, want = expected[(seed, k)]
                    assert r["status"] == status
                    if want is not None:
                        assert decisions(r["plan"]) == want
                elif kind == "cancelled":
                    c.send({"id": f"c{i}", "algorithm": "anytime", "time_limit": 30, "reply": "summary"})
                    c.send({"op": "cancel", "id": f"c{i}"})
                    got = [c.receive(), c.receive()]
                    plan = next(g for g in got if "termination" in g or not g["ok"])
                    assert plan["ok"] and plan["termination"] in ("cancelled", "optimum proven"), got
                elif kind == "timed":
                    c.send({"id": i, "algorithm": "anytime", "time_limit": 1e-5, "reply": "summary"})
                    r = c.receive()
                    assert r["ok"] and r["termination"] in ("time limit", "optimum proven", "cancelled"), r
                else:
                    c.send_raw(rng.choice(MALFORMED))
                    r = c.receive()
                    assert r["ok"] is False and r["error"], r
                counts[kind] += 1
        except Exception as exc:  # pragma: no cover
            errors.append(exc)
        finally:
            c.close()

    threads = [threading.Thread(target=client, args=(500, random.Random(k))) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors[:3]
    assert all(v > 50 for v in counts.values()), counts
    # A line past the 1 MiB limit, then a good request on the same connection.
    c = Client(path)
    c.send_raw(b"x" * (1 << 21) + b"\n")
    assert c.receive()["ok"] is False
    c.send({"id": "after", "op": "ping"})
    assert c.receive() == {"id": "after", "ok": True}
    c.close()
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=20) == 0
    assert not os.path.exists(path)


def test_memory_stays_flat_over_ten_thousand_requests(chair, tmp_path):  # noqa: F811
    path = str(tmp_path / "m.sock")
    proc = start(chair, path, "-q")
    c = Client(path)
    req = (json.dumps({"algorithm": "exact", "reply": "summary", "changes": {"obstacles": [BOXES[1]]}}) + "\n").encode()
    for _ in range(500):
        c.send_raw(req)
        assert c.receive()["ok"]
    before = rss_kb(proc.pid)
    for _ in range(10000):
        c.send_raw(req)
        assert c.receive()["ok"]
    after = rss_kb(proc.pid)
    c.close()
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=20) == 0
    assert after - before <= 5 * 1024, f"resident memory grew by {after - before} kB"


def test_the_socket_file_rules(chair, tmp_path):  # noqa: F811
    # A stale socket (nothing listens) is replaced.
    stale = str(tmp_path / "stale.sock")
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.bind(stale)
    s.close()
    proc = start(chair, stale)
    c = Client(stale)
    c.send({"op": "ping", "id": 1})
    assert c.receive()["ok"]
    # A second server on the same live socket is refused, and the first goes on.
    second = subprocess.run([CLI, "serve", chair, "--socket", stale], capture_output=True, timeout=20)
    assert second.returncode == 2 and b"a server is listening" in second.stderr
    c.send({"op": "ping", "id": 2})
    assert c.receive()["id"] == 2
    c.close()
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=20) == 0
    # Any other file is never replaced.
    regular = tmp_path / "file.sock"
    regular.write_text("keep me")
    r = subprocess.run([CLI, "serve", chair, "--socket", str(regular)], capture_output=True, timeout=20)
    assert r.returncode == 2 and b"not a socket" in r.stderr
    assert regular.read_text() == "keep me"
    r = subprocess.run([CLI, "serve", str(tmp_path / "missing.tgc"), "--socket", str(tmp_path / "x.sock")],
                       capture_output=True, timeout=20)
    assert r.returncode == 2

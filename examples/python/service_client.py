#!/usr/bin/env python3
"""A client of `teamgrasp serve` (formats/README.md, "Service protocol"),
with nothing but the standard library: one JSON object per line each way.

    build/bin/teamgrasp serve out/chair.tgc --socket /tmp/teamgrasp.sock &
    python3 examples/python/service_client.py /tmp/teamgrasp.sock
"""
import json
import socket
import sys


class Client:
    def __init__(self, path):
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.sock.connect(path)
        self.file = self.sock.makefile("rwb")
        self.next_id = 0

    def send(self, request):
        """Sends a request (an id is added when it has none) and returns its id."""
        if "id" not in request:
            self.next_id += 1
            request = dict(request, id=self.next_id)
        self.file.write((json.dumps(request) + "\n").encode())
        self.file.flush()
        return request["id"]

    def receive(self):
        line = self.file.readline()
        if not line:
            raise ConnectionError("the service closed the connection")
        return json.loads(line)

    def call(self, request):
        """One request and its reply (no other request in flight)."""
        self.send(request)
        return self.receive()

    def close(self):
        self.file.close()
        self.sock.close()


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "/tmp/teamgrasp.sock"
    c = Client(path)
    info = c.call({"op": "info"})["caches"][0]
    print(f"serving {info['path']}: robots {', '.join(info['robots'])}")
    first = c.call({"algorithm": "exact", "time_limit": 1.0})
    print(f"plan: {first['status']}, {first['regrasps']} regrasps ({first['seconds'] * 1e3:.2f} ms in the planner)")
    x, y, _ = first["plan"]["operations"][0]["inputs"][0]["base"]
    box = {"size": [0.3, 0.3, 0.3], "pose": [x, y, 0.15, 0, 0, 0]}
    second = c.call({"algorithm": "exact", "changes": {"obstacles": [box]}, "reply": "summary"})
    print(f"with a box where {first['plan']['operations'][0]['inputs'][0]['robot_name']} stood: {second['status']}, "
          f"{second['changes']['masked_by_obstacles']} values masked")
    third = c.call({"changes": {"unavailable": [info["robots"][-1]]}, "reply": "summary"})
    print(f"without {info['robots'][-1]}: {third['status']} {third.get('reason', '')}")
    # A long search, cancelled by its id.
    rid = c.send({"algorithm": "anytime", "time_limit": 30, "reply": "summary"})
    c.send({"op": "cancel", "id": rid})
    replies = [c.receive(), c.receive()]
    plan = next(r for r in replies if "termination" in r)
    print(f"cancelled request: {plan['termination']}")
    print(f"malformed request: {c.call({'algorithm': 'fastest'})['error']}")
    c.close()


if __name__ == "__main__":
    main()

"""Temporary files that are never swept while their writer lives: a writer in
another PID namespace (`unshare -p`) holds PATH.tmp.PID under its own PID,
which names no process here; `teamgrasp plan -o PATH` must leave it alone
while it holds its lock, and sweep it once the writer is gone."""
import os
import shutil
import subprocess
import sys

import pytest

from test_teamgrasp import ROOT, chair  # noqa: F401 (the session's coarse chair cache)

CLI = os.environ.get("TEAMGRASP_CLI", os.path.join(ROOT, "build", "bin", "teamgrasp"))

# Runs in a new PID namespace: makes its next child PID N, whose temporary
# file of OUT is created and locked as a writer's (flock), then waits.
HOLDER = r"""
import fcntl, os, sys
out, n = sys.argv[1], int(sys.argv[2])
with open("/proc/sys/kernel/ns_last_pid", "w") as f:
    f.write(str(n - 1))
pid = os.fork()
if pid == 0:
    path = f"{out}.tmp.{os.getpid()}"
    f = open(path, "w")
    fcntl.flock(f, fcntl.LOCK_EX)
    f.write("half of a plan")
    f.flush()
    print(path, flush=True)
    sys.stdin.readline()
    os._exit(0)
os.waitpid(pid, 0)
"""


def test_a_live_writer_in_another_pid_namespace_is_never_swept(chair, tmp_path):  # noqa: F811
    if os.geteuid() != 0 or not shutil.which("unshare"):
        pytest.skip("needs root and unshare (util-linux)")
    out = str(tmp_path / "plan.json")
    pid_max = int(open("/proc/sys/kernel/pid_max").read())
    n = next(k for k in range(min(400000, pid_max - 100), pid_max - 1) if not os.path.exists(f"/proc/{k}"))
    holder = subprocess.Popen(["unshare", "-p", "--fork", "--mount-proc", sys.executable, "-c", HOLDER, out, str(n)],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    temporary = holder.stdout.readline().decode().strip()
    assert temporary == f"{out}.tmp.{n}", holder.stderr.read().decode()
    assert not os.path.exists(f"/proc/{n}")  # its PID names no process here
    try:
        r = subprocess.run([CLI, "plan", chair, "-o", out, "--algorithm", "exact"], capture_output=True)
        assert r.returncode == 0, r.stderr.decode()
        assert os.path.exists(temporary), "a live writer's temporary file was swept"
        assert open(temporary).read() == "half of a plan"
    finally:
        holder.stdin.write(b"\n")
        holder.stdin.close()
        holder.wait(timeout=20)
    # The writer is gone (its lock with it): the next writer sweeps the file.
    r = subprocess.run([CLI, "plan", chair, "-o", out, "--algorithm", "exact"], capture_output=True)
    assert r.returncode == 0, r.stderr.decode()
    assert not os.path.exists(temporary)

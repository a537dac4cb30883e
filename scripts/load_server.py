"""Bounded load and fault loops against ``hexcpg serve`` on loopback; each loop stops by itself.

1. **Concurrent clients**: 32 ``RemoteEnv`` clients at once (threads), 200 steps each with
   random actions (a new episode after each end): every step must succeed.
2. **A client killed with SIGKILL** mid-episode (a child process): the server must serve the next
   client, and its world count must return to what it was (the dead client's world is destroyed
   by ``--idle-timeout``).
3. **1,000 create/join/leave/destroy cycles** on one stream: the server's resident memory must
   stay within +10 MiB (measured after 50 warm-up cycles).

Writes ``--out`` (default ``docs/data/load_server.json``; results.md shows it) and exits 1 if a
loop failed::

    .venv/bin/python scripts/load_server.py
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import grpc
import numpy as np
from dm_env_rpc.v1 import connection as dm_connection
from dm_env_rpc.v1 import dm_env_rpc_pb2 as pb, error

from hexcpg.remote import LocalServer, RemoteEnv

ROOT = Path(__file__).resolve().parents[1]
MAX_WORLDS = 64
IDLE_TIMEOUT_S = 1.0


def world_count(address: str) -> int:
    """The server's number of worlds, seen from outside: create worlds until --max-worlds
    refuses one (RESOURCE_EXHAUSTED), then destroy them again."""
    conn = dm_connection.Connection(grpc.insecure_channel(address))
    made = []
    try:
        while True:
            try:
                made.append(conn.send(pb.CreateWorldRequest()).world_name)
            except error.DmEnvRpcError as e:
                if e.code != grpc.StatusCode.RESOURCE_EXHAUSTED.value[0]:
                    raise
                break
    finally:
        for w in made:
            conn.send(pb.DestroyWorldRequest(world_name=w))
        conn.close()
    return MAX_WORLDS - len(made)


def concurrent(address: str, clients: int, steps: int) -> dict:
    errors: list[str] = []
    done = [0] * clients

    def client(i: int):
        try:
            env = RemoteEnv(address, terrain="obstacles", task="path")
            rng = np.random.default_rng(i)
            env.reset(seed=i)
            for _ in range(steps):
                _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 18).astype(np.float32))
                done[i] += 1
                if term or trunc:
                    env.reset()
            env.close()
        except Exception as e:  # noqa: BLE001 - every failure is counted and reported
            errors.append(f"client {i}: {type(e).__name__}: {e}")

    t0 = time.perf_counter()
    threads = [threading.Thread(target=client, args=(i,)) for i in range(clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(600)
    wall = time.perf_counter() - t0
    return {"clients": clients, "steps_each": steps, "steps": sum(done), "errors": len(errors),
            "error_messages": errors[:5], "seconds": round(wall, 2), "steps_per_second": round(sum(done) / wall, 1)}


CHILD = """
import sys, numpy as np
from hexcpg.remote import RemoteEnv
env = RemoteEnv(sys.argv[1], terrain="obstacles")
env.reset(seed=0)
while True:
    env.step(np.zeros(18, np.float32))
    print("stepping", flush=True)
"""


def sigkill(address: str) -> dict:
    before = world_count(address)
    child = subprocess.Popen([sys.executable, "-c", CHILD, address], stdout=subprocess.PIPE, text=True)
    line = child.stdout.readline()
    assert line.startswith("stepping"), line
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    child.stdout.close()
    # Right after the kill its world is still there (it goes --idle-timeout after its stream broke).
    after_kill = world_count(address)
    # The next client is served at once.
    env = RemoteEnv(address)
    env.reset(seed=1)
    n = 0
    for _ in range(20):
        env.step(np.zeros(18, np.float32))
        n += 1
    env.close()
    # The killed client's world goes after --idle-timeout.
    deadline = time.monotonic() + 10 * IDLE_TIMEOUT_S + 5
    after = world_count(address)
    while after != before and time.monotonic() < deadline:
        time.sleep(0.25)
        after = world_count(address)
    return {"worlds_before": before, "worlds_after_kill": after_kill, "worlds_after": after, "next_client_steps": n,
            "idle_timeout_s": IDLE_TIMEOUT_S}


def cycles(server: LocalServer, n: int, warmup: int = 50) -> dict:
    conn = dm_connection.Connection(grpc.insecure_channel(server.address))

    def cycle():
        w = conn.send(pb.CreateWorldRequest()).world_name
        conn.send(pb.JoinWorldRequest(world_name=w))
        conn.send(pb.LeaveWorldRequest())
        conn.send(pb.DestroyWorldRequest(world_name=w))

    for _ in range(warmup):
        cycle()
    rss0 = server.rss_bytes()
    t0 = time.perf_counter()
    for _ in range(n):
        cycle()
    wall = time.perf_counter() - t0
    rss1 = server.rss_bytes()
    conn.close()
    return {"cycles": n, "rss_before_mib": round(rss0 / 2**20, 2), "rss_after_mib": round(rss1 / 2**20, 2),
            "rss_growth_mib": round((rss1 - rss0) / 2**20, 2), "seconds": round(wall, 2)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--binary", default=str(ROOT / "target" / "release" / "hexcpg"))
    ap.add_argument("--out", default=str(ROOT / "docs" / "data" / "load_server.json"))
    ap.add_argument("--clients", type=int, default=32)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--cycles", type=int, default=1000)
    a = ap.parse_args()
    args = ["--threads", "2", "--max-worlds", str(MAX_WORLDS), "--idle-timeout", str(IDLE_TIMEOUT_S)]
    with LocalServer(a.binary, *args) as server:
        print(f"== server {server.address}", flush=True)
        r = {"server_args": args}
        r["concurrent"] = concurrent(server.address, a.clients, a.steps)
        print("== concurrent", r["concurrent"], flush=True)
        r["sigkill"] = sigkill(server.address)
        print("== sigkill", r["sigkill"], flush=True)
        r["cycles"] = cycles(server, a.cycles)
        print("== cycles", r["cycles"], flush=True)
        r["server_alive"] = server.process.poll() is None
    r["passed"] = bool(r["concurrent"]["errors"] == 0 and r["concurrent"]["steps"] == a.clients * a.steps
                       and r["sigkill"]["worlds_after_kill"] == r["sigkill"]["worlds_before"] + 1
                       and r["sigkill"]["worlds_after"] == r["sigkill"]["worlds_before"]
                       and r["sigkill"]["next_client_steps"] > 0 and r["cycles"]["rss_growth_mib"] <= 10.0
                       and r["server_alive"])
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(r, indent=2) + "\n")
    print(f"== passed: {r['passed']} -> {a.out}")
    return 0 if r["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())

"""The server's speed against the in-process env, in the same run (a benchmark, not a test).

Per-step latency (p50/p99) and env steps/s of ``HexCPG-v0`` on obstacles: in-process
(``HexCPGEnv``, one process; alternating with one remote client, the median of ``--repeats``
runs each, and the one-client ratio as the median of the ``--repeats`` adjacent pairs' ratios,
since this machine's speed drifts by tens of percent between runs a few seconds apart), then ``RemoteEnv`` clients of one ``hexcpg serve --threads 2`` on
loopback, 1, 2, 8 and 32 at once (each client its own process, so the clients' Python does not
share a GIL). Targets: 1 client >= 0.8x the in-process env; 8 clients >= 1.7x one client.
Writes ``--out`` (default ``docs/data/bench_server.json``; results.md shows it)::

    .venv/bin/python scripts/bench_server.py
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def run_env(env, steps: int, seed: int) -> list[float]:
    """Step ``env`` ``steps`` times with random actions (a new episode after each end);
    returns each step's seconds."""
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    out = []
    for _ in range(steps):
        a = rng.uniform(-1, 1, 18).astype(np.float32)
        t = time.perf_counter()
        _, _, term, trunc, _ = env.step(a)
        out.append(time.perf_counter() - t)
        if term or trunc:
            env.reset()
    return out


def _client(address: str, steps: int, seed: int, start, q):
    from hexcpg.remote import RemoteEnv
    env = RemoteEnv(address, terrain="obstacles")
    env.reset(seed=seed)
    start.wait()
    t0 = time.perf_counter()
    lat = run_env(env, steps, seed)
    q.put((time.perf_counter() - t0, lat))
    env.close()


def remote(address: str, clients: int, steps: int) -> dict:
    ctx = mp.get_context("spawn")
    start, q = ctx.Event(), ctx.Queue()
    procs = [ctx.Process(target=_client, args=(address, steps, i, start, q)) for i in range(clients)]
    for p in procs:
        p.start()
    time.sleep(2.0 + 0.1 * clients)  # every client connected and reset
    t0 = time.perf_counter()
    start.set()
    results = [q.get(timeout=900) for _ in procs]
    wall = time.perf_counter() - t0
    for p in procs:
        p.join()
    lat = np.concatenate([r[1] for r in results])
    return {"clients": clients, "steps": clients * steps, "seconds": round(wall, 3),
            "steps_per_second": round(clients * steps / wall, 1),
            "latency_ms_p50": round(float(np.percentile(lat, 50)) * 1e3, 3),
            "latency_ms_p99": round(float(np.percentile(lat, 99)) * 1e3, 3)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--binary", default=str(ROOT / "target" / "release" / "hexcpg"))
    ap.add_argument("--out", default=str(ROOT / "docs" / "data" / "bench_server.json"))
    ap.add_argument("--steps", type=int, default=400, help="steps per client (and in-process)")
    ap.add_argument("--clients", default="1,2,8,32")
    ap.add_argument("--repeats", type=int, default=9, help="alternating in-process / one-client runs")
    a = ap.parse_args()
    import hexcpg
    from hexcpg.remote import LocalServer

    local = hexcpg.HexCPGEnv(terrain="obstacles")
    run_env(local, 20, 0)  # warm up

    def in_process() -> dict:
        t0 = time.perf_counter()
        lat = np.asarray(run_env(local, a.steps, 0))
        wall = time.perf_counter() - t0
        return {"clients": 0, "steps": a.steps, "seconds": round(wall, 3),
                "steps_per_second": round(a.steps / wall, 1),
                "latency_ms_p50": round(float(np.percentile(lat, 50)) * 1e3, 3),
                "latency_ms_p99": round(float(np.percentile(lat, 99)) * 1e3, 3)}

    r = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
         "env": "HexCPG-v0, terrain obstacles, control period 0.5 s (120 physics steps a step)",
         "repeats": a.repeats}
    with LocalServer(a.binary, "--threads", "2") as server:
        # The in-process env and one remote client alternate, `repeats` times each (the same
        # episodes and actions); the median run of each is reported.
        pairs = []
        for i in range(a.repeats):
            pairs.append((in_process(), remote(server.address, 1, a.steps)))
            print(f"== repeat {i}: in-process {pairs[-1][0]['steps_per_second']}, "
                  f"1 client {pairs[-1][1]['steps_per_second']} steps/s", flush=True)

        def median(rows):
            return sorted(rows, key=lambda x: x["steps_per_second"])[len(rows) // 2]
        r["in_process"] = median([p[0] for p in pairs])
        r["remote"] = [median([p[1] for p in pairs])]
        r["repeats_steps_per_second"] = [[p[0]["steps_per_second"], p[1]["steps_per_second"]] for p in pairs]
        for k in [int(x) for x in a.clients.split(",") if int(x) != 1]:
            row = remote(server.address, k, a.steps if k <= 8 else max(50, a.steps // 4))
            r["remote"].append(row)
            print("== remote", row, flush=True)
    one = next(x for x in r["remote"] if x["clients"] == 1)
    eight = next((x for x in r["remote"] if x["clients"] == 8), None)
    pair_ratios = sorted(b / a for a, b in r["repeats_steps_per_second"])
    r["pair_ratios_one_client_vs_in_process"] = [round(x, 3) for x in pair_ratios]
    r["ratio_one_client_vs_in_process"] = round(pair_ratios[len(pair_ratios) // 2], 3)
    if eight:
        r["ratio_eight_clients_vs_one"] = round(eight["steps_per_second"] / one["steps_per_second"], 3)
    r["targets"] = {"one_client_vs_in_process": 0.8, "eight_clients_vs_one": 1.7}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(r, indent=2) + "\n")
    print(f"== 1 client / in-process {r['ratio_one_client_vs_in_process']}, "
          f"8 clients / 1 {r.get('ratio_eight_clients_vs_one')} -> {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

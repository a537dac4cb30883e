#!/usr/bin/env python3
"""The table fit of ``hexcpg fit-table`` (issue 35) with its episodes distributed over Ray actors.

The fit itself (the bins, CMA-ES, the copy-instead-of-simulate rule, the race, the dataset) is
the Rust ``hexcpg._core.FitTable``, and the flags are checked by the same Rust code as the
CLI's (``hexcpg._core.fit_table_setup``); this script only ships each batch's episode jobs to
Ray actors (``hexcpg._core.FitWorker``) and their scores back. An episode's score depends only
on its job, so the same flags give the same table as ``hexcpg fit-table``, byte for byte, and
the checkpoint (``DIR/fit-table-checkpoint.json``, written atomically after every batch) is the
same format: either program can resume the other's fit.

    .venv/bin/python scripts/fit_table_ray.py --conditions docs/data/conditions.json \\
        --tuned-tripod policy/data/tuned_tripod.json --out work/fit-table/table.json \\
        --checkpoint-dir work/fit-table --workers 8 --address auto

``ray.init()`` starts a local Ray by default; ``--address`` joins an existing cluster
(``--address auto`` or ``ray://host:10001``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from tqdm import tqdm

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ga_ray import write_atomic  # noqa: E402

CHECKPOINT_FILE = "fit-table-checkpoint.json"


def fail(message: str) -> SystemExit:
    """The CLI's way: one ``error:`` line on stderr, exit status 2."""
    print(f"error: {message}", file=sys.stderr)
    return SystemExit(2)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    # The defaults are `hexcpg fit-table`'s (the registered fit, docs/protocol.md).
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--conditions", required=True)
    p.add_argument("--tuned-tripod", default=None)
    p.add_argument("--fit-seeds", default="1-2")
    p.add_argument("--confirm-seeds", default="3-4")
    p.add_argument("--runs", type=int, default=50)
    p.add_argument("--paths", default="1,2,3")
    p.add_argument("--robot", default="standard")
    p.add_argument("--population", type=int, default=8)
    p.add_argument("--generations", type=int, default=2)
    p.add_argument("--sigma", type=float, default=0.15)
    p.add_argument("--sweeps", type=int, default=2)
    p.add_argument("--alpha", type=float, default=0.10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True)
    p.add_argument("--checkpoint-dir", default=None, help="folder of the checkpoint (default: the output's folder)")
    p.add_argument("--resume", action="store_true")
    p.add_argument("--stop-after", type=int, default=None, help=argparse.SUPPRESS)
    p.add_argument("--workers", type=int, default=2, help="Ray actors (each runs episodes on one thread)")
    p.add_argument("--address", default=None, help="an existing Ray cluster (default: start a local one)")
    p.add_argument("--json", action="store_true", help="print one JSON object with the run's figures")
    p.add_argument("--quiet", action="store_true")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    a = parse_args(argv)
    from hexcpg import _core

    if a.workers < 1:
        raise fail(f"--workers = {a.workers} is out of range: allowed [1, 1024]")
    try:
        paths = [int(t) for t in a.paths.split(",") if t.strip()]
    except ValueError:
        raise fail(f"--paths: {a.paths!r} is not a list of path numbers (1..=3)") from None
    try:
        settings = {
            "conditions": a.conditions, "tuned_tripod": a.tuned_tripod,
            "fit_seeds": _core.parse_seeds("--fit-seeds", a.fit_seeds),
            "confirm_seeds": _core.parse_seeds("--confirm-seeds", a.confirm_seeds),
            "runs": a.runs, "paths": paths, "robot": a.robot, "population": a.population,
            "generations": a.generations, "sigma": a.sigma, "sweeps": a.sweeps, "alpha": a.alpha,
            "seed": a.seed, "out": a.out,
        }
        setup = json.loads(_core.fit_table_setup(json.dumps(settings)))
    except (ValueError, OverflowError) as e:
        raise fail(f"{e}") from None
    config = json.dumps(setup["config"])
    nf, nc = setup["fitting_episodes"], setup["confirming_episodes"]
    out = os.path.abspath(a.out)
    ck_dir = os.path.abspath(a.checkpoint_dir) if a.checkpoint_dir else os.path.dirname(out)
    os.makedirs(ck_dir, exist_ok=True)
    ck = os.path.join(ck_dir, CHECKPOINT_FILE)
    try:
        write_atomic(out + ".probe", "")
        os.unlink(out + ".probe")
    except OSError as e:
        raise fail(f"--out: cannot write {out}: {e}") from None
    if a.resume:
        try:
            with open(ck) as f:
                fit = _core.FitTable.from_checkpoint(f.read(), config, nf, nc)
        except (OSError, ValueError) as e:
            raise fail(f"{ck}: {e}") from None
    else:
        if os.path.exists(ck):
            raise fail(
                f"a checkpoint already exists at {ck}: pass --resume to continue it, or delete it to start again"
            )
        fit = _core.FitTable(config, nf, nc)
    resumed_from = fit.batches

    import ray

    ray.init(address=a.address, num_cpus=None if a.address else a.workers,
             include_dashboard=False, logging_level="ERROR", log_to_driver=False)

    @ray.remote(num_cpus=1)
    class EpisodeWorker:
        """The fit's episodes, built once; runs chunks of jobs on one thread."""

        def __init__(self, config_json: str):
            from hexcpg import _core as core

            self.worker = core.FitWorker(config_json)

        def run(self, jobs_json: str) -> str:
            return self.worker.run(jobs_json, threads=1)

    workers = [EpisodeWorker.remote(config) for _ in range(a.workers)]
    ray.get([w.run.remote("[]") for w in workers])
    t0 = time.perf_counter()
    simulated, done_here = 0, 0
    try:
        while not fit.done:
            if a.stop_after is not None and done_here >= a.stop_after:
                break
            label = fit.describe()
            jobs = json.loads(fit.ask_jobs())
            bar = tqdm(total=len(jobs), desc=label, unit="episodes", disable=a.quiet or a.json, file=sys.stderr)
            # Small chunks keep every actor busy; the order is restored before `tell`.
            chunk = max(1, len(jobs) // (a.workers * 8))
            parts = [jobs[i:i + chunk] for i in range(0, len(jobs), chunk)]
            futures = [workers[k % len(workers)].run.remote(json.dumps(part)) for k, part in enumerate(parts)]
            scores = []
            for part, res in zip(parts, ray.get(futures)):
                scores.extend(json.loads(res))
                bar.update(len(part))
            bar.close()
            fit.tell(json.dumps(scores))
            write_atomic(ck, fit.checkpoint_json())
            simulated += len(jobs)
            done_here += 1
    finally:
        ray.shutdown()
    wall = max(time.perf_counter() - t0, 1e-9)
    start, final, changed = fit.outcome()
    finished = fit.done
    if finished:
        write_atomic(out, fit.dataset_json(setup["command"]))
        os.unlink(ck)
    report = {
        "out": a.out, "finished": finished, "resumed_from_batch": resumed_from,
        "episodes_simulated": simulated, "wall_seconds": wall, "start_successes": list(start),
        "final_successes": list(final), "changed_bins": list(changed), "log": json.loads(fit.log_json()),
        "command": setup["command"], "episodes_per_second": simulated / wall, "workers": a.workers,
    }
    if a.json:
        print(json.dumps(report))
    else:
        print(f"fit-table on {a.workers} Ray workers: {simulated} episodes in {wall:.1f} s "
              f"({simulated / wall:.2f} episodes/s); successes (fitting, confirming): start {list(start)}, "
              f"table {list(final)}; bins changed {list(changed)}"
              + (f" -> {a.out}" if finished else f" (stopped; resume with --resume from {ck})"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

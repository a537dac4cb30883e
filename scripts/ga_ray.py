#!/usr/bin/env python3
"""The GA sweep of ``hexcpg ga`` with its rollouts distributed over Ray actors.

The sweep itself (every GA's state, selection, crossover, mutation, the dataset) is the Rust
``hexcpg._core.GASweep``; this script only ships each generation's rollout jobs to Ray actors
and their outcomes back. A rollout's result depends only on its job, so the same flags give
the same dataset as ``hexcpg ga``, byte for byte, and the checkpoint file
(``DIR/ga-checkpoint.json``, written atomically after every generation) is the same format:
either program can resume the other's run.

    .venv/bin/python scripts/ga_ray.py --heights 0,0.05 --curvatures 0,0.4 \\
        --population 8 --generations 4 --fields 2 --seconds 3 --out /tmp/ds.json --workers 2

``ray.init()`` starts a local Ray by default; ``--address`` joins an existing cluster
(``--address auto`` or ``ray://host:10001``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

from tqdm import tqdm


def _floats(flag: str, text: str) -> list[float]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise SystemExit(f"error: {flag}: the list is empty: give comma-separated numbers")
    out = []
    for t in items:
        try:
            out.append(float(t))
        except ValueError:
            raise SystemExit(f"error: {flag}: {t!r} is not a number") from None
    return out


def write_atomic(path: str, text: str) -> None:
    """Temp file in the same folder, fsync, rename: a crash leaves the old file or the new."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix="." + os.path.basename(path) + ".")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from hexcpg import _core

    # The defaults are the Rust sweep's (`SweepConfig::default()`, the paper's budget), as in `hexcpg ga`.
    d = json.loads(_core.default_sweep_config_json())
    join = lambda xs: ",".join(str(x) for x in xs)  # noqa: E731
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--heights", default=join(d["heights"]))
    p.add_argument("--curvatures", default=join(d["curvatures"]))
    p.add_argument("--robots", default=join(d["robots"]))
    p.add_argument("--population", type=int, default=d["ga"]["population"])
    p.add_argument("--generations", type=int, default=d["ga"]["generations"])
    p.add_argument("--fields", type=int, default=d["fields"])
    p.add_argument("--seconds", type=float, default=d["seconds"])
    p.add_argument("--seed", type=int, default=d["seed"])
    p.add_argument("--keep", type=int, default=None, help=f"default: {d['keep']}, or the population when smaller")
    p.set_defaults(default_keep=d["keep"])
    p.add_argument("--elite", type=int, default=d["ga"]["elite"])
    p.add_argument("--density", type=float, default=d["density"])
    p.add_argument("--fall-penalty", type=float, default=d["fall_penalty"],
                   help="m subtracted per fall (0 = the paper's fitness)")
    p.add_argument("--out", required=True)
    p.add_argument("--checkpoint", default=None, help="folder of ga-checkpoint.json (default: the dataset's folder)")
    p.add_argument("--resume", action="store_true")
    p.add_argument("--workers", type=int, default=2, help="Ray actors (each runs rollouts on one thread)")
    p.add_argument("--address", default=None, help="an existing Ray cluster (default: start a local one)")
    p.add_argument("--json", action="store_true", help="print one JSON object with the run's figures")
    p.add_argument("--quiet", action="store_true")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from hexcpg import _core

    robots = [r.strip() for r in args.robots.split(",") if r.strip()]
    if not robots:
        raise SystemExit("error: --robots: the list is empty")
    if args.workers < 1:
        raise SystemExit(f"error: --workers = {args.workers} is out of range: allowed [1, 1024]")
    overrides = {
        "heights": _floats("--heights", args.heights),
        "curvatures": _floats("--curvatures", args.curvatures),
        "robots": robots,
        "ga": {"population": args.population, "generations": args.generations, "elite": args.elite},
        "fields": args.fields,
        "seconds": args.seconds,
        "density": args.density,
        "fall_penalty": args.fall_penalty,
        "seed": args.seed,
        "keep": args.keep if args.keep is not None else min(args.default_keep, args.population),
    }
    try:
        config = _core.sweep_config(json.dumps(overrides))
    except ValueError as e:
        raise SystemExit(f"error: --{str(e).replace('_', '-', 1)}") from None
    out = os.path.abspath(args.out)
    ck_dir = os.path.abspath(args.checkpoint) if args.checkpoint else os.path.dirname(out)
    os.makedirs(ck_dir, exist_ok=True)
    ck = os.path.join(ck_dir, "ga-checkpoint.json")
    try:
        write_atomic(out + ".probe", "")
        os.unlink(out + ".probe")
    except OSError as e:
        raise SystemExit(f"error: --out: cannot write {out}: {e}") from None
    if args.resume:
        try:
            with open(ck) as f:
                sweep = _core.GASweep.from_checkpoint(f.read(), config)
        except (OSError, ValueError) as e:
            raise SystemExit(f"error: {ck}: {e}") from None
    else:
        if os.path.exists(ck):
            raise SystemExit(
                f"error: a checkpoint already exists at {ck}: pass --resume to continue it, or delete it"
            )
        sweep = _core.GASweep(config)
    resumed_from = sweep.generation

    import ray

    ray.init(address=args.address, num_cpus=None if args.address else args.workers,
             include_dashboard=False, logging_level="ERROR", log_to_driver=False)

    @ray.remote(num_cpus=1)
    class RolloutWorker:
        """Runs chunks of rollout jobs on one thread."""

        def run(self, jobs_json: str) -> str:
            from hexcpg import _core as core

            return core.evaluate_jobs(jobs_json, threads=1)

    workers = [RolloutWorker.remote() for _ in range(args.workers)]
    # Start every actor (process start-up and import) before the clock starts.
    ray.get([w.run.remote("[]") for w in workers])
    r0, s0 = sweep.rollouts, sweep.physics_steps
    t0 = time.perf_counter()
    gens = args.generations
    bar = tqdm(total=gens, initial=sweep.generation, desc="GA generations", unit="gen",
               disable=args.quiet or args.json, file=sys.stderr)
    try:
        while not sweep.done:
            jobs = json.loads(sweep.ask_jobs())
            # Small chunks keep every actor busy; the order is restored before `tell`.
            chunk = max(1, len(jobs) // (args.workers * 8))
            parts = [jobs[i:i + chunk] for i in range(0, len(jobs), chunk)]
            futures = [workers[k % len(workers)].run.remote(json.dumps(part)) for k, part in enumerate(parts)]
            outcomes = []
            for res in ray.get(futures):
                outcomes.extend(json.loads(res))
            sweep.tell(json.dumps(jobs), json.dumps(outcomes))
            write_atomic(ck, sweep.checkpoint_json())
            best, mean = sweep.last_stats()
            wall = max(time.perf_counter() - t0, 1e-9)
            bar.set_postfix(best=f"{best:.3f}", mean=f"{mean:.3f}",
                            rollouts_per_s=f"{(sweep.rollouts - r0) / wall:.1f}")
            bar.update(1)
    finally:
        bar.close()
        ray.shutdown()
    wall = max(time.perf_counter() - t0, 1e-9)
    write_atomic(out, sweep.dataset_json())
    os.unlink(ck)
    rollouts = sweep.rollouts - r0
    steps = sweep.physics_steps - s0
    report = {
        "out": out, "runs": sweep.runs, "rollouts": rollouts, "physics_steps": steps,
        "wall_seconds": wall, "rollouts_per_s": rollouts / wall, "physics_steps_per_s": steps / wall,
        "workers": args.workers, "resumed_from_generation": resumed_from,
    }
    if args.json:
        print(json.dumps(report))
    else:
        print(f"wrote {out}: {rollouts} rollouts on {args.workers} Ray workers in {wall:.1f} s "
              f"({rollouts / wall:.1f} rollouts/s, {steps / wall:.0f} physics steps/s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Python `query_path` throughput with 1 and 2 threads beside the Rust in-process figure,
measured in the same run on the same tasks and library.

    python tools/python/bench_query.py [--library FILE] [--cases 20] [--rounds 3] [--seed 7]

Tasks: seeded coupler paths of random crank-rocker four-bars (100 points, random similarity
and start, 0.2% noise), half closed loops and half open 40% portions. The Rust figure comes
from `cargo run --release --example query_throughput` (tools/query_throughput.rs), which
times `query_path` in process on the same tasks; both sides open the library, load its trees
and answer every task once before timing. Per-query latencies are medians over every call;
throughput is queries over the wall time of the whole timed run.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

import kinatlas

ROOT = Path(__file__).resolve().parents[2]


def crank_rocker(rng):
    """Random crank-rocker link lengths (ground, crank, coupler, rocker), ratios within 5,
    with the crank shortest and s + l < p + q (Grashof), so the crank turns fully."""
    while True:
        ground, crank, coupler, rocker = rng.uniform(1.0, 5.0, 4)
        s, l = min(ground, coupler, rocker), max(ground, coupler, rocker)
        p_q = ground + coupler + rocker - s - l
        if crank < s and crank + l < s + p_q:
            return ground, crank, coupler, rocker


def coupler_path(rng, closed, points=100):
    """A four-bar's coupler-point path: the whole loop, or 40% of it; placed at random."""
    ground, crank, coupler, rocker = crank_rocker(rng)
    u, v = rng.uniform(-2.0, 2.0, 2)
    start = rng.uniform(0.0, 2 * np.pi)
    span = 2 * np.pi if closed else 0.4 * 2 * np.pi
    phi = start + span * np.arange(points) / (points if closed else points - 1)
    a = np.c_[crank * np.cos(phi), crank * np.sin(phi)]
    b0 = np.array([ground, 0.0])
    d = b0 - a
    dist = np.hypot(d[:, 0], d[:, 1])
    along = (coupler**2 - rocker**2 + dist**2) / (2 * dist)
    h = np.sqrt(np.maximum(coupler**2 - along**2, 0.0))
    b = a + (along[:, None] * d + h[:, None] * np.c_[-d[:, 1], d[:, 0]]) / dist[:, None]
    ex = (b - a) / coupler
    p = a + u * ex + v * np.c_[-ex[:, 1], ex[:, 0]]
    angle, scale = rng.uniform(0, 2 * np.pi), rng.uniform(0.5, 20.0)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    p = scale * p @ rotation.T + rng.uniform(-50.0, 50.0, 2)
    size = np.ptp(p, axis=0).max()
    return p + rng.normal(0.0, 0.002 * size, p.shape)


def python_run(lib, tasks, threads, rounds):
    """Answers every task `rounds` times from `threads` threads; per-call latencies, ms,
    and queries per second over the run."""
    jobs = [tasks[i % len(tasks)] for i in range(len(tasks) * rounds)]
    lock = threading.Lock()
    times = []

    def worker():
        while True:
            with lock:
                if not jobs:
                    return
                points, closed = jobs.pop()
            t = time.perf_counter()
            lib.query_path(points, closed=closed)
            elapsed = (time.perf_counter() - t) * 1e3
            with lock:
                times.append(elapsed)

    pool = [threading.Thread(target=worker) for _ in range(threads)]
    start = time.perf_counter()
    for t in pool:
        t.start()
    for t in pool:
        t.join()
    wall = time.perf_counter() - start
    return times, len(times) / wall


def rust_run(library, task_file, threads, rounds):
    env = dict(os.environ)
    command = [
        "cargo", "run", "--quiet", "--release", "--example", "query_throughput", "--",
        "--library", str(library), "--tasks", str(task_file),
        "--threads", str(threads), "--rounds", str(rounds),
    ]
    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"the Rust figure failed: {done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--library", help="library file (default: the default library)")
    parser.add_argument("--cases", type=int, default=20, help="paths of each kind")
    parser.add_argument("--rounds", type=int, default=3, help="times each task is answered")
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()

    library = Path(args.library) if args.library else Path(kinatlas.default_library())
    if not library.exists():
        sys.exit(f"no library at {library}: build it with `kinatlas build` first")
    rng = np.random.default_rng(args.seed)
    tasks = [(coupler_path(rng, closed), closed) for closed in (True, False) for _ in range(args.cases)]

    with tempfile.TemporaryDirectory() as folder:
        task_file = Path(folder) / "tasks.json"
        task_file.write_text(
            json.dumps([{"points": p.tolist(), "closed": c} for p, c in tasks])
        )
        t = time.perf_counter()
        lib = kinatlas.Library.open(library)
        for points, closed in tasks:  # loads the trees, warms the caches
            lib.query_path(points, closed=closed)
        print(f"library   {lib.info()['entries']} entries ({library}); "
              f"opened and warmed in {time.perf_counter() - t:.2f} s")
        print(f"tasks     {len(tasks)} paths x {args.rounds} rounds per run\n")
        print("threads  rust ms/query  python ms/query  ratio   rust q/s  python q/s  ratio")
        for threads in (1, 2):
            rust = rust_run(library, task_file, threads, args.rounds)
            times, qps = python_run(lib, tasks, threads, args.rounds)
            py_median = float(np.median(times))
            print(
                f"{threads:>7}  {rust['median_ms']:>13.2f}  {py_median:>15.2f}  "
                f"{py_median / rust['median_ms']:>5.3f}  {rust['queries_per_second']:>9.1f}  "
                f"{qps:>10.1f}  {qps / rust['queries_per_second']:>5.3f}"
            )


if __name__ == "__main__":
    main()

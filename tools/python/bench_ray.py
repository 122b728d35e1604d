"""kinatlas.ray on a local Ray runtime: the N-shard build as Ray tasks against the plain
build, and the query service's latency against the single file and the set opened from
files, on the shipped path and motion examples.

    RAY_USAGE_STATS_ENABLED=0 python tools/python/bench_ray.py [--preset tiny] [--shards 4]
        [--cpus 2] [--rounds 5]

Each build is timed once, start to last file written (the Ray build includes fetching the
shards from the object store and writing them and the manifest, not starting Ray). Query latencies are medians of `--rounds` calls per example,
after one untimed call that loads the trees; every answer is checked equal to the single
file's (timing and file fields aside).
"""

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

# The installed package, not its sources beside this script.
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]


import kinatlas  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "library" / "examples"
IGNORED = {"elapsed_ms", "seconds", "build_seconds", "file", "library"}


def plain(doc):
    if isinstance(doc, dict):
        return {k: plain(v) for k, v in doc.items() if k not in IGNORED}
    if isinstance(doc, list):
        return [plain(v) for v in doc]
    return doc


def median_ms(call, rounds):
    call()
    times = []
    for _ in range(rounds):
        started = time.perf_counter()
        call()
        times.append((time.perf_counter() - started) * 1e3)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="tiny")
    parser.add_argument("--shards", type=int, default=4)
    parser.add_argument("--cpus", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()

    import ray

    import kinatlas.ray as kray

    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    ray.init(num_cpus=args.cpus, include_dashboard=False, log_to_driver=False)
    with tempfile.TemporaryDirectory() as folder:
        single = Path(folder) / "single.sqlite"
        started = time.perf_counter()
        kinatlas.build(args.preset, single, threads=args.cpus)
        plain_s = time.perf_counter() - started
        manifest = Path(folder) / "set.toml"
        started = time.perf_counter()
        kray.build_shards(args.preset, args.shards, manifest)
        ray_s = time.perf_counter() - started
        print(
            f"build {args.preset}: plain ({args.cpus} threads) {plain_s:.2f} s; "
            f"{args.shards} shards as Ray tasks on {args.cpus} CPUs {ray_s:.2f} s "
            f"({ray_s / plain_s:.2f}x)"
        )

        whole = kinatlas.Library.open(single)
        files = kinatlas.Library.open(manifest)
        cases = [
            ("query_path", "table6.2-closed.csv", {}),
            ("query_motion", "ch7.6-crank-rocker-motion.csv", {"grid": 24}),
        ]
        # The actors share the runtime's CPUs.
        with kray.ShardService(manifest, num_cpus=min(1, args.cpus / args.shards)) as service:
            for method, name, options in cases:
                data = kinatlas.read_task(EXAMPLES / name)
                answers = [getattr(lib, method)(data, **options) for lib in (whole, files, service)]
                assert all(plain(a) == plain(answers[0]) for a in answers), name
                times = [
                    median_ms(lambda lib=lib: getattr(lib, method)(data, **options), args.rounds)
                    for lib in (whole, files, service)
                ]
                print(
                    f"{method} {name}: single file {times[0]:.1f} ms, "
                    f"{args.shards}-shard set from files {times[1]:.1f} ms, "
                    f"Ray service {times[2]:.1f} ms ({times[2] / times[0]:.2f}x the file); "
                    "answers identical"
                )
    ray.shutdown()


if __name__ == "__main__":
    main()

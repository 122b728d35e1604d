"""kinatlas.ray's query service on local multi-node Ray clusters (``ray.cluster_utils``):
throughput in queries per second with the shards' actors spread over 1, 2 and 4 worker
nodes, against the single file queried in this process.

    RAY_USAGE_STATS_ENABLED=0 python tools/python/bench_cluster.py [--preset tiny]
        [--shards 4] [--nodes 1,2,4] [--clients 4] [--rounds 3]

The library is built once as a single file and once as ``--shards`` shards with a
manifest (in a temporary folder this process owns); each cluster (a head running only
this driver, and N worker nodes of ``ceil(shards / N)`` CPUs, one per actor) serves the
set read from there (``ShardService(manifest)``: the shards go to the actors through the
object store). A round sends a batch of queries (the shipped closed-path example, or the
crank-rocker motion with ``grid=24``) from ``--clients`` threads sharing one library at
once; throughput is the batch over the round's wall time, the median of ``--rounds``
rounds after one untimed round. Every answer is checked equal to the single file's
(timing and file fields aside). All the nodes share this machine's cores: more nodes
spread the actors, not the CPU.
"""

import argparse
import math
import os
import statistics
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

# The installed package, not its sources beside this script.
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]


import kinatlas  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "library" / "examples"
IGNORED = {"elapsed_ms", "seconds", "build_seconds", "file", "library"}

CASES = [
    ("query_path", "table6.2-closed.csv", {}, 16),
    ("query_motion", "ch7.6-crank-rocker-motion.csv", {"grid": 24}, 4),
]


def plain(doc):
    if isinstance(doc, dict):
        return {k: plain(v) for k, v in doc.items() if k not in IGNORED}
    if isinstance(doc, list):
        return [plain(v) for v in doc]
    return doc


def throughput(library, method, data, options, batch, clients, rounds, expected):
    """Median queries per second of ``batch`` queries from ``clients`` threads."""
    call = getattr(library, method)
    rates = []
    with ThreadPoolExecutor(clients) as pool:
        for r in range(rounds + 1):
            started = time.perf_counter()
            answers = list(pool.map(lambda _: call(data, **options), range(batch)))
            seconds = time.perf_counter() - started
            assert all(plain(a) == expected for a in answers), method
            if r:
                rates.append(batch / seconds)
    return statistics.median(rates)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="tiny")
    parser.add_argument("--shards", type=int, default=4)
    parser.add_argument("--nodes", default="1,2,4")
    parser.add_argument("--clients", type=int, default=4)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    nodes = [int(n) for n in args.nodes.split(",")]

    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    import ray
    from ray.cluster_utils import Cluster

    import kinatlas.ray as kray

    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        single = folder / "single.sqlite"
        kinatlas.build(args.preset, single)
        files = [
            folder / f"set.shard-{i}-of-{args.shards}.sqlite" for i in range(1, args.shards + 1)
        ]
        for i, f in enumerate(files, start=1):
            kinatlas.build(args.preset, f, shard=f"{i}/{args.shards}")
        manifest = folder / "set.toml"
        kinatlas.write_shard_set(manifest, files)
        whole = kinatlas.Library.open(single)
        work = [(m, kinatlas.read_task(EXAMPLES / n), o, b) for m, n, o, b in CASES]
        expected = [plain(getattr(whole, m)(d, **o)) for m, d, o, _ in work]

        def rates(library):
            return [
                throughput(library, m, d, o, b, args.clients, args.rounds, e)
                for (m, d, o, b), e in zip(work, expected)
            ]

        rows = [("single file, this process", rates(whole))]
        rows.append(
            (
                f"{args.shards}-shard set from files, this process",
                rates(kinatlas.Library.open(manifest)),
            )
        )
        for n in nodes:
            cluster = Cluster(
                initialize_head=True, head_node_args={"num_cpus": 0, "include_dashboard": False}
            )
            for i in range(n):
                local = folder / f"cluster-{n}-node-{i}"
                local.mkdir()
                cluster.add_node(
                    num_cpus=math.ceil(args.shards / n),
                    env_vars={"TMPDIR": str(local), "KINATLAS_RAY_DIR": str(local)},
                )
            cluster.wait_for_nodes()
            ray.init(address=cluster.address, log_to_driver=False)
            with kray.ShardService(manifest) as service:
                spread = len({w["node"] for w in service.where()})
                rows.append(
                    (
                        f"Ray service, {n} worker node{'s' if n > 1 else ''} ({spread} used)",
                        rates(service),
                    )
                )
            ray.shutdown()
            cluster.shutdown()

    print(
        f"{args.preset} preset, {args.shards} shards, {args.clients} client threads, "
        f"median of {args.rounds} rounds; answers identical"
    )
    header = " | ".join(
        f"{m} {n}{' grid=' + str(o['grid']) if o else ''} (q/s)" for m, n, o, _ in CASES
    )
    print(f"| | {header} |")
    print("|---|" + "---|" * len(CASES))
    base = rows[0][1]
    for name, values in rows:
        cells = " | ".join(f"{v:.2f} ({v / b:.2f}x)" for v, b in zip(values, base))
        print(f"| {name} | {cells} |")


if __name__ == "__main__":
    main()

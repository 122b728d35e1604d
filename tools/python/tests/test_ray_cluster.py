"""kinatlas.ray on a local multi-node Ray cluster (``ray.cluster_utils.Cluster``): a head
that runs nothing but the driver, and three worker nodes, each with its own private
folder as its processes' local storage (``TMPDIR`` and ``KINATLAS_RAY_DIR`` of its
raylet and workers). The shards are built on the workers and travel through the object
store only; the service's actors hold them in their own node's folder; a worker node
removed mid-service has its actors restarted elsewhere, and the answers stay the single
file's. Skipped only when ray is not installed."""

import os
import time

import pytest

ray = pytest.importorskip("ray")
cluster_utils = pytest.importorskip("ray.cluster_utils")

import kinatlas  # noqa: E402
import kinatlas.ray as kray  # noqa: E402
from conftest import read_task  # noqa: E402
from test_ray import assert_no_actor_left  # noqa: E402
from test_shards import assert_same_library, same_answer  # noqa: E402

WORKERS = 3


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """The cluster, its worker nodes and each one's private folder, and the driver
    connected to it."""
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    started = time.perf_counter()
    cluster = cluster_utils.Cluster(
        initialize_head=True,
        head_node_args={
            "num_cpus": 0,
            "include_dashboard": False,
            # A node that stops answering is declared dead within about 2 s.
            "_system_config": {
                "health_check_initial_delay_ms": 0,
                "health_check_period_ms": 500,
                "health_check_timeout_ms": 500,
                "health_check_failure_threshold": 4,
            },
        },
    )
    workers = {}
    for i in range(WORKERS):
        folder = tmp_path_factory.mktemp(f"node-{i}")
        node = cluster.add_node(
            num_cpus=3,
            env_vars={"TMPDIR": str(folder), "KINATLAS_RAY_DIR": str(folder)},
        )
        workers[node.node_id] = (node, folder)
    cluster.wait_for_nodes()
    ray.init(address=cluster.address, log_to_driver=False)
    print(f"\ncluster of a head and {WORKERS} workers up in {time.perf_counter() - started:.1f} s")
    yield cluster, workers
    ray.shutdown()
    cluster.shutdown()


def held_in_own_folder(placed, workers):
    """Every shard is held in the private folder of the node its actor runs on."""
    for where in placed:
        assert where["node"] in workers, where
        folder = workers[where["node"]][1]
        assert os.path.dirname(os.path.dirname(where["path"])) == str(folder), where


def test_a_sharded_build_and_service_across_nodes_survive_a_lost_node(cluster, tiny, tmp_path):
    cluster, workers = cluster
    started = time.perf_counter()
    shards = kray.build_shards("tiny", 4)
    print(f"4-shard build across the workers: {time.perf_counter() - started:.1f} s")
    # Built on the workers (the head runs nothing), on more than one, with no driver path:
    # the shards are bytes in the object store, and the workers' folders are left empty.
    built_on = [s["node"] for s in shards.summaries]
    assert set(built_on) <= set(workers) and len(set(built_on)) > 1, built_on
    assert shards.manifest is None
    assert all(list(folder.iterdir()) == [] for _, folder in workers.values())
    # Saved by the driver, the set is the single file's library.
    saved = tmp_path / "set.toml"
    shards.save(saved)
    files = kinatlas.shard_set_files(saved)
    assert_same_library(files, tiny.path)

    path = read_task("table6.2-closed.csv")
    motion = read_task("ch7.6-crank-rocker-motion.csv")
    expected_path = tiny.query_path(path, k=3)
    expected_motion = tiny.query_motion(motion, grid=24)
    service = kray.ShardService(shards)
    try:
        placed = service.where()
        held_in_own_folder(placed, workers)
        assert len({w["node"] for w in placed}) > 1, placed
        assert same_answer(service.query_path(path, k=3), expected_path)
        assert same_answer(service.query_motion(motion, grid=24), expected_motion)

        # The worker holding the most shards is lost, mid-service.
        counts = {}
        for w in placed:
            counts[w["node"]] = counts.get(w["node"], 0) + 1
        lost = max(counts, key=counts.get)
        started = time.perf_counter()
        cluster.remove_node(workers[lost][0], allow_graceful=False)
        # The query waits for the lost shards' actors to start elsewhere.
        assert same_answer(service.query_path(path, k=3), expected_path)
        print(
            f"query through the loss of a node holding {counts[lost]} of 4 shards: "
            f"{time.perf_counter() - started:.1f} s"
        )
        assert same_answer(service.query_motion(motion, grid=24), expected_motion)
        moved = service.where()
        assert lost not in {w["node"] for w in moved}
        held_in_own_folder(moved, workers)
    finally:
        service.close()
    assert_no_actor_left()

    # The saved set, read by the driver from its own folder, served across the nodes left.
    with kray.ShardService(saved) as service:
        held_in_own_folder(service.where(), workers)
        assert same_answer(service.query_path(path, k=3), expected_path)
    assert_no_actor_left()

"""Executors: the registry, and the Dask executor on a LocalCluster of two workers gives the
process pool's table, without losing a run when a worker is killed mid-sweep."""

import os
import signal

import pytest

from sharedtable.errors import SharedTableError
from sharedtable.experiments.executors import EXECUTORS, make_executor
from sharedtable.experiments.runner import WALL_CLOCK_COLUMNS, run_experiment
from sharedtable.experiments.spec import load_experiment

distributed = pytest.importorskip("distributed")


def _deterministic(df):
    return df[[c for c in df.columns if c not in WALL_CLOCK_COLUMNS]]


@pytest.fixture(scope="module")
def experiment():
    return load_experiment("paper", runs=5, layouts=["fig2"])


@pytest.fixture(scope="module")
def process_table(experiment, tmp_path_factory):
    rep = run_experiment(experiment, tmp_path_factory.mktemp("proc"), jobs=2, progress=False)
    assert rep.executed == 10 and rep.executor == "process"
    return rep.results


def test_registry_names_the_executors():
    assert EXECUTORS.names() == ("process", "dask")
    with pytest.raises(SharedTableError, match="unknown executor"):
        make_executor("spark", 2)
    with pytest.raises(SharedTableError, match="--scheduler needs --executor dask"):
        make_executor("process", 2, "tcp://127.0.0.1:8786")


def test_dask_local_cluster_gives_the_process_pools_table(experiment, process_table, tmp_path):
    rep = run_experiment(experiment, tmp_path, jobs=2, progress=False, executor="dask")
    assert rep.executed == 10 and rep.jobs == 2 and rep.executor == "dask"
    assert _deterministic(rep.results).equals(_deterministic(process_table))
    again = run_experiment(experiment, tmp_path, jobs=2, progress=False, executor="dask")
    assert again.executed == 0 and again.reused == 10  # resume: nothing to run


def test_killing_a_worker_loses_no_run(experiment, process_table, tmp_path):
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        pids = client.run(os.getpid)
        killed = []

        def kill_one(row):
            if killed:
                return
            busy = [w for w, tasks in client.processing().items() if tasks]
            victim = busy[0] if busy else next(iter(pids))
            os.kill(pids[victim], signal.SIGKILL)
            killed.append(victim)

        rep = run_experiment(
            experiment,
            tmp_path,
            progress=False,
            executor="dask",
            scheduler=cluster.scheduler_address,
            on_row=kill_one,
        )
        assert killed
        assert pids[killed[0]] not in client.run(os.getpid).values()  # it did die
    df = rep.results
    assert len(df) == 10 and df["run_id"].is_unique
    assert _deterministic(df).equals(_deterministic(process_table))


def test_unreachable_scheduler_is_one_error(experiment, tmp_path, monkeypatch):
    from sharedtable.experiments import dask_executor

    monkeypatch.setattr(dask_executor, "CONNECT_TIMEOUT_S", 1.0)
    with pytest.raises(SharedTableError, match="cannot reach the Dask scheduler"):
        run_experiment(
            experiment,
            tmp_path,
            progress=False,
            executor="dask",
            scheduler="tcp://127.0.0.1:9",
        )

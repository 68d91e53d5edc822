"""A real Dask cluster on this machine, for the tests that run a study on Dask and compare it with local processes."""

import pytest


def local_cluster():
    """A distributed.LocalCluster (a context manager) of two worker processes of one thread each, on the loopback,
    without a dashboard; the test is skipped where the distributed package is not installed."""
    distributed = pytest.importorskip("distributed")
    return distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                    dashboard_address=None)

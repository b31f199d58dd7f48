"""Markers of the runner's tests (registered here, so pyproject.toml keeps to the build)."""


def pytest_configure(config) -> None:
    config.addinivalue_line(
        "markers", "cluster: starts a multi-node ray.cluster_utils.Cluster (about 30 s; keep at most one in the default run)")

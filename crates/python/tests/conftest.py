"""Shared fixtures: the repository, the `afford` command line, small data."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

CRATE = pathlib.Path(__file__).resolve().parents[1]
REPO = CRATE.parents[1]


@pytest.fixture(scope="session")
def afford_bin():
    """The `afford` command-line tool of this repository: $AFFORD_BIN, or
    built with `cargo build --bin afford` (a no-op when it is up to date)."""
    given = os.environ.get("AFFORD_BIN")
    if given:
        return pathlib.Path(given)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    subprocess.run(["cargo", "build", "--quiet", "--bin", "afford"], cwd=REPO, check=True)
    return target / "debug" / "afford"


@pytest.fixture(scope="session")
def three_class():
    import afford

    return afford.three_class_dual_view(3)


@pytest.fixture
def blobs():
    from sklearn.datasets import make_blobs
    from sklearn.preprocessing import StandardScaler

    X, y = make_blobs(n_samples=240, centers=3, n_features=4, random_state=1)
    return np.ascontiguousarray(StandardScaler().fit_transform(X)), y

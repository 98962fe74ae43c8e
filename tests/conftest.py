import numpy as np
import pytest
from hypothesis import settings

from sharedtable import kernels
from sharedtable.conflicts import ConflictModel
from sharedtable.layout import load_layout

# Property tests draw the same examples on every run (CI must not depend on luck).
settings.register_profile("sharedtable", derandomize=True, deadline=None)
settings.load_profile("sharedtable")


@pytest.fixture(scope="session")
def layouts():
    return {name: load_layout(name) for name in ("fig2", "easy", "hard")}


@pytest.fixture(scope="session")
def models(layouts):
    return {name: ConflictModel.for_layout(lay) for name, lay in layouts.items()}


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="module")
def compiled():
    """The kernels compiled (skips without numba, or with SHAREDTABLE_JIT=0)."""
    pytest.importorskip("numba")
    if not kernels.load():
        pytest.skip("kernels kept interpreted (SHAREDTABLE_JIT=0)")
    return kernels

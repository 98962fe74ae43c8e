import pytest

from sharedtable.layout import load_layout
from sharedtable.robots.placement import nominal_placement
from sharedtable.robots.primitive import PrimitivePlanner


@pytest.fixture(scope="session")
def hard():
    return load_layout("hard")


@pytest.fixture(scope="session")
def planner(hard):
    return PrimitivePlanner(hard.geometry, nominal_placement(hard.geometry))

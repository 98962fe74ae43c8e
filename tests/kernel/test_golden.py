"""Every entry point gives the seeded metrics recorded before the turn kernel (issue 13)."""

from __future__ import annotations

import json

import pytest
from golden import GOLDEN, compute

SECTIONS = ("play", "simulate", "env", "reproduce")


@pytest.fixture(scope="module")
def now() -> dict:
    return json.loads(json.dumps(compute(), sort_keys=True))


@pytest.fixture(scope="module")
def recorded() -> dict:
    return json.loads(GOLDEN.read_text())


@pytest.mark.parametrize("section", SECTIONS)
def test_entry_point_metrics_unchanged(section, now, recorded):
    assert now[section].keys() == recorded[section].keys()
    for key, entry in recorded[section].items():
        # Every recorded metric keeps its value; metrics added since may appear beside them.
        got = {k: now[section][key].get(k) for k in entry}
        assert got == entry, f"{section} {key}"

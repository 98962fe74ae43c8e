"""1,000 episodes on seeded random layouts finish: no time-limit failure, no collision (issue 10).

250 layouts of ``random:250:7`` x both robots x 2 seeds, the stochastic human, through the
experiment runner on all cores (the livelock of issue 10 was a human ending its retreat inside
the stopped robot's resume distance; see ``docs/simulation.md``).
"""

import pytest

from sharedtable.experiments.runner import run_experiment
from sharedtable.experiments.spec import load_experiment


@pytest.mark.slow
def test_a_thousand_random_layout_episodes_finish(tmp_path):
    exp = load_experiment("heldout", layouts=["random:250:7"], runs=2)
    df = run_experiment(exp, tmp_path, jobs=0, progress=False).results
    assert len(df) == 1000
    assert set(df["robot"]) == {"task-oriented", "supportive"}
    assert df["failed"].sum() == 0
    assert df["collisions"].sum() == 0
    assert df["all_placed"].all()

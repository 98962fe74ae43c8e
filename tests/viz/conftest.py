import matplotlib
import numpy as np
import pytest

from sharedtable.conflicts import ConflictModel
from sharedtable.kernel import run_episode
from sharedtable.policies import make_human_policy, make_robot_policy
from sharedtable.sim.world import World

matplotlib.use("Agg")


@pytest.fixture(scope="session")
def fig2_episode(layouts):
    """The fig2 layout and one logged episode on it (exact planner, seed 0)."""
    lay = layouts["fig2"]
    model = ConflictModel.for_layout(lay)
    world = World(lay, planner="exact", seed=0, log_steps=True)
    run_episode(
        world,
        make_robot_policy("task-oriented", model),
        make_human_policy("closest", model),
        np.random.default_rng(0),
    )
    return lay, world


@pytest.fixture(scope="session")
def fig2_renderer(fig2_episode):
    """A frame renderer for the fig2 episode (safety thresholds of its config)."""
    from sharedtable.viz.frames import FrameRenderer

    lay, world = fig2_episode
    cfg = world.config
    return FrameRenderer(lay, cfg.stop_distance_m, cfg.resume_distance_m)

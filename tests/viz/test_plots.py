import numpy as np
import pandas as pd
import pytest
from PIL import Image

from sharedtable.errors import SharedTableError
from sharedtable.viz.plots import PAPER_TABLE_I, boxplot_metric, plot_results


@pytest.fixture
def results():
    rng = np.random.default_rng(0)
    rows = []
    for lay in ("easy", "hard"):
        for rob in ("task-oriented", "supportive"):
            for seed in range(5):
                rows.append(
                    {
                        "layout": lay,
                        "robot": rob,
                        "seed": seed,
                        "task_time_s": 15 + rng.normal(),
                        "safety_stops": int(rng.integers(0, 8)),
                    }
                )
    return pd.DataFrame(rows)


def test_plot_results_writes_two_pngs(results, tmp_path):
    paths = plot_results(results, tmp_path / "plots", paper=PAPER_TABLE_I)
    assert [p.name for p in paths] == ["task_time.png", "safety_stops.png"]
    for p in paths:
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] > 100


def test_boxplot_one_condition_missing(results, tmp_path):
    df = results[~((results.layout == "hard") & (results.robot == "supportive"))]
    assert boxplot_metric(df, "task_time_s", tmp_path / "t.png").exists()


@pytest.mark.parametrize("drop", ["layout", "robot", "safety_stops"])
def test_missing_column(results, tmp_path, drop):
    with pytest.raises(SharedTableError, match=drop):
        plot_results(results.drop(columns=[drop]), tmp_path)


def test_empty_and_non_numeric(results, tmp_path):
    with pytest.raises(SharedTableError, match="empty"):
        boxplot_metric(results.iloc[:0], "task_time_s", tmp_path / "t.png")
    bad = results.assign(task_time_s="slow")
    with pytest.raises(SharedTableError, match="numeric"):
        boxplot_metric(bad, "task_time_s", tmp_path / "t.png")


def test_zero_spread_box_stays_visible(tmp_path):
    """All supportive runs with the same count: its colour must still show, as a line and points."""
    from viz_helpers import near, rgb

    from sharedtable.viz import palette

    rows = []
    for lay in ("easy", "hard"):
        for rob in ("task-oriented", "supportive"):
            for seed in range(10):
                stops = 2 if rob == "supportive" else seed % 4
                rows.append({"layout": lay, "robot": rob, "seed": seed, "safety_stops": stops})
    path = boxplot_metric(pd.DataFrame(rows), "safety_stops", tmp_path / "s.png")
    px = rgb(Image.open(path))
    green = near(px, palette.SUPPORTIVE, 10)
    assert green.sum() > 400  # a thick line in each scenario, plus the points
    ys = np.nonzero(green)[0]
    assert ys.max() - ys.min() < 0.05 * px.shape[0]  # all at one height: the value 2


def test_jitter_is_seeded(results, tmp_path):
    a = boxplot_metric(results, "task_time_s", tmp_path / "a.png", rng=np.random.default_rng(1))
    b = boxplot_metric(results, "task_time_s", tmp_path / "b.png", rng=np.random.default_rng(1))
    c = boxplot_metric(results, "task_time_s", tmp_path / "c.png", rng=np.random.default_rng(2))
    assert a.read_bytes() == b.read_bytes() != c.read_bytes()
    d = boxplot_metric(results, "task_time_s", tmp_path / "d.png")
    e = boxplot_metric(results, "task_time_s", tmp_path / "e.png")
    assert d.read_bytes() == e.read_bytes()  # the default is seeded too

"""Table-to-robot calibration: the rigid fit, its refusals, the point files, the CLI."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sharedtable.board import Cell
from sharedtable.cli import run
from sharedtable.errors import SharedTableError
from sharedtable.robots.calibration import fit_placement, read_point_pairs
from sharedtable.robots.placement import load_placement


def _truth(seed=0):
    rng = np.random.default_rng(seed)
    # Upright robot: any yaw, a base tilted by at most ~2 deg.
    angles = [rng.uniform(-np.pi, np.pi), *rng.uniform(-0.035, 0.035, 2)]
    r = Rotation.from_euler("zyx", angles).as_matrix()
    return r, rng.uniform(-0.5, 0.5, 3)


def _touch(table, r, t, noise_m, seed=1):
    rng = np.random.default_rng(seed)
    return table @ r.T + t + rng.normal(0, noise_m, table.shape)


TABLE = np.array(
    [[-0.42, -0.18, 0], [0.42, -0.18, 0], [0.42, 0.18, 0], [-0.42, 0.18, 0], [0, 0, 0]]
)


def test_fit_recovers_a_known_transform_from_noisy_touches():
    r, t = _truth()
    p = fit_placement(TABLE, _touch(TABLE, r, t, noise_m=0.0003))
    assert p.residual_rms_m < 0.0006
    assert np.abs(p.rotation - r).max() < 2e-3
    assert np.abs(p.translation_m - t).max() < 1e-3
    exact = fit_placement(TABLE, _touch(TABLE, r, t, noise_m=0.0))
    assert exact.residual_rms_m < 1e-9
    np.testing.assert_allclose(exact.rotation, r, atol=1e-9)


def test_three_points_suffice_but_not_two():
    r, t = _truth()
    fit_placement(TABLE[:3], _touch(TABLE[:3], r, t, 0.0))
    with pytest.raises(SharedTableError, match="at least 3"):
        fit_placement(TABLE[:2], _touch(TABLE[:2], r, t, 0.0))


def test_a_mistyped_point_is_refused_with_the_residual():
    r, t = _truth()
    base = _touch(TABLE, r, t, 0.0)
    base[2, 1] += 0.012  # one point 12 mm off
    with pytest.raises(SharedTableError, match=r"RMS residual .* mm exceeds 2.00 mm .*point 3"):
        fit_placement(TABLE, base)
    # A looser threshold accepts it and reports the residual.
    p = fit_placement(TABLE, base, max_residual_m=0.01)
    assert 0.002 < p.residual_rms_m < 0.01


def test_swapped_axes_are_refused():
    r, t = _truth()
    base = _touch(TABLE, r, t, 0.0)[:, [1, 0, 2]]  # x and y swapped: a mirror, not a rotation
    # A planar mirror fits exactly as a rotation that turns the table upside down: refused.
    with pytest.raises(SharedTableError, match=r"tilted 1[5-8]\d deg"):
        fit_placement(TABLE, base)


def test_collinear_and_non_finite_points_are_refused():
    line = np.array([[0, 0, 0], [0.1, 0, 0], [0.2, 0, 0], [0.3, 0.001, 0]])
    with pytest.raises(SharedTableError, match="collinear"):
        fit_placement(line, line + 1)
    bad = TABLE.copy()
    bad[0, 0] = np.nan
    with pytest.raises(SharedTableError, match="finite"):
        fit_placement(bad, TABLE)


def test_point_files_json_with_cell_names_and_csv(tmp_path, hard):
    g = hard.geometry
    r, t = _truth()
    names = ["A1", "A15", "G15", "G1"]
    table = np.array([[*g.location_xy(Cell.parse(n)), 0.0] for n in names])
    base = _touch(table, r, t, 0.0)
    js = tmp_path / "points.json"
    js.write_text(
        json.dumps(
            {"points": [{"table": n, "base": list(b)} for n, b in zip(names, base, strict=True)]}
        )
    )
    a, b = read_point_pairs(js, g)
    np.testing.assert_allclose(a, table)
    np.testing.assert_allclose(b, base)
    cs = tmp_path / "points.csv"
    rows = ["table_x,table_y,base_x,base_y,base_z"] + [
        f"{p[0]},{p[1]},{q[0]},{q[1]},{q[2]}" for p, q in zip(table, base, strict=True)
    ]
    cs.write_text("\n".join(rows) + "\n")
    a2, b2 = read_point_pairs(cs, g)
    np.testing.assert_allclose(a2, table)
    np.testing.assert_allclose(b2, base)
    for text in ('{"points": [{"table": "Z99", "base": [0, 0, 0]}]}', '{"points": 3}', "{oops"):
        js.write_text(text)
        with pytest.raises(SharedTableError):
            read_point_pairs(js, g)


def _err(capsys):
    cap = capsys.readouterr()
    assert cap.err.startswith("error:") and "Traceback" not in cap.err
    lines = cap.err.strip().splitlines()  # one error line, and at most a pointer to --help
    assert len(lines) == 1 or (len(lines) == 2 and lines[1].startswith("(see:"))
    return cap.err


def test_cli_calibrate_saves_reports_and_refuses(tmp_path, capsys):
    r, t = _truth(3)
    base = _touch(TABLE, r, t, 0.0002)
    pts = tmp_path / "points.json"
    pts.write_text(
        json.dumps(
            {
                "points": [
                    {"table": list(a), "base": list(b)} for a, b in zip(TABLE, base, strict=True)
                ]
            }
        )
    )
    out = tmp_path / "placement.json"
    assert run(["robot", "calibrate", str(pts), "-o", str(out)]) == 0
    msg = capsys.readouterr().out
    assert "RMS residual" in msg and "mm" in msg
    placement = load_placement(out)
    assert placement.n_points == 5
    np.testing.assert_allclose(placement.rotation, r, atol=3e-3)
    assert run(["robot", "calibrate", str(pts), "-o", str(out)]) == 2
    assert "--force" in _err(capsys)
    base[0, 2] += 0.02
    pts.write_text(
        json.dumps(
            {
                "points": [
                    {"table": list(a), "base": list(b)} for a, b in zip(TABLE, base, strict=True)
                ]
            }
        )
    )
    out2 = tmp_path / "refused.json"
    assert run(["robot", "calibrate", str(pts), "-o", str(out2)]) == 2
    assert "calibration refused" in _err(capsys)
    assert not out2.exists()
    assert run(["robot", "calibrate", str(tmp_path / "none.json"), "-o", str(out2)]) == 2
    assert "not found" in _err(capsys)

"""rerun logging: a synthetic result saved to .rrd and read back with rerun.chunk.RrdReader."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from scenarios.io import recording as R
from scenarios.io.recording import (close_recording, color_for, default_blueprint, log_result,
                                 open_recording, quat_xyzw, synthetic_result)


def _rows(path):
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    temporal, static = Counter(), Counter()
    for chunk in reader.stream():
        (static if chunk.is_static else temporal)[chunk.entity_path.lstrip("/")] += chunk.num_rows
        if not chunk.is_static:
            assert chunk.timeline_names == [R.TIMELINE]
    return reader, temporal, static


def test_rrd_round_trip(tmp_path):
    result = synthetic_result(n=500, n_frames=12)
    path = tmp_path / "run.rrd"
    rec = open_recording(rrd=path, blueprint=default_blueprint(result.series))
    log_result(result, rec)
    close_recording(rec)
    reader, temporal, static = _rows(path)
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    # every series: one row per sample on sim_time (+ one static SeriesLines row)
    for key in result.series:
        assert temporal[key] == 500, key
        assert static[key] == 1, key
    for entity in (R.BACKBONE, R.DISCS, R.CABLES, R.TIP):
        assert temporal[entity] == 12, entity
    for label in ("true", "EIFS/constant"):
        assert temporal[f"{R.FORCES}/{label}"] == 12
    assert static[f"{R.TABLES}/demo"] == 1 and static[R.SUMMARY] == 1
    expected = set(result.series) | {R.BACKBONE, R.DISCS, R.CABLES, R.TIP,
                                     f"{R.FORCES}/true", f"{R.FORCES}/EIFS/constant"}
    assert set(temporal) == expected


def test_no_sink_logs_nothing():
    assert open_recording() is None
    log_result(synthetic_result(n=10, n_frames=1), None)  # no-op, no viewer
    close_recording(None)


def test_bad_sinks(tmp_path):
    with pytest.raises(ValueError, match="--rrd .* does not exist"):
        open_recording(rrd=tmp_path / "no" / "x.rrd")
    with pytest.raises(ValueError, match="is a directory"):
        open_recording(rrd=tmp_path)
    with pytest.raises(ValueError, match="--connect"):
        open_recording(connect="http://127.0.0.1:9876")


def test_quaternion_rebuilds_the_matrix():
    """Unit [x, y, z, w] with R = I + 2w[v]x + 2[v]x² (v = [x, y, z]) — the half-turns included."""
    from scipy.spatial.transform import Rotation

    mats = np.concatenate([Rotation.random(200, random_state=3).as_matrix(),
                           np.diag([1.0, 1, 1])[None], np.diag([1.0, -1, -1])[None],
                           np.diag([-1.0, 1, -1])[None], np.diag([-1.0, -1, 1])[None]])
    q = quat_xyzw(mats)
    assert np.linalg.norm(q, axis=1) == pytest.approx(np.ones(len(q)), abs=1e-12)
    for m, (x, y, z, w) in zip(mats, q):
        k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
        assert np.eye(3) + 2 * w * k + 2 * k @ k == pytest.approx(m, abs=1e-12)


def test_colours_distinct_per_estimator_and_mode():
    labels = ["true", "IFS/constant", "EIFS/constant", "EIFS/oracle", "EFOGM/constant",
              "EFOGM/measured", "EFOGM/model", "EFOGM/oracle"]
    colours = [color_for(s) for s in labels]
    assert len(set(colours)) == len(labels)
    assert color_for("EIFS/constant") == color_for("EIFS/constant")


def test_blueprint_adds_views_for_other_groups():
    import rerun.blueprint as rrb

    assert isinstance(default_blueprint(["q/beta/true", "beta_static/x"]), rrb.Blueprint)

"""rerun logging: a synthetic result saved to .rrd and read back with rerun.chunk.RrdReader."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from scenarios.io import recording as R
from scenarios.io.recording import (LiveStream, close_recording, color_for, decimate, default_blueprint,
                                   log_result, open_recording, quat_xyzw, series_entities, stream_frame,
                                   synthetic_result)
from scenarios.io.recording_layout import outlier_labels


def _rows(path):
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    temporal, static = Counter(), Counter()
    for chunk in reader.stream():
        (static if chunk.is_static else temporal)[chunk.entity_path.lstrip("/")] += chunk.num_rows
        if not chunk.is_static:
            assert chunk.timeline_names == [R.TIMELINE]
    return reader, temporal, static


def _blueprint(path):
    """{view name: (class, [query])}, {container name: [child view names]} of the .rrd's one blueprint."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    (store,) = reader.blueprints()
    fields: dict = {}
    for chunk in reader.stream(store=store):
        batch = chunk.to_record_batch()
        for i, f in enumerate(batch.schema):
            if ":" in f.name:
                fields.setdefault(chunk.entity_path.lstrip("/"), {})[f.name] = batch.column(i).to_pylist()[-1]
    views = {}
    for path, comp in fields.items():
        if "ViewBlueprint:display_name" in comp:
            query = fields.get(f"{path}/ViewContents", {}).get("ViewContents:query", [])
            views[path] = (comp["ViewBlueprint:display_name"][0], comp["ViewBlueprint:class_identifier"][0], query)
    containers = {comp.get("ContainerBlueprint:display_name", [path])[0]:
                  [views[c][0] for c in comp["ContainerBlueprint:contents"] if c in views]
                  for path, comp in fields.items() if "ContainerBlueprint:contents" in comp}
    return {v[0]: v[1:] for v in views.values()}, containers, fields


def _log(result, path, **kw):
    rec = open_recording(rrd=path)
    log_result(result, rec, **kw)
    close_recording(rec)


def test_rrd_round_trip(tmp_path):
    result = synthetic_result(n=500, n_frames=12)
    path = tmp_path / "run.rrd"
    _log(result, path)
    reader, temporal, static = _rows(path)
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    entities = series_entities(result.series)
    recorded = {k for e in entities for k in e.keys}
    # every series is a column of one entity (50 Hz here: none decimated), except the redundant
    # error/<axis>/* (= estimate - truth) and exact duplicates (IFS ignores the Lc mode)
    assert not any(k.startswith(("error/x/", "error/y/", "error/z/")) for k in recorded)
    assert {k for k in result.series if k.startswith("force/")} - recorded == {
        f"force/{a}/IFS/{m}" for a in "xyz" for m in ("measured", "oracle")}
    for e in entities:
        assert temporal[e.path] == 500 and static[e.path] == 1, e.path
    for entity in (R.BACKBONE, R.DISCS, R.CABLES, R.FORCES, f"{R.FORCES}/true", R.ESTIMATES):
        assert temporal[entity] == 12, entity
    assert static[R.SUMMARY] == 1 and static[R.WORLD] == 1
    assert set(temporal) == {e.path for e in entities} | {R.BACKBONE, R.DISCS, R.CABLES, R.FORCES,
                                                          f"{R.FORCES}/true", R.ESTIMATES}


def test_multi_series_entities_one_time_column(tmp_path):
    """force/x/EIFS holds every non-outlier Lc mode of EIFS's Fx as columns of one chunk."""
    from rerun.chunk import RrdReader

    result = synthetic_result(n=200, n_frames=2)
    path = tmp_path / "run.rrd"
    _log(result, path)
    for chunk in RrdReader(path).stream():
        if chunk.entity_path == "/force/x/EIFS" and not chunk.is_static:
            batch = chunk.to_record_batch()
            assert [f.name for f in batch.schema if not f.name.startswith("rerun.")] == [R.TIMELINE, "Scalars:scalars"]
            rows = batch.column("Scalars:scalars").to_pylist()
            assert all(len(r) == 2 for r in rows)  # constant, oracle (measured is an outlier)
            assert rows[-1] == pytest.approx([result.series["force/x/EIFS/constant"][-1],
                                              result.series["force/x/EIFS/oracle"][-1]])


def test_default_layout_read_back(tmp_path):
    """One tab per estimator (Fx, Fy, Fz with the truth; |ΔF|), outliers out of every view,
    the robot Z-up with a camera, the summary with the tables in a text view."""
    result = synthetic_result(n=300, n_frames=3)
    path = tmp_path / "run.rrd"
    _log(result, path, robot_length=0.37)
    views, containers, fields = _blueprint(path)
    for est in ("IFS", "EIFS", "EFOGM"):
        assert containers[est] == [f"{est}: F{a} true vs estimated (N)" for a in "xyz"] + [f"{est}: |ΔF| = |F̂ − F| (N)"]
        for a in "xyz":
            assert views[f"{est}: F{a} true vs estimated (N)"] == ("TimeSeries", [f"/force/{a}", f"/force/{a}/{est}"])
        assert views[f"{est}: |ΔF| = |F̂ − F| (N)"][1] == [f"/error/norm/{est}"]
    assert not any("outliers" in q for _, queries in views.values() for q in queries)
    assert views["robot"][0] == "3D" and views["summary"][0] == "TextDocument"
    (eye,) = [c for p, c in fields.items() if p.endswith("/EyeControls3D")]
    eye_pos, target = np.array(eye["EyeControls3D:position"][0]), np.array(eye["EyeControls3D:look_target"][0])
    assert eye["EyeControls3D:eye_up"][0] == [0.0, 0.0, 1.0]
    assert np.linalg.norm(eye_pos - target) > 1.5 * 0.37  # the whole robot in a ~45° field of view
    _, _, static = _rows(path)
    from rerun.chunk import RrdReader

    text = coords = None
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path == "/summary":
            text = batch.column("TextDocument:text").to_pylist()[0][0]
        if chunk.entity_path == "/world":
            coords = batch.column("ViewCoordinates:xyz").to_pylist()[0][0]
        if chunk.entity_path == "/force/x/outliers" and chunk.is_static:
            assert batch.column("SeriesLines:names").to_pylist()[0] == ["EIFS/measured", "EFOGM/measured"]
    assert "| a | b |" in text and "## run" in text
    import rerun as rr

    assert coords == list(rr.ViewCoordinates.RIGHT_HAND_Z_UP.as_component_batches()[0].as_arrow_array().to_pylist()[0])


def test_outliers_and_duplicates():
    result = synthetic_result(n=400, n_frames=1)
    assert outlier_labels(result.series) == {"EIFS/measured", "EFOGM/measured"}
    by_path = {e.path: e for e in series_entities(result.series)}
    assert by_path["force/x/IFS"].names == ("IFS/constant = IFS/measured = IFS/oracle",)
    assert by_path["force/x/outliers"].outlier and not by_path["force/x/EIFS"].outlier
    assert by_path["error/norm/EIFS"].names == ("EIFS/constant", "EIFS/oracle")


def test_colours_distinct_within_entities_and_axes():
    entities = series_entities(synthetic_result(n=50, n_frames=1).series)
    for e in entities:
        assert len(set(e.colors)) == len(e.colors), e.path
    for label in ("EIFS/constant", "true"):
        assert len({color_for(label, a) for a in "xyz"}) == 3


def test_decimation_keeps_at_least_the_rate():
    t = np.arange(0, 1200) / 120.0
    keep = decimate(t, 30.0)
    assert keep.step == 4 and np.all(np.diff(t[keep]) <= 1 / 30 + 1e-12)
    assert decimate(t, 50.0).step == 2 and decimate(t, None) == slice(None)
    assert decimate(t, 500.0).step == 1


def test_push_frames_at_30_hz():
    from scenarios.experiments.push_pipeline import PushConfig

    assert PushConfig().frame_interval_s <= 1 / 30


def test_live_frames_logged_once(tmp_path):
    """Frames streamed during the run are not logged again; estimated arrows follow at the end."""
    result = synthetic_result(n=100, n_frames=5)
    live_forces = [{"true": f.forces["true"]} for f in result.frames]
    estimated = [f.forces for f in result.frames]
    path = tmp_path / "live.rrd"
    rec = open_recording(rrd=path)
    live = LiveStream(rec)
    stream_frame(result.frames[0])  # no live stream active: a no-op
    assert live.n_sent == 0 and result.frames[0].streamed is None
    with live.active():
        for frame, forces in zip(result.frames, live_forces):
            frame.forces = forces  # what the run loop knows: the true force only
            stream_frame(frame)
    assert live.n_sent == 5 and all(f.streamed == {"true"} for f in result.frames)
    for frame, forces in zip(result.frames, estimated):
        frame.forces = forces
    log_result(result, rec, live=live)
    close_recording(rec)
    _, temporal, _ = _rows(path)
    for entity in (R.BACKBONE, R.DISCS, R.CABLES, f"{R.FORCES}/true", R.ESTIMATES):
        assert temporal[entity] == 5, entity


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


def test_blueprint_adds_views_for_other_groups(tmp_path):
    import rerun.blueprint as rrb

    series = {"q/beta/true": np.zeros(3), "beta_static/x": np.ones(3)}
    assert isinstance(default_blueprint(series_entities(series)), rrb.Blueprint)
    assert isinstance(default_blueprint(), rrb.Blueprint)  # the live layout: robot and summary

"""Segmented estimation and streaming scores against the one-batch stages, and the series spool
against plain in-memory series: the same numbers, the same files."""

import copy
import pickle

import numpy as np
import pyarrow.parquet as pq
import pytest

from scenarios.experiments import push_pipeline, push_stream
from scenarios.experiments.pipeline import error_statistics, score_covariance, score_forces
from scenarios.io import names, series_files
from scenarios.io.recording import synthetic_result
from scenarios.io.results import FrameKeeper, tidy_table, write_outputs
from scenarios.io.spool import SeriesSpool


def _segments(n, rng):
    cuts = np.sort(rng.choice(np.arange(1, n), size=min(6, n - 1), replace=False))
    return list(zip(np.r_[0, cuts], np.r_[cuts, n]))


def test_observers_in_segments_equal_one_batch(short_push, robot7):
    """Every observer × Lc mode run over uneven consecutive segments (state carried over) gives
    exactly the numbers of one batch over the log (the simulated Lc mode's integration included)."""
    config, run, _, estimates, _ = short_push
    _, model = push_pipeline.estimator_model(config, robot7)
    pieces = _segments(len(run.log), np.random.default_rng(1))
    assert len(pieces) > 3
    for key, obs in push_pipeline.observers(config, model).items():
        outs = [obs.batch(run.log.segment(int(a), int(b)), reset=i == 0) for i, (a, b) in enumerate(pieces)]
        whole = estimates[key]
        for field in ("wrench", "tau", "q"):
            got = np.concatenate([getattr(o, field) for o in outs])
            assert np.array_equal(got, getattr(whole, field)), (key, field)
        if hasattr(whole, "covariance"):
            assert np.array_equal(np.concatenate([o.covariance for o in outs]), whole.covariance), key


def test_segment_shares_the_logs_rows(short_push):
    log = short_push[1].log
    seg = log.segment(3, 9)
    assert len(seg) == 6 and np.shares_memory(seg.tip_position, log.tip_position)
    assert np.array_equal(seg.q_orientation, log.q_orientation[3:9]) and np.array_equal(seg.true_q, log.true_q[3:9])
    for bad in ((5, 5), (-1, 3), (0, len(log) + 1)):
        with pytest.raises(ValueError, match="segment"):
            log.segment(*bad)


def test_streaming_statistics_equal_the_batch_ones():
    """Running sums over random segments = error_statistics / score_covariance of the whole, 1e-12."""
    rng = np.random.default_rng(0)
    n = 500
    err = rng.normal(0.05, 0.1, size=(n, 3))
    mask = rng.random(n) < 0.7
    a = rng.normal(size=(n, 6, 6))
    cov = np.einsum("nij,nkj->nik", a, a) + 1e-3 * np.eye(6)
    cov[:, 1, :] = cov[:, :, 1] = 0.0  # a fixed axis (y): not scored
    stats, cons = push_stream.ErrorStats(), push_stream.CovarianceStats()
    for lo, hi in _segments(n, rng):
        stats.add(err[lo:hi], mask[lo:hi])
        cons.add(cov[lo:hi], err[lo:hi], mask[lo:hi])
    want = error_statistics(err, mask)
    got = stats.statistics()
    for kind in want:
        for k in want[kind]:
            assert got[kind][k] == pytest.approx(want[kind][k], rel=1e-12, abs=0)

    class Est:
        covariance = cov

    class Score:
        error = err

    ref, res = score_covariance(Est, Score, mask), cons.result()
    assert res["nees_dof"] == ref["nees_dof"] == 2 and set(res["error_std_N"]) == {"x", "z"}
    assert res["nees_mean"] == pytest.approx(ref["nees_mean"], rel=1e-12)
    for k in ("sigma_mean_N", "error_std_N", "error_rms_N"):
        for ax in ref[k]:
            assert res[k][ax] == pytest.approx(ref[k][ax], rel=1e-12)
    assert push_stream.ErrorStats().statistics() is None and push_stream.CovarianceStats().result() is None


def test_streamed_stages_equal_the_batch_stages(short_push, robot7):
    """estimate_and_score in 7-sample segments + its to_result = estimate, score, to_result:
    the same series (spooled on disk), scores, summary and frame arrows."""
    config, run, law, estimates, _ = short_push
    run = copy.deepcopy(run)
    _, model = push_pipeline.estimator_model(config, robot7)
    scores = score_forces(estimates, run.log.true_wrench[:, :3], run.window, phases=run.phases)
    batch = push_pipeline.to_result(config, robot=robot7, seed=0, name="x-push", run=copy.deepcopy(run), law=law,
                                    estimates=estimates, scores=scores, q_model=None)
    streamed = push_stream.estimate_and_score(run, run.log, push_pipeline.observers(config, model),
                                              q_measured=run.log.q_orientation, lc_series_from="EIFS", segment=7)
    result = push_stream.to_result(config, robot=robot7, seed=0, name="x-push", run=run, law=law,
                                   streamed=streamed, q_model=None)
    assert isinstance(result.series, SeriesSpool) and list(result.series) == list(batch.series)
    for key in batch.series:
        assert np.array_equal(result.series[key], batch.series[key]), key

    def close(a, b, path=""):
        if isinstance(a, dict):
            assert list(a) == list(b), path
            for k in a:
                close(a[k], b[k], f"{path}.{k}")
        elif isinstance(a, float):
            assert a == pytest.approx(b, rel=1e-12, abs=1e-300), path
        else:
            assert a == b, path

    close(result.summary, batch.summary)
    assert result.summary["error_statistics_N"]["EIFS"]["constant"]["unloading"] is None  # no unloading ramp
    for fr, ref in zip(result.frames, batch.frames):
        assert list(fr.forces) == list(ref.forces)
        for label, (o, v) in ref.forces.items():
            assert np.array_equal(fr.forces[label][1], v), label


def test_spooled_series_write_the_same_files(tmp_path, monkeypatch):
    """A result whose series are spooled (appended in uneven blocks) writes byte-identical CSV
    and the same long-form Parquet rows as the in-memory one, in small row blocks and groups."""
    mem = synthetic_result(n=3000, n_frames=3)
    spooled = synthetic_result(n=3000, n_frames=3)
    spool = SeriesSpool()
    for i, (key, v) in enumerate(spooled.series.items()):
        if i % 3 == 0:
            spool.put(key, v)
        else:
            for a in range(0, v.size, 701):
                spool.append(key, v[a:a + 701])
    spooled.series = spool
    write_outputs(mem, tmp_path / "mem")
    monkeypatch.setattr(series_files, "ROWS_PER_WRITE", 999)
    monkeypatch.setattr(series_files, "ROW_GROUP", 4000)
    write_outputs(spooled, tmp_path / "spool")
    for f in (tmp_path / "mem").glob("*.csv"):
        assert f.read_bytes() == (tmp_path / "spool" / f.name).read_bytes(), f.name
    a, b = pq.read_table(tmp_path / "mem" / "series.parquet"), pq.ParquetFile(tmp_path / "spool" / "series.parquet")
    assert b.metadata.num_row_groups > 10 and b.schema_arrow == a.schema
    assert b.read().to_pylist() == a.to_pylist() == tidy_table(mem).to_pylist()  # the in-memory long form
    assert pickle.loads(pickle.dumps(spool)).keys() == mem.series.keys()
    assert all(np.array_equal(spool[k], mem.series[k]) for k in mem.series)


def test_spool_checks_and_cleans_up():
    spool = SeriesSpool()
    spool.put("q/beta/true", np.arange(3.0))
    spool.append("force/x/true", np.arange(4.0))
    spool.append("force/x/true", np.arange(2.0))
    assert spool.size("force/x/true") == 6 and np.array_equal(spool.read("force/x/true", 3, 5), [3.0, 0.0])
    with pytest.raises(ValueError, match="already"):
        spool.put("q/beta/true", np.zeros(3))
    with pytest.raises(ValueError, match="shape"):
        spool.append("force/y/true", np.zeros((2, 2)))
    spool.append("q/beta/true", np.ones(2))  # replaces the held column, keeps its place
    assert list(spool) == ["q/beta/true", "force/x/true"] and np.array_equal(spool["q/beta/true"], [1.0, 1.0])
    folder = spool._dir
    spool.close()
    assert not folder.exists() and len(spool) == 0
    with pytest.raises(KeyError):
        spool[names.force("x", "true")]


@pytest.mark.parametrize("offered", [5, 8, 9, 100, 1000])
def test_frame_keeper_thins_evenly_within_its_limit(offered):
    keeper = FrameKeeper(limit=8)
    kept = [i for i in range(offered) if keeper.offer(i)]
    assert list(keeper) == [i for i in kept if i % keeper.stride == 0] and len(keeper) <= 8
    if offered <= 8:
        assert list(keeper) == list(range(offered))
    else:
        assert keeper[0] == 0 and set(np.diff(keeper)) == {keeper.stride} and len(keeper) > 8 // 2
    with pytest.raises(ValueError, match="frame limit"):
        FrameKeeper(limit=1)


@pytest.mark.parametrize("budget", [0, 100, 1 << 30])
def test_spool_reads_the_same_whether_values_wait_in_memory_or_on_disk(monkeypatch, budget):
    """Appended blocks kept in memory (a budget above the total), all written out at once (0) or
    part way (100 bytes): the same slices, sizes and order; the copies read do not alias it."""
    from scenarios.io import spool as spool_module
    monkeypatch.setattr(spool_module, "BUFFER_BYTES", budget)
    rng = np.random.default_rng(3)
    data = {f"force/{ax}/true": rng.normal(size=50) for ax in "xyz"}
    spool = SeriesSpool()
    for a in range(0, 50, 13):
        for key, v in data.items():
            block = v[a:a + 13].copy()
            spool.append(key, block)
            block[:] = np.nan                             # the caller's buffer reused: the spool kept a copy
    assert list(spool) == list(data)
    for key, v in data.items():
        assert spool.size(key) == 50
        assert np.array_equal(spool.read(key, 7, 31), v[7:31]) and np.array_equal(spool[key], v)
        spool.read(key, 0, 5)[:] = 0.0
        assert np.array_equal(spool.read(key, 0, 50), v)
    if budget == 1 << 30:
        assert not any(spool._dir.iterdir())               # nothing went to disk
    spool.append("force/x/true", np.ones(2))             # after reads: appends again
    assert np.array_equal(spool["force/x/true"], np.r_[data["force/x/true"], 1.0, 1.0])
    spool.close()
    assert len(spool) == 0


def test_error_columns_give_the_sums_of_the_masked_error_bit_for_bit():
    """ErrorStats over error_columns (one evaluation, several masks) against the masked error's
    own columns summed one by one (the former add): the same sums, squares, maxima and |ΔF|."""
    rng = np.random.default_rng(4)
    err = rng.normal(size=(20001, 3)) * [1.0, 1e-3, 30.0]
    cols = push_stream.error_columns(err)
    assert cols[3].tobytes() == np.linalg.norm(err, axis=1).tobytes()
    for mask in (np.ones(20001, bool), rng.random(20001) < 0.3, np.arange(20001) > 19900, np.arange(20001) < 3001):
        e = err[mask]
        ref = [np.abs(e[:, a]) for a in range(3)] + [np.linalg.norm(e, axis=1)]
        stats = push_stream.ErrorStats()
        stats.add_columns(cols, mask)
        stats.add(err, mask)
        assert stats.n == 2 * e.shape[0]
        assert stats.abs_sum.tobytes() == (2 * np.array([c.sum() for c in ref])).tobytes()
        assert stats.sq_sum.tobytes() == (2 * np.array([(c ** 2).sum() for c in ref])).tobytes()
        assert stats.max.tobytes() == np.array([c.max() for c in ref]).tobytes()


def test_segment_errors_are_error_columns_and_add_columns_bit_for_bit():
    """The compiled pass (scenarios.experiments._error_kernel) against numpy: the error, its columns
    and, per mask, ErrorStats after add_sums equal to ErrorStats after add_columns, for lengths around
    numpy's pairwise blocks, empty masks, a strided truth and NaN (its maxima propagate it)."""
    rng = np.random.default_rng(7)
    for n in (1, 5, 8, 9, 127, 128, 129, 255, 1000, 2640, 4096, 5003):
        wrench = rng.normal(size=(n, 6)) * 10.0 ** rng.uniform(-4, 2, (n, 6))
        true_f = (rng.normal(size=(n, 6)) * [1.0, 1e-2, 3.0, 0, 0, 0])[:, :3]      # a strided view, as the log's
        if n > 100:
            wrench[n // 3, 1] = np.nan
        masks = np.stack([np.ones(n, bool), rng.random(n) < 0.4, np.zeros(n, bool), np.arange(n) >= n // 2])
        err, cols, sums = push_stream.segment_errors(wrench, true_f, masks)
        ref_err = wrench[:, :3] - true_f
        assert err.tobytes() == ref_err.tobytes() and cols.tobytes() == push_stream.error_columns(ref_err).tobytes()
        for mask, part in zip(masks, sums):
            fast, slow = push_stream.ErrorStats(), push_stream.ErrorStats()
            for _ in range(2):                                   # two segments' worth
                fast.add_sums(*part)
                slow.add_columns(push_stream.error_columns(ref_err), mask)
            assert fast.n == slow.n
            for name in ("abs_sum", "sq_sum", "max"):
                assert getattr(fast, name).tobytes() == getattr(slow, name).tobytes(), (n, name)

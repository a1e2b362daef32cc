"""The results store: whole-or-absent folders, which copy wins, the rebuilt index."""

from __future__ import annotations

from trainsim3d.batch import store


def _done(outdir, run_id, value, *, varied=None):
    tmp = store.new_tmp_dir(outdir, run_id)
    store.write_json(tmp / "inputs.json", {"varied": varied or {"x": value},
                                           "code_version": "v1"})
    store.write_json(tmp / "metrics.json", {"status": "done", "scalars": {"m": value}})
    store.finish_manifest(tmp, run_id=run_id, status="done")
    return store.commit(tmp, outdir, run_id=run_id)


def test_done_wins_failed_is_replaced_and_broken_is_not_done(tmp_path):
    assert store.write_failure(tmp_path, "a", error="boom", kind="exception",
                               inputs={"varied": {"x": 1}}) == "failed"
    assert _done(tmp_path, "a", 1.0) == "done"          # a retry replaces the failure
    assert _done(tmp_path, "a", 2.0) == "done"          # a second finished copy is dropped
    assert store.read_json(tmp_path / "runs" / "a" / "metrics.json")["scalars"]["m"] == 1.0
    assert store.write_failure(tmp_path, "a", error="late", kind="worker",
                               inputs={}) == "done"     # nor does a late failure replace it
    # a file cut short (size differs from the manifest) makes the folder not whole
    _done(tmp_path, "b", 3.0)
    (tmp_path / "runs" / "b" / "metrics.json").write_text("{}")
    assert store.run_status(tmp_path, "b") is None
    assert not [p for p in (tmp_path / "runs").iterdir() if p.name.startswith(".")]


def test_index_rebuilt_from_folders_with_current_flag(tmp_path):
    _done(tmp_path, "r1", 1.0)
    _done(tmp_path, "r2", 2.0)
    store.write_failure(tmp_path, "r3", error="diverged", kind="diverged",
                        inputs={"varied": {"x": 3.0}})
    store.new_tmp_dir(tmp_path, "r4")  # left by a killed batch
    store.write_json(tmp_path / "batch.json", {"runs": [{"run_id": "r1"}, {"run_id": "r3"}]})
    store.rebuild_index(tmp_path)
    rows = {r["run_id"]: r for r in store.read_index(tmp_path)}
    assert sorted(rows) == ["r1", "r2", "r3"]
    assert rows["r3"]["status"] == "failed" and rows["r3"]["error"] == "diverged"
    assert rows["r3"]["m"] is None and rows["r1"]["m"] == 1.0 and rows["r3"]["x"] == 3.0
    assert [rows[k]["current"] for k in ("r1", "r2", "r3")] == [True, False, True]
    assert store.clean_temporary(tmp_path) == 1

"""Results store of a batch: one folder per run and an index rebuilt from them.

Layout of ``OUTDIR``::

    batch.json                 the batch as expanded: file, name, varied keys, limits, run ids
    index.parquet              one row per run folder (rebuilt from the folders, never edited)
    runs/<run_id>/             a finished run:
        inputs.json            base scenario, overrides, resolved inputs, varied values
        settings.json          solver settings (step, output interval, duration)
        metrics.json           status "done", fidelity, code version, "scalars" (the index
                               columns), worst couplers (1-D); runs with 3-D vehicles: the
                               run's own metrics ("wheels" per-wheel maxima, "criteria"
                               verdicts, "window" of a mixed run, settings) and as "scalars"
                               their maxima (trainsim3d.batch.adapter.maxima_3d)
        timeseries.parquet     time histories: 1-D runs t_s, per-vehicle speed and position,
                               per-coupler force; 3-D and mixed runs the 3-D histories (the
                               wheels.csv columns: time_s, distance_m, wheel forces, ...)
        timeseries_1d.parquet  mixed runs: the 1-D pass over the whole train
        report.html            the run's own report (3-D and mixed: run/report.html)
        manifest.json          written last: every file and its size
    runs/<run_id>/ (failed)    failure.json (status "failed", error, kind) and manifest.json

A folder is built under ``runs/.tmp-<run_id>-<unique>`` and renamed when complete, so a run
folder is either whole or absent; a killed batch leaves at most ``.tmp-*`` folders, which the
next batch removes. A run counts as done when its manifest lists files that all exist with
their recorded sizes and its metrics say "done".
"""

from __future__ import annotations

import json
import os
import shutil
import uuid
from pathlib import Path

from trainsim3d.outputs import write_file_atomically

MANIFEST = "manifest.json"
TMP_PREFIX = ".tmp-"
TRASH_PREFIX = ".trash-"
BASE_COLUMNS = ("run_id", "status", "error", "code_version", "current")


def runs_dir(outdir: Path) -> Path:
    return Path(outdir) / "runs"


def new_tmp_dir(outdir: Path, run_id: str) -> Path:
    path = runs_dir(outdir) / f"{TMP_PREFIX}{run_id}-{uuid.uuid4().hex[:8]}"
    path.mkdir(parents=True)
    return path


def write_json(path: Path, data) -> None:
    Path(path).write_text(json.dumps(data, indent=2, sort_keys=True, default=_plain))


def _plain(value):
    try:
        import numpy as np

        if isinstance(value, np.generic):
            return value.item()
        if isinstance(value, np.ndarray):
            return value.tolist()
    except ImportError:  # pragma: no cover
        pass
    return str(value)


def read_json(path: Path):
    return json.loads(Path(path).read_text())


def finish_manifest(folder: Path, *, run_id: str, status: str) -> None:
    """Write the manifest (last): every other file of the folder (and of its subfolders, by
    relative path) and its size."""
    files = {p.relative_to(folder).as_posix(): p.stat().st_size
             for p in sorted(folder.rglob("*")) if p.is_file() and p.name != MANIFEST}
    write_json(folder / MANIFEST, {"run_id": run_id, "status": status, "files": files})


def folder_status(folder: Path) -> str | None:
    """"done" or "failed" for a whole run folder, ``None`` if absent or not whole."""
    try:
        manifest = read_json(folder / MANIFEST)
        for name, size in manifest["files"].items():
            if (folder / name).stat().st_size != size:
                return None
        if manifest["run_id"] != folder.name or manifest["status"] not in ("done", "failed"):
            return None
        if manifest["status"] == "done":
            return "done" if read_json(folder / "metrics.json")["status"] == "done" else None
        return "failed"
    except (OSError, ValueError, KeyError, TypeError):
        return None


def commit(tmp: Path, outdir: Path, *, run_id: str) -> str:
    """Rename a complete temporary folder to ``runs/<run_id>``.

    A finished run already there wins (the new copy is dropped: a run computed twice, e.g. after
    a lost worker, is kept once); a failed or broken record there is replaced. Returns the
    status of the folder now in place.
    """
    target = runs_dir(outdir) / run_id
    existing = folder_status(target) if target.exists() else None
    if existing == "done":
        shutil.rmtree(tmp, ignore_errors=True)
        return "done"
    if target.exists():
        trash = runs_dir(outdir) / f"{TRASH_PREFIX}{run_id}-{uuid.uuid4().hex[:8]}"
        os.rename(target, trash)
        shutil.rmtree(trash, ignore_errors=True)
    try:
        os.rename(tmp, target)
    except OSError:  # another worker committed the same run between the check and here
        shutil.rmtree(tmp, ignore_errors=True)
    return folder_status(target) or "failed"


def write_failure(outdir: Path, run_id: str, *, error: str, kind: str, inputs: dict) -> str:
    """Record a failed run (unless a finished copy exists); return the status in place."""
    tmp = new_tmp_dir(outdir, run_id)
    write_json(tmp / "failure.json", {"run_id": run_id, "status": "failed", "error": error,
                                      "kind": kind})
    write_json(tmp / "inputs.json", inputs)
    finish_manifest(tmp, run_id=run_id, status="failed")
    return commit(tmp, outdir, run_id=run_id)


def clean_temporary(outdir: Path) -> int:
    """Remove ``.tmp-*`` and ``.trash-*`` folders left by a killed batch; return how many."""
    root = runs_dir(outdir)
    if not root.is_dir():
        return 0
    stale = [p for p in root.iterdir() if p.name.startswith((TMP_PREFIX, TRASH_PREFIX))]
    for path in stale:
        shutil.rmtree(path, ignore_errors=True)
    return len(stale)


def run_status(outdir: Path, run_id: str) -> str | None:
    return folder_status(runs_dir(outdir) / run_id)


def read_record(folder: Path) -> dict | None:
    """One index row from a whole run folder: run_id, status, error, varied values, scalars."""
    status = folder_status(folder)
    if status is None:
        return None
    inputs = read_json(folder / "inputs.json")
    row = {"run_id": folder.name, "status": status, "error": "",
           "code_version": inputs.get("code_version", "")}
    row.update({key: value for key, value in inputs.get("varied", {}).items()})
    if status == "done":
        metrics = read_json(folder / "metrics.json")
        row.update(metrics.get("scalars", {}))
    else:
        failure = read_json(folder / "failure.json")
        row["error"] = failure.get("error", "")
    return row


def read_records(outdir: Path) -> list[dict]:
    root = runs_dir(outdir)
    if not root.is_dir():
        return []
    rows = []
    for folder in sorted(root.iterdir()):
        if folder.is_dir() and not folder.name.startswith("."):
            row = read_record(folder)
            if row is not None:
                rows.append(row)
    return rows


def _column(values: list):
    import pyarrow as pa

    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return pa.array(values, type=pa.bool_())
    if present and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       for v in present):
        kind = pa.int64() if all(isinstance(v, int) for v in present) else pa.float64()
        return pa.array([None if v is None else (float(v) if kind == pa.float64() else v)
                         for v in values], type=kind)
    return pa.array([None if v is None else str(v) for v in values], type=pa.string())


def rebuild_index(outdir: Path) -> Path:
    """Write ``OUTDIR/index.parquet`` from the run folders (atomically); return its path.

    Columns: run_id, status, error, code_version, current (the run belongs to the batch as
    last expanded in batch.json: runs of an earlier code version or batch file stay in the
    store but are not current), then every varied key and every scalar metric met in any
    folder (absent values are null, e.g. the metrics of a failed run).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = read_records(outdir)
    listed = None
    if (Path(outdir) / "batch.json").is_file():
        listed = {r["run_id"] for r in read_json(Path(outdir) / "batch.json").get("runs", [])}
    for row in rows:
        row["current"] = listed is None or row["run_id"] in listed
    columns = list(BASE_COLUMNS)
    for row in rows:
        columns += [k for k in row if k not in columns]
    table = pa.table({c: _column([row.get(c) for row in rows]) for c in columns})
    path = Path(outdir) / "index.parquet"
    return write_file_atomically(path, lambda tmp: pq.write_table(table, tmp),
                                 option="batch index")


def read_index(outdir: Path) -> list[dict]:
    """The rows of ``index.parquet`` as dicts."""
    import pyarrow.parquet as pq

    path = Path(outdir) / "index.parquet"
    if not path.is_file():
        from trainsim3d.errors import InputError

        raise InputError(f"{path}: no batch index here (run `trainsim3d batch` first)")
    return pq.read_table(path).to_pylist()


def write_timeseries(path: Path, result) -> None:
    """Time histories of a 1-D result as Parquet (float64, loss-free)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns = {"t_s": result.t_s}
    for i in range(result.n_vehicles):
        columns[f"speed_mps.v{i + 1}"] = result.speed_mps[:, i]
    for i in range(result.n_vehicles):
        columns[f"position_m.v{i + 1}"] = result.position_m[:, i]
    for k in range(result.coupler_force_n.shape[1]):
        columns[f"coupler_force_n.c{k + 1}"] = result.coupler_force_n[:, k]
    pq.write_table(pa.table(columns), path)


def write_histories(path: Path, histories) -> None:
    """Time histories of a 3-D or mixed run (name -> 1-D array, one length) as Parquet."""
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table({name: np.asarray(values) for name, values in histories.items()}),
                   path)


def read_timeseries(folder: Path, name: str = "timeseries.parquet") -> dict:
    """Columns of a run's ``timeseries.parquet`` (or another Parquet file) as numpy arrays."""
    import pyarrow.parquet as pq

    table = pq.read_table(Path(folder) / name)
    return {name: table.column(name).to_numpy() for name in table.column_names}

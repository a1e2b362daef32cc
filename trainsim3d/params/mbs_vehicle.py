"""A vehicle file's ``[mbs]`` section, wagon or locomotive: one loader that dispatches on
``[mbs] kind`` (absent or ``"wagon"``: :mod:`trainsim3d.params.mbs`; ``"locomotive"``:
:mod:`trainsim3d.params.mbs_locomotive`)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from trainsim3d.params.mbs import MbsWagon, mbs_from_table
from trainsim3d.params.mbs_locomotive import MbsLocomotive, locomotive_from_table
from trainsim3d.params.schema import read_toml


def load_mbs_vehicle(name_or_path: str | Path, *,
                     overrides: Mapping[str, object] | None = None) -> MbsWagon | MbsLocomotive:
    """Read and validate the ``[mbs]`` section of a wagon or locomotive file (name or path,
    resolved as the 1-D loader resolves it); *overrides* maps dotted keys of the file
    (``mbs.body.mass_kg``) to values set before validation, as for the 1-D loader."""
    from trainsim3d.params.overrides import apply_overrides
    from trainsim3d.params.vehicles import find_vehicle_file  # one resolver for vehicle names
    path = find_vehicle_file(name_or_path)
    raw = apply_overrides(read_toml(path), overrides, where=str(path))
    mbs = raw.get("mbs")
    if isinstance(mbs, dict) and mbs.get("kind") == "locomotive":
        return locomotive_from_table(raw, where=str(path))
    return mbs_from_table(raw, where=str(path))

"""Loading and validating the data files in ``vehicles/``, ``track/`` and ``scenarios/``."""

from trainsim3d.params.datapath import find_data_file, search_dirs, shipped_data_dir
from trainsim3d.params.schema import Field, check_table, read_toml

__all__ = ["Field", "check_table", "find_data_file", "read_toml", "search_dirs",
           "shipped_data_dir"]

"""Loading and validating data files into plain dataclasses (vehicle specs, coupler rows).

The bottom of the layering above ``units``/``errors``: nothing here imports ``forces``,
``track``, ``longitudinal`` or anything above them (the scenario loader, which composes the
1-D model from vehicles and a route, is :mod:`trainsim3d.scenario`).
"""

from trainsim3d.params.datapath import find_data_file, search_dirs, shipped_data_dir
from trainsim3d.params.schema import Field, check_table, read_toml

__all__ = ["Field", "check_table", "find_data_file", "read_toml", "search_dirs",
           "shipped_data_dir"]

"""Loading and validating data files into plain dataclasses (vehicle specs, coupler rows).

The bottom of the layering above ``units``/``errors``: nothing here imports ``forces``,
``track``, ``longitudinal`` or anything above them (the scenario loader, which composes the
1-D model from vehicles and a route, is :mod:`trainsim3d.scenario`).
"""

from trainsim3d.params.schema import Field, check_table, read_toml, repo_data_dir

__all__ = ["Field", "check_table", "read_toml", "repo_data_dir"]

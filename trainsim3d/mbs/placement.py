"""Where a body sits on the track: position and orientation from the :class:`Alignment`.

A body at route position ``s`` (plan metres), ``lateral_m`` to the left of the centre line and
``height_m`` above the running plane has its axes along the track frame: x along the tangent, y
to the left rail, z normal to the canted running plane (``Alignment.frame``)::

    p = c(s) + lateral_m * l(s) + height_m * u(s),      R = [t(s) | l(s) | u(s)]

with ``c`` the centre line, ``(t, l, u)`` the frame. Global axes are the alignment's (x east,
y north, z up); gravity acts along global -z.
"""

from __future__ import annotations

import numpy as np

from trainsim3d.track import Alignment


def track_pose(alignment: Alignment, s_m: float, *, lateral_m: float = 0.0,
               height_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Global position (m) and body-to-global rotation matrix of a body placed on the track."""
    tangent, lateral, up = (np.asarray(v, dtype=float) for v in alignment.frame(float(s_m)))
    position = (np.asarray(alignment.position(float(s_m)), dtype=float)
                + lateral_m * lateral + height_m * up)
    return position, np.column_stack([tangent, lateral, up])

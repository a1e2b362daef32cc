"""trainsim3d.metrics: derailment and safety indices of wheel-rail forces (pure functions).

Nothing here imports Exudyn or the solvers: the functions take time histories (numpy arrays in
SI units) and return indices, so they serve 3-D runs, mixed runs and measured data alike.

* :mod:`~trainsim3d.metrics.wheel_rail`: derailment coefficient Y/Q, sliding means over a
  distance (EN 14363's 2 m) or a time (AAR's 50 ms), Nadal's limit, wheel unloading rate,
  wheelset lateral force and Prud'homme's limit, wear number and wear power, traction ratio.

References
----------
EN_14363
AAR_MSRP
NADAL_1908
PRUDHOMME_1967
"""

from trainsim3d.metrics.wheel_rail import (derailment_coefficient, nadal_limit,
                                           prudhomme_limit_n, sliding_mean_distance,
                                           sliding_mean_time, traction_ratio, unloading_rate,
                                           wear_number_n, wear_power_w, wheelset_lateral_force_n)

__all__ = ["derailment_coefficient", "nadal_limit", "prudhomme_limit_n", "sliding_mean_distance",
           "sliding_mean_time", "traction_ratio", "unloading_rate", "wear_number_n",
           "wear_power_w", "wheelset_lateral_force_n"]

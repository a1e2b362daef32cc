"""Layout of a coupler connection's parameter row and the registry of draft-gear model names.

A vehicle file's ``[coupler]`` table is validated into one float row (the layout below) that
the force laws of :mod:`trainsim3d.forces.couplers` read; the layout lives here, at the bottom
of the layering, so that the loaders in ``params/`` can fill rows without importing the laws
(``forces`` imports it from here and re-exports it).
"""

from __future__ import annotations

# ---- parameter row layout -------------------------------------------------------------------
P_MODEL = 0
P_SLACK = 1          # total free slack of the connection (m)
P_STOP_DEFL = 2      # deflection at which the gear goes solid (m)
P_STOP_K = 3         # end-stop stiffness (N/m)
P_K = 4              # linear stiffness (N/m)
P_D = 5              # viscous damping (N s/m)
P_F0 = 6             # mt2: initial pressure (preload) F0 (N)
P_TAU = 7            # mt2: preload ramp rate tau (1/m), eq. 10
P_X0 = 8             # mt2: preload ramp range x0 (m), eq. 10
P_LAMBDA = 9         # mt2: peak compensation lambda (N), eq. 11
P_VE = 10            # mt2: critical velocity v_e (m/s); elastomer: switching speed ev (m/s)
P_KDW = 11           # mt2: unloading stiffness k_dw (N/m), eq. 12
P_KTRANS = 12        # mt2 / tabulated: transition stiffness k' (N/m), eq. 13
P_CTRANS = 13        # mt2: transition hysteresis coefficient as damping (N s/m), eq. 14
P_NLOAD = 14         # number of loading-table points (<= TABLE_POINTS)
P_LOAD_X = 15
TABLE_POINTS = 8
P_LOAD_F = P_LOAD_X + TABLE_POINTS
P_NUNL = P_LOAD_F + TABLE_POINTS
P_UNL_X = P_NUNL + 1
P_UNL_F = P_UNL_X + TABLE_POINTS
N_PARAMS = P_UNL_F + TABLE_POINTS

MODEL_LINEAR_SLACK = 0
MODEL_MT2 = 1
MODEL_ELASTOMER = 2
MODEL_TABULATED = 3
DRAFT_GEAR_MODELS = {"linear_slack": MODEL_LINEAR_SLACK, "mt2_friction": MODEL_MT2,
                     "elastomer": MODEL_ELASTOMER, "tabulated": MODEL_TABULATED}

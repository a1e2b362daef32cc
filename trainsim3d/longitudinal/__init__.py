"""The 1-D train: model, packed state, compiled kernel, batch solver, stepping API, worst couplers.

Modules, bottom up: ``profile`` (track as the 1-D train sees it), ``controls`` (driving
commands), ``model`` (the train), ``chain`` (chain form of the couplers), ``kernel`` (compiled
steps), ``state`` (constants packed once, the state as one object), ``result``, ``solver``
(batch solve and step choice), ``stepping`` (one step at a time for co-simulation), ``worst``
(worst-coupler ranking).
"""

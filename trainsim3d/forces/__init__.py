"""Force laws shared by the 1-D train and the 3-D multibody wagons (pure functions).

- :mod:`.couplers`: slack, draft gears (linear, MT-2 friction, elastomer, tabulated), end stops
- :mod:`.resistance`: running (Davis, TB/T 1407), grade and curve resistance
- :mod:`.traction`: traction and dynamic brake curves, adhesion limit
- :mod:`.brakes`: brake-signal propagation, cylinder filling, brake-block force and friction
- :mod:`.suspension`: three-piece bogie: friction wedge, centre plate, side bearings

References
----------
TBT_1407
"""

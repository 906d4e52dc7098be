"""Pure, vectorised physics: numpy only, no pydantic, no pandas, no I/O.

Sign convention everywhere: force, torque, power and current are positive for propulsion /
discharge and negative for regeneration / charge. Every function takes scalars and arrays alike.
"""

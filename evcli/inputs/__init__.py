"""Inputs: what the user gives evsim, read and validated: the vehicle spec, the drive cycle, the
bundled resources and the names that find them."""

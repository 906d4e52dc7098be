"""The model's equations, each written once: numpy ufuncs only, no pydantic, no pandas, no I/O.

Every function is marked :func:`jitable`: called from Python it is plain numpy and works on
scalars and arrays alike (the numpy executor passes one value per vehicle of a batch); called
from a numba-compiled loop the very same source compiles for scalars (the compiled executor).
So no equation has a second, scalar copy anywhere. The one helper both need is :func:`select`,
numpy's ``where`` that stays a scalar on scalars when compiled (numba's ``np.where`` returns a
0-d array there).

Sign convention everywhere: force, torque, power and current are positive for propulsion /
discharge and negative for regeneration / charge.
"""

import numpy as np
from numba import types
from numba.extending import overload
from numba.extending import register_jitable as jitable

__all__ = ["jitable", "select"]


def select(condition, if_true, if_false):
    """``if_true`` where ``condition`` holds, else ``if_false``: ``np.where``, elementwise."""
    return np.where(condition, if_true, if_false)


@overload(select)
def _select_compiled(condition, if_true, if_false):
    if all(isinstance(t, types.Number | types.Boolean) for t in (condition, if_true, if_false)):

        def scalar_select(condition, if_true, if_false):
            return if_true if condition else if_false

        return scalar_select
    return lambda condition, if_true, if_false: np.where(condition, if_true, if_false)

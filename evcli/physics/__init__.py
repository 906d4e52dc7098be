"""The model's equations, each written once: numpy ufuncs only, no pydantic, no pandas, no I/O.

Every function is marked :func:`jitable`: called from Python it is plain numpy and works on
scalars and arrays alike (the numpy executor passes one value per vehicle of a batch); called
from a numba-compiled loop the very same source compiles for scalars (the compiled executor).
So no equation has a second, scalar copy anywhere. Two helpers serve both: :func:`select`,
numpy's ``where`` that stays a scalar on scalars when compiled (numba's ``np.where`` returns a
0-d array there), and :func:`by_kind`, a question a component of several kinds answers, each
kind by its own function, chosen by the record's class (in Python at the call, in numba when it
compiles for the record's type: a loop compiled for one kind holds no branch for another).

A division by a parameter or by the time step is written as a product with its reciprocal in
parentheses, ``x * (1.0 / efficiency)``, ``v * (gear_ratio / wheel_radius_m)``: the compiled
step then works each reciprocal out once and shares it between every use (a division costs
several multiplications, and ``x / efficiency`` written out three times is three), and the time
step's once per run. Both executors run the same expression, so they stay bit-identical.

Sign convention everywhere: force, torque, power and current are positive for propulsion /
discharge and negative for regeneration / charge.
"""

from collections.abc import Callable

import numpy as np
from numba import types
from numba.extending import overload, register_jitable


def jitable(function=None, **options):
    """numba's ``register_jitable``, compiled to be inlined into its caller (``forceinline``):
    a call left in a compiled step loop stops LLVM from vectorising the loop, and costs a call
    a step where it does not, and LLVM's own inliner leaves the larger functions (a motor map's
    lookups and inverse, the limits that call them) as calls. ``options`` as numba takes them."""
    options.setdefault("forceinline", True)
    if function is None:
        return register_jitable(**options)
    return register_jitable(**options)(function)


__all__ = ["by_kind", "every", "jitable", "select"]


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


def every(condition) -> bool:
    """Whether ``condition`` holds for every vehicle (an array's every element, or the one value):
    a loop that has its answer for all of them may stop."""
    return bool(np.all(condition))


@overload(every)
def _every_compiled(condition):
    if isinstance(condition, types.Boolean):
        return lambda condition: condition
    return lambda condition: np.all(condition)


def by_kind(answers: dict[type, Callable]) -> Callable:
    """One question of a component that comes in kinds: ``answers`` maps each kind's record class
    to the jitable function that answers it for that kind, the record its first argument. The
    result is called like any of them, from Python or from compiled code."""

    def answer(record, *args):
        return answers[type(record)](record, *args)

    @overload(answer, jit_options={"forceinline": True})
    def _compiled(record, *args):
        implementation = answers.get(getattr(record, "instance_class", None))
        if implementation is not None:
            return lambda record, *args: implementation(record, *args)
        return None

    return answer

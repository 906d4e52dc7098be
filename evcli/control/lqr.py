"""The linear-quadratic regulator: the state feedback u = -K x that minimises the integral of
x' Q x + u' R u for x' = A x + B u (paper section 2.2.2 and its Figures 5-6, after its ref. [29]).

K = R^-1 B' P, with P the stabilising solution of the continuous algebraic Riccati equation
A' P + P A - P B R^-1 B' P + Q = 0, found from the stable eigenvectors of the Hamiltonian matrix
[[A, -B R^-1 B'], [-Q, -A']] (A. J. Laub, "A Schur method for solving algebraic Riccati
equations", IEEE Trans. Autom. Control 24 (1979) 913-921): a few lines of numpy for the two-state
loops here, so no solver library is needed. Numpy only, at assembly (not in the drive loop).
"""

from __future__ import annotations

import numpy as np


def lqr_gain(a, b, q, r) -> np.ndarray:
    """K of the LQR for each of a stack of systems: ``a`` (..., n, n), ``b`` (..., n, m), ``q``
    (..., n, n), ``r`` (..., m, m); returns (..., m, n)."""
    a, b, q, r = (np.asarray(x, dtype=float) for x in (a, b, q, r))
    n = a.shape[-1]
    r_inv = np.linalg.inv(r)
    b_t = np.swapaxes(b, -1, -2)
    hamiltonian = np.concatenate(
        (np.concatenate((a, -b @ r_inv @ b_t), axis=-1), np.concatenate((-q, -np.swapaxes(a, -1, -2)), axis=-1)),
        axis=-2,
    )
    values, vectors = np.linalg.eig(hamiltonian)
    order = np.argsort(values.real, axis=-1)[..., :n]  # the n stable eigenvalues (negative real parts)
    stable = np.take_along_axis(vectors, order[..., None, :], axis=-1)
    p = np.real(stable[..., n:, :] @ np.linalg.inv(stable[..., :n, :]))
    return r_inv @ b_t @ p


def speed_loop_gains(authority_mps2, error_weight_per_mps2, integral_weight_per_m2, pedal_weight_per_frac2):
    """(k_p [pedal per m/s], k_i [pedal per m]) of the LQR on the speed error e and its integral:
    the state x = (integral of e, e), x' = (e, -b u) for a pedal u that accelerates the vehicle by
    ``b`` [m/s^2] a unit (the road load's slope with speed, a few hundredths per second, is left
    out: it is small against the loop's bandwidth), Q = diag(integral weight, error weight), R =
    the pedal weight. The law u = -K x is then u = k_p e + k_i integral(e): a PI controller whose
    gains the Riccati equation chooses. For this double integrator the Riccati solution has a
    closed form, k_i = sqrt(q_i / r), k_p = sqrt(q_e / r + 2 k_i / b) (the double integrator's
    gains with the input scaled by b; :func:`lqr_gain` gives the same, tests/test_lqr_driver.py),
    which holds for any weights in bounds: an eigenvector solver's matrices turn singular at
    weights a float can still hold. Gains beyond a float come out infinite, and the step check
    refuses them."""
    b, q_e, q_i, r = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (authority_mps2, error_weight_per_mps2,
                                         integral_weight_per_m2, pedal_weight_per_frac2)))  # fmt: skip
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        ki = np.sqrt(q_i / r)
        kp = np.sqrt(q_e / r + 2.0 * ki / b)
    return kp, ki

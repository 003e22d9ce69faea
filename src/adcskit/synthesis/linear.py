"""The small-angle Euler-angle model that Pareschi et al. (2024, §10.2.1) used for pole
placement, about the LVLH frame (x nadir, z orbit normal) rotating at the mean motion n.

With A_BL = I - [alpha x], w = alpha' + A_BL n z, linearising I w' + w x I w = tau gives

    alpha_x'' = ( n (I_x + I_y - I_z) alpha_y' - n^2 (I_z - I_y) alpha_x + tau_x) / I_x
    alpha_y'' = (-n (I_x + I_y - I_z) alpha_x' + n^2 (I_x - I_z) alpha_y + tau_y) / I_y
    alpha_z'' =  tau_z / I_z

(no gravity gradient, as the document's open-loop poles show), x = (alpha, alpha'),
u = tau: x' = A x + B u with B = [0; I^-1]. For the deployed microsat the poles are
0 +- 0.00111i, 0 +- 0.00015i, 0, 0 (eq. 43 prints 0 +- 0.0011i, 0 +- 0.0002i, 0).
``pole_placement`` returns K of u = -K x for given closed-loop poles (scipy place_poles; the
document used MATLAB place with the poles of eq. 44).
"""

import numpy as np
from scipy.signal import place_poles


def small_angle_model(I_diag, n):
    Ix, Iy, Iz = I_diag
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    A[3, 0], A[3, 4] = -n**2 * (Iz - Iy) / Ix, n * (Ix + Iy - Iz) / Ix
    A[4, 1], A[4, 3] = n**2 * (Ix - Iz) / Iy, -n * (Ix + Iy - Iz) / Iy
    B = np.zeros((6, 3))
    B[3:, :] = np.diag(1.0 / np.asarray(I_diag))
    return A, B


def open_loop_poles(A):
    ev = np.linalg.eigvals(A)
    return ev[np.lexsort((ev.imag, -np.abs(ev)))]


def pole_placement(A, B, poles):
    if len(poles) != A.shape[0]:
        raise ValueError(f"poles: {len(poles)} given; expected {A.shape[0]} (complex pairs "
                         "both listed)")
    result = place_poles(A, B, np.asarray(poles))
    return result.gain_matrix, result.computed_poles

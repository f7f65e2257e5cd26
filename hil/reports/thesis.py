"""The numbers Yalman (2017) printed, as printed: the one place they are typed in.

They are data to compare against (hil/reports/reproduce.py) and the "thesis" design model the
controllers may be designed on (hil/design_model.py); nothing computes from them silently.
Keys are the reproduction ids; values are the printed text, digits as printed.
"""

from __future__ import annotations

import numpy as np

PRINTED: dict[str, str] = {
    "surge.e_ss": "0.0741",  # Sec 4.1.1
    # Sec 5.3, the decoupled longitudinal model at u0 = 1.54 m/s
    "lon.f_q.sin_theta": "-0.70465",
    "lon.f_q.q": "-0.50715",
    "lon.f_q.q|q|": "-22.603",
    "lon.f_q.q^2": "-0.018872",
    "lon.f_q.const": "-0.033384",
    "lon.b_q": "-1.6733",
    # (6.5), the decoupled lateral model at u0 = 1.54 m/s
    "lat.f_v.v": "-0.80243",
    "lat.f_v.v|v|": "-20.0",
    "lat.f_v.r": "-0.60456",
    "lat.f_v.r|r|": "-0.32267",
    "lat.f_r.r": "-0.50996",
    "lat.f_r.r|r|": "-11.359",
    "lat.f_r.v": "-4.6135",
    "lat.f_r.v|v|": "-5.0125",
    "lat.b_v": "0.29728",
    "lat.b_r": "-1.6821",
    # (5.7) and Sec 5.2.2
    "pitch.A32": "-0.6892",
    "pitch.A33": "-0.8247",
    "pitch.B3": "-4.1537",
    "pitch.poles_re": "-0.4123",
    "pitch.poles_im": "0.7205",
    "pitch.zeta": "0.6901",
    "pitch.omega_n": "6.2014",
    "pitch.K_theta_p": "-9.0920",
    "pitch.K_theta_d": "-1.8619",
    "pitch.B3_in_characteristic_equation": "4.154",
    "depth.closed_loop_poles_re": "-0.4124",
    "depth.closed_loop_poles_im": "1.8512",
}

#: Design specifications the thesis gives (Sec 5.2.2, 5.3): inputs, not results.
PITCH_OS_PERCENT = 5.0
PITCH_TP_S = 0.7
K_PZ = -0.7
THETA_BAR_DEG = 20.0
U0 = 1.54


def value(key: str) -> float:
    return float(PRINTED[key])


def pitch_linear_printed() -> tuple[np.ndarray, np.ndarray]:
    """(5.7) as printed: A, B on x = [z, theta, q], u = delta_s."""
    A = np.array([[0.0, -U0, 0.0], [0.0, 0.0, 1.0],
                  [0.0, value("pitch.A32"), value("pitch.A33")]])
    B = np.array([[0.0], [0.0], [value("pitch.B3")]])
    return A, B


def lateral_linear_printed() -> tuple[np.ndarray, np.ndarray]:
    """(6.8) as printed: A, B on x = [v, r, psi], u = delta_r."""
    A = np.array([[value("lat.f_v.v"), value("lat.f_v.r"), 0.0],
                  [value("lat.f_r.v"), value("lat.f_r.r"), 0.0], [0.0, 1.0, 0.0]])
    B = np.array([[value("lat.b_v")], [value("lat.b_r")], [0.0]])
    return A, B

"""The ocean current: constant or slowly varying (first-order Gauss-Markov), horizontal, NED.

Fossen (2011), Sec. 10.3: an irrotational current of speed V_c flowing toward direction
beta_c (from north, clockwise) has the NED velocity v_c^n = V_c [cos beta_c, sin beta_c, 0].
The model (:mod:`plant_server.kernel`, ``rhs_current``) turns it into the relative velocity
v_r = v - J1^T v_c^n of the hydrodynamic terms. Here only the current's own evolution:

    V_c(t_k) = V_mean + d_V(t_k)            beta_c(t_k) = beta_mean + d_beta(t_k)
    d(t_k+1) = a d(t_k) + sigma sqrt(1 - a^2) n_k,   a = exp(-dt/tau),  n_k ~ N(0, 1)

the exact discretization of d_dot = -d/tau + white noise with stationary standard deviation
sigma (``gm_sigma_*``), started at d = 0 (the mean). ``gm_tau_s = 0`` is a constant current.
The speed is not clipped: a negative V_c is a flow toward beta_c + 180 deg. The process is
sampled once per control tick and held over the tick's RK4 substeps (the current changes over
minutes, a tick is 10 ms); the draws come from ``numpy.random.default_rng(seed)``, two
standard normals per tick (speed, direction) in one stream, so any run of the same seed and
tick length sees the same current (hil/sil draws the same stream in one block).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_BLOCK = 1024  # ticks of draws taken from the generator at a time (same stream as one block)


@dataclass(frozen=True)
class CurrentOptions:
    """``[plant.current]`` in SI units and radians (the scenario file has degrees)."""

    speed_m_s: float = 0.0
    direction_rad: float = 0.0  # the direction the water flows toward, from north, clockwise
    gm_tau_s: float = 0.0  # Gauss-Markov time constant; 0: constant current
    gm_sigma_speed_m_s: float = 0.0  # stationary standard deviation of the speed
    gm_sigma_direction_rad: float = 0.0  # ... and of the direction
    seed: int = 0

    @property
    def varying(self) -> bool:
        return self.gm_tau_s > 0.0 and (self.gm_sigma_speed_m_s > 0.0
                                        or self.gm_sigma_direction_rad > 0.0)

    @property
    def active(self) -> bool:
        """False: no current at all, and the plant runs today's model unchanged."""
        return self.speed_m_s != 0.0 or self.varying

    def gm_coefficients(self, dt: float) -> tuple[float, float, float]:
        """(a, b_speed, b_direction) of the recursion d <- a d + b n for a tick of ``dt``."""
        if not self.varying:
            return 1.0, 0.0, 0.0
        a = math.exp(-dt / self.gm_tau_s)
        q = math.sqrt(-math.expm1(-2.0 * dt / self.gm_tau_s))
        return a, self.gm_sigma_speed_m_s * q, self.gm_sigma_direction_rad * q


def ned(speed_m_s: float, direction_rad: float) -> tuple[float, float, float]:
    """v_c^n of a horizontal current: [V cos beta, V sin beta, 0]."""
    return (speed_m_s * math.cos(direction_rad), speed_m_s * math.sin(direction_rad), 0.0)


class CurrentProcess:
    """The current of one run, advanced tick by tick (:meth:`step`)."""

    def __init__(self, options: CurrentOptions) -> None:
        self.options = options
        self.d_speed = 0.0
        self.d_direction = 0.0
        self._rng = np.random.default_rng(options.seed)
        self._draws = np.zeros((0, 2))
        self._i = 0
        self._coef: tuple[float, tuple[float, float, float]] | None = None

    @property
    def speed_m_s(self) -> float:
        return self.options.speed_m_s + self.d_speed

    @property
    def direction_rad(self) -> float:
        return self.options.direction_rad + self.d_direction

    def ned(self) -> tuple[float, float, float]:
        """The current now, NED (m/s)."""
        return ned(self.speed_m_s, self.direction_rad)

    def step(self, dt: float) -> None:
        """Advance the Gauss-Markov deviations by one tick of ``dt`` (no-op when constant)."""
        o = self.options
        if not o.varying:
            return
        if self._coef is None or self._coef[0] != dt:
            self._coef = (dt, o.gm_coefficients(dt))
        a, b_s, b_d = self._coef[1]
        if self._i >= len(self._draws):
            self._draws = self._rng.standard_normal((_BLOCK, 2))
            self._i = 0
        n_s, n_d = self._draws[self._i]
        self._i += 1
        self.d_speed = a * self.d_speed + b_s * float(n_s)
        self.d_direction = a * self.d_direction + b_d * float(n_d)


def draws(options: CurrentOptions, n: int) -> np.ndarray:
    """The (n, 2) standard normals :class:`CurrentProcess` consumes over n ticks."""
    return np.random.default_rng(options.seed).standard_normal((n, 2))

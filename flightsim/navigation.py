"""Navigation: a GNSS receiver model and the Kalman filter that guidance flies on.

:class:`GnssReceiver` turns the true position into fixes at ``rate_hz`` with Gaussian
horizontal/vertical noise, a constant bias and dropouts (a Poisson process of outages of
fixed length). :class:`NavFilter` is a Kalman filter (filterpy's equations) over
``[east, north, up, v_east, v_north, v_up]`` driven by the accelerometer (modelled as the
true ENU acceleration plus a constant bias and white noise) and corrected by each fix. Both
take their randomness from a ``numpy.random.Generator`` handed in by the caller.

filterpy is the reference the tests hold the filter to, not an import of this module: its
package imports every filter it has (the UKF's and the statistics' SciPy, about a second of
CPU), and a flight needs none of them; the one formula taken from it, the discrete white
noise of :func:`white_noise_q`, is written out.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from flightsim import _navkernels
from scenarios.model import Gnss

#: Accelerometer white noise per sample (m/s^2) and the spread of its constant bias.
IMU_NOISE_MPS2 = 0.05
IMU_BIAS_SIGMA_MPS2 = 0.01


def white_noise_q(dt_s: float, var: float, block_size: int) -> NDArray[np.float64]:
    """The process noise ``(2 b, 2 b)`` of ``b = block_size`` axes of a constant-velocity
    model driven by white acceleration of variance ``var`` held over each step of ``dt_s``
    (Bar-Shalom, Li and Kirubarajan 2001, p. 274), ordered by derivative
    (``[x, y, z, x', y', z']``): filterpy's ``Q_discrete_white_noise(dim=2, dt, var,
    block_size, order_by_dim=False)``, computed the same way (so the same floats)."""
    q2 = np.array([[0.25 * dt_s**4, 0.5 * dt_s**3], [0.5 * dt_s**3, dt_s**2]])
    q: NDArray[np.float64] = np.kron(q2, np.eye(block_size)) * var
    return q


class GnssReceiver:
    """Fixes of the true position: ``truth + bias + N(0, diag(sh, sh, sv)^2)``.

    Parameters
    ----------
    gnss : Gnss
        Rate, noise, bias and dropout model.
    rng : numpy.random.Generator
        Source of the noise and of the dropout schedule.
    horizon_s : float
        Longest flight the dropout schedule must cover (s).
    """

    #: fixes' noise drawn at once (the draws are the same, one fix's three at a time)
    _BLOCK = 256

    def __init__(self, gnss: Gnss, rng: np.random.Generator, horizon_s: float) -> None:
        self.gnss = gnss
        self.period_s = 1.0 / gnss.rate_hz
        self._rng = rng
        self._bias = tuple(float(b) for b in gnss.bias_m)
        self._sigma = (gnss.sigma_h_m, gnss.sigma_h_m, gnss.sigma_v_m)
        self.dropouts_s = _dropout_schedule(gnss, rng, horizon_s)
        self.next_fix_s = 0.0
        self._noise: list[list[float]] = []  # standard normals, three a fix
        self._i = 0

    def in_dropout(self, t_s: float) -> bool:
        """Whether ``t_s`` falls in a dropout."""
        for a, b in self.dropouts_s:
            if a <= t_s < b:
                return True
            if a > t_s:
                break
        return False

    def due(self, t_s: float) -> bool:
        """Whether a fix is due at ``t_s`` (fixes come every ``1 / rate_hz`` s)."""
        return t_s + 1e-9 >= self.next_fix_s

    def fix(
        self, t_s: float, truth_enu_m: tuple[float, float, float]
    ) -> tuple[float, float, float] | None:
        """The fix at ``t_s`` ``(east, north, up)``, or ``None`` during a dropout. Advances
        the schedule.

        The noise is drawn whether or not the fix is lost, so a dropout does not shift the
        noise of later fixes (runs with and without dropouts stay comparable). The noise of
        fix ``k`` is the generator's standard normals ``3k .. 3k + 2`` (after the dropout
        schedule's draws), drawn in blocks.
        """
        self.next_fix_s += self.period_s
        while self.next_fix_s <= t_s:
            self.next_fix_s += self.period_s
        if self._i >= len(self._noise):
            self._noise = self._rng.standard_normal((self._BLOCK, 3)).tolist()
            self._i = 0
        ze, zn, zu = self._noise[self._i]
        self._i += 1
        if self.in_dropout(t_s):
            return None
        (te, tn, tu), (be, bn, bu), (se, sn, su) = truth_enu_m, self._bias, self._sigma
        return te + be + ze * se, tn + bn + zn * sn, tu + bu + zu * su


def _dropout_schedule(
    gnss: Gnss, rng: np.random.Generator, horizon_s: float
) -> tuple[tuple[float, float], ...]:
    """Outage intervals ``(start_s, end_s)``: Poisson arrivals at ``dropout_rate_per_min``,
    each ``dropout_duration_s`` long."""
    if gnss.dropout_rate_per_min <= 0 or gnss.dropout_duration_s <= 0:
        return ()
    rate_hz = gnss.dropout_rate_per_min / 60.0
    out = []
    t = float(rng.exponential(1.0 / rate_hz))
    while t < horizon_s:
        out.append((t, t + gnss.dropout_duration_s))
        t += gnss.dropout_duration_s + float(rng.exponential(1.0 / rate_hz))
    return tuple(out)


class Accelerometer:
    """ENU acceleration as an IMU would report it: truth + constant bias + white noise.

    The noise is drawn from ``rng`` in blocks (one draw per call would cost more than the
    filter), so a flight consumes the stream in the same order every time.
    """

    _BLOCK = 1024

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self.bias = rng.standard_normal(3) * IMU_BIAS_SIGMA_MPS2
        self._noise: list[list[float]] = []  # bias + noise, a block of rows as floats
        self._i = 0
        self._u = np.zeros((3, 1))

    def sample(self, ae_mps2: float, an_mps2: float, au_mps2: float) -> tuple[float, float, float]:
        """The measurement of the true ENU acceleration ``(east, north, up)``."""
        if self._i >= len(self._noise):
            block = self._rng.standard_normal((self._BLOCK, 3)) * IMU_NOISE_MPS2 + self.bias
            self._noise = block.tolist()
            self._i = 0
        ne, nn, nu = self._noise[self._i]
        self._i += 1
        return ae_mps2 + ne, an_mps2 + nn, au_mps2 + nu

    def measure(self, ae_mps2: float, an_mps2: float, au_mps2: float) -> NDArray[np.float64]:
        """:meth:`sample` as an array of shape ``(3, 1)``, reused by the next call."""
        u = self._u
        u[0, 0], u[1, 0], u[2, 0] = self.sample(ae_mps2, an_mps2, au_mps2)
        return u


class NavFilter:
    """Loosely coupled GNSS/accelerometer Kalman filter.

    State ``[east, north, up, v_east, v_north, v_up, b_east, b_north, b_up]`` (m, m/s,
    m/s^2): position, velocity and the accelerometer's bias. The measured acceleration
    drives the prediction (``u``), the bias is subtracted from it, and each GNSS fix
    corrects position (and, through the correlations, velocity and bias). The equations are
    filterpy's ``KalmanFilter`` (its process noise filterpy's ``Q_discrete_white_noise``:
    :func:`white_noise_q`), stepped by the numba kernels of
    :mod:`flightsim._navkernels` (the update in Joseph form, as filterpy's) on one packed
    array (``F``, ``B``, ``Q``, ``R``, ``x`` and ``P`` are views of it).

    Parameters
    ----------
    dt_s : float
        Prediction step (s): the guidance interval.
    gnss : Gnss
        Fix noise (sets the measurement covariance ``R``).
    x0 : numpy.ndarray
        Initial position and velocity ``(6,)``; the bias starts at 0.
    """

    def __init__(self, dt_s: float, gnss: Gnss, x0: NDArray[np.float64]) -> None:
        i3 = np.eye(3)
        z3 = np.zeros((3, 3))
        h2 = 0.5 * dt_s * dt_s
        K = _navkernels
        # everything the kernels read and write in one array (:func:`_navkernels.step`);
        # the attributes are views of it
        self._m = m = np.zeros((K.N_ROWS, 9))
        self.F = m[K.F_ROWS]
        self.F[:] = np.block([[i3, dt_s * i3, -h2 * i3], [z3, i3, -dt_s * i3], [z3, z3, i3]])
        self.B = m[K.BT_ROWS].T
        self.B[:] = np.vstack([h2 * i3, dt_s * i3, z3])
        self.H = np.hstack([i3, z3, z3])
        self.Q = m[K.Q_ROWS]
        # accelerometer white noise enters position and velocity; the bias drifts slowly
        self.Q[:6, :6] = white_noise_q(dt_s, 4.0 * IMU_NOISE_MPS2**2, 3)
        self.Q[6:, 6:] = i3 * (1e-4 * IMU_BIAS_SIGMA_MPS2) ** 2 * dt_s
        r = np.array([gnss.sigma_h_m, gnss.sigma_h_m, gnss.sigma_v_m]) ** 2
        self.R = m[K.R_ROWS, :3]
        self.R[:] = np.diag(np.maximum(r, 1e-4))
        self._x = m[K.X_ROW]
        self._x[:6] = np.asarray(x0, dtype=np.float64)
        self._P = m[K.P_ROWS]
        self._P[:] = np.diag(
            np.concatenate(
                [np.maximum(r, 1.0), [1.0, 1.0, 1.0], [(3 * IMU_BIAS_SIGMA_MPS2) ** 2] * 3]
            )
        )
        #: ``step(do_predict, ae, an, au, do_fix, ze, zn, zu)``: :meth:`advance` on plain
        #: floats and flags, the kernel bound to the packed array (no Python frame between
        #: the flight loop and the kernel)
        self.step: Callable[..., tuple[float, ...]] = functools.partial(_navkernels.step, m)

    def predict(self, accel_enu_mps2: NDArray[np.float64]) -> None:
        """Propagate one step with the measured acceleration, ``(3, 1)`` (or ``(3,)``)."""
        ae, an, au = np.asarray(accel_enu_mps2, dtype=np.float64).reshape(3).tolist()
        self.predict_enu(ae, an, au)

    def predict_enu(self, ae_mps2: float, an_mps2: float, au_mps2: float) -> None:
        """:meth:`predict` with the measured acceleration as three floats (east, north, up)."""
        _navkernels.step(self._m, True, ae_mps2, an_mps2, au_mps2, False, 0.0, 0.0, 0.0)

    def update(self, fix_enu_m: NDArray[np.float64] | tuple[float, float, float]) -> None:
        """Correct with a position fix ``(3,)``."""
        ze, zn, zu = np.asarray(fix_enu_m, dtype=np.float64).reshape(3).tolist()
        _navkernels.step(self._m, False, 0.0, 0.0, 0.0, True, ze, zn, zu)

    def advance(
        self,
        accel_enu_mps2: tuple[float, float, float] | None,
        fix_enu_m: tuple[float, float, float] | None,
    ) -> tuple[float, ...]:
        """A guidance step in one kernel call: :meth:`predict_enu` with the measured
        acceleration (unless ``None``), then :meth:`update` with the fix (unless ``None``).
        Returns :meth:`estimate` after it."""
        ae, an, au = accel_enu_mps2 or (0.0, 0.0, 0.0)
        ze, zn, zu = fix_enu_m or (0.0, 0.0, 0.0)
        return _navkernels.step(
            self._m, accel_enu_mps2 is not None, ae, an, au, fix_enu_m is not None, ze, zn, zu
        )

    def estimate(self) -> tuple[float, ...]:
        """The position and velocity estimate and the position covariance, 15 floats:
        ``x[0:6]`` (east, north, up, v_east, v_north, v_up), then ``P[:3, :3]`` row by row."""
        return tuple(self._x[:6].tolist() + self._P[:3, :3].ravel().tolist())

    @property
    def x(self) -> NDArray[np.float64]:
        """State estimate ``(9,)`` (a view: copy to keep it)."""
        return self._x

    @property
    def P(self) -> NDArray[np.float64]:
        """State covariance ``(9, 9)`` (a view: copy to keep it)."""
        return self._P

    @property
    def pos_cov(self) -> NDArray[np.float64]:
        """Covariance of the position estimate ``(3, 3)`` (east, north, up; m^2): the
        filter's ``P[:3, :3]`` (a view: copy to keep it)."""
        return self._P[:3, :3]


def warm_kernels() -> None:
    """Load the filter's numba kernels (from their on-disk cache; compiled the first time on
    a machine), so that a process's first flight does not pay for it."""
    _navkernels.warm()

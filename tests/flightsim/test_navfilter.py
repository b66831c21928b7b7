"""The navigation filter's kernels against filterpy's ``KalmanFilter`` (the reference)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from flightsim.navigation import IMU_NOISE_MPS2, NavFilter, white_noise_q
from scenarios.model import Gnss


def test_the_filter_matches_filterpy_step_for_step() -> None:
    """A hundred steps of predictions with random accelerations and a fix every fourth:
    state and covariance equal to filterpy's within rounding."""
    rng = np.random.default_rng(5)
    gnss = Gnss(sigma_h_m=1.5, sigma_v_m=3.0)
    x0 = rng.normal(size=6) * 100.0
    nav = NavFilter(0.05, gnss, x0)
    kf = KalmanFilter(dim_x=9, dim_z=3, dim_u=3)
    kf.F, kf.B, kf.H, kf.Q, kf.R = nav.F, nav.B, nav.H, nav.Q, nav.R
    kf.x = nav.x.copy().reshape(9, 1)
    kf.P = nav.P.copy()
    for i in range(100):
        u = rng.normal(size=(3, 1))
        nav.predict(u)
        kf.predict(u=u)
        if i % 4 == 0:
            z = rng.normal(size=3) * 10.0
            nav.update(z)
            kf.update(z.reshape(3, 1))
        np.testing.assert_allclose(nav.x, kf.x[:, 0], rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(nav.P, kf.P, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(nav.pos_cov, kf.P[:3, :3], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("dt_s", [0.02, 0.05, 0.1, 1.0 / 3.0, 1.0, 2.5])
@pytest.mark.parametrize("block_size", [1, 3])
def test_the_process_noise_is_filterpys(dt_s: float, block_size: int) -> None:
    """:func:`white_noise_q` is filterpy's ``Q_discrete_white_noise`` (dim 2, ordered by
    derivative), float for float: the filter's noise is the reference's, not an
    approximation of it."""
    from filterpy.common import Q_discrete_white_noise

    var = 4.0 * IMU_NOISE_MPS2**2
    ref = Q_discrete_white_noise(dim=2, dt=dt_s, var=var, block_size=block_size, order_by_dim=False)
    got = white_noise_q(dt_s, var, block_size)
    assert got.shape == ref.shape == (2 * block_size, 2 * block_size)
    assert np.array_equal(got, ref)


def test_the_navigation_filter_imports_no_filterpy_or_scipy_stats() -> None:
    """A flight's filter needs neither filterpy nor SciPy's statistics (which filterpy's
    package imports, about a second of CPU; numba itself imports ``scipy.linalg`` for its
    BLAS): a fresh interpreter that builds and steps one has loaded neither."""
    probe = (
        "import sys, numpy as np\n"
        "from flightsim.navigation import NavFilter\n"
        "from scenarios.model import Gnss\n"
        "nav = NavFilter(0.05, Gnss(sigma_h_m=1.5, sigma_v_m=3.0), np.zeros(6))\n"
        "nav.predict(np.ones(3)); nav.update((1.0, 2.0, 3.0))\n"
        "heavy = ('filterpy', 'scipy.stats')\n"
        "print(sorted(m for m in sys.modules if m.startswith(heavy)))\n"
    )
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[]"

"""Metric functions against signals with known values."""

import numpy as np
import pytest

from exo_verify.simulate import metrics

h = 1e-3
t = np.arange(0, 10001) * h


def test_rmse_of_a_sine_and_a_constant():
    e = np.column_stack([0.3 * np.sin(2 * np.pi * t), np.full_like(t, -0.2)])
    r = metrics.rmse(e)
    assert r[0] == pytest.approx(0.3 / np.sqrt(2), rel=1e-4)
    assert r[1] == pytest.approx(0.2, rel=1e-14)


def test_max_abs():
    x = np.column_stack([np.sin(t), -3 * np.exp(-t)])
    np.testing.assert_allclose(metrics.max_abs(x), [1.0, 3.0], rtol=1e-6)


def test_settling_time_of_an_exponential():
    e = np.column_stack([0.5 * np.exp(-t), 0.005 * np.ones_like(t), np.ones_like(t)])
    st = metrics.settling_time(t, e, band=0.01)
    # 0.5 exp(-t) = 0.01 at t = ln 50; the last sample outside the band is just before
    assert st[0] == pytest.approx(np.log(50.0), abs=h)
    assert st[0] < np.log(50.0)
    assert st[1] == 0.0          # never outside the band
    assert np.isnan(st[2])       # still outside at the end: not settled


def test_settling_band_is_configurable():
    e = 0.5 * np.exp(-t)
    assert metrics.settling_time(t, e, band=0.1)[0] == pytest.approx(np.log(5.0), abs=h)


def test_chattering_separates_smooth_from_switching():
    smooth = np.sin(t)
    switching = 0.5 * (-1.0) ** np.arange(len(t))
    assert metrics.chattering(smooth)[0] < 1e-6
    assert metrics.chattering(switching)[0] == pytest.approx(4 * 0.5)


def test_energy_is_the_integral_of_tau_squared():
    tau = np.full((10000, 2), 2.0)
    tau[:, 1] = np.sin(2 * np.pi * t[:-1])
    en = metrics.energy(tau, h)
    assert en[0] == pytest.approx(4.0 * 10.0)
    assert en[1] == pytest.approx(5.0, rel=1e-6)


def test_all_metrics_keys_and_shapes():
    e = np.zeros((len(t), 3))
    tau = np.ones((len(t) - 1, 3))
    m = metrics.all_metrics(t, e, tau, h)
    assert set(m) == set(metrics.METRIC_NAMES)
    assert all(v.shape == (3,) for v in m.values())


def test_a_diverged_error_is_never_settled():
    e = np.zeros((len(t), 2))
    e[5000:, 0] = np.nan
    e[5000:6000, 1] = np.inf
    st = metrics.settling_time(t, e)
    assert np.isnan(st[0])
    assert st[1] == pytest.approx(t[5999])

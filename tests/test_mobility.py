"""PURL-II mobility, eq. (28), against the wheel kinematics (26), and the weights (30)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from purl_gym.kinematics import ee_position, wheel_rates_to_twist
from purl_gym.metrics.mobility import mobility_weights, normalized_mobility, platform_mobility
from purl_gym.parameters import get_parameters

FIG11_POSE = np.array([-1.0, -1.0, 1.3, math.radians(60)])
FIG11_ARM = np.radians([18, 60, 90, 0, 0])
FIG11_GOAL = np.array([1.0, 0.5, 0.7])


@pytest.mark.parametrize("params", ["purl2", "paper-sim"])
def test_mobility_28_against_wheel_kinematics_26(params):
    # Every wheel-rate input of unit 2-norm, qdot_r^2 + qdot_l^2 = 1, gives (26)'s (nu, omega)
    # with |nu| = nu(omega) of (28).
    p = get_parameters(params)
    phi = np.linspace(0, 2 * math.pi, 721)
    nu, omega = wheel_rates_to_twist(np.cos(phi), np.sin(phi), p)
    # Squares: the square root of (28) magnifies round-off where nu -> 0.
    np.testing.assert_allclose(nu**2, platform_mobility(omega, p) ** 2, atol=1e-15)
    # (nu, omega l) lie on the circle of radius r / sqrt(2) (Fig. 7).
    np.testing.assert_allclose(np.hypot(nu, omega * p.half_track), p.wheel_radius / math.sqrt(2),
                               rtol=1e-12)


def test_mobility_extremes():
    p = get_parameters("purl2")
    r, l = p.wheel_radius, p.half_track
    assert float(platform_mobility(0.0, p)) == pytest.approx(r / math.sqrt(2), rel=1e-15)
    assert float(normalized_mobility(0.0, p)) == pytest.approx(1.0, rel=1e-15)
    limit = r / (math.sqrt(2) * l)
    assert float(platform_mobility(limit, p)) == pytest.approx(0.0, abs=1e-9)
    assert float(platform_mobility(2 * limit, p)) == 0.0  # infeasible for a unit input
    omega = np.linspace(-limit, limit, 101)
    hat = normalized_mobility(omega, p)
    np.testing.assert_allclose(hat**2, 1 - 2 * omega**2 * l**2 / r**2, atol=1e-12)
    assert np.all((hat >= 0) & (hat <= 1 + 1e-12))
    np.testing.assert_allclose(platform_mobility(omega, p), platform_mobility(-omega, p))


def test_sum_normalisation_would_not_give_28():
    # The text's "qdot_l + qdot_r = 1" makes nu = r/2 whatever omega: (28) needs the 2-norm.
    p = get_parameters("purl2")
    qdot_r = np.linspace(-2, 3, 11)
    nu, omega = wheel_rates_to_twist(qdot_r, 1 - qdot_r, p)
    np.testing.assert_allclose(nu, p.wheel_radius / 2)
    assert not np.allclose(nu, platform_mobility(omega, p))


@pytest.mark.parametrize("distance, expected", [
    ("distance", (0.345, 0.331, 1.06, 1.0)),
    ("epsilon", (2.0, 1.61, 1.06, 1.0)),
])
def test_fig11_weights(distance, expected):
    z_ee = float(ee_position(FIG11_POSE, FIG11_ARM, "paper-sim")[2])
    assert z_ee == pytest.approx(1.3 + math.sin(math.radians(60)) - 0.5, abs=1e-12)
    weights = mobility_weights(FIG11_POSE, FIG11_GOAL, z_ee, omega=0.0, params="paper-sim",
                               distance=distance)
    np.testing.assert_allclose(weights, expected, atol=5e-3)


def test_weights_fall_with_mobility_toward_the_goal():
    z_ee = float(ee_position(FIG11_POSE, FIG11_ARM, "paper-sim")[2])
    fast = mobility_weights(FIG11_POSE, FIG11_GOAL, z_ee, omega=0.0, params="paper-sim",
                            distance="epsilon")
    turning = mobility_weights(FIG11_POSE, FIG11_GOAL, z_ee, omega=0.3, params="paper-sim",
                               distance="epsilon")
    assert np.all(turning[:2] > fast[:2]) and turning[2] == fast[2]
    away = FIG11_POSE.copy()
    away[3] = math.radians(240)  # facing away: projections clipped, w = 1/e
    np.testing.assert_allclose(mobility_weights(away, FIG11_GOAL, z_ee, distance="epsilon")[:2],
                               10.0)


@pytest.mark.parametrize("call", [
    lambda: platform_mobility(np.nan),
    lambda: platform_mobility(np.array([0.1, np.inf])),
    lambda: mobility_weights(FIG11_POSE[:3], FIG11_GOAL, 1.0),
    lambda: mobility_weights(FIG11_POSE, FIG11_GOAL[:2], 1.0),
    lambda: mobility_weights(FIG11_POSE, FIG11_GOAL, 1.0, distance="manhattan"),
    lambda: mobility_weights(FIG11_POSE, FIG11_GOAL, 1.0, eps=0.0),
    lambda: platform_mobility(0.1, params="segway"),
])
def test_bad_input_raises_value_error(call):
    with pytest.raises(ValueError):
        call()

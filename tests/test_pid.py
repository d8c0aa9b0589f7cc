"""Incremental PID, eqs. (37)-(39), with the corrected nu2 = KD (docs/papers/purl2.md §7)."""

from __future__ import annotations

import numpy as np
import pytest

from purl_gym.control import IncrementalPID

KP, KI, KD, TS = 2.0, 30.0, 0.004, 1e-3  # continuous gains of (37); 1 kHz as on PURL-II


def positional(errors: np.ndarray, kp: float, ki: float, kd: float, ts: float) -> np.ndarray:
    """m(k) = Kp e(k) + KI sum_{j<=k} e(j) + KD (e(k) - e(k-1)), KI = Ki Ts, KD = Kd / Ts."""
    previous = np.concatenate([[0.0], errors[:-1]])
    return kp * errors + ki * ts * np.cumsum(errors) + kd / ts * (errors - previous)


def incremental_with(nu: tuple[float, float, float], errors: np.ndarray) -> np.ndarray:
    """Sum of the increments (39) with the given coefficients."""
    padded = np.concatenate([[0.0, 0.0], errors])
    delta = nu[0] * padded[2:] + nu[1] * padded[1:-1] + nu[2] * padded[:-2]
    return np.cumsum(delta)


def test_coefficients_are_the_corrected_39():
    pid = IncrementalPID(KP, KI, KD, TS)
    k_i, k_d = KI * TS, KD / TS
    np.testing.assert_allclose(pid.nu, [KP + k_i + k_d, -KP - 2 * k_d, k_d])


def test_incremental_equals_positional_over_random_errors():
    errors = np.random.default_rng(0).normal(0.0, 1.0, 200)
    pid = IncrementalPID(KP, KI, KD, TS)
    out = np.array([pid(e)[0] for e in errors])
    np.testing.assert_allclose(out, positional(errors, KP, KI, KD, TS), rtol=0, atol=1e-11)


def test_the_printed_2kd_is_wrong():
    errors = np.random.default_rng(0).normal(0.0, 1.0, 200)
    k_i, k_d = KI * TS, KD / TS
    printed = incremental_with((KP + k_i + k_d, -KP - 2 * k_d, 2 * k_d), errors)
    corrected = incremental_with((KP + k_i + k_d, -KP - 2 * k_d, k_d), errors)
    reference = positional(errors, KP, KI, KD, TS)
    np.testing.assert_allclose(corrected, reference, atol=1e-11)
    assert np.max(np.abs(printed - reference)) > 1.0  # a KD-sized error in every sample


def test_channels_are_independent_and_reset_clears_the_history():
    errors = np.random.default_rng(1).normal(0.0, 1.0, (50, 2))
    pid = IncrementalPID(KP, KI, KD, TS, channels=2)
    out = np.array([pid(e) for e in errors])
    for c in range(2):
        np.testing.assert_allclose(out[:, c], positional(errors[:, c], KP, KI, KD, TS), atol=1e-11)
    pid.reset()
    np.testing.assert_array_equal(pid(np.zeros(2)), np.zeros(2))


def test_output_clamp_and_no_windup():
    pid = IncrementalPID(KP, KI, 0.0, TS, limit=1.0)
    for _ in range(5000):  # a large error for 5 s saturates the output ...
        out = pid(10.0)
        assert abs(out[0]) <= 1.0
    out = pid(-0.01)  # ... and it comes off the limit on the first sample of the reversed error
    assert out[0] < 1.0


def test_wheel_velocity_loop_tracks_a_step_without_steady_state_error():
    """First-order wheel (time constant 50 ms, gain 10 rad/s per unit PWM) at 1 kHz."""
    tau, gain, target = 0.05, 10.0, 8.0
    pid = IncrementalPID(0.05, 2.0, 0.0, TS, limit=1.0)
    rate = 0.0
    for _ in range(3000):
        pwm = pid(target - rate)[0]
        rate += TS / tau * (gain * pwm - rate)
    assert rate == pytest.approx(target, abs=1e-3)


@pytest.mark.parametrize("ts", [0.0, -1e-3, float("nan")])
def test_bad_sample_time_raises(ts):
    with pytest.raises(ValueError, match="sample_time"):
        IncrementalPID(KP, KI, KD, ts)


def test_run_equals_calls_bit_for_bit():
    """The closed loop of ``run`` (Python floats) and one ``__call__`` per period agree exactly."""
    rng = np.random.default_rng(2)
    measured = rng.normal(0.0, 3.0, (40, 2)).tolist()
    targets = [1.5, -0.5]
    reference = IncrementalPID(KP, KI, KD, TS, limit=[0.8, 2.0], channels=2)
    expected = [reference(np.subtract(targets, y)) for y in measured]
    pid = IncrementalPID(KP, KI, KD, TS, limit=[0.8, 2.0], channels=2)
    feed, outputs = iter(measured), []
    pid.run(targets, lambda: next(feed), lambda m: outputs.append(list(m)), len(measured))
    np.testing.assert_array_equal(outputs, expected)
    np.testing.assert_array_equal(pid.output, reference.output)
    assert np.abs(np.array(expected)).max() == 2.0  # the clamp was exercised
    np.testing.assert_array_equal(pid(np.ones(2)), reference(np.ones(2)))  # same history

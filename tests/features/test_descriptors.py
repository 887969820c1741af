"""Descriptors of paper 004: Fourier smoothness, quadratic curvature with its five cases, relative position."""

from __future__ import annotations

import numpy as np
import pytest

from graspprim.features.descriptors import (
    CURVATURE_CASES,
    eval_fourier_series,
    fit_fourier_series,
    quadratic_curvature,
    relative_position,
    smoothness,
)

D = 0.15  # open distance used in these unit tests (m)


def test_fourier_fit_recovers_a_series() -> None:
    """A profile that is a 5-harmonic series is fitted exactly, and f'' matches the analytic one."""
    x = np.linspace(0, 1, 60)
    y = 1.0 + 0.2 * np.cos(np.pi * x) - 0.05 * np.sin(3 * np.pi * x)
    coeffs = fit_fourier_series(x, y, harmonics=5)
    np.testing.assert_allclose(eval_fourier_series(coeffs, x), y, atol=1e-9)
    f2 = -0.2 * np.pi**2 * np.cos(np.pi * x) + 0.05 * 9 * np.pi**2 * np.sin(3 * np.pi * x)
    np.testing.assert_allclose(eval_fourier_series(coeffs, x, derivative=2), f2, atol=1e-6)


def _profile(widths_of_depth, length: float = 0.1, n: int = 50):
    z = 0.5 * length - (np.arange(n) + 0.5) * length / n
    return z, widths_of_depth(0.5 * length - z), 0.5 * length, length


def test_smoothness_positive_for_constant_negative_for_steps() -> None:
    """A constant profile gives s = 1, a three-step staircase s < 0 at the default t = 25."""
    s_flat, m_flat, _ = smoothness(*_profile(lambda d: np.full_like(d, 0.05)), harmonics=5, threshold=25.0)
    assert s_flat == pytest.approx(1.0) and m_flat == pytest.approx(0.0, abs=1e-9)
    steps = lambda d: np.select([d < 0.033, d < 0.066], [0.03, 0.06], 0.09)  # noqa: E731
    s_step, m_step, _ = smoothness(*_profile(steps), harmonics=5, threshold=25.0)
    assert s_step < 0 and m_step > 25


def test_smoothness_is_scale_free() -> None:
    """Normalised units: the same shape at 10x the size has the same s."""
    shape = lambda d, L: 0.02 + 0.01 * np.sin(np.pi * d / L)  # noqa: E731
    s_small, *_ = smoothness(*_profile(lambda d: shape(d, 0.1), 0.1), harmonics=5, threshold=25.0)
    s_big, *_ = smoothness(*_profile(lambda d: 10 * shape(d, 1.0), 1.0), harmonics=5, threshold=25.0)
    assert s_small == pytest.approx(s_big, abs=1e-9)


@pytest.mark.parametrize(
    ("profile", "case"),
    [
        (lambda z: 0.05 + 20 * z**2, "max-min-max"),  # waist (hourglass)
        (lambda z: 0.08 - 20 * z**2, "min-max-min"),  # barrel (sphere-like)
        (lambda z: 0.06 + 0.3 * z, "max-min"),  # wider at the top, read top down
        (lambda z: 0.06 - 0.3 * z, "min-max"),  # cone standing on its tip vs on its base
        (lambda z: np.full_like(z, 0.06), "none"),  # constant: not bending
    ],
)
def test_curvature_five_cases(profile, case: str) -> None:
    """Each of the paper's five extremum cases is recognised on the finger interval."""
    z = np.linspace(0.05, -0.05, 51)
    c, index, m = quadratic_curvature(z, profile(z), np.array([-0.05]), np.array([0.05]), D, 0.002)
    assert CURVATURE_CASES[int(index[0])] == case
    assert m[0] == pytest.approx(np.max(profile(z)), abs=1e-4)
    assert c[0] == pytest.approx(1 - 4 * (m[0] / D - 0.5) ** 2, abs=1e-9)


def test_curvature_peaks_at_half_the_opening() -> None:
    """c = 1 when the largest width is d/2, 0 at 0 and at d, negative beyond d."""
    z = np.linspace(0.05, -0.05, 21)
    for width, expected in [(D / 2, 1.0), (D, 0.0), (1e-9, 0.0)]:
        c, *_ = quadratic_curvature(z, np.full_like(z, width), np.array([-0.05]), np.array([0.05]), D, 0.002)
        assert c[0] == pytest.approx(expected, abs=1e-6)
    c, *_ = quadratic_curvature(z, np.full_like(z, 1.2 * D), np.array([-0.05]), np.array([0.05]), D, 0.002)
    assert c[0] < 0
    c, *_ = quadratic_curvature(z, np.full_like(z, D / 2), np.array([-0.05]), np.array([0.05]), D, 0.002, 0.0)
    assert c[0] == 0.0  # a fixed value for "not bending" when asked for


def test_curvature_uses_only_the_finger_interval() -> None:
    """Candidates see only their own interval: a step outside it does not change their case."""
    z = np.linspace(0.1, -0.1, 101)
    widths = np.where(z > 0.0, 0.03, 0.09)
    _, index, _ = quadratic_curvature(z, widths, np.array([0.02, -0.09]), np.array([0.1, -0.01]), D, 0.002)
    assert [CURVATURE_CASES[i] for i in index] == ["none", "none"]


def test_relative_position() -> None:
    """h = 1 at the centre, 0 at the top, symmetric below (Eq. 4 with |.|)."""
    np.testing.assert_allclose(relative_position(np.array([0.0, 0.05, -0.05, 0.025]), 0.0, 0.05), [1, 0, 0, 0.5])

"""The paper's primitive rule: 18 mm / 36 mm from the hand, thresholds derived from d, l, w."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import pytest

from graspprim.features.errors import SelectionConfigError
from graspprim.features.primitive_rule import PRIMITIVE_IDS, PrimitiveRule
from graspprim.sim_collect.hand.config import HandConfig


def test_default_hand_gives_the_papers_thresholds() -> None:
    """With w = 20 mm the fingertip thresholds are the paper's 18 mm and 36 mm."""
    hand = HandConfig()
    rule = PrimitiveRule.from_hand(hand)
    assert rule.fingertip_width_max == pytest.approx(0.9 * hand.fingertip_thickness)
    assert rule.fingertip_thickness_max == pytest.approx(1.8 * hand.fingertip_thickness)
    if hand.fingertip_thickness == pytest.approx(0.020):
        assert rule.fingertip_width_max == pytest.approx(0.018)
        assert rule.fingertip_thickness_max == pytest.approx(0.036)
    assert rule.palm_width_max == pytest.approx(hand.root_spacing)


def test_thresholds_follow_the_hand() -> None:
    """A bigger hand scales every threshold."""
    base = HandConfig()
    big = dataclasses.replace(base, fingertip_thickness=0.03, root_spacing=0.06)
    small_rule, big_rule = PrimitiveRule.from_hand(base), PrimitiveRule.from_hand(big)
    assert big_rule.fingertip_width_max > small_rule.fingertip_width_max
    assert big_rule.palm_width_max > small_rule.palm_width_max


@pytest.mark.parametrize(
    ("width", "thickness", "expected"),
    [
        (0.010, 0.010, "fingertip"),  # pen lying down
        (0.015, 0.015, "fingertip"),  # marble
        (0.0179, 0.0359, "fingertip"),  # just inside both paper limits
        (0.018, 0.010, "palm"),  # width at the limit: not fingertip -> palm
        (0.008, 0.071, "palm"),  # phone standing on edge: thin, goes deep into the hand
        (0.022, 0.148, "palm"),  # book standing on edge
        (0.010, 0.140, "palm"),  # standing pen: narrow but too tall to pinch with the tips
        (0.039, 0.010, "palm"),  # just inside the finger roots
        (0.040, 0.100, "wrapping"),  # at the root spacing: the fingers must wrap it
        (0.080, 0.080, "wrapping"),  # apple
        (0.100, 0.010, "wrapping"),  # wide: wrapping regardless of thickness
    ],
)
def test_classify_paper_rule(width: float, thickness: float, expected: str) -> None:
    """Explicit thresholds (the paper's 18/36 mm, a 40 mm root spacing) give the expected primitive."""
    rule = PrimitiveRule(0.018, 0.036, 0.040)
    assert rule.classify(width, thickness) == expected
    assert rule.primitive_id(width, thickness) == PRIMITIVE_IDS[expected]


def test_rule_validation() -> None:
    """Non-positive or inconsistent thresholds and impossible sizes are rejected."""
    with pytest.raises(SelectionConfigError, match="fingertip_width_max must be > 0"):
        PrimitiveRule(fingertip_width_max=0.0)
    with pytest.raises(SelectionConfigError, match="palm_width_max"):
        PrimitiveRule(palm_width_max=0.01)
    with pytest.raises(SelectionConfigError, match="finite and >= 0"):
        PrimitiveRule().classify(-0.01, 0.01)
    with pytest.raises(SelectionConfigError, match="finite and >= 0"):
        PrimitiveRule().classify(float("nan"), 0.01)


def test_importable_without_open3d_or_scipy() -> None:
    """The rule module (used by the collector and classifiers) imports neither open3d nor SciPy."""
    code = (
        "import sys; from graspprim.features.primitive_rule import PrimitiveRule; PrimitiveRule.from_hand(); "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('open3d', 'scipy')]; assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)

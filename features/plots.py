"""Reproductions of paper 004's Figs. 4 and 5: an object's cloud with its box frame, and its width profile
with the fitted five-harmonic Fourier series (box: smooth, s > 0; stepped ladder: rough, s < 0).

Run ``python -m graspprim.features.plots --out features/figures`` to regenerate the committed figures, or
``graspprim select --cloud FILE --plot-dir DIR`` for the profiles of any cloud.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from graspprim.features import synthetic
from graspprim.features.descriptors import eval_fourier_series
from graspprim.features.selection import SelectionResult, select_grasps

AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")


def plot_width_profile(result: SelectionResult, closing_axis: int, path: str | Path, title: str = "") -> Path:
    """Write a two-panel figure: the object cloud with its frame, and the width profile with its fit.

    Args:
        result: output of :func:`~graspprim.features.selection.select_grasps`.
        closing_axis: 0 or 1, the horizontal box axis the fingers close along.
        path: PNG to write.
        title: figure title prefix.

    Returns:
        The path written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    profiles, frame = result.profiles, result.frame
    points = frame.points_object_from_world(result.segmentation.points_object) * 1000
    fig = plt.figure(figsize=(9.0, 3.8), dpi=90)
    ax3d = fig.add_subplot(1, 2, 1, projection="3d")
    step = max(1, points.shape[0] // 4000)
    ax3d.scatter(points[::step, 0], points[::step, 1], points[::step, 2], s=0.5, c="0.35", depthshade=False)
    ax3d.set_box_aspect(np.maximum(np.ptp(points, axis=0), 1e-3))
    length = 0.6 * float(np.max(frame.extents)) * 1000
    for k, color in enumerate(AXIS_COLORS):
        ax3d.quiver(0, 0, 0, *(np.eye(3)[k] * length), color=color, linewidth=2)
    ax3d.set_xlabel("x (mm)")
    ax3d.set_ylabel("y (mm)")
    ax3d.set_zlabel("z (mm)")
    ax3d.set_title("(a) cloud and box frame", fontsize=9)

    ax = fig.add_subplot(1, 2, 2)
    depth_fine = (profiles.z_top - profiles.z_fine) * 1000
    widths_fine = profiles.widths_fine[closing_axis] * 1000
    ax.plot(depth_fine, widths_fine, "o", ms=3, color="0.4", label="width (fine bins)")
    depth_cand = (profiles.z_top - profiles.z_candidates) * 1000
    ax.plot(depth_cand, profiles.widths_candidates[closing_axis] * 1000, "s", ms=5, mfc="none",
            color="k", label="candidate slices (w/2)")  # fmt: skip
    grid = np.linspace(0, 1, 300)
    fitted = eval_fourier_series(result.fourier_coeffs[closing_axis], grid) * float(np.max(widths_fine))
    ax.plot(grid * profiles.length * 1000, fitted, "-", color=AXIS_COLORS[closing_axis], label="Fourier fit (5)")
    s, m = result.profile_smoothness[closing_axis], result.profile_m[closing_axis]
    ax.set_title(f"(b) s = {s:.2f}, max |f''| = {m:.2f} (normalised)", fontsize=9)
    ax.set_xlabel("position below the top (mm)")
    ax.set_ylabel(f"width along {'xyz'[closing_axis]} (mm)")
    ax.set_ylim(0, max(float(widths_fine.max()) * 1.25, 1.0))
    ax.legend(fontsize=7, loc="lower right")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def _single_view(points: np.ndarray, normals: np.ndarray, rng: np.random.Generator, noise: float) -> np.ndarray:
    """Front-facing points seen from a camera in front of and above the object, with Gaussian noise (m)."""
    visible = points[synthetic.visible_from(points, normals, np.array([0.25, -0.45, 0.6]))]
    return visible + rng.normal(scale=noise, size=visible.shape)


def paper_figures(out_dir: str | Path, noise: float = 0.0005, seed: int = 4) -> list[Path]:
    """Write ``fig4_box.png`` (smooth box) and ``fig5_ladder.png`` (stepped ladder) into ``out_dir``.

    Both objects are seen from one viewpoint, as with the paper's Kinect, with ``noise`` (m) Gaussian noise.

    Returns:
        The two paths.
    """
    rng = np.random.default_rng(seed)
    out_dir = Path(out_dir)
    box = _single_view(*synthetic.box_surface((0.08, 0.05, 0.16), 20000, rng), rng, noise)
    ladder = _single_view(*synthetic.ladder_surface((0.10, 0.07, 0.04), 0.05, 0.035, 20000, rng), rng, noise)
    box_result, ladder_result = select_grasps(box), select_grasps(ladder)
    return [
        plot_width_profile(box_result, 0, out_dir / "fig4_box.png", "Fig. 4 reproduction: smooth box"),
        plot_width_profile(ladder_result, 0, out_dir / "fig5_ladder.png", "Fig. 5 reproduction: stepped ladder"),
    ]


def main(argv: list[str] | None = None) -> None:
    """``python -m graspprim.features.plots [--out DIR]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "figures")
    args = parser.parse_args(argv)
    for path in paper_figures(args.out):
        print(path)


if __name__ == "__main__":
    main()

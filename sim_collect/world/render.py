"""Offscreen pictures of a grasp scene (MuJoCo ``Renderer``, EGL on the CPU)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np


def render_rgb(model: mujoco.MjModel, data: mujoco.MjData, width: int = 480, height: int = 360,
               lookat: tuple[float, float, float] = (0.0, 0.0, 0.08), distance: float = 0.5,
               azimuth: float = 120.0, elevation: float = -20.0) -> np.ndarray:
    """An RGB image (height, width, 3) uint8 of the scene from a free camera; shadows off for speed."""
    renderer = mujoco.Renderer(model, height, width)
    try:
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        cam = mujoco.MjvCamera()
        cam.lookat[:] = lookat
        cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
        renderer.update_scene(data, cam)
        return renderer.render().copy()
    finally:
        renderer.close()


def save_montage(images: list[np.ndarray], titles: list[str], path: str | Path) -> Path:
    """Side-by-side panels with titles, written as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(images), figsize=(4 * len(images), 3.4), squeeze=False)
    for ax, img, title in zip(axes[0], images, titles, strict=True):
        ax.imshow(img)
        ax.set_title(title, fontsize=9)
        ax.axis("off")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path

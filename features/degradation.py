"""Reproduce the degradation tables of ``features/README.md``: noise and half occlusion on synthetic views.

Run ``python -m graspprim.features.degradation``. The camera table needs MuJoCo:
``python -m graspprim.features.degradation --camera``.
"""

from __future__ import annotations

import argparse

import numpy as np

from graspprim.features import synthetic as syn
from graspprim.features.selection import select_grasps

CAMERA = np.array([0.25, -0.45, 0.6])


def shapes(rng: np.random.Generator) -> dict[str, tuple[np.ndarray, np.ndarray, tuple[float, float]]]:
    """Name -> (points, normals, true widths along box axes 0 and 1) for the six test objects."""
    objects = {
        "box 60x40x100": (syn.box_surface((0.06, 0.04, 0.10), 20000, rng), (0.06, 0.04)),
        "cylinder r30 h100": (syn.cylinder_surface(0.03, 0.10, 20000, rng), (0.06, 0.06)),
        "sphere r40": (syn.sphere_surface(0.04, 20000, rng), (0.08, 0.08)),
        "pen r5 l140": (syn.lying_cylinder_surface(0.005, 0.14, 20000, rng), (0.14, 0.01)),
        "ladder 90/60/30": (syn.ladder_surface((0.09, 0.06, 0.03), 0.04, 0.03, 20000, rng), (0.09, 0.04)),
        "plate 120x70x8": (syn.box_surface((0.12, 0.07, 0.008), 20000, rng), (0.12, 0.07)),
    }
    return {name: (p, n, truth) for name, ((p, n), truth) in objects.items()}


def noise_table(sigmas: tuple[float, ...] = (0.0, 0.001, 0.002, 0.003), seeds: int = 3) -> None:
    """Print worst width error, mean s per axis, mean thickness and the best primitives per noise level."""
    truth_thickness = {"box": 0.1, "cylinder": 0.1, "sphere": 0.08, "pen": 0.01, "ladder": 0.09, "plate": 0.008}
    for sigma in sigmas:
        print(f"isotropic noise sigma = {sigma * 1000:.0f} mm")
        rows: dict[str, list] = {}
        for seed in range(seeds):
            rng = np.random.default_rng(10 + seed)
            for name, (points, normals, truth) in shapes(rng).items():
                seen = points[syn.visible_from(points, normals, CAMERA)]
                result = select_grasps(seen + rng.normal(scale=sigma, size=seen.shape))
                widths = result.profiles.widths_candidates.max(axis=1)
                error = np.abs(widths - np.array(truth)) * 1000
                bias = (result.frame.extents[2] - truth_thickness[name.split()[0]]) * 1000
                rows.setdefault(name, []).append((*error, *result.profile_smoothness, bias, result.best.primitive))
        for name, values in rows.items():
            a = np.array([v[:5] for v in values], dtype=float)
            primitives = sorted({v[5] for v in values})
            print(f"  {name:18s} width err max {a[:, 0].max():5.1f} {a[:, 1].max():5.1f} mm  "
                  f"s {a[:, 2].mean():5.2f} {a[:, 3].mean():5.2f}  thickness bias {a[:, 4].mean():+5.1f} mm  "
                  f"best {'/'.join(primitives)}")  # fmt: skip


def occlusion_table() -> None:
    """Print widths when the half x < 0 or y < 0 of one view is removed."""
    print("half occlusion (one view, half removed)")
    for name, (points, normals, truth) in shapes(np.random.default_rng(3)).items():
        seen = points[syn.visible_from(points, normals, CAMERA)]
        for axis in (0, 1):
            result = select_grasps(seen[seen[:, axis] >= 0])
            widths = result.profiles.widths_candidates.max(axis=1) * 1000
            best = result.best.primitive if result.best else None
            print(f"  {name:18s} cut {'xy'[axis]} < 0: widths {widths[0]:6.1f} {widths[1]:6.1f} "
                  f"(full {truth[0] * 1000:.0f} {truth[1] * 1000:.0f}) mm, best {best}")  # fmt: skip


def camera_table(ranges: tuple[float, ...] = (0.5, 0.8, 1.2), seeds: int = 5) -> None:
    """Print width errors of a 60 x 40 x 50 mm box on the table seen by the simulated depth camera."""
    import mujoco

    from graspprim.sim_collect.world.depth_camera import DepthCameraConfig, capture_point_cloud

    xml = """<mujoco><worldbody><geom type="plane" size="2 2 0.01"/>
    <body pos="0 0 0.025"><geom type="box" size="0.03 0.02 0.025"/></body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    direction = np.array([0.1, -0.6, 0.8]) / np.linalg.norm([0.1, -0.6, 0.8])
    print("simulated depth camera, 320 x 240, box 60 x 40 x 50 mm on the table")
    for distance in ranges:
        errors, bias, primitives = [], [], set()
        for seed in range(seeds):
            config = DepthCameraConfig(position=tuple(direction * distance), look_at=(0, 0, 0.02), width=320,
                                       height=240, seed=seed)  # fmt: skip
            result = select_grasps(capture_point_cloud(model, data, config))
            errors.append(np.abs(result.profiles.widths_candidates.max(axis=1) - [0.06, 0.04]) * 1000)
            bias.append((result.frame.extents[2] - 0.05) * 1000)
            primitives.add(result.best.primitive)
        sigma = (config.sigma0 + config.sigma_k * distance**2) * 1000
        worst = np.max(errors, axis=0)
        print(f"  range {distance} m, sigma {sigma:.1f} mm: width err max x {worst[0]:.1f} y {worst[1]:.1f} mm, "
              f"thickness bias {np.mean(bias):+.1f} mm, best {'/'.join(sorted(primitives))}")  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    """``python -m graspprim.features.degradation [--camera]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--camera", action="store_true", help="also run the MuJoCo depth-camera table")
    args = parser.parse_args(argv)
    noise_table()
    occlusion_table()
    if args.camera:
        camera_table()


if __name__ == "__main__":
    main()

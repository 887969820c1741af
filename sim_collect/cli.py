"""Command-line jobs of the simulation package: ``graspprim grasp`` and ``graspprim demo``."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from graspprim.sim_collect.hand_config import ANGLE_BIN_DEG

OBJECTS_HELP = "Object catalog YAML (default: the shipped catalog, sim_collect/objects/default.yaml)."
DEMO_OBJECTS = (("apple", "wrapping"), ("paper_cup_70", "wrapping"), ("book", "palm"))


def _sweep(spec, primitive: str, seed: int, step_deg: float = ANGLE_BIN_DEG):
    """Close in ``step_deg`` steps, branching a lift-and-hold trial at each; first hold wins."""
    from graspprim.sim_collect.env import GraspEnv
    from graspprim.sim_collect.holding import OUTCOME_HOLD, try_hold

    env = GraspEnv(spec, primitive, seed=seed)
    env.reset()
    trials = []
    angle = 0.0
    while angle <= 180.0:
        env.close_to(angle)
        snap = env.save_state()
        result = try_hold(env)
        trials.append((angle, result))
        if result.outcome == OUTCOME_HOLD:
            return env, trials  # env is left holding the object up in the air
        env.restore_state(snap)
        angle += step_deg
    return env, trials


def grasp(
    name: str = typer.Argument(..., help="Object name in the catalog, e.g. apple or paper_cup_70."),
    primitive: str = typer.Option("wrapping", help="Grasp primitive: fingertip, palm or wrapping."),
    stop_deg: float = typer.Option(90.0, min=0.0, max=180.0, help="Motor angle A to stop closing at (deg)."),
    objects: Path = typer.Option(None, "--objects", help=OBJECTS_HELP),
    seed: int = typer.Option(0, help="Seed of the execution's randomisation."),
    no_suction: bool = typer.Option(False, "--no-suction", help="Switch the vacuum pump off."),
    png: Path = typer.Option(None, help="Write a rendered picture of the final state here."),
) -> None:
    """Run one grasp execution: approach, close to --stop-deg, lift 10 cm, hold 1 s, and score it."""
    from graspprim.sim_collect.catalog import find_object, load_catalog
    from graspprim.sim_collect.env import GraspEnv
    from graspprim.sim_collect.holding import try_hold

    spec = find_object(load_catalog(objects), name)
    env = GraspEnv(spec, primitive, seed=seed, suction=not no_suction)
    env.reset()
    frames = env.close_to(stop_deg)
    last = frames[-1] if frames else env.observe()
    result = try_hold(env)
    typer.echo(f"{spec.name} [{primitive}] stop at A={last.A_deg:.1f} deg (bin {last.A_bin}): "
               f"T={''.join(map(str, last.T))} P={''.join(map(str, last.P))} -> {result.name} "
               f"(slip {result.slip_m * 1000:.1f} mm, lifted {result.lifted_m * 1000:.0f} mm, "
               f"peak squeeze {result.max_squeeze_n:.2f} N, deform rate {result.max_deform_rate:.3f})")
    if png is not None:
        from graspprim.sim_collect.render import render_rgb, save_montage

        save_montage([render_rgb(env.model, env.data, lookat=(0, 0, 0.15))], [f"{spec.name}: {result.name}"], png)
        typer.echo(f"wrote {png}")


def demo(
    out: Path = typer.Option(Path("demo_out"), help="Folder for the demo's outputs."),
    objects: Path = typer.Option(None, "--objects", help=OBJECTS_HELP),
    seed: int = typer.Option(0, help="Seed of the executions' randomisation."),
) -> None:
    """The main job, end to end: grasp three catalog objects, stopping at the first angle bin that holds."""
    from rich.console import Console
    from rich.progress import track
    from rich.table import Table

    from graspprim.sim_collect.catalog import find_object, load_catalog
    from graspprim.sim_collect.render import render_rgb, save_montage

    catalog = load_catalog(objects)
    table = Table(title="Soft-hand grasps: first motor angle that holds (5 deg bins)")
    for col in ("object", "primitive", "stop A (deg)", "outcomes by bin", "slip (mm)", "squeeze (N)", "deform rate"):
        table.add_column(col)
    images, titles = [], []
    for name, primitive in track(DEMO_OBJECTS, description="grasping"):
        env, trials = _sweep(find_object(catalog, name), primitive, seed)
        angle, res = trials[-1]
        codes = "".join(r.name[0] for _, r in trials)
        table.add_row(name, primitive, f"{angle:.0f}" if res.name == "hold" else "none", codes,
                      f"{res.slip_m * 1000:.1f}", f"{res.max_squeeze_n:.2f}", f"{res.max_deform_rate:.3f}")
        images.append(render_rgb(env.model, env.data, lookat=(0, 0, 0.15)))
        titles.append(f"{name} ({primitive}): {res.name} at A={angle:.0f} deg")
    console = Console(width=None if sys.stdout.isatty() else 150)  # pipes and CI logs get the whole table
    console.print(table)
    console.print("outcomes by bin: d = drop/slip, h = hold, c = crush (one letter per 5 deg bin from 0 deg)")
    png = save_montage(images, titles, out / "demo_grasps.png")
    console.print(f"wrote {png}")


def collect(
    out: Path = typer.Option(..., "--out", help="Dataset folder (LeRobot v3.0 layout)."),
    episodes: int = typer.Option(..., "--episodes", min=1, help="Number of grasp executions."),
    seed: int = typer.Option(0, "--seed", help="Seed of the episodes' randomisation."),
    objects: Path = typer.Option(None, "--objects", help=OBJECTS_HELP),
    workers: int = typer.Option(1, "--workers", min=1, help="Parallel worker processes (or Ray CPUs)."),
    backend: str = typer.Option("local", "--backend", help="local (processes) or ray."),
    address: str = typer.Option(None, "--address", help="Ray cluster address; default starts one on loopback."),
    resume: bool = typer.Option(False, "--resume", help="Continue an interrupted collection in --out."),
    fps: int = typer.Option(100, "--fps", help="Rate of the data groups (Hz); divides the 500 Hz physics."),
    primitive_mix: str = typer.Option("rule", "--primitive-mix",
                                      help="rule: the paper's width/thickness rule; all: every primitive."),
) -> None:
    """Collect physics-labelled grasp executions into a LeRobot v3.0 dataset (resumable)."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from graspprim.dataset.cli import print_summary, summarize
    from graspprim.sim_collect.collect import CollectConfig
    from graspprim.sim_collect.collect import collect as run_collect
    from graspprim.sim_collect.first_hold_plot import plot_first_hold

    cfg = CollectConfig(out=out, episodes=episodes, seed=seed, objects=objects, workers=workers, backend=backend,
                        address=address, resume=resume, fps=fps, primitive_mix=primitive_mix)
    columns = (TextColumn("collecting"), BarColumn(), MofNCompleteColumn(),
               TextColumn("{task.fields[rate]:.2f} episodes/s"), TimeRemainingColumn())
    with Progress(*columns) as progress:
        task = progress.add_task("collect", total=episodes, rate=0.0)
        new = [0]

        def start(_planned: int, skipped: int) -> None:
            progress.advance(task, skipped)

        def advance(_result) -> None:
            new[0] += 1
            progress.advance(task)
            progress.update(task, rate=new[0] / max(progress.tasks[task].elapsed or 0.0, 1e-9))

        run_collect(cfg, on_start=start, on_episode=advance)
    print_summary(summarize(out))
    typer.echo(f"wrote {plot_first_hold(out, out / 'first_hold.png', objects)}")

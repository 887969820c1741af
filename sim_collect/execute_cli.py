"""``graspprim execute``: compare stop policies in closed loop on the same simulated trials."""

from __future__ import annotations

import json
from pathlib import Path

import typer

DEFAULT_POLICIES = ["oracle", "fixed-angle", "first-contact", "never"]


def _bar_chart(summary: dict, path: Path) -> None:
    """One stacked bar per policy: success / drop / crush rates."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(summary["policies"])
    fig, ax = plt.subplots(figsize=(max(4.0, 1.3 * len(names) + 1.5), 3.6))
    bottom = [0.0] * len(names)
    for key, colour in (("success_rate", "#2ca02c"), ("drop_rate", "#7f7f7f"), ("crush_rate", "#d62728")):
        values = [summary["policies"][n][key] for n in names]
        ax.bar(names, values, bottom=bottom, color=colour, label=key.removesuffix("_rate"))
        bottom = [b + v for b, v in zip(bottom, values, strict=True)]
    ax.set_ylim(0, 1)
    ax.set_ylabel("share of trials")
    cfg = summary["config"]
    ax.set_title(f"{len(cfg['objects']) + len(cfg['unseen_objects'])} objects x {cfg['trials_per_object']} trials, "
                 f"seed {cfg['seed']}", fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    plt.setp(ax.get_xticklabels(), rotation=20, ha="right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _html(summary: dict, path: Path, chart: str) -> None:
    """A self-contained page: the rates per policy, the seen/unseen split, the per-object rows, the chart."""
    from html import escape

    def pct(v) -> str:
        return "-" if v is None else f"{100 * v:.0f}%"

    cfg = summary["config"]
    head = "<tr><th>policy</th><th>n</th><th>success</th><th>drop</th><th>crush</th><th>stop angle</th>" \
           "<th>time to grasp</th><th>seen success</th><th>unseen success</th></tr>"
    rows = []
    for name, p in summary["policies"].items():
        unseen = p["unseen"]["success_rate"] if p["unseen"] else None
        rows.append(f"<tr><td>{escape(name)}</td><td>{p['n_trials']}</td><td>{pct(p['success_rate'])}</td>"
                    f"<td>{pct(p['drop_rate'])}</td><td>{pct(p['crush_rate'])}</td>"
                    f"<td>{p['mean_stop_angle_deg']:.1f}&deg;</td><td>{p['mean_time_to_grasp_s']:.2f} s</td>"
                    f"<td>{pct(p['seen']['success_rate'])}</td><td>{pct(unseen)}</td></tr>")
    objects = [r["object"] for r in next(iter(summary["policies"].values()))["per_object"]]
    obj_head = "<tr><th>policy</th>" + "".join(f"<th>{escape(o)}</th>" for o in objects) + "</tr>"
    obj_rows = []
    for name, p in summary["policies"].items():
        cells = "".join(f"<td>{pct(r['success_rate'])} / {pct(r['drop_rate'])} / {pct(r['crush_rate'])}</td>"
                        for r in p["per_object"])
        obj_rows.append(f"<tr><td>{escape(name)}</td>{cells}</tr>")
    page = f"""<!doctype html><html><head><meta charset="utf-8"><title>graspprim execute</title>
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse;margin:1em 0}}
td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}td:first-child{{text-align:left}}</style></head><body>
<h1>Closed-loop execution</h1>
<p>seed {cfg['seed']}, {cfg['trials_per_object']} trials per object, primitive {escape(str(cfg['primitive']))},
lift {cfg['hold']['lift_m']} m, hold {cfg['hold']['hold_s']} s; the same trials for every policy.</p>
<table>{head}{''.join(rows)}</table>
<img src="{escape(chart)}" alt="outcome rates per policy">
<h2>Per object (success / drop / crush)</h2><table>{obj_head}{''.join(obj_rows)}</table>
</body></html>
"""
    path.write_text(page)


def execute(
    models: Path = typer.Option(None, "--models", help="Folder of artifact folders, for model:<name> policies."),
    objects: Path = typer.Option(None, "--objects", help="Object catalog YAML of the seen objects "
                                 "(default: the shipped catalog)."),
    unseen_objects: Path = typer.Option(None, "--unseen-objects", help="Catalog of objects the models were not "
                                        "trained on (reported as the unseen split)."),
    only: list[str] = typer.Option([], "--object", help="Execute only these objects (repeatable)."),
    trials: int = typer.Option(3, min=1, help="Trials per object (same draws for every policy)."),
    seed: int = typer.Option(0, help="Seed of the trials' randomisation."),
    out: Path = typer.Option(Path("execution"), "--out", help="Output folder (summary.json, outcomes.png)."),
    policy: list[str] = typer.Option(DEFAULT_POLICIES, "--policy", help="model:<name>, fixed-angle, "
                                     "first-contact, oracle, never or service:<name> (repeatable)."),
    primitive: str = typer.Option(None, help="Execute this primitive on every object instead of the rule's."),
    dataset: Path = typer.Option(None, "--dataset", help="Collected dataset the fixed-angle baseline is tuned on."),
    service: str = typer.Option(None, "--service", help="Base URL of a running `graspprim serve` for "
                                "service:<name> policies (WebSocket /v1/stop/stream)."),
    api_key_env: str = typer.Option(None, "--api-key-env", help="Environment variable holding the service's "
                                    "API key (sent as X-API-Key)."),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as JSON instead of a table."),
) -> None:
    """Closed-loop execution: close until each policy says stop, lift 10 cm, hold 2 s, score; same trials for all.

    Writes ``summary.json``, ``outcomes.png`` and ``report.html`` to ``--out``.
    """
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.table import Table

    from graspprim.sim_collect.catalog import find_object, load_catalog
    from graspprim.sim_collect.executor import run_execution
    from graspprim.sim_collect.policies import make_policy

    seen = load_catalog(objects)
    unseen = load_catalog(unseen_objects) if unseen_objects is not None else []
    if only:
        seen_names = {o.name for o in seen}
        seen = [find_object(seen, n) for n in only if n in seen_names]
        unseen = [find_object(unseen, n) for n in only if n not in seen_names] if unseen else []
        missing = [n for n in only if n not in {o.name for o in seen + unseen}]
        if missing:
            find_object(load_catalog(objects), missing[0])  # raises the catalog's error naming the object
    import os

    from graspprim.sim_collect.errors import ConfigError

    api_key = None
    if api_key_env:
        api_key = os.environ.get(api_key_env)
        if not api_key:
            raise ConfigError(f"--api-key-env {api_key_env}: the environment variable is unset or empty")
    policies = [make_policy(p, models=models, dataset=dataset, service=service, api_key=api_key) for p in policy]
    total = (len(seen) + len(unseen)) * trials * len(policies)
    console = Console(stderr=True)
    with Progress(TextColumn("[bold]execute"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  TextColumn("{task.description}"), console=console, disable=json_out) as bar:
        task = bar.add_task("", total=total)

        def tick(row) -> None:
            bar.update(task, advance=1, description=f"{row.policy} {row.object}#{row.trial}: {row.outcome}")

        summary = run_execution(seen, trials, seed, policies, unseen=unseen or None, primitive=primitive,
                                progress=tick)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    _bar_chart(summary, out / "outcomes.png")
    _html(summary, out / "report.html", "outcomes.png")
    if json_out:
        typer.echo(json.dumps(summary, indent=2))
        return
    table = Table(title=f"closed-loop execution ({out / 'summary.json'})")
    for col in ("policy", "n", "success", "drop", "crush", "stop angle", "time to grasp"):
        table.add_column(col, justify="left" if col == "policy" else "right")
    for name, p in summary["policies"].items():
        table.add_row(name, str(p["n_trials"]), f"{p['success_rate']:.2f}", f"{p['drop_rate']:.2f}",
                      f"{p['crush_rate']:.2f}", f"{p['mean_stop_angle_deg']:.1f}",
                      f"{p['mean_time_to_grasp_s']:.2f} s")
    Console().print(table)

"""End-of-collection summary: episodes, frames, paper-style groups, positives and outcomes."""

from __future__ import annotations

from pathlib import Path

from graspprim.sim_collect.holding import OUTCOME_NAMES

PAPER_GROUPS, PAPER_POSITIVES = 3132, 592  # paper 004 Table III


def summarize(root: Path) -> dict:
    """Counts of a dataset folder as a JSON-ready dict."""
    from graspprim.dataset.reader import groups_view, load_frames

    frames = load_frames(root)
    groups = groups_view(frames)
    episodes = frames.groupby("episode_index").first()
    held = frames.groupby("episode_index")["stop"].max()

    def outcome_table(by: str) -> dict:
        counts = frames.groupby([by, "outcome"]).size().unstack(fill_value=0)
        counts.columns = [OUTCOME_NAMES[int(c)] for c in counts.columns]
        table = counts.to_dict(orient="index")
        for key, row in table.items():
            row["episodes"] = int((episodes[by] == key).sum())
            row["episodes_with_hold"] = int(held[episodes.index[episodes[by] == key]].sum())
        return table

    return {
        "episodes": int(len(episodes)), "frames": int(len(frames)), "groups": int(len(groups)),
        "positive_groups": int(groups["stop"].sum()),
        "positive_share_groups": float(groups["stop"].mean()),
        "paper_positive_share_groups": PAPER_POSITIVES / PAPER_GROUPS,
        "episodes_with_hold": int(held.sum()),
        "per_primitive": outcome_table("primitive"), "per_category": outcome_table("category"),
        "per_object": outcome_table("object"),
    }


def print_summary(root: Path) -> dict:
    """Print the summary tables with rich and return the summary dict."""
    from rich.console import Console
    from rich.table import Table

    s = summarize(root)
    console = Console()
    console.print(f"[bold]{root}[/]: {s['episodes']} episodes, {s['frames']} frames, {s['groups']} paper-style "
                  f"groups, {s['positive_groups']} positive groups ({100 * s['positive_share_groups']:.1f} %; "
                  f"paper: {PAPER_POSITIVES}/{PAPER_GROUPS} = {100 * s['paper_positive_share_groups']:.1f} %), "
                  f"{s['episodes_with_hold']} executions reach a hold")
    for key, title in (("per_primitive", "primitive"), ("per_category", "category")):
        table = Table(title=f"outcome of stopping at each frame, per {title}")
        for col in (title, "episodes", "with a hold", *OUTCOME_NAMES):
            table.add_column(col, justify="right" if col != title else "left")
        for name, row in sorted(s[key].items()):
            table.add_row(str(name), str(row["episodes"]), str(row["episodes_with_hold"]),
                          *(str(row.get(o, 0)) for o in OUTCOME_NAMES))
        console.print(table)
    return s


def plot_first_hold(root: Path, png: Path, objects: Path | None = None) -> Path:
    """The physics sanity check: motor angle at the first hold against object width and mass, per primitive.

    Width is the catalog object's narrower horizontal extent; mass is the catalog mass times the
    episode's randomisation draw.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from graspprim.dataset.reader import load_episodes, load_frames
    from graspprim.sim_collect.catalog import find_object, load_catalog

    catalog = load_catalog(objects)
    frames = load_frames(root)
    episodes = load_episodes(root).set_index("episode_index")
    first = frames[frames["stop"] == 1][["episode_index", "A_deg"]].set_index("episode_index")
    rows = first.join(episodes[["object", "primitive", "draw"]])
    specs = {name: find_object(catalog, name) for name in rows["object"].unique()}
    rows["width_mm"] = [1000 * min(specs[o].extents()[:2]) for o in rows["object"]]
    rows["mass_g"] = [1000 * specs[o].mass * d["mass_scale"] for o, d in zip(rows["object"], rows["draw"], strict=True)]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for primitive, group in rows.groupby("primitive"):
        for ax, col in zip(axes, ("width_mm", "mass_g"), strict=True):
            ax.scatter(group[col], group["A_deg"], s=18, alpha=0.7, label=primitive)
    axes[0].set_xlabel("object width across the closing direction (mm)")
    axes[1].set_xlabel("object mass (g)")
    axes[1].set_xscale("log")
    axes[0].set_ylabel("motor angle A at the first hold (deg)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(title="primitive")
    n_all = episodes.shape[0]
    fig.suptitle(f"First holding moment of {len(rows)} of {n_all} executions (oracle labels, {root.name})")
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png

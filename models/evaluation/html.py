"""One self-contained HTML page of the cross-validation report (inline CSS, PNGs as base64 data URIs)."""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from graspprim.models.evaluation.metrics import METRIC_NAMES, PAPER_TABLE_III, REPORT_TARGETS, ConfusionTable
from graspprim.models.evaluation.plots import SPLIT_TITLES

if TYPE_CHECKING:
    from graspprim.models.evaluation.report import ReportResult

__all__ = ["REPORT_TARGETS", "render_html", "targets_check"]


_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1200px; color: #222; }
table { border-collapse: collapse; margin: 0.6em 0 1.2em; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }
th { background: #eee; } td.name, th.name { text-align: left; }
table.categories td { white-space: nowrap; }
tr.paper td { background: #f4f0ff; font-style: italic; }
tr.reference td { background: #f2f2f2; font-style: italic; }
.ok { color: #1b7f2a; font-weight: bold; } .miss { color: #b3261e; font-weight: bold; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.4em 0; }
.confusions { display: flex; flex-wrap: wrap; gap: 1.2em; } .note { background: #fffbe6; padding: 0.6em 1em; }
"""


def _pct(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "&ndash;"
    return f"{100 * value:.2f}"


def _img(path: Path, alt: str) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}"></figure>'


def _confusion_html(table: ConfusionTable, caption: str) -> str:
    cells = table.paper_layout()
    rows = "".join(f"<tr><th class='name'>{html.escape(idx)}</th>" + "".join(f"<td>{v}</td>" for v in row) + "</tr>"
                   for idx, row in zip(cells.index, cells.to_numpy(), strict=True))
    head = "<tr><th></th>" + "".join(f"<th>{html.escape(c)}</th>" for c in cells.columns) + "</tr>"
    return f"<table class='confusion'><caption>{html.escape(caption)}</caption>{head}{rows}</table>"


def _metrics_table(result: ReportResult, split: str) -> str:
    cols = [*METRIC_NAMES, "hold", "drop", "crush", "no_stop"]
    head = "<tr><th class='name'>model</th>" + "".join(f"<th>{c.replace('_', ' ')} %</th>" for c in cols) + "</tr>"
    rows = []
    for name in result.config.models:
        m = result.metrics["models"][name][split]
        overall = m["outcome_rates"]["overall"]
        vals = [m[c] for c in METRIC_NAMES] + [overall[c] for c in ("hold", "drop", "crush", "no_stop")]
        rows.append(f"<tr><td class='name'>{html.escape(name)}</td>" + "".join(f"<td>{_pct(v)}</td>" for v in vals)
                    + "</tr>")
    for label, rates in (("oracle: stop at first hold", result.metrics["oracle"]["first_hold"]),
                         ("oracle: stop at the stop label", result.metrics["oracle"]["stop_label"]),
                         ("baseline: never stop (close fully)", result.metrics["oracle"]["close_fully"])):
        o = rates["overall"]
        rows.append(f"<tr><td class='name'>{label}</td>" + "<td>&ndash;</td>" * len(METRIC_NAMES)
                    + "".join(f"<td>{_pct(o[c])}</td>" for c in ("hold", "drop", "crush", "no_stop")) + "</tr>")
    paper = result.metrics["paper_table_iii"]
    rows.append("<tr class='paper'><td class='name'>paper Table III (537/42/55/2498)</td>"
                + "".join(f"<td>{_pct(paper[c])}</td>" for c in METRIC_NAMES) + "<td>&ndash;</td>" * 4 + "</tr>")
    return f"<table class='metrics' id='metrics-{split}'>{head}{''.join(rows)}</table>"


def _tuned_table(result: ReportResult, split: str) -> str:
    names = [n for n in result.config.models if "tuned" in result.metrics["models"][n][split]]
    if not names:
        return ""
    cols = [*METRIC_NAMES, "hold", "drop", "crush", "no_stop"]
    head = ("<tr><th class='name'>model</th><th>thresholds (min&ndash;max over folds)</th>"
            + "".join(f"<th>{c.replace('_', ' ')} %</th>" for c in cols) + "</tr>")
    rows = []
    for name in names:
        t = result.metrics["models"][name][split]["tuned"]
        o = t["outcome_rates"]["overall"]
        ths = f"{min(t['thresholds']):.3g}&ndash;{max(t['thresholds']):.3g}"
        vals = [t[c] for c in METRIC_NAMES] + [o[c] for c in ("hold", "drop", "crush", "no_stop")]
        rows.append(f"<tr><td class='name'>{html.escape(name)}</td><td>{ths}</td>"
                    + "".join(f"<td>{_pct(v)}</td>" for v in vals) + "</tr>")
    return (f"<h3>Threshold tuned for the hold rate inside each training set</h3><table class='tuned' "
            f"id='tuned-{split}'>{head}{''.join(rows)}</table>")


def _hold_names(result: ReportResult, split: str) -> list[str]:
    return [n for n in result.config.models if "hold_policy" in result.metrics["models"][n][split]]


def _hold_table(result: ReportResult, split: str) -> str:
    """Hold-ability policy per model (tau mean over folds, ROC-AUC of P(hold)) beside the oracle and never-stop."""
    names = _hold_names(result, split)
    if not names:
        return ""
    outs = ("hold", "drop", "crush", "no_stop")
    head = ("<tr><th class='name'>policy</th><th>&tau; mean (min&ndash;max over folds)</th><th>ROC-AUC of "
            "P(hold) %</th>" + "".join(f"<th>{c.replace('_', ' ')} %</th>" for c in outs) + "</tr>")
    rows = []
    for name in names:
        h = result.metrics["models"][name][split]["hold_policy"]
        o = h["outcome_rates"]["overall"]
        taus = h["tau_per_fold"]
        rows.append(f"<tr><td class='name'>{html.escape(name)}, hold-ability policy</td>"
                    f"<td>{h['tau']:.3f} ({min(taus):.2f}&ndash;{max(taus):.2f})</td><td>{_pct(h['roc_auc'])}</td>"
                    + "".join(f"<td>{_pct(o[c])}</td>" for c in outs) + "</tr>")
    for label, rates in (("oracle: stop at first hold", result.metrics["oracle"]["first_hold"]),
                         ("baseline: never stop (close fully)", result.metrics["oracle"]["close_fully"])):
        o = rates["overall"]
        rows.append(f"<tr class='reference'><td class='name'>{label}</td><td>&ndash;</td><td>&ndash;</td>"
                    + "".join(f"<td>{_pct(o[c])}</td>" for c in outs) + "</tr>")
    return (f"<h3>Hold-ability policy: stop at the first group with P(hold) &ge; &tau;</h3><table "
            f"class='hold-policy' id='hold-policy-{split}'>{head}{''.join(rows)}</table>"
            f"<h4>Hold-ability policy per category</h4>"
            + _category_table(result, split, [(f"{n} hold policy", result.metrics["models"][n][split]["hold_policy"]
                                               ["outcome_rates"]) for n in names], "hold-policy-categories"))


def _category_table(result: ReportResult, split: str, panels: list[tuple[str, Any]] | None = None,
                    css: str = "categories") -> str:
    if panels is None:
        panels = [(n, result.metrics["models"][n][split]["outcome_rates"]) for n in result.config.models]
    else:
        panels = list(panels)
    panels.append(("oracle (first hold)", result.metrics["oracle"]["first_hold"]))
    panels.append(("never stop", result.metrics["oracle"]["close_fully"]))
    cats = sorted(panels[0][1]["by_category"])
    head = "<tr><th class='name'>category</th><th>episodes</th>" + "".join(
        f"<th>{html.escape(n)} hold / drop / crush %</th>" for n, _ in panels) + "</tr>"
    rows = []
    for cat in cats:
        n_ep = panels[0][1]["by_category"][cat]["n_episodes"]
        cells = "".join("<td>" + " / ".join(_pct(r["by_category"][cat][k]) for k in ("hold", "drop", "crush"))
                        + "</td>" for _, r in panels)
        rows.append(f"<tr><td class='name'>{html.escape(cat)}</td><td>{n_ep}</td>{cells}</tr>")
    return f"<table class='categories {css}'>{head}{''.join(rows)}</table>"


def _inputs_table(result: ReportResult, split: str) -> str:
    """Every model under every input set on one split: paper-label recall / specificity and the hold-ability
    policy's hold / drop / crush, side by side."""
    by = result.metrics.get("by_inputs") or {}
    sets = [s for s in result.inputs if s in by]
    head = ("<tr><th class='name' rowspan='2'>model</th>"
            + "".join(f"<th colspan='5'>{html.escape(s)}</th>" for s in sets) + "</tr><tr>"
            + "<th>recall %</th><th>spec. %</th><th>hold %</th><th>drop %</th><th>crush %</th>" * len(sets) + "</tr>")
    rows = []
    for name in result.config.models:
        cells = []
        for s in sets:
            m = by[s]["models"][name][split]
            hp = (m.get("hold_policy") or {}).get("outcome_rates", {}).get("overall", {})
            cells += [m["recall"], m["specificity"], hp.get("hold"), hp.get("drop"), hp.get("crush")]
        rows.append(f"<tr><td class='name'>{html.escape(name)}</td>" + "".join(f"<td>{_pct(v)}</td>" for v in cells)
                    + "</tr>")
    cells = []
    for s in sets:
        first = by[s]["ceiling"]["at_recall"][0]
        cells.append(f"<td colspan='2'>{_pct(first['specificity'])} spec. at {_pct(first['recall'])} recall</td>"
                     "<td colspan='3'>&ndash;</td>")
    rows.append(f"<tr class='reference'><td class='name'>information ceiling (memoryless, in-sample)</td>"
                f"{''.join(cells)}</tr>")
    o = result.metrics["oracle"]["first_hold"]["overall"]
    rows.append("<tr class='reference'><td class='name'>oracle: stop at first hold</td>"
                + ("<td>&ndash;</td><td>&ndash;</td>" + "".join(f"<td>{_pct(o[c])}</td>" for c in ("hold", "drop",
                                                                                                  "crush"))) * len(sets)
                + "</tr>")
    return (f"<table class='inputs' id='inputs-{split}'><caption>{html.escape(SPLIT_TITLES[split])}: paper label "
            f"(recall / specificity) and hold-ability policy (hold / drop / crush) per input set</caption>{head}"
            f"{''.join(rows)}</table>")


def _inputs_section(result: ReportResult) -> str:
    by = result.metrics.get("by_inputs") or {}
    if len(by) < 2:
        return ""
    lines = "".join(f"<li><b>{html.escape(s)}</b>: {html.escape(by[s]['description'])}; ceiling over "
                    f"{by[s]['ceiling']['n_input_vectors']} distinct input vectors, ROC-AUC "
                    f"{by[s]['ceiling']['roc_auc']:.3f}</li>" for s in result.inputs if s in by)
    return ("<h2 id='input-sets'>Input sets side by side</h2><ul>" + lines + "</ul>"
            + "".join(_inputs_table(result, split) for split in result.splits)
            + "<p>The detailed sections below are those of the first input set ("
            + html.escape(result.inputs[0]) + "); every set's numbers are in <code>metrics.json</code> under "
            "<code>by_inputs</code>.</p>")


def _datasets_section(result: ReportResult) -> str:
    datasets = result.metrics.get("datasets")
    if not datasets:
        return ""
    names = list(datasets)
    head = ("<tr><th class='name'>model</th><th class='name'>split</th>" + "".join(
        f"<th>{html.escape(d)}: recall / spec. %</th><th>{html.escape(d)}: policy hold / crush %</th>" for d in names)
        + "</tr>")
    rows = []
    for name in result.config.models:
        for split in result.splits:
            m = result.metrics["models"][name][split]
            per = m.get("per_dataset", {})
            cells = []
            for d in names:
                e = per.get(d)
                if e is None:
                    cells.append("<td>&ndash;</td><td>&ndash;</td>")
                    continue
                hp = (e.get("hold_policy") or {}).get("outcome_rates", {}).get("overall", {})
                cells.append(f"<td>{_pct(e['recall'])} / {_pct(e['specificity'])}</td>"
                             f"<td>{_pct(hp.get('hold'))} / {_pct(hp.get('crush'))}</td>")
            rows.append(f"<tr><td class='name'>{html.escape(name)}</td><td class='name'>"
                        f"{html.escape(SPLIT_TITLES[split])}</td>{''.join(cells)}</tr>")
    oracle = "".join(f"<td colspan='2'>{_pct(datasets[d]['oracle']['first_hold']['overall']['hold'])}</td>"
                     for d in names)
    rows.append(f"<tr class='reference'><td class='name'>oracle: first hold</td><td></td>{oracle}</tr>")
    sizes = ", ".join(f"{html.escape(d)}: {v['n_episodes']} executions, {v['n_groups']} groups, {v['n_objects']} "
                      "objects" for d, v in datasets.items())
    return (f"<h2 id='datasets'>Per dataset ({len(names)} datasets, {result.metrics['inputs'][0]} inputs)</h2>"
            f"<p>{sizes}. Each cell scores the pooled out-of-fold decisions of the split on that dataset's rows; "
            "in <em>leave one dataset out</em> a dataset's rows were predicted by a model trained on the other "
            f"datasets only (transfer).</p><table class='datasets'>{head}{''.join(rows)}</table>")


def targets_check(metrics: dict[str, Any]) -> list[tuple[str, bool | None, str]]:
    """The issue's targets on the grouped split: (description, met or None if not evaluable, measured)."""
    models = metrics["models"]
    out: list[tuple[str, bool | None, str]] = []
    if "dt" in models:
        dt = models["dt"]["grouped_kfold"]
        out.append((f"dt recall >= {100 * REPORT_TARGETS['dt_recall']:.1f} % and specificity >= "
                    f"{100 * REPORT_TARGETS['dt_specificity']:.1f} %",
                    dt["recall"] >= REPORT_TARGETS["dt_recall"]
                    and dt["specificity"] >= REPORT_TARGETS["dt_specificity"],
                    f"{_pct(dt['recall'])} % / {_pct(dt['specificity'])} %"))
    best = max(models, key=lambda n: models[n]["grouped_kfold"]["balanced_accuracy"])
    b = models[best]["grouped_kfold"]
    out.append((f"best model ({best}, by balanced accuracy) recall >= 97 % and specificity >= 99 %",
                b["recall"] >= REPORT_TARGETS["best_recall"] and b["specificity"] >= REPORT_TARGETS["best_specificity"],
                f"{_pct(b['recall'])} % / {_pct(b['specificity'])} %"))
    hold = {n: models[n]["grouped_kfold"]["outcome_rates"]["overall"]["hold"] for n in models}
    hold.update({f"{n}, tuned threshold": models[n]["grouped_kfold"]["tuned"]["outcome_rates"]["overall"]["hold"]
                 for n in models if "tuned" in models[n]["grouped_kfold"]})
    hold.update({f"{n}, hold-ability policy": models[n]["grouped_kfold"]["hold_policy"]["outcome_rates"]["overall"]
                 ["hold"] for n in models if "hold_policy" in models[n]["grouped_kfold"]})
    top = max(hold, key=hold.get)
    bound = metrics["oracle"]["first_hold"]["overall"]["hold"]
    out.append((f"best stop-at-first-positive hold rate >= 95 % ({top})", hold[top] >= REPORT_TARGETS["best_hold"],
                f"{_pct(hold[top])} %, i.e. {_pct(hold[top] / bound if bound else None)} % of the first-hold "
                f"oracle's {_pct(bound)} %"))
    return out


def render_html(result: ReportResult, pngs: dict[str, Path]) -> str:
    """The page as a string; every image in ``pngs`` is embedded as a data URI."""
    m = result.metrics
    ds, cfg = m["dataset"], m["config"]
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>graspprim CV report</title>"
             f"<style>{_CSS}</style></head><body>",
             "<h1>graspprim: stop-decision cross-validation report</h1>",
             f"<p>{ds['n_episodes']} executions, {ds['n_groups']} paper-style groups, {ds['n_positive']} positives "
             f"(stop = 1), {ds['episodes_without_positive']} executions with no positive, {ds['n_objects']} objects. "
             f"Models {', '.join(cfg['models'])}; seed {cfg['seed']}; {cfg['folds']}-fold episode-grouped "
             f"StratifiedGroupKFold and {cfg['object_folds']}-fold leave-objects-out GroupKFold; history "
             f"{cfg['history']} groups." + (f" Runtime {m['runtime_s']:.0f} s." if "runtime_s" in m else "") + "</p>",
             f"<p class='note'>{html.escape(m['paper_table_iii']['note'])} Our tables use the same layout: rows = "
             "hypothesised class, columns = true class, with totals.</p>",
             "<h2>Targets (episode-grouped split)</h2><ul id='targets'>"]
    for text, ok, measured in targets_check(m):
        cls, word = ("ok", "met") if ok else ("miss", "not met")
        parts.append(f"<li>{html.escape(text)}: <span class='{cls}'>{word}</span> (measured {measured})</li>")
    parts.append("</ul>")
    orc = {k: v["overall"] for k, v in m["oracle"].items()}
    parts.append(f"<p id='bounds'>Bounds on this dataset: {ds['episodes_without_positive']} of {ds['n_episodes']} "
                 f"executions have no <code>stop = 1</code> group, so even the first-hold oracle holds in "
                 f"{_pct(orc['first_hold']['hold'])} %; stopping exactly at the group labelled <code>stop = 1</code> "
                 f"holds in {_pct(orc['stop_label']['hold'])} % (that group's outcome is its first frame's, the "
                 f"moment its state is first sensed); never stopping holds in {_pct(orc['close_fully']['hold'])} %."
                 "</p>")
    ceiling = m.get("ceiling")
    if ceiling:
        at = "; ".join(f"at recall {_pct(r['recall'])} % at most {_pct(r['specificity'])} % specificity"
                       for r in ceiling["at_recall"])
        what = "{M, T, P, A}" if ceiling.get("inputs", "paper") == "paper" else "{M, T, P, A, L_bin}"
        parts.append(f"<p id='ceiling'>Information ceiling of the {html.escape(ceiling.get('inputs', 'paper'))} "
                     f"inputs on this dataset: the "
                     f"{ds['n_groups']} groups have {ceiling['n_input_vectors']} distinct {what} vectors, "
                     f"{ceiling['n_ambiguous_vectors']} of them seen both as <code>stop = 1</code> and 0. The best "
                     f"any memoryless classifier (the tree included) can reach on these very rows, in-sample: {at} "
                     f"(ROC-AUC {ceiling['roc_auc']:.3f}). Targets above this line cannot be met by a function of "
                     "the current group alone; only history can add information.</p>")
    parts.append("<p>Outcome rates: the policy stops at its first positive decision in an execution (groups in time "
                 "order, out-of-fold predictions); that group's <code>outcome</code> is the result. With no positive "
                 "at all the hand closes fully and the last group's outcome counts (<em>no stop</em>). The oracle "
                 "stops at the first group whose outcome is hold (the upper bound); the second oracle stops at the "
                 "group labelled <code>stop = 1</code>; the baseline never stops and closes fully. The default "
                 "decision is each model's own <code>predict</code>; the tuned rows instead use a threshold on "
                 "<code>predict_proba</code> chosen, per outer fold, from inner episode folds of that fold's "
                 "training set only, to maximise the hold rate.</p>")
    parts.append(_inputs_section(result))
    parts.append(_datasets_section(result))
    if any(_hold_names(result, split) for split in result.splits):
        parts.append("<p id='hold-policy-note'>Hold-ability policy: the same estimators trained on "
                     "<code>outcome == 1</code> (&ldquo;would stopping at this group hold?&rdquo;, true for a run of "
                     "groups per execution) instead of the paper's <code>stop</code> label (one group per execution "
                     "against ~50 near-identical negatives). The hand stops at the first group whose out-of-fold "
                     "P(hold) &ge; &tau;; &tau; comes from the grid " + ", ".join(f"{t:g}" for t in cfg["tau_grid"])
                     + f" and is chosen per outer fold on {cfg['inner_folds']} inner episode-grouped folds of that "
                     "fold's training set only (never on test rows). The paper-label rows above are unchanged.</p>")
    for split in result.splits:
        parts.append(f"<h2 id='split-{split}'>{SPLIT_TITLES[split].capitalize()}</h2>")
        parts.append(_metrics_table(result, split))
        parts.append(_tuned_table(result, split))
        parts.append(_hold_table(result, split))
        parts.append("<h3>Confusion tables (paper layout)</h3><div class='confusions'>")
        for name in result.config.models:
            oof = result.oof[name, split]
            parts.append(_confusion_html(ConfusionTable.from_predictions(oof.y_true, oof.y_pred), name))
        parts.append(_confusion_html(PAPER_TABLE_III, "paper Table III") + "</div>")
        parts.append("<h3>Stop at first positive, per category</h3>" + _category_table(result, split))
        for key in (f"confusion_{split}", f"curves_{split}", f"outcomes_{split}", f"hold_outcomes_{split}"):
            if key in pngs:
                parts.append(_img(pngs[key], key))
    if "tree" in pngs:
        parts.append(f"<h2>Decision tree ({html.escape(result.inputs[0])} inputs)</h2>" + _img(pngs["tree"], "tree"))
    for key in sorted(k for k in pngs if k.startswith("tree_")):
        parts.append(f"<h2>Decision tree ({html.escape(key[5:].replace('_', '+'))} inputs)</h2>"
                     + _img(pngs[key], key))
    if "learning_curve" in pngs:
        parts.append("<h2>Learning curve</h2>" + _img(pngs["learning_curve"], "learning_curve"))
    parts.append(f"<p><small>Created {html.escape(str(m.get('created_at', '')))}.</small></p></body></html>")
    return "\n".join(parts)

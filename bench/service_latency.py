"""Latency of the prediction service: in-process decision, HTTP POST /v1/stop, WebSocket streams at 1 kHz.

A real uvicorn process (``python -m graspprim.service.cli``) serves on 127.0.0.1; the clients run in this
process (HTTP, one WebSocket stream) and in four child processes (the concurrent streams). Rows:

* in-process: ``CompiledTree.decide``, the service's ``LoadedModel.decide`` (+ Pydantic validation of the raw
  message + JSON reply, as the stream does it), and
  sklearn's one-row ``predict`` on the same tree;
* HTTP keep-alive, sequential: ``POST /v1/stop`` (compiled) vs ``POST /v1/stop/naive`` (sklearn per request);
* WebSocket at a 1 kHz send rate (single-threaded raw-socket client, ``bench/service_wsclient.py``): one
  client, then four concurrent clients (child processes), each decision's round trip and the count of
  missed 1 ms deadlines (reply later than 1 ms after the message's 1 kHz slot, so a late client wake-up
  counts too) and of round trips above 1 ms.

Usage::

    python bench/service_latency.py                     # trains dt (+ temporal) on /work/datasets/default_510
    python bench/service_latency.py --models DIR --seconds 10
"""

from __future__ import annotations

import argparse
import http.client
import json
import multiprocessing as mp
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

DATASET = Path("/work/datasets/default_510")
OUT = Path(__file__).parent / "results" / "service_latency.json"
GROUP = {"mode": 2, "tactile": [1, 1, 0, 0, 1, 0, 0, 0], "pressure": [1, 1, 1, 0, 0, 0, 0, 0], "angle_deg": 62.5}


def _stats_us(samples_s: list[float] | np.ndarray) -> dict:
    a = np.asarray(samples_s, dtype=np.float64) * 1e6
    return {"n": int(a.size), "p50_us": round(float(np.percentile(a, 50)), 2),
            "p99_us": round(float(np.percentile(a, 99)), 2), "max_us": round(float(a.max()), 2),
            "mean_us": round(float(a.mean()), 2)}


def prepare_models(models: Path | None, with_temporal: bool) -> tuple[Path, str]:
    if models is not None:
        return models, "given"
    out = Path(tempfile.mkdtemp(prefix="graspprim-bench-models-"))
    if DATASET.is_dir():
        from graspprim.models.cli import train_model

        for name in ("dt", "temporal") if with_temporal else ("dt",):
            train_model(DATASET, name, out / name, cv_folds=0)
        return out, str(DATASET)
    from graspprim.service.testing import make_artifacts

    make_artifacts(out, ("dt", "temporal") if with_temporal else ("dt",))
    return out, "synthetic"


def bench_in_process(models: Path, groups: list[dict]) -> dict:
    import json as _json

    from graspprim.service.group import MODE_NAMES, angle_bin
    from graspprim.service.predictor import History, load_model
    from graspprim.service.schemas import StreamMessage

    def parse(text: str) -> tuple:
        msg = StreamMessage.model_validate_json(text)
        return (msg.mode if type(msg.mode) is int else MODE_NAMES[msg.mode], tuple(msg.tactile),
                tuple(msg.pressure), angle_bin(msg.angle_deg))

    m = load_model("dt", models / "dt")
    texts = [_json.dumps(g) for g in groups]
    values = [parse(t) for t in texts]
    clock = time.perf_counter
    compiled = m.compiled
    out: dict = {}
    hist = History()
    for label, fn in (
        ("compiled_decide", lambda i: compiled.decide(*values[i])),
        ("service_decide", lambda i: m.decide(values[i], None)),
        ("validate_decide_json", lambda i: _json.dumps({"stop": m.decide(parse(texts[i]), hist)[0]})),
    ):
        for i in range(2000):
            fn(i % len(values))
        samples = []
        for i in range(50_000):
            t0 = clock()
            fn(i % len(values))
            samples.append(clock() - t0)
        out[label] = _stats_us(samples)
    rows = np.asarray([History().row([float(values[0][0] == k) for k in (1, 2, 3)] + [0.0] * 17, m.history)],
                      dtype=np.float32)
    est = m.estimator
    for _ in range(200):
        est.predict(rows)
    samples = []
    for _ in range(3000):
        t0 = clock()
        est.predict(rows)
        samples.append(clock() - t0)
    out["sklearn_predict"] = _stats_us(samples)
    return out


def bench_http(port: int, path: str, n: int) -> dict:
    conn = http.client.HTTPConnection("127.0.0.1", port)
    body = json.dumps(GROUP).encode()
    headers = {"content-type": "application/json"}
    samples, failed = [], 0
    for i in range(n + 200):
        t0 = time.perf_counter()
        conn.request("POST", path, body, headers)
        r = conn.getresponse()
        r.read()
        dt = time.perf_counter() - t0
        if r.status != 200:
            failed += 1
        if i >= 200:
            samples.append(dt)
    conn.close()
    return {**_stats_us(samples), "failed": failed}


def ws_stream(port: int, model: str, seconds: float, rate_hz: float, start_at: float, groups: list[dict]) -> dict:
    """One 1 kHz stream: send a group at each slot, wait for the reply; returns RTT stats and deadline misses."""
    from service_wsclient import RawWebSocket

    period = 1.0 / rate_hz
    n = int(seconds * rate_hz)
    texts = [json.dumps({**g, "seq": i}) for i, g in enumerate(groups)]
    rtts, lateness, missed, late_sends, errors = [], [], 0, 0, 0
    ws = RawWebSocket("127.0.0.1", port, f"/v1/stop/stream?model={model}")
    try:
        for i in range(200):  # warm-up
            ws.send(texts[i % len(texts)])
            ws.recv()
        time.sleep(max(0.0, start_at - time.time()))
        t_start = time.perf_counter()
        for i in range(n):
            slot = t_start + i * period
            delay = slot - time.perf_counter()
            if delay > 0:  # sleep, not spin: a spinning client would take the CPU the server needs
                time.sleep(delay)
            t_send = time.perf_counter()
            if t_send - slot > period:
                late_sends += 1
            ws.send(texts[i % len(texts)])
            reply = ws.recv()
            t_recv = time.perf_counter()
            if reply.startswith('{"error"'):
                errors += 1
            rtts.append(t_recv - t_send)
            lateness.append(t_recv - slot)
            if t_recv - slot > period:
                missed += 1
    finally:
        ws.close()
    rtt_over = int((np.asarray(rtts) > period).sum())
    return {**_stats_us(rtts), "missed_1ms_deadlines": missed, "rtt_over_1ms": rtt_over, "late_sends": late_sends,
            "errors": errors,
            "deadline_p99_us": round(float(np.percentile(np.asarray(lateness) * 1e6, 99)), 2),
            "messages": n, "achieved_rate_hz": round(n / (time.perf_counter() - t_start), 1)}


def ws_multiplexed(port: int, model: str, seconds: float, rate_hz: float, n_streams: int,
                   groups: list[dict]) -> dict:
    """``n_streams`` concurrent streams at ``rate_hz`` each, driven by one single-threaded client (select), the
    streams' 1 ms slots staggered by ``1 / (rate_hz * n_streams)`` as independent control loops would be."""
    import select

    from service_wsclient import RawWebSocket

    period = 1.0 / rate_hz
    socks = [RawWebSocket("127.0.0.1", port, f"/v1/stop/stream?model={model}") for _ in range(n_streams)]
    texts = [json.dumps(g) for g in groups]
    try:
        for ws in socks:
            for i in range(200):
                ws.send(texts[i % len(texts)])
                ws.recv()
            ws.sock.setblocking(False)
        n = int(seconds * rate_hz)
        sent: list[list[float]] = [[] for _ in socks]
        slots: list[list[float]] = [[] for _ in socks]
        recv: list[list[float]] = [[] for _ in socks]
        errors = 0
        by_fd = {ws.fileno(): k for k, ws in enumerate(socks)}
        t_start = time.perf_counter() + 0.01
        total = n * n_streams
        j = 0
        while j < total or any(len(recv[k]) < len(sent[k]) for k in range(n_streams)):
            next_slot = t_start + j * period / n_streams if j < total else time.perf_counter() + 0.01
            timeout = max(0.0, next_slot - time.perf_counter())
            readable, _, _ = select.select(socks, [], [], timeout)
            now = time.perf_counter()
            for ws in readable:
                k = by_fd[ws.fileno()]
                for frame in ws.read_available():
                    recv[k].append(now)
                    if frame.startswith('{"error"'):
                        errors += 1
            if j < total and time.perf_counter() >= next_slot:
                k = j % n_streams
                slots[k].append(next_slot)
                sent[k].append(time.perf_counter())
                socks[k].sock.setblocking(True)
                socks[k].send(texts[(j // n_streams) % len(texts)])
                socks[k].sock.setblocking(False)
                j += 1
            if time.perf_counter() - t_start > seconds * 3 + 10:
                break
    finally:
        for ws in socks:
            ws.sock.setblocking(True)
            ws.close()
    per_stream, all_rtt, missed, over = [], [], 0, 0
    for k in range(n_streams):
        m = min(len(recv[k]), len(sent[k]))
        rtt = np.asarray(recv[k][:m]) - np.asarray(sent[k][:m])
        late = np.asarray(recv[k][:m]) - np.asarray(slots[k][:m])
        per_stream.append({**_stats_us(rtt), "missed_1ms_deadlines": int((late > period).sum()),
                           "rtt_over_1ms": int((rtt > period).sum()), "messages": len(sent[k]),
                           "replies": len(recv[k])})
        all_rtt.append(rtt)
        missed += int((late > period).sum())
        over += int((rtt > period).sum())
    return {"streams": per_stream, "all": _stats_us(np.concatenate(all_rtt)), "missed_1ms_deadlines_total": missed,
            "rtt_over_1ms_total": over, "messages_total": sum(s["messages"] for s in per_stream),
            "errors": errors, "stagger_us": round(period / n_streams * 1e6, 1)}


def server_stream_histogram(port: int) -> dict:
    """Server-side time per stream message (receive -> reply sent) from ``/metrics``: fraction within each bound."""
    conn = http.client.HTTPConnection("127.0.0.1", port)
    conn.request("GET", "/metrics")
    text = conn.getresponse().read().decode()
    conn.close()
    buckets, count = {}, None
    for line in text.splitlines():
        if line.startswith("graspprim_stream_decision_seconds_bucket"):
            le = line.split('le="')[1].split('"')[0]
            buckets[le] = float(line.rsplit(" ", 1)[1])
        elif line.startswith("graspprim_stream_decision_seconds_count"):
            count = float(line.rsplit(" ", 1)[1])
    if not count:
        return {}
    return {"messages": int(count), **{f"within_{le}s": round(v / count, 5) for le, v in buckets.items()
                                       if le in ("0.0001", "0.00025", "0.0005", "0.001", "0.002")}}


def _ws_child(args: tuple) -> dict:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    return ws_stream(*args)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--models", type=Path, default=None, help="Models folder (default: train dt/temporal).")
    parser.add_argument("--seconds", type=float, default=10.0, help="Duration of each WebSocket run.")
    parser.add_argument("--http-requests", type=int, default=3000)
    parser.add_argument("--no-temporal", action="store_true", help="Skip the temporal-model stream row.")
    parser.add_argument("--ws", default="websockets-sansio", help="uvicorn WebSocket implementation.")
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)

    from graspprim.service.testing import free_port, sample_groups, start_server

    models, source = prepare_models(args.models, not args.no_temporal)
    groups = sample_groups(500, seed=0)
    results: dict = {"machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                                 "platform": platform.platform(),
                                 "load_average_before": [round(v, 2) for v in os.getloadavg()]},
                     "models_from": source, "ws_seconds": args.seconds}
    print("in-process ...", flush=True)
    results["in_process"] = bench_in_process(models, groups)
    port = free_port()
    results["uvicorn_ws"] = args.ws
    proc = start_server(models, port, env={"GRASPPRIM_ENABLE_NAIVE_ROUTE": "1"}, extra_args=("--ws", args.ws))
    try:
        print("HTTP ...", flush=True)
        results["http_stop_compiled"] = bench_http(port, "/v1/stop?model=dt", args.http_requests)
        results["http_stop_naive_sklearn"] = bench_http(port, "/v1/stop/naive?model=dt", args.http_requests)
        print("WebSocket, 1 client at 1 kHz ...", flush=True)
        results["ws_1_client_1khz"] = ws_stream(port, "dt", args.seconds, 1000.0, time.time(), groups)
        print("WebSocket, 4 clients at 1 kHz ...", flush=True)
        start_at = time.time() + 3.0
        ctx = mp.get_context("spawn")
        with ctx.Pool(4) as pool:
            per_client = pool.map(_ws_child, [(port, "dt", args.seconds, 1000.0, start_at + i * 0.00025, groups)
                                              for i in range(4)])
        rtts_p99 = [c["p99_us"] for c in per_client]
        results["ws_4_clients_1khz"] = {
            "clients": per_client,
            "missed_1ms_deadlines_total": sum(c["missed_1ms_deadlines"] for c in per_client),
            "rtt_over_1ms_total": sum(c["rtt_over_1ms"] for c in per_client),
            "messages_total": sum(c["messages"] for c in per_client),
            "worst_client_p99_us": max(rtts_p99), "errors": sum(c["errors"] for c in per_client)}
        print("WebSocket, 4 streams at 1 kHz from one client process ...", flush=True)
        results["ws_4_streams_1khz_one_client_process"] = ws_multiplexed(port, "dt", args.seconds, 1000.0, 4, groups)
        if (models / "temporal").is_dir():
            print("WebSocket, 1 client at 1 kHz, temporal model ...", flush=True)
            results["ws_1_client_1khz_temporal"] = ws_stream(port, "temporal", min(args.seconds, 5.0), 1000.0,
                                                             time.time(), groups)
        results["server_side_stream_histogram"] = server_stream_histogram(port)
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    results["load_average_after"] = [round(v, 2) for v in os.getloadavg()]
    ip = results["in_process"]
    results["ratios"] = {
        "http_naive_over_compiled_p50": round(results["http_stop_naive_sklearn"]["p50_us"]
                                              / results["http_stop_compiled"]["p50_us"], 2),
        "in_process_sklearn_over_compiled_p50": round(ip["sklearn_predict"]["p50_us"]
                                                      / ip["compiled_decide"]["p50_us"], 1)}
    results["targets"] = {
        "in_process_decision_p50_le_5us": ip["compiled_decide"]["p50_us"] <= 5.0,
        "http_stop_p50_le_2ms": results["http_stop_compiled"]["p50_us"] <= 2000.0,
        "ws_1_client_p99_le_1ms": results["ws_1_client_1khz"]["p99_us"] <= 1000.0,
        "ws_4_clients_zero_missed": results["ws_4_clients_1khz"]["missed_1ms_deadlines_total"] == 0,
        "ws_4_streams_one_process_zero_missed":
            results["ws_4_streams_1khz_one_client_process"]["missed_1ms_deadlines_total"] == 0}
    print_table(results)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {args.out}")
    return results


def print_table(r: dict) -> None:
    rows = [(f"in-process {k}", v) for k, v in r["in_process"].items()]
    rows += [("HTTP POST /v1/stop (compiled)", r["http_stop_compiled"]),
             ("HTTP POST /v1/stop/naive (sklearn)", r["http_stop_naive_sklearn"]),
             ("WS 1 client @1 kHz (dt)", r["ws_1_client_1khz"])]
    rows += [(f"WS 4 clients @1 kHz, client {i}", c) for i, c in enumerate(r["ws_4_clients_1khz"]["clients"])]
    rows += [(f"WS 4 streams, 1 process, stream {i}", c)
             for i, c in enumerate(r["ws_4_streams_1khz_one_client_process"]["streams"])]
    if "ws_1_client_1khz_temporal" in r:
        rows.append(("WS 1 client @1 kHz (temporal)", r["ws_1_client_1khz_temporal"]))
    print(f"{'row':40s} {'n':>7s} {'p50 us':>9s} {'p99 us':>9s} {'max us':>9s} {'missed':>7s} {'rtt>1ms':>8s}")
    for name, s in rows:
        missed, over = s.get("missed_1ms_deadlines", ""), s.get("rtt_over_1ms", "")
        print(f"{name:40s} {s['n']:7d} {s['p50_us']:9.2f} {s['p99_us']:9.2f} {s['max_us']:9.1f} {missed!s:>7s} "
              f"{over!s:>8s}")
    w4 = r["ws_4_clients_1khz"]
    print(f"4-client missed 1 ms deadlines: {w4['missed_1ms_deadlines_total']} of {w4['messages_total']} "
          f"(round trip > 1 ms: {w4['rtt_over_1ms_total']})")
    m4 = r["ws_4_streams_1khz_one_client_process"]
    print(f"4 streams from one process, missed 1 ms deadlines: {m4['missed_1ms_deadlines_total']} of "
          f"{m4['messages_total']} (round trip > 1 ms: {m4['rtt_over_1ms_total']})")
    print(f"server-side stream time: {r.get('server_side_stream_histogram')}")
    print(f"load average before/after: {r['machine']['load_average_before']} / {r['load_average_after']}")
    print(f"ratios: {r['ratios']}")
    print(f"targets: {r['targets']}")


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    main()

"""Bounded load test of the prediction service on loopback: N clients for T seconds, a model reload midway.

A real server (``python -m graspprim.service.cli``, API key from an environment variable) serves synthetic
artifacts (or ``--models``). Clients run in child processes: most send ``POST /v1/stop`` (alternating the
compiled ``dt`` and the ``temporal`` model, every 10th request a 20-group ``/v1/stop/batch``) on a keep-alive
connection; the rest run WebSocket streams of 100 groups per connection (one connection per simulated grasp)
at 500 Hz. At ``--reload-at`` seconds a new version of ``dt`` is written into the models folder and
``POST /v1/models/dt/reload`` is called. The server's RSS is sampled every ``--sample-every`` seconds.

Reported: requests and failures per client (any non-200, exception or WebSocket error reply counts as a
failure), latency p50/p99, the reload's status and versions, the RSS samples and their drift.

Usage::

    python bench/service_load.py                                  # 8 clients x 60 s, reload at 30 s
    python bench/service_load.py --clients 2 --seconds 8 --reload-at 4 --out /tmp/load.json
"""

from __future__ import annotations

import argparse
import http.client
import json
import multiprocessing as mp
import os
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

OUT = Path(__file__).parent / "results" / "service_load.json"
KEY_ENV = "GRASPPRIM_LOAD_API_KEY"


def _http_client(port: int, seconds: float, seed: int, groups: list[dict]) -> dict:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    headers = {"content-type": "application/json"}
    lat, failures, versions, n = [], [], set(), 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        g = groups[(n + seed) % len(groups)]
        if n % 10 == 9:
            path, body = "/v1/stop/batch?model=dt", {"groups": groups[:20], "sequence": True}
        else:
            path, body = ("/v1/stop?model=dt" if n % 2 else "/v1/stop?model=temporal"), g
        t0 = time.perf_counter()
        try:
            conn.request("POST", path, json.dumps(body), headers)
            r = conn.getresponse()
            data = r.read()
            if r.status != 200:
                failures.append(f"{path}: {r.status} {data[:200]!r}")
            elif path.startswith("/v1/stop?model=dt"):
                versions.add(json.loads(data)["version"])
        except Exception as exc:  # noqa: BLE001 - every failure is counted, none may stop the client
            failures.append(f"{path}: {type(exc).__name__}: {exc}")
            conn.close()
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
        lat.append(time.perf_counter() - t0)
        n += 1
    conn.close()
    return {"kind": "http", "requests": n, "failures": len(failures), "failure_samples": failures[:5],
            "p50_ms": round(float(np.percentile(lat, 50)) * 1e3, 3),
            "p99_ms": round(float(np.percentile(lat, 99)) * 1e3, 3), "dt_versions_seen": sorted(versions)}


def _ws_client(port: int, seconds: float, seed: int, groups: list[dict]) -> dict:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from service_wsclient import RawWebSocket

    lat, failures, n, streams = [], [], 0, 0
    end = time.monotonic() + seconds
    texts = [json.dumps(g) for g in groups]
    while time.monotonic() < end:
        model = "temporal" if streams % 2 else "dt"
        try:
            ws = RawWebSocket("127.0.0.1", port, f"/v1/stop/stream?model={model}")
            streams += 1
            t_start = time.perf_counter()
            for i in range(100):
                slot = t_start + i * 0.002
                delay = slot - time.perf_counter()
                if delay > 0:
                    time.sleep(delay)
                t0 = time.perf_counter()
                ws.send(texts[(i + seed) % len(texts)])
                reply = ws.recv()
                lat.append(time.perf_counter() - t0)
                n += 1
                if '"error"' in reply:
                    failures.append(reply[:200])
            ws.close()
        except Exception as exc:  # noqa: BLE001
            failures.append(f"{type(exc).__name__}: {exc}")
            time.sleep(0.05)
    return {"kind": "ws", "requests": n, "streams": streams, "failures": len(failures),
            "failure_samples": failures[:5], "p50_ms": round(float(np.percentile(lat, 50)) * 1e3, 3),
            "p99_ms": round(float(np.percentile(lat, 99)) * 1e3, 3)}


def _client(args: tuple) -> dict:
    kind, port, seconds, seed, groups = args
    return (_ws_client if kind == "ws" else _http_client)(port, seconds, seed, groups)


def _new_version(folder: Path) -> None:
    """Write a new version of an artifact in place (same model, new created_at -> new version string)."""
    card_path = folder / "model_card.json"
    card = json.loads(card_path.read_text())
    card["created_at"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    tmp = card_path.with_suffix(".tmp")
    tmp.write_text(json.dumps(card, indent=2))
    os.replace(tmp, card_path)


def run(clients: int = 8, seconds: float = 60.0, reload_at: float = 30.0, sample_every: float = 5.0,
        models: Path | None = None, ws_clients: int | None = None, threads: bool = False) -> dict:
    """Run the load test; returns the results dict (see the module docstring)."""
    import psutil

    from graspprim.service.testing import free_port, make_artifacts, sample_groups, start_server

    work = Path(tempfile.mkdtemp(prefix="graspprim-load-"))
    try:
        if models is None:
            make_artifacts(work / "models", ("dt", "temporal"))
        else:
            shutil.copytree(models, work / "models")
        key = "load-test-key"
        port = free_port()
        proc = start_server(work / "models", port, env={KEY_ENV: key}, api_key_env=KEY_ENV)
        try:
            server = psutil.Process(proc.pid)
            groups = sample_groups(200, seed=1)
            n_ws = max(1, clients // 4) if ws_clients is None else ws_clients
            jobs = [("ws" if i < n_ws else "http", port, seconds, i * 7, groups) for i in range(clients)]
            rss: list[dict] = []
            reload_result: dict = {}

            def supervise(t0: float) -> None:
                next_sample, reloaded = 0.0, False
                while (now := time.monotonic() - t0) < seconds + 0.5:
                    if now >= next_sample:
                        rss.append({"t_s": round(now, 1), "rss_mb": round(server.memory_info().rss / 2**20, 1)})
                        next_sample += sample_every
                    if not reloaded and now >= reload_at:
                        reloaded = True
                        _new_version(work / "models" / "dt")
                        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
                        t = time.perf_counter()
                        conn.request("POST", "/v1/models/dt/reload", headers={"X-API-Key": key})
                        r = conn.getresponse()
                        reload_result.update(status=r.status, body=json.loads(r.read()), at_s=round(now, 1),
                                             seconds=round(time.perf_counter() - t, 3))
                        conn.close()
                    time.sleep(0.05)

            t0 = time.monotonic()
            sup = threading.Thread(target=supervise, args=(t0,), daemon=True)
            sup.start()
            if threads:
                from concurrent.futures import ThreadPoolExecutor

                with ThreadPoolExecutor(clients) as pool:
                    per_client = list(pool.map(_client, jobs))
            else:
                with mp.get_context("spawn").Pool(clients) as pool:
                    per_client = pool.map(_client, jobs)
            sup.join()
        finally:
            proc.terminate()
            proc.wait(timeout=10)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    steady = [s["rss_mb"] for s in rss if s["t_s"] >= min(10.0, seconds / 3)]
    return {"clients": clients, "ws_clients": n_ws, "seconds": seconds, "reload": reload_result,
            "requests_total": sum(c["requests"] for c in per_client),
            "failures_total": sum(c["failures"] for c in per_client),
            "requests_per_s": round(sum(c["requests"] for c in per_client) / seconds, 1),
            "per_client": per_client, "rss_samples": rss,
            "rss_drift_mb_after_warmup": round(max(steady) - min(steady), 1) if steady else None}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--reload-at", type=float, default=30.0)
    parser.add_argument("--sample-every", type=float, default=5.0)
    parser.add_argument("--models", type=Path, default=None)
    parser.add_argument("--out", type=Path, default=OUT)
    a = parser.parse_args(argv)
    r = run(a.clients, a.seconds, a.reload_at, a.sample_every, a.models)
    print(f"{'client':8s} {'kind':5s} {'requests':>9s} {'failures':>9s} {'p50 ms':>8s} {'p99 ms':>8s}")
    for i, c in enumerate(r["per_client"]):
        print(f"{i:<8d} {c['kind']:5s} {c['requests']:9d} {c['failures']:9d} {c['p50_ms']:8.3f} {c['p99_ms']:8.3f}")
    print(f"total {r['requests_total']} requests ({r['requests_per_s']}/s), {r['failures_total']} failed")
    print(f"reload: {r['reload']}")
    print(f"RSS MB: {[s['rss_mb'] for s in r['rss_samples']]} (drift after warm-up {r['rss_drift_mb_after_warmup']})")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(r, indent=2) + "\n")
    print(f"wrote {a.out}")
    return r


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    main()

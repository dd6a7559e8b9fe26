"""The studio never blocks: how fast it answers while it counts, and how fast it stops.

    python benchmarks/bench_studio.py [--quick]

A real ``templan studio`` server (a subprocess, as a user starts it) on

* the shipped tea domain (24 valid plans: counted at once), and
* a random partial order on 60 actions (``after:`` only, seed 1), whose
  linear extensions take minutes to count: the studio counts them in the
  background with its 30-second budget while it answers the page.

For each: the latency of ``GET /api/state`` (the page's poll) and of
``POST /api/next`` (the guide's question), min/median/max of 20 requests
(5 with --quick) after a warm-up; then Ctrl+C (SIGINT) while a request is in
flight: the time until the port stops accepting connections and until the
process has exited (Python's own teardown included), min/median/max of 5
starts (2 with --quick).  Before the studio never blocked, the 60-action
state request did not come back at all (the count ran inside the event loop)
and Ctrl+C did not stop the server.

Results: benchmarks/results/studio.csv.
"""

from __future__ import annotations

import json
import os
import random
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness import machine, write_csv

ROOT = Path(__file__).resolve().parent.parent
TEA = ROOT / "domains" / "tea" / "domain.yaml"
DIRECT = urllib.request.build_opener(urllib.request.ProxyHandler({}))


def partial_order(n: int = 60, p: float = 0.05, seed: int = 1) -> dict[str, Any]:
    """A random partial order on `n` actions (the studio tests use the same one)."""
    rng = random.Random(seed)
    actions: dict[str, Any] = {}
    for j in range(n):
        after = [f"x{i}" for i in range(j) if rng.random() < p]
        actions[f"x{j}"] = {"after": after} if after else {}
    return {"name": "poset", "actions": actions}


def start(source: Path) -> tuple[subprocess.Popen[str], str]:
    command = [sys.executable, "-m", "templan", "studio", str(source), "--port", "0", "--json"]
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen(
        [*command, "--no-save"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    lines = [proc.stdout.readline()]  # type: ignore[union-attr]
    while "}" not in lines[-1]:
        lines.append(proc.stdout.readline())  # type: ignore[union-attr]
    return proc, json.loads("".join(lines))["url"]


def get_state(url: str) -> dict[str, Any]:
    with DIRECT.open(url + "api/state", timeout=120) as reply:
        return json.load(reply)  # type: ignore[no-any-return]


def post_next(url: str) -> None:
    request = urllib.request.Request(
        url + "api/next", data=b'{"prefix": []}', headers={"Content-Type": "application/json"}
    )
    try:
        DIRECT.open(request, timeout=120).read()
    except OSError:
        pass  # a 503 (out of budget) is an answer too


def timed(fn: Any, repeat: int) -> tuple[float, float, float]:
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), max(times)


def stop(source: Path) -> tuple[float, float, str]:
    """Start a studio, ask it something, press Ctrl+C: (stop listening, exit) seconds."""
    proc, url = start(source)
    try:
        status = get_state(url)["valid_plans"]["status"]
        threading.Thread(target=post_next, args=(url,), daemon=True).start()
        time.sleep(0.3)
        port = int(url.rsplit(":", 1)[1].strip("/"))
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        while True:
            with socket.socket() as probe:
                if probe.connect_ex(("127.0.0.1", port)) != 0:
                    break
            time.sleep(0.005)
        closed = time.monotonic() - t0
        proc.wait(timeout=60)
        exited = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate(timeout=60)
    return closed, exited, status


def main() -> None:
    quick = "--quick" in sys.argv
    repeat, starts = (5, 2) if quick else (20, 5)
    rows: list[list[object]] = []
    with tempfile.TemporaryDirectory() as tmp:
        poset = Path(tmp, "poset.yaml")
        poset.write_text(json.dumps(partial_order()))  # JSON is YAML
        for name, source in [("tea", TEA), ("partial order, 60 actions", poset)]:
            proc, url = start(source)
            try:
                status = get_state(url)["valid_plans"]["status"]
                for what, fn in [
                    ("GET /api/state", lambda: get_state(url)),
                    ("POST /api/next", lambda: post_next(url)),
                ]:
                    lo, med, hi = timed(fn, repeat)
                    rows.append([name, what, status, f"{lo:.4f}", f"{med:.4f}", f"{hi:.4f}"])
                    print(f"{name:28} {what:16} ({status:8}) {1000 * med:8.1f} ms median")
            finally:
                proc.send_signal(signal.SIGINT)
                proc.communicate(timeout=60)
            results = [stop(source) for _ in range(starts)]
            for k, what in [(0, "Ctrl+C: stops listening"), (1, "Ctrl+C: process exits")]:
                values = [r[k] for r in results]
                lo, med, hi = min(values), statistics.median(values), max(values)
                rows.append([name, what, results[0][2], f"{lo:.4f}", f"{med:.4f}", f"{hi:.4f}"])
                print(f"{name:28} {what:24} {med:6.3f} s median, {hi:6.3f} s max")
    path = write_csv(
        "studio", ["domain", "what", "count status", "min_s", "median_s", "max_s"], rows
    )
    print(f"{machine()}\nwrote {path}")


if __name__ == "__main__":
    main()

"""Load on the served twin: N clients polling ``GET /api/state`` while the rover drives.

``python -m bench.api_load [--clients 100] [--hz 10] [--seconds 30] [--scenario path1]``

Starts ``rovertwin serve`` in a subprocess on a free port of 127.0.0.1 at time scale 1.0
(the twin in real time), starts the mission so the rover drives, then runs N concurrent
clients (asyncio, one ``httpx.AsyncClient`` each, so N connections) that each request
``/api/state`` at ``--hz`` on an absolute schedule for ``--seconds``. Meanwhile one more
client samples ``/api/health`` twice a second for the twin's real-time factor. Prints one
table, everything measured in that one run, against the targets (p99 <= 50 ms, no errors,
real-time factor >= 0.98). Exit status 0 when every target is met, 1 otherwise.

Latency is measured by the client: from sending the request to having read the whole body.
The clients share the machine with the server, so on a small machine they also compete
with it for CPU: the figures are an upper bound of what the server alone costs.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import numpy as np

HOST = "127.0.0.1"
REPO = Path(__file__).resolve().parents[1]
P99_TARGET_MS = 50.0
RTF_TARGET = 0.98
HEALTH_HZ = 2.0
START_TIMEOUT_S = 60.0


@dataclass
class Tally:
    """What the clients measured."""

    latencies_s: list[float] = field(default_factory=list)
    errors: int = 0
    error_kinds: dict[str, int] = field(default_factory=dict)
    late: int = 0
    """Requests sent more than one period after they were due (the client fell behind)."""
    elapsed_s: float = 0.0
    """Wall time from the first request due to the last answer."""
    server_cpu_s: float | None = None
    client_cpu_s: float = 0.0
    """CPU time the server process and these clients used during the load [s]."""

    def error(self, kind: str) -> None:
        self.errors += 1
        self.error_kinds[kind] = self.error_kinds.get(kind, 0) + 1


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((HOST, 0))
        port: int = sock.getsockname()[1]
        return port


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU time of a process [s] (Linux ``/proc``; None elsewhere)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def start_server(scenario: str, port: int, db: Path) -> subprocess.Popen[bytes]:
    """``rovertwin serve`` in real time on 127.0.0.1, its run database at ``db``."""
    command = [sys.executable, "-m", "server.cli", "serve", scenario]
    command += ["--host", HOST, "--port", str(port), "--time-scale", "1.0"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "ROVERTWIN_DB": str(db)}
    return subprocess.Popen(
        command, cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )


def stop_server(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(15.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5.0)


async def wait_until_up(base: str, proc: subprocess.Popen[bytes]) -> None:
    deadline = time.monotonic() + START_TIMEOUT_S
    async with httpx.AsyncClient(base_url=base, timeout=2.0) as http:
        while True:
            if proc.poll() is not None:
                err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
                raise SystemExit(f"the server exited ({proc.returncode}):\n{err[-2000:]}")
            try:
                if (await http.get("/api/health")).status_code == 200:
                    return
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline:
                raise SystemExit(f"the server did not answer within {START_TIMEOUT_S:.0f} s")
            await asyncio.sleep(0.2)


async def poller(base: str, hz: float, t0: float, t_end: float, tally: Tally) -> None:
    """One client: ``GET /api/state`` at ``hz`` (absolute schedule) until ``t_end``."""
    period = 1.0 / hz
    limits = httpx.Limits(max_connections=1, max_keepalive_connections=1)
    async with httpx.AsyncClient(base_url=base, timeout=5.0, limits=limits) as http:
        k = 0
        while True:
            due = t0 + k * period
            now = time.perf_counter()
            if due >= t_end or now >= t_end:
                return
            if due > now:
                await asyncio.sleep(due - now)
            elif now - due > period:
                tally.late += 1
            sent = time.perf_counter()
            try:
                response = await http.get("/api/state")
                response.read()
            except httpx.HTTPError as err:
                tally.error(type(err).__name__)
            else:
                if response.status_code == 200:
                    tally.latencies_s.append(time.perf_counter() - sent)
                else:
                    tally.error(f"HTTP {response.status_code}")
            k += 1


async def health_sampler(base: str, t0: float, t_end: float, rtf: list[float]) -> None:
    """The twin's real-time factor from ``/api/health``, ``HEALTH_HZ`` times a second."""
    async with httpx.AsyncClient(base_url=base, timeout=5.0) as http:
        k = 0
        while (due := t0 + k / HEALTH_HZ) < t_end:
            await asyncio.sleep(max(0.0, due - time.perf_counter()))
            try:
                body = (await http.get("/api/health")).json()
            except (httpx.HTTPError, ValueError):
                rtf.append(0.0)  # no answer: count it as a stalled twin
            else:
                value = body.get("real_time_factor")
                rtf.append(float(value) if isinstance(value, int | float) else 0.0)
            k += 1


async def load(
    base: str, pid: int, clients: int, hz: float, seconds: float
) -> tuple[Tally, list[float]]:
    async with httpx.AsyncClient(base_url=base, timeout=10.0) as http:
        started = await http.post("/api/mission/start")
        if started.status_code != 200:
            raise SystemExit(f"cannot start the mission: {started.status_code} {started.text}")
        await asyncio.sleep(1.0)  # let the rover get going
        mode = (await http.get("/api/state")).json()["mode"]
    tally = Tally()
    rtf: list[float] = []
    t0 = time.perf_counter() + 0.5
    t_end = t0 + seconds
    # Spread the clients' phases over one period, as independent clients would be.
    tasks = [poller(base, hz, t0 + i / (clients * hz), t_end, tally) for i in range(clients)]
    server_cpu0, client_cpu0 = cpu_seconds(pid), time.process_time()
    await asyncio.gather(health_sampler(base, t0, t_end, rtf), *tasks)
    tally.elapsed_s = time.perf_counter() - t0
    server_cpu1 = cpu_seconds(pid)
    if server_cpu0 is not None and server_cpu1 is not None:
        tally.server_cpu_s = server_cpu1 - server_cpu0
    tally.client_cpu_s = time.process_time() - client_cpu0
    if mode != "driving":
        print(f"note: the twin's mode was {mode!r} when the load started")
    return tally, rtf


def report(tally: Tally, rtf: list[float], clients: int, hz: float, seconds: float) -> bool:
    lat_ms = np.array(tally.latencies_s) * 1e3
    p50, p95, p99 = (
        float(np.percentile(lat_ms, q)) if lat_ms.size else float("nan") for q in (50, 95, 99)
    )
    rtf_min = min(rtf) if rtf else float("nan")
    rtf_mean = statistics.fmean(rtf) if rtf else float("nan")
    served = int(lat_ms.size)
    wanted = int(clients * hz * seconds)
    rows: list[tuple[str, str, str, bool | None]] = [
        ("latency p50 [ms]", f"{p50:.1f}", "", None),
        ("latency p95 [ms]", f"{p95:.1f}", "", None),
        ("latency p99 [ms]", f"{p99:.1f}", f"<= {P99_TARGET_MS:g}", p99 <= P99_TARGET_MS),
        ("errors", f"{tally.errors}", "0", tally.errors == 0),
        ("requests served", f"{served} of {wanted}", "", None),
        ("throughput [req/s]", f"{served / max(tally.elapsed_s, 1e-9):.0f}", "", None),
        ("requests sent late", f"{tally.late}", "", None),
        ("real-time factor min", f"{rtf_min:.3f}", f">= {RTF_TARGET:g}", rtf_min >= RTF_TARGET),
        ("real-time factor mean", f"{rtf_mean:.3f}", f">= {RTF_TARGET:g}", rtf_mean >= RTF_TARGET),
    ]
    print(f"\nGET /api/state: {clients} clients x {hz:g} Hz for {seconds:g} s, time scale 1.0")
    print(f"{'':24}{'measured':>16}  {'target':>8}")
    ok = True
    for name, value, target, met in rows:
        mark = "" if met is None else ("  ok" if met else "  MISSED")
        ok = ok and met is not False
        print(f"{name:24}{value:>16}  {target:>8}{mark}")
    print(f"{'health samples':24}{len(rtf):>16}")
    wall = max(tally.elapsed_s, 1e-9)
    if tally.server_cpu_s is not None:
        print(f"{'server CPU [cores]':24}{tally.server_cpu_s / wall:>16.2f}")
    print(f"{'client CPU [cores]':24}{tally.client_cpu_s / wall:>16.2f}")
    print(f"{'load wall time [s]':24}{wall:>16.1f}")
    if tally.error_kinds:
        print("errors by kind: " + ", ".join(f"{k} {n}" for k, n in tally.error_kinds.items()))
    return ok


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.api_load", description=__doc__)
    parser.add_argument("--clients", type=int, default=100, help="concurrent clients (100)")
    parser.add_argument("--hz", type=float, default=10.0, help="requests per second each (10)")
    parser.add_argument("--seconds", type=float, default=30.0, help="duration of the load (30)")
    parser.add_argument("--scenario", default="path1", help="scenario to serve (path1)")
    args = parser.parse_args(argv)
    if not (1 <= args.clients <= 2000 and 0 < args.hz <= 100 and 0 < args.seconds <= 600):
        parser.error("need 1 <= clients <= 2000, 0 < hz <= 100, 0 < seconds <= 600")
    port = free_port()
    base = f"http://{HOST}:{port}"
    with tempfile.TemporaryDirectory(prefix="rovertwin-bench-") as folder:
        proc = start_server(args.scenario, port, Path(folder) / "runs.db")
        try:
            asyncio.run(wait_until_up(base, proc))
            tally, rtf = asyncio.run(load(base, proc.pid, args.clients, args.hz, args.seconds))
        finally:
            stop_server(proc)
    return 0 if report(tally, rtf, args.clients, args.hz, args.seconds) else 1


if __name__ == "__main__":
    sys.exit(main())

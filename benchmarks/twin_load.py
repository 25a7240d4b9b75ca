"""Load test of the real-time twin (docs/operate.md, `make bench-twin`).

    python benchmarks/twin_load.py [--clients 20] [--seconds 60] [--out FILE]

The twin of the paper winder runs in this process (pacer, OPC UA server, HMI); ``--clients``
OPC UA clients (SignAndEncrypt, a viewer's login) in a child process subscribe to four values
each at 10 Hz, and Debian's chromium shows the HMI (playwright with the system executable),
for ``--seconds`` once all are connected. It reports the pacer's counts and lateness
percentiles over that window, the notifications received, and whether every controller sample
was stepped (simulated time exact). Bounded: it stops by itself; loopback only.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))


async def _clients(url: str, cert: str, key: str, count: int, seconds: float) -> None:
    """Child process: ``count`` subscribed clients; prints 'connected', then the counts."""
    from twin_support import subscribed_viewer

    received = [0] * count
    started, ended = [0] * count, [0] * count
    # At most four handshakes at once: twenty RSA handshakes together on a loaded 2-core
    # machine can outlast the server's 30 s activation window.
    handshakes = asyncio.Semaphore(4)
    all_ready = asyncio.Event()
    connected = 0

    def one(i: int):
        def on_change() -> None:
            received[i] += 1

        def ready() -> None:
            nonlocal connected
            handshakes.release()
            connected += 1
            if connected == count:
                print("connected", flush=True)
                all_ready.set()

        async def done() -> None:
            await all_ready.wait()
            started[i] = received[i]
            await asyncio.sleep(seconds)
            ended[i] = received[i]

        return subscribed_viewer(url, cert, key, on_change, ready, done)

    async def gated(i: int) -> None:
        await handshakes.acquire()
        await one(i)

    await asyncio.gather(*(gated(i) for i in range(count)))
    print(
        json.dumps({"notifications": [e - s for e, s in zip(ended, started, strict=True)]}),
        flush=True,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--lead", type=float, default=0.05, help="twin.lead (s)")
    ap.add_argument("--out", type=Path)
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        asyncio.run(_clients(*args.child, args.clients, args.seconds))
        return

    import subprocess

    from twin_support import PASSWORDS, TwinThread, client_certificate, twin_config

    from contactroll import load_scenario

    tmp = Path(tempfile.mkdtemp(prefix="twin-bench-"))
    core = load_scenario("paper-winder").to_core_config()
    config = twin_config(tmp / "state", hmi=True)
    config.lead = args.lead
    twin = TwinThread(core, config)
    cert, key = client_certificate(tmp / "certs", "bench")
    twin.trust(cert)
    child = subprocess.Popen(
        [
            sys.executable,
            __file__,
            "--clients",
            str(args.clients),
            "--seconds",
            str(args.seconds),
            "--child",
            twin.url,
            str(cert),
            str(key),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    browser_updates = 0
    try:
        from playwright.sync_api import sync_playwright

        with sync_playwright() as p:
            browser = p.chromium.launch(
                executable_path=shutil.which("chromium"), args=["--no-sandbox"]
            )
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.goto(twin.running.hmi.url)
            page.fill("#username", "alice")
            page.fill("#password", PASSWORDS["alice"])
            page.click("#submit")
            page.wait_for_selector("#chart-delta canvas")
            line = child.stdout.readline()
            if line.strip() != "connected":
                raise SystemExit(f"the clients did not connect: {line!r}")
            twin.running.pacer.reset_stats()
            sent0, s0, started = twin.running.hmi.sent, twin.running.twin.sim.sample, time.time()
            shown = set()
            while time.time() - started < args.seconds:
                shown.add(page.inner_text("#v-t"))
                time.sleep(0.02)
            browser_updates = len(shown)
            window = time.time() - started
            stats = twin.running.pacer.stats()
            sent = twin.running.hmi.sent - sent0
            stepped = twin.running.twin.sim.sample - s0
            browser.close()
        counts = json.loads(child.stdout.readline())
    finally:
        child.wait(timeout=120)
        twin.stop()
    sim, final = twin.running.twin.sim, twin.running.pacer.stats()
    exact = abs(sim.t - (core["time"]["start"] + sim.sample * core["time"]["sample_time"])) < 1e-9
    report = {
        "clients": args.clients,
        "lead_s": args.lead,
        "seconds": round(window, 2),
        "pacer": stats,
        "controller_samples_stepped": stepped,
        "controller_samples_expected": round(window / core["time"]["sample_time"]),
        "all_samples_stepped": sim.sample == final["batches"] * final["samples_per_batch"],
        "sample_time_exact_in_simulated_time": exact,
        "opcua_notifications_per_client_per_s": [
            round(n / window, 1) for n in counts["notifications"]
        ],
        "hmi_messages_per_s": round(sent / window, 1),
        "browser_value_updates_per_s": round(browser_updates / window, 1),
    }
    text = json.dumps(report, indent=2)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()

"""Screenshots of the operator console and the 3D view for the README.

``python -m scripts.screenshots [--out docs/images] [--scenario path1] [--time-scale 6]``
(or ``make screenshots``)

Starts ``rovertwin serve`` on a free port, opens the console in Debian's Chromium, starts
the mission and takes ``console.png`` while the rover drives (the plots filling); a second
page shows the 3D view alone, its camera following the rover, and ``view3d.png`` is taken
while the arm is at the sample. Everything is real: the server, the browser and its software WebGL.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx

from bench.api_load import HOST, free_port, start_server, stop_server
from tests.browser_check import CHROMIUM_ARGS, browser_missing, chromium_path

REPO = Path(__file__).resolve().parents[1]


def wait(probe: Any, timeout_s: float, what: str) -> Any:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            value = probe()
        except httpx.TransportError:
            value = None
        if value:
            return value
        time.sleep(0.25)
    raise SystemExit(f"screenshots: {what} did not happen within {timeout_s:.0f} s")


def dismiss_notices(frame: Any) -> None:
    """Close viser's notices (a software-WebGL warning on machines without a GPU)."""
    buttons = frame.locator("[class*=Notification-closeButton]")
    for k in range(buttons.count()):
        buttons.nth(k).click()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m scripts.screenshots", description=__doc__)
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "images")
    parser.add_argument("--scenario", default="path1")
    parser.add_argument("--time-scale", type=float, default=3.0)
    args = parser.parse_args(argv)
    why = browser_missing()
    if why is not None:
        raise SystemExit(f"screenshots need a browser: {why}")
    from playwright.sync_api import sync_playwright

    args.out.mkdir(parents=True, exist_ok=True)
    port = free_port()
    base = f"http://{HOST}:{port}"
    with tempfile.TemporaryDirectory() as tmp:
        proc = start_server(args.scenario, port, Path(tmp) / "runs.db", args.time_scale)
        try:
            with httpx.Client(base_url=base, timeout=10.0) as http, sync_playwright() as pw:
                wait(lambda: http.get("/api/health").status_code == 200, 90.0, "the server")
                browser = pw.chromium.launch(
                    executable_path=chromium_path(), args=list(CHROMIUM_ARGS)
                )
                view = browser.new_page(viewport={"width": 1200, "height": 760})
                view.goto(base + "/viewer/", wait_until="domcontentloaded", timeout=120_000)
                wait(lambda: http.get("/api/viewer").json()["clients"] >= 1, 90.0, "the 3D view")
                view.get_by_label("Follow rover").check(timeout=60_000)
                dismiss_notices(view)
                page = browser.new_page(viewport={"width": 1500, "height": 950})
                page.goto(base + "/", wait_until="domcontentloaded", timeout=120_000)
                wait(lambda: http.get("/api/viewer").json()["clients"] >= 2, 90.0, "the console")
                time.sleep(3.0)
                dismiss_notices(page.frame_locator("#viewer"))
                page.locator("#btn-start").click()
                wait(lambda: http.get("/api/state").json()["sim_time_s"] > 40.0, 120.0, "driving")
                page.screenshot(path=str(args.out / "console.png"))
                page.close()
                at_sample = ("at_sample", "pick", "back_up")
                wait(
                    lambda: http.get("/api/state").json()["arm_mode"] in at_sample,
                    300.0,
                    "the arm at the sample",
                )
                view.screenshot(path=str(args.out / "view3d.png"))
                browser.close()
        finally:
            stop_server(proc)
    print(f"screenshots: {args.out / 'console.png'}, {args.out / 'view3d.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

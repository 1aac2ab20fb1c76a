"""Drive a whole mission over the REST API and print its metrics.

Start a server first (``rovertwin serve``), then::

    python examples/drive_mission.py [--url http://127.0.0.1:8000]

The script loads the scenario ``path2`` (a fresh twin), sets the cruise speed to 0.3 m/s,
starts the mission, waits until it is ``done`` or ``failed`` and prints the metrics that
``rovertwin run`` would report. ``--keep-scenario`` drives whatever scenario is loaded.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from server.client import ClientError, RovertwinClient


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Drive a whole mission and print its metrics.")
    parser.add_argument("--url", default="http://127.0.0.1:8000", help="the server's address")
    parser.add_argument("--scenario", default="path2", help="scenario to load (default path2)")
    parser.add_argument("--keep-scenario", action="store_true", help="do not load one")
    parser.add_argument("--speed", type=float, default=0.3, help="cruise speed [m/s]")
    parser.add_argument("--timeout", type=float, default=1800.0, help="wall seconds to wait")
    args = parser.parse_args(argv)

    try:
        with RovertwinClient(args.url) as rover:
            # A scenario load builds a fresh twin: the rover settles at the path's start.
            if not args.keep_scenario:
                rover.load_scenario(args.scenario)
            rover.set_speed(args.speed)

            # Commands answer once the simulation applied them, with the state that shows it.
            started = rover.start()
            print(f"mission started: mode {started['state']['mode']}")

            # The mission drives the path, stops near the sample and runs the arm.
            final = rover.wait_for_mode({"done", "failed"}, timeout_s=args.timeout)
            print(f"mission ended: mode {final['mode']} at t = {final['sim_time_s']:.1f} s")

            metrics = rover.mission_metrics()
    except ClientError as err:
        print(f"drive_mission: {err}", file=sys.stderr)
        return 1
    print(json.dumps(metrics, indent=2, sort_keys=True))
    return 0 if final["mode"] == "done" else 2


if __name__ == "__main__":
    sys.exit(main())

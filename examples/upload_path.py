"""Upload a path file (CSV, TXT, JSON or MATLAB .mat) to the twin, then start the mission.

::

    python examples/upload_path.py my_path.csv [--url http://127.0.0.1:8000]
    python examples/upload_path.py my_path.mat --struct route

A CSV file holds ``x_m,y_m`` rows in world coordinates [m]; a .mat file holds a struct or
matrix variable (``--struct`` names it). The server validates the file (422 names the bad
waypoint or the file) and replaces the path; the rover drives it from where it stands.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from server.client import ApiError, ClientError, RovertwinClient


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Upload a path file, then start the mission.")
    parser.add_argument("file", type=Path, help="the path file (.csv, .txt, .json or .mat)")
    parser.add_argument("--struct", help="for a .mat file: the variable holding the path")
    parser.add_argument("--url", default="http://127.0.0.1:8000", help="the server's address")
    args = parser.parse_args(argv)

    try:
        with RovertwinClient(args.url) as rover:
            state = rover.upload_path(args.file, struct=args.struct)
            path = rover.get_path()
            print(
                f"path {state['path_version']}: {len(path['waypoints'])} waypoints, "
                f"{path['length_m']:.2f} m"
            )
            started = rover.start()
            print(f"mission started: mode {started['state']['mode']}")
    except ApiError as err:  # the server refused: err.field names the culprit
        print(
            f"upload_path: refused ({err.code}, field {err.field}): {err.message}", file=sys.stderr
        )
        return 1
    except ClientError as err:  # the server could not be reached
        print(f"upload_path: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

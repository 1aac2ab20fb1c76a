"""Headless speed: real-time factor of whole missions and the control loop's overhead.

Runs path 1 and path 2 through the full twin loop (sense → control → gate → record →
physics), then replays the same torques through the physics alone (``RoverSim.actuate`` +
``RoverSim.advance``, i.e. ``mj_step`` with the model's contact-set refresh) from the same
settled start. Prints each figure as a ratio measured in this one run.

    python -m bench.headless_speed
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from server.runner import run_headless
from server.scenario import load_scenario
from server.twin import Twin


def replay_physics(scenario_name: str, torques: np.ndarray) -> float:
    """Wall time [s] of stepping the physics alone with recorded torques (one row a period)."""
    twin = Twin(load_scenario(scenario_name))
    sim = twin.sim
    t0 = time.perf_counter()
    for row in torques:
        sim.actuate(row)
        sim.advance()
    return time.perf_counter() - t0


def measure(scenario_name: str, repeats: int) -> dict[str, float]:
    """Full-loop and physics-only figures of one headless mission (best of ``repeats``).

    The two are run alternately so that a busy moment on the machine hits both alike.
    """
    full, bare = [], []
    sim_s = 0.0
    for _ in range(repeats):
        twin = Twin(load_scenario(scenario_name))
        result = run_headless(twin)
        sim_s = result.sim_time_s
        full.append(result.wall_time_s)
        cols = twin.log.columns()
        names = [f"tau_drive_{w}" for w in ("LF", "LM", "LB", "RF", "RM", "RB")]
        names += [f"tau_steer_{c}" for c in ("LF", "RF", "LB", "RB")]
        bare.append(replay_physics(scenario_name, np.column_stack([cols[n] for n in names])))
    return {
        "sim_s": sim_s,
        "wall_s": min(full),
        "rtf": sim_s / min(full),
        "bare_wall_s": min(bare),
        "ratio": min(full) / min(bare),
    }


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", default=["path1", "path2"])
    parser.add_argument("--repeats", type=int, default=3, help="runs per figure (best kept)")
    args = parser.parse_args()
    print(
        f"{'scenario':<10}{'sim [s]':>9}{'wall [s]':>10}{'RTF':>8}{'physics-only [s]':>18}"
        f"{'loop / physics':>16}"
    )
    for name in args.scenarios:
        m = measure(name, args.repeats)
        print(
            f"{name:<10}{m['sim_s']:>9.1f}{m['wall_s']:>10.2f}{m['rtf']:>8.1f}"
            f"{m['bare_wall_s']:>18.2f}{m['ratio']:>16.3f}"
        )
    print("targets: RTF >= 20 (path 1); loop / physics <= 1.15")


if __name__ == "__main__":
    main()

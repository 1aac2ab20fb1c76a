"""Switching the grasp welds at run time (the seed's joint-mode switching).

A weld engaged at run time must hold the bodies where they are: its relative pose
(``eq_data[3:10]``: position of body 2 in body 1's frame, then the relative quaternion) is
written from the current poses before it is activated, or MuJoCo would pull the bodies to
their compile-time relative pose.
"""

from __future__ import annotations

import mujoco
import numpy as np


def relative_pose(d: mujoco.MjData, body1: int, body2: int) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and quaternion (w-x-y-z) of body 2 in body 1's frame: T_1_2 = T_w_1⁻¹ T_w_2."""
    rot1 = d.xmat[body1].reshape(3, 3)
    pos = rot1.T @ (d.xpos[body2] - d.xpos[body1])
    inv1 = np.zeros(4)
    mujoco.mju_negQuat(inv1, d.xquat[body1])
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, inv1, d.xquat[body2])
    return pos, quat


def engage_weld(m: mujoco.MjModel, d: mujoco.MjData, eq: int) -> None:
    """Activate weld ``eq`` holding its two bodies at their current relative pose."""
    body1, body2 = int(m.eq_obj1id[eq]), int(m.eq_obj2id[eq])
    pos, quat = relative_pose(d, body1, body2)
    m.eq_data[eq, 0:3] = 0.0
    m.eq_data[eq, 3:6] = pos
    m.eq_data[eq, 6:10] = quat
    m.eq_data[eq, 10] = 1.0
    d.eq_active[eq] = 1


def release_weld(d: mujoco.MjData, eq: int) -> None:
    """Deactivate weld ``eq``."""
    d.eq_active[eq] = 0


def is_engaged(d: mujoco.MjData, eq: int) -> bool:
    """Whether weld ``eq`` is active now."""
    return bool(d.eq_active[eq])

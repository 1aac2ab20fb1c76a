"""Pure-pursuit path tracking on a polyline of waypoints."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

_TAU = 2.0 * math.pi
_MIN_SEGMENT_M = 1e-9
_WINDOW_BACK = 1
_WINDOW_AHEAD = 5


class PursuitOutput(NamedTuple):
    """Result of one pure-pursuit step.

    Fields:
        alpha: target direction angle α [rad]: from the rover heading to the line from the rover
            centre to the look-ahead point, > 0 = point to the left, in (−π, π].
        lookahead_x, lookahead_y: the look-ahead point in the world frame [m].
        cross_track_m: signed distance from the path [m], > 0 = rover left of the path.
        s_m: arc length of the closest point on the path [m].
        remaining_m: path length − s_m [m]; negative once past the end.
        segment: index of the segment holding the closest point.
    """

    alpha: float
    lookahead_x: float
    lookahead_y: float
    cross_track_m: float
    s_m: float
    remaining_m: float
    segment: int


def _validated_waypoints(waypoints: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return a read-only float copy of ``waypoints`` [m], shape (N, 2), or raise ValueError."""
    pts = np.array(waypoints, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"waypoints must have shape (N, 2), got {pts.shape}")
    if pts.shape[0] < 2:
        raise ValueError(f"waypoints need at least 2 points, got {pts.shape[0]}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("waypoints must be finite (found NaN or inf)")
    lengths = np.hypot(*np.diff(pts, axis=0).T)
    short = np.flatnonzero(lengths < _MIN_SEGMENT_M)
    if short.size:
        raise ValueError(
            f"waypoints have zero-length segments at indices {short.tolist()} "
            "(consecutive duplicate points)"
        )
    pts.flags.writeable = False
    return pts


class PurePursuit:
    """Pure-pursuit tracker of a polyline path.

    The closest point is the projection of the rover onto the path. The first step (and the first
    after ``reset``) searches every segment; later steps search only segments previous−1 …
    previous+5, so a path that passes near itself does not make the tracker jump. The last segment
    is extended beyond the final waypoint (for the closest point, so ``remaining_m`` goes negative
    past the end, and for the look-ahead point, so steering stays smooth while the rover stops).

    The look-ahead point is the first point on the path ahead of the closest point whose distance
    from the rover is >= L_d. If the closest point itself is already farther than L_d (rover far
    off the path), the look-ahead point is the closest point.

    Args:
        waypoints: path vertices, shape (N, 2), x and y in the world frame [m].
        lookahead_m: look-ahead distance L_d [m], > 0.
    """

    __slots__ = ("_cum", "_length", "_lookahead", "_n_seg", "_prev", "_segments", "_waypoints")

    def __init__(self, waypoints: NDArray[np.float64], lookahead_m: float) -> None:
        lookahead = float(lookahead_m)
        if not (math.isfinite(lookahead) and lookahead > 0.0):
            raise ValueError(f"lookahead_m must be finite and > 0, got {lookahead_m}")
        pts = _validated_waypoints(waypoints)
        segments: list[tuple[float, float, float, float, float]] = []
        cum: list[float] = []
        s = 0.0
        for (x0, y0), (x1, y1) in zip(pts[:-1].tolist(), pts[1:].tolist(), strict=True):
            length = math.hypot(x1 - x0, y1 - y0)
            segments.append((x0, y0, (x1 - x0) / length, (y1 - y0) / length, length))
            cum.append(s)
            s += length
        self._waypoints = pts
        self._lookahead = lookahead
        self._segments = tuple(segments)
        self._cum = tuple(cum)
        self._length = s
        self._n_seg = len(segments)
        self._prev = -1

    @property
    def waypoints(self) -> NDArray[np.float64]:
        """The path vertices, shape (N, 2) [m] (read-only array)."""
        return self._waypoints

    @property
    def length_m(self) -> float:
        """Total path length [m]."""
        return self._length

    @property
    def lookahead_m(self) -> float:
        """Look-ahead distance L_d [m]."""
        return self._lookahead

    def reset(self) -> None:
        """Forget the previous segment: the next step searches the whole path."""
        self._prev = -1

    def step(self, x: float, y: float, yaw: float) -> PursuitOutput:
        """One tracking step for the rover at (x, y) [m] with heading ``yaw`` [rad].

        Closest point on segment k: t = clamp((p − a_k)·u_k, 0, ℓ_k) (no upper clamp on the last
        segment), s = s_k + t. Look-ahead point: on segment j, the larger root of
        |a_j + u_j·t − p| = L_d. α = atan2(y_la − y, x_la − x) − yaw, wrapped to (−π, π] [rad].
        """
        segments = self._segments
        n_seg = self._n_seg
        last = n_seg - 1
        prev = self._prev
        if prev < 0:
            lo = 0
            hi = n_seg
        else:
            lo = prev - _WINDOW_BACK if prev > _WINDOW_BACK else 0
            hi = prev + _WINDOW_AHEAD + 1
            if hi > n_seg:
                hi = n_seg

        best_d2 = math.inf
        best_k = lo
        best_t = 0.0
        best_cross = 0.0
        for k in range(lo, hi):
            sx, sy, ux, uy, length = segments[k]
            rx = x - sx
            ry = y - sy
            t = rx * ux + ry * uy
            if t < 0.0:
                t = 0.0
            elif t > length and k != last:
                t = length
            ex = rx - t * ux
            ey = ry - t * uy
            d2 = ex * ex + ey * ey
            if d2 < best_d2:
                best_d2 = d2
                best_k = k
                best_t = t
                best_cross = ux * ry - uy * rx
        self._prev = best_k

        # Look-ahead: walk forward from the closest point to the circle of radius L_d.
        lookahead2 = self._lookahead * self._lookahead
        sx, sy, ux, uy, length = segments[best_k]
        if best_d2 >= lookahead2:
            lx = sx + best_t * ux
            ly = sy + best_t * uy
        else:
            j = best_k
            while True:
                wx = sx - x
                wy = sy - y
                b = wx * ux + wy * uy
                # The closest point (j = k) or the segment start (j > k) lies inside the circle,
                # so the discriminant is positive; the guard only absorbs rounding.
                disc = b * b - (wx * wx + wy * wy - lookahead2)
                t_hit = (math.sqrt(disc) if disc > 0.0 else 0.0) - b
                if t_hit <= length or j == last:
                    lx = sx + t_hit * ux
                    ly = sy + t_hit * uy
                    break
                j += 1
                sx, sy, ux, uy, length = segments[j]

        alpha = math.remainder(math.atan2(ly - y, lx - x) - yaw, _TAU)
        if alpha <= -math.pi:
            alpha += _TAU
        s_m = self._cum[best_k] + best_t
        return PursuitOutput(
            alpha,
            lx,
            ly,
            math.copysign(math.sqrt(best_d2), best_cross),
            s_m,
            self._length - s_m,
            best_k,
        )

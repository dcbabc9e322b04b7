"""Rigid motions: rotation exponential/logarithm and the desired object trajectory.

The object's motion is piecewise a constant *hybrid* twist ``(v, omega)`` in palm axes: ``v`` the
velocity of the object's centre of mass, ``omega`` its angular velocity, both constant on each
segment, so that ``p(t) = p_k + v (t - t_k)`` and ``R(t) = exp((t - t_k) [omega]x) R_k``.
A twist plus a duration is one segment; waypoints give one segment between each pair.
"""

from __future__ import annotations

import numpy as np



_IDENTITY = np.eye(3)


def rotation_exp(vectors) -> np.ndarray:
    """Rodrigues' formula for (..., 3) rotation vectors (rad): (..., 3, 3) rotation matrices.

    ``R = I + a [w]x + b (w w^T - theta^2 I)`` with ``a = sin(theta) / theta`` and
    ``b = (1 - cos(theta)) / theta^2`` (Taylor series below theta = 1e-2: the servo loop's steps).
    """
    vectors = np.asarray(vectors, dtype=float)
    theta2 = (vectors * vectors).sum(axis=-1)
    if (theta2 < 1e-4).all():  # series to theta^4: error below theta^6 / 5040 < 2e-16
        a = 1.0 - theta2 * (1.0 / 6.0 - theta2 / 120.0)
        b = 0.5 - theta2 * (1.0 / 24.0 - theta2 / 720.0)
    else:
        theta = np.sqrt(theta2)
        small = theta < 1e-4
        safe = np.where(small, 1.0, theta)
        a = np.where(small, 1.0 - theta2 / 6.0, np.sin(safe) / safe)
        b = np.where(small, 0.5 - theta2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    b = b[..., None, None]
    out = (b * vectors[..., :, None]) * vectors[..., None, :]
    out += (1.0 - b * theta2[..., None, None]) * _IDENTITY
    aw = a[..., None] * vectors
    out[..., 0, 1] -= aw[..., 2]
    out[..., 0, 2] += aw[..., 1]
    out[..., 1, 0] += aw[..., 2]
    out[..., 1, 2] -= aw[..., 0]
    out[..., 2, 0] -= aw[..., 1]
    out[..., 2, 1] += aw[..., 0]
    return out


def rotation_log(matrices) -> np.ndarray:
    """Rotation vectors (..., 3) of (..., 3, 3) rotation matrices (angle in [0, pi])."""
    from scipy.spatial.transform import Rotation  # local: reporting only

    matrices = np.asarray(matrices, dtype=float)
    flat = matrices.reshape(-1, 3, 3)
    return Rotation.from_matrix(flat).as_rotvec().reshape(matrices.shape[:-2] + (3,))


class ObjectMotion:
    """The desired object trajectory ``g_po^d(t)``: piecewise-constant hybrid twists.

    Parameters
    ----------
    times : (m + 1,) float
        Segment boundaries (s), strictly increasing, starting at 0.
    position : (3,) float
        Centre of mass at t = 0, palm frame (length).
    rotation : (3, 3) float
        Orientation at t = 0.
    velocities, angular : (m, 3) float
        Each segment's centre velocity (length / s) and angular velocity (rad / s), palm axes.
    """

    def __init__(self, times, position, rotation, velocities, angular):
        self.times = np.asarray(times, dtype=float)
        self.velocities = np.asarray(velocities, dtype=float).reshape(-1, 3)
        self.angular = np.asarray(angular, dtype=float).reshape(-1, 3)
        steps = np.diff(self.times)
        positions = [np.asarray(position, dtype=float)]
        rotations = [np.asarray(rotation, dtype=float)]
        for dt, v, w in zip(steps, self.velocities, self.angular):
            positions.append(positions[-1] + v * dt)
            rotations.append(rotation_exp(w * dt) @ rotations[-1])
        self.positions = np.array(positions)
        self.rotations = np.array(rotations)
        self.turning = np.any(self.angular != 0.0, axis=1)

    @classmethod
    def from_twist(cls, twist, duration, position=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0)):
        """One segment: constant twist ``(v, omega)`` for ``duration`` seconds."""
        twist = np.asarray(twist, dtype=float)
        return cls([0.0, float(duration)], position, rotation_exp(rotation), twist[:3], twist[3:])

    @classmethod
    def from_waypoints(cls, times, positions, rotations):
        """Straight segments between poses: positions (m + 1, 3), rotation vectors (m + 1, 3)."""
        times = np.asarray(times, dtype=float)
        positions = np.asarray(positions, dtype=float)
        matrices = rotation_exp(rotations)
        steps = np.diff(times)[:, None]
        velocities = np.diff(positions, axis=0) / steps
        relative = matrices[1:] @ np.transpose(matrices[:-1], (0, 2, 1))
        angular = rotation_log(relative) / steps
        return cls(times, positions[0], matrices[0], velocities, angular)

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def segment(self, t: float) -> int:
        """Index of the segment holding time t (the last one from its start on)."""
        return int(min(max(np.searchsorted(self.times, t, side="right") - 1, 0), len(self.velocities) - 1))

    def pose(self, t: float, segment: int | None = None):
        """``(R (3, 3), p (3,))`` at time t."""
        k = self.segment(t) if segment is None else segment
        dt = t - self.times[k]
        position = self.positions[k] + self.velocities[k] * dt
        if not self.turning[k]:
            return self.rotations[k], position
        return rotation_exp(self.angular[k] * dt) @ self.rotations[k], position

    def twist(self, segment: int):
        """``(v (3,), omega (3,))`` on a segment."""
        return self.velocities[segment], self.angular[segment]

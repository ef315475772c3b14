"""Shared by the scene's browser tests: where a world point appears on viser's camera."""

from __future__ import annotations

import numpy as np

__all__ = ["project"]


def project(camera, point) -> tuple[float, float]:
    """Pixel of a world point for viser's camera (P_world = R p_camera + t; camera x right,
    y down, z forward; square pixels from the vertical fov)."""
    w, x, y, z = camera.wxyz
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    pc = r.T @ (np.asarray(point, dtype=float) - np.asarray(camera.position, dtype=float))
    f = 0.5 * camera.image_height / np.tan(0.5 * camera.fov)
    return (0.5 * camera.image_width + f * pc[0] / pc[2], 0.5 * camera.image_height + f * pc[1] / pc[2])

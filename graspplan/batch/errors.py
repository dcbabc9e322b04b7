"""The batch layer's own error."""

from __future__ import annotations

from ..errors import GraspplanError


class BatchError(GraspplanError):
    """A batch cannot start: no job file matched, or the output folder is not usable (exit code 2)."""

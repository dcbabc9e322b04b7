"""Quality functions and metrics, chosen by name from an explicit registry."""

from .base import Evaluation, QualityFunction, Sense, get, names, register

__all__ = ["Evaluation", "QualityFunction", "Sense", "get", "names", "register"]

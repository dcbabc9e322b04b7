"""Pictures: line charts along the gradient flows, 3-D views of the contacts' paths, GLB scenes.

matplotlib and trimesh are imported inside the drawing functions only, never when this package
is imported.
"""

from .figures import write_figures
from .traces import FlowTraces, check_result, traces_from_document, traces_from_run

__all__ = ["FlowTraces", "check_result", "traces_from_document", "traces_from_run", "write_figures"]

"""fmireach: sound reachability of FMU plants driven by ONNX neural-network controllers."""

from fmireach.errors import FmireachError
from fmireach.version import __version__

__all__ = ["FmireachError", "__version__", "load_problem", "reach"]


def __getattr__(name):
    """Return the API functions lazily, so that ``import fmireach`` stays light."""
    import importlib

    if name == "load_problem":
        return importlib.import_module("fmireach.reach.problem").load_problem
    if name == "reach":
        # the subpackage is callable: fmireach.reach(problem, options) -> Solution
        return importlib.import_module("fmireach.reach")
    raise AttributeError(f"module 'fmireach' has no attribute {name!r}")

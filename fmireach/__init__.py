"""fmireach: sound reachability of FMU plants driven by ONNX neural-network controllers."""

from importlib.metadata import PackageNotFoundError, version as _version

from fmireach.errors import FmireachError

try:
    __version__ = _version("fmireach")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["FmireachError", "__version__", "load_problem", "reach"]


def __getattr__(name):
    """Return the API functions lazily, so that ``import fmireach`` stays light."""
    import importlib

    if name == "load_problem":
        return importlib.import_module("fmireach.reach.solution").load_problem
    if name == "reach":
        # the subpackage is callable: fmireach.reach(problem, options) -> Solution
        return importlib.import_module("fmireach.reach")
    raise AttributeError(f"module 'fmireach' has no attribute {name!r}")

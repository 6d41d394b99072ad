"""fmireach: sound reachability of FMU plants driven by ONNX neural-network controllers."""

from fmireach.errors import FmireachError

#: The package version; pyproject.toml reads it from here (importlib.metadata would cost a run ~20 ms).
__version__ = "0.1.0"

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

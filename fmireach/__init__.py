"""fmireach: sound reachability of FMU plants driven by ONNX neural-network controllers."""

from importlib.metadata import PackageNotFoundError, version as _version

from fmireach.errors import FmireachError

try:
    __version__ = _version("fmireach")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["FmireachError", "__version__"]

"""FMU plants: model description, safe archive access, equation extraction, the Modelica-subset exporter.

``read_model_description(path)`` returns a ``ModelInfo`` (plain frozen data);
``fmireach.fmu.archive`` is the only way the package opens an FMU archive.
"""

from fmireach.fmu.model_description import ModelInfo, Variable, read_model_description

__all__ = ["ModelInfo", "Variable", "read_model_description"]

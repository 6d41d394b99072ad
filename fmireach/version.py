"""The package version, in a module of its own so that every layer can name it without importing the API.

pyproject.toml reads it from here (importlib.metadata would cost a run ~20 ms).
"""

__version__ = "0.1.0"

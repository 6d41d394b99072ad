"""Exception hierarchy: every error fmireach raises on purpose is a ``FmireachError``.

Messages name the file, key, variable, node or operation at fault and say what
would fix it; the CLI prints them as one line and maps them to exit codes.
"""


class FmireachError(Exception):
    """Base class of every error fmireach raises on purpose."""

    exit_code = 4


class InputError(FmireachError):
    """A problem file, FMU, ONNX file or expression that cannot be handled (exit 2)."""

    exit_code = 2


class ProblemFileError(InputError):
    """A problem file key that is missing, mistyped or out of range."""


class ExpressionError(InputError):
    """An expression that does not parse or uses something outside the language."""


class FMUError(InputError):
    """An FMU that cannot be read, extracted or cross-checked."""


class HybridModelError(FMUError):
    """A model with events (event indicators, discrete-time variables) that continuous extraction refuses."""


class ONNXError(InputError):
    """An ONNX file that cannot be loaded, or an unsupported operator or shape."""


class DomainError(FmireachError, ArithmeticError):
    """A set-valued operation whose argument leaves the function's domain.

    Raised, for instance, by ``log`` of a Taylor model whose range reaches 0;
    callers above the arithmetic layer turn it into an "unknown" with this reason.
    """


class ValidationError(FmireachError):
    """A step that could not be proved (e.g. no Picard contraction); becomes "unknown"."""


class SoundnessAlarm(FmireachError):
    """A simulated trajectory left a computed reach set: a bug, never a verdict."""

    exit_code = 4

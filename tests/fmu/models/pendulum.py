"""The hand-written Reference-layout pendulum: its FMU variants and its equations in closed form."""

from __future__ import annotations

from pathlib import Path

import mpmath

from models.fmubuild import build_fmu

HEADERS = ("config.h", "model.h")
FMI2_SOURCES = ["model.c", "equations.c", "fmi2Functions.c"]
FMI3_SOURCES = ["model.c", "equations.c", "fmi3Functions.c", "fmi3Unsupported.c"]


def pendulum(dest: Path, fmi: int = 2, *, binary: bool = True, equations: str = "equations.c",
             replace: dict[str, str] | None = None, identifier: str = "Pendulum",
             defines: tuple[str, ...] = ()) -> Path:
    """Return the path of a pendulum FMU (FMI ``fmi``) whose equations are in ``equations``."""
    sources = [equations if s == "equations.c" else s for s in (FMI2_SOURCES if fmi == 2 else FMI3_SOURCES)]
    replace = dict(replace or {})
    description = "modelDescription2.xml" if fmi == 2 else "modelDescription3.xml"
    if equations != "equations.c":
        replace['<File name="equations.c"/>'] = f'<File name="{equations}"/>'
    build = None
    if fmi == 3:
        build = "buildDescription.xml"
    return build_fmu("reference", description, sources, dest, identifier=identifier, headers=HEADERS,
                     binary=binary, build_description=build, replace=replace,
                     build_replace={'<SourceFile name="equations.c"/>': f'<SourceFile name="{equations}"/>'},
                     defines=defines)


def closed_form(env: dict) -> dict:
    """Return der(theta), der(omega) of the pendulum at ``env`` with 50-digit arithmetic."""
    g, L, m, d = (mpmath.mpf(env[k]) for k in ("g", "L", "m", "d"))
    theta, omega, u = (mpmath.mpf(env[k]) for k in ("theta", "omega", "u"))
    return {"theta": omega, "omega": -(g / L) * mpmath.sin(theta) - d * omega + u / (m * L * L)}

"""Builders of the OpenModelica-style test FMUs (FMI 2.0 or 3.0, with or without binary)."""

from __future__ import annotations

from models.fmubuild import build_fmu

MODEL_SOURCES = ["TwoMass.c", "TwoMass_03lsy.c", "TwoMass_06inz.c", "TwoMass_FMU.c", "omc_runtime.c"]
HEADERS = ("simulation_data.h", "TwoMass_model.h", "model_api.h", "omc_glue.h")


def two_mass(dest, fmi=2, main="TwoMass.c", binary=True):
    """Return the path of the OpenModelica-style TwoMass FMU whose main file is ``main``."""
    wrapper = ["fmi2Wrapper.c", "fmi2Unsupported.c"] if fmi == 2 else ["fmi3Wrapper.c", "fmi3Unsupported.c"]
    sources = [main if s == "TwoMass.c" else s for s in MODEL_SOURCES] + wrapper
    return build_fmu("openmodelica", f"modelDescription{fmi}.xml", sources, dest, identifier="TwoMass",
                     headers=HEADERS, binary=binary, replace={'<File name="TwoMass.c"/>': f'<File name="{main}"/>'},
                     build_description="buildDescription.xml" if fmi == 3 else None,
                     build_replace={'<SourceFile name="TwoMass.c"/>': f'<SourceFile name="{main}"/>'})



def slider(dest, binary=True, replace=None, generated=None):
    """Return the path of the OpenModelica-style Slider FMU (FMI 2.0): relations of states and inputs, with events."""
    return build_fmu("openmodelica", "modelDescriptionSlider.xml",
                     ["Slider.c", "Slider_FMU.c", "omc_runtime.c", "fmi2Wrapper.c", "fmi2Unsupported.c"], dest,
                     identifier="Slider", headers=("simulation_data.h", "Slider_model.h", "model_api.h", "omc_glue.h"),
                     binary=binary, defines=("MODEL_EVENTS",), replace=replace, generated=generated)


def heater(dest, binary=True, generated=None):
    """Return the path of the OpenModelica-style Heater FMU (FMI 2.0): two CombiTable1Ds with literal data."""
    return build_fmu("openmodelica", "modelDescriptionHeater.xml",
                     ["Heater.c", "Heater_functions.c", "Heater_FMU.c", "omc_runtime.c", "fmi2Wrapper.c",
                      "fmi2Unsupported.c"], dest, identifier="Heater",
                     headers=("simulation_data.h", "Heater_model.h", "Heater_literals.h", "model_api.h", "omc_glue.h"),
                     binary=binary, generated=generated)

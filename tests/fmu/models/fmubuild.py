"""Builds the test FMUs from the hand-written sources beside this file (used by test fixtures)."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy

MODELS = Path(__file__).parent
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"


def compile_binary(folder: Path, sources: list[str], out: Path, defines: tuple[str, ...] = ()) -> Path:
    """Return ``out`` after compiling ``sources`` of ``folder`` into a shared library."""
    command = ["gcc", "-shared", "-fPIC", "-O1", "-std=c99", "-I", str(folder), "-I", str(FMI_HEADERS)]
    command += [f"-D{d}" for d in defines] + [str(folder / s) for s in sources] + ["-o", str(out), "-lm"]
    subprocess.run(command, check=True, capture_output=True, text=True)
    return out


def build_fmu(layout: str, description: str, sources: list[str], dest: Path, *, identifier: str,
              headers: tuple[str, ...] = (), binary: bool = True, build_description: str | None = None,
              resources: dict[str, str] | None = None, replace: dict[str, str] | None = None,
              build_replace: dict[str, str] | None = None, defines: tuple[str, ...] = (),
              generated: dict[str, str] | None = None) -> Path:
    """Return the path of an FMU zipped from ``models/<layout>``: description, sources, binary.

    ``sources`` are compiled, ``headers`` (and files other sources include) only shipped;
    ``generated`` are files written for this FMU (name -> text) before both; ``replace`` and
    ``build_replace`` rewrite text in the model and build descriptions (to derive variants of one model).
    """
    folder = MODELS / layout
    dest.mkdir(parents=True, exist_ok=True)
    work = dest / f"{identifier}-build"
    if work.exists():
        shutil.rmtree(work)
    shutil.copytree(folder, work)
    for shared in (MODELS / "common").iterdir():
        shutil.copy(shared, work / shared.name)
    for name, content in (generated or {}).items():
        (work / name).write_text(content)
    text = (folder / description).read_text()
    for old, new in (replace or {}).items():
        text = text.replace(old, new)
    fmu = dest / f"{identifier}.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", text)
        for name in list(sources) + list(headers):
            z.write(work / name, f"sources/{name}")
        if build_description is not None:
            build = (work / build_description).read_text()
            for old, new in (build_replace or {}).items():
                build = build.replace(old, new)
            z.writestr("sources/buildDescription.xml", build)
        for name, content in (resources or {}).items():
            z.writestr(f"resources/{name}", content)
        if binary:
            library = compile_binary(work, [s for s in sources if s.endswith(".c")], work / f"{identifier}.so",
                                     defines)
            folder_name = "x86_64-linux" if 'fmiVersion="3' in text else "linux64"
            z.write(library, f"binaries/{folder_name}/{identifier}.so")
    return fmu

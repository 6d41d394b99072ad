"""A binary for this platform compiled from an FMU's sources, for FMUs that ship none.

Many source FMUs (OpenModelica's among them) ship a win64 binary only. Their
listed sources (``<SourceFiles>`` of the model description, else every
top-level ``.c`` file no other one includes) are then compiled here, one
``gcc -c`` per translation unit, as many at once as there are CPUs, and linked
into ``binaries/<platform>/<modelIdentifier>.so``, one copy per model
identifier. The compiler sees the build description's defines and include
folders, every folder of ``sources/`` and fmpy's FMI headers, and runs through
:mod:`fmireach.fmu.sandbox`: include directives checked before, the files it
read checked after, resource limits and a clean environment throughout. The
library is then loaded once in a confined child process, so one that does not
load (a symbol from a library the FMU does not ship) is refused with the
loader's message before anything uses it.

Only the listed sources are compiled, as fmpy's CMake build and the FMI
standard do; a solver source shipped beside them but not listed is not
guessed in. ``provide_binary`` serves the library from the cache of
:mod:`fmireach.fmu.cache` when the FMU's bytes are unchanged.
"""

from __future__ import annotations

import re
import sys
import tempfile
from pathlib import Path

from fmireach.errors import FMUError
from fmireach.fmu import sandbox

#: This platform's binaries folder, by FMI major version.
PLATFORM = {
    "linux": {"2": "linux64", "3": "x86_64-linux"}, "darwin": {"2": "darwin64", "3": "x86_64-darwin"},
    "win32": {"2": "win64", "3": "x86_64-windows"},
}.get(sys.platform, {"2": "linux64", "3": "x86_64-linux"})
SUFFIX = {"linux": ".so", "darwin": ".dylib", "win32": ".dll"}.get(sys.platform, ".so")
#: Code generation: position independent, no fused multiply-add (the arithmetic the C text says), warnings off;
#: the FMI functions unprefixed, as a shared library exports them (the FMI headers' override macros, the
#: Reference FMUs' switch).
CFLAGS = ("-c", "-fPIC", "-O1", "-ffp-contract=off", "-w", "-DFMI2_OVERRIDE_FUNCTION_PREFIX",
          "-DFMI3_OVERRIDE_FUNCTION_PREFIX", "-DDISABLE_PREFIX")
#: What one compiler process may use.
LIMITS = sandbox.Limits(cpu_seconds=300, wall_seconds=600, memory_bytes=2 * 2**30, file_bytes=256 * 2**20)
#: Loads the library given as first argument and says why when it cannot or when it lacks the second, a function.
_LOAD = ("import ctypes, sys\ntry:\n    library = ctypes.CDLL(sys.argv[1])\n"
         "except OSError as exc:\n    sys.exit('error: ' + str(exc))\n"
         "if not hasattr(library, sys.argv[2]):\n    sys.exit('error: it exports no function ' + sys.argv[2])\n")
#: A function every binary of an FMI version exports.
_ENTRY = {"2": "fmi2Instantiate", "3": "fmi3GetVersion"}
_QUOTED_INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*"([^"]+)"', re.MULTILINE)


def platform(info) -> str:
    """Return the binaries folder of this platform for the FMU's FMI version."""
    return PLATFORM[info.fmi_version[0]]


def ships_binary(info) -> bool:
    """Return True when the FMU ships a binary for this platform."""
    return platform(info) in info.platforms


def provide_binary(path: str | Path, info, root: Path, cache_dir=None, enabled: bool | None = None) -> bool:
    """Return False when the unpacked FMU at ``root`` has a binary for this platform; else True after adding one.

    The added binary is compiled from ``root/sources`` (FMUError naming the
    cause when that fails) or taken from the cache (``cache_dir``, ``enabled``
    as in ``fmireach.fmu.cache.extract_cached``).
    """
    if ships_binary(info):
        return False
    from fmireach.fmu.cache import compiled_binary  # the cache module imports the extractor, which imports this

    def build() -> bytes:
        with tempfile.TemporaryDirectory(prefix="fmireach-build-") as tmp:
            return compile_binary(path, info, root, Path(tmp)).read_bytes()

    data = compiled_binary(path, build, variant=repr(CFLAGS), cache_dir=cache_dir, enabled=enabled)
    _install(data, info, root)
    return True


def _install(data: bytes, info, root: Path) -> None:
    folder = root / "binaries" / platform(info)
    folder.mkdir(parents=True, exist_ok=True)
    for identifier in dict.fromkeys(info.model_identifiers.values()):
        (folder / (identifier + SUFFIX)).write_bytes(data)


def translation_units(path: str | Path, info, sources: Path) -> list[Path]:
    """Return the C files of ``sources`` the FMU's build compiles; FMUError when a listed one is missing or outside."""
    if info.source_files:
        files = []
        for name in info.source_files:
            if not name.endswith(".c"):
                continue
            file = sources / name
            if not sandbox.inside(file.resolve(), [sources.resolve()]):
                raise FMUError(f"{path}: <SourceFiles> lists {name!r}, which is not in the FMU's sources/ folder")
            if not file.is_file():
                raise FMUError(f"{path}: source file {name} is listed in the model description but not in sources/")
            files.append(file)
        if files:
            return files
    candidates = sorted(f for f in sources.glob("*.c") if f.is_file()) if sources.is_dir() else []
    included = {name.rsplit("/", 1)[-1] for f in candidates
                for name in _QUOTED_INCLUDE.findall(f.read_text(errors="replace"))}
    return [f for f in candidates if f.name not in included]


def compile_binary(path: str | Path, info, root: Path, work: Path) -> Path:
    """Return the library compiled in ``work`` from the sources of the FMU unpacked at ``root``.

    ``path`` is the FMU file (named in messages), ``info`` its model
    description. FMUError (never a traceback) when an include is refused, the sources do
    not compile (the compiler's first error) or the library does not load (the
    loader's message, and which shipped file would have defined a missing symbol).
    """
    from fmireach.fmu.extract.preprocess import FMI_HEADERS, include_dirs  # pycparser: imported when needed

    where = platform(info)
    sources = root / "sources"
    units = translation_units(path, info, sources) if sources.is_dir() else []
    if not units:
        raise FMUError(f"{path}: no {where} binary and no C sources to compile one from; export the FMU with a "
                       f"{where} binary or with its source code")
    gcc = sandbox.which("gcc", f"{path}: no {where} binary; compiling one from its sources needs gcc")
    system = sandbox.system_include_dirs(gcc)
    command = [gcc, *CFLAGS, *(f"-D{k}" if v is None else f"-D{k}={v}" for k, v in info.defines.items())]
    for folder in include_dirs(sources, info.include_dirs):
        command += ["-I", str(folder)]
    command += ["-I", str(FMI_HEADERS)]
    trusted = [FMI_HEADERS, *system]
    try:
        sandbox.check_includes(units, sandbox.search_path(command, system), sources, trusted, display=root)
    except FMUError as exc:
        raise FMUError(f"{path}: {exc}") from None
    jobs = [command + ["-MD", "-MF", f"{i}.d", str(unit), "-o", f"{i}.o"] for i, unit in enumerate(units)]
    results = sandbox.run_all(jobs, f"{path}: gcc", cwd=work, limits=LIMITS)
    for i, (unit, done) in enumerate(zip(units, results)):
        shown = unit.relative_to(root).as_posix()
        deps = work / f"{i}.d"
        if deps.is_file():
            try:
                sandbox.check_dependencies(deps.read_text(errors="replace"), [sources, *trusted], shown, work)
            except FMUError as exc:
                raise FMUError(f"{path}: {exc}") from None
        if done.returncode != 0:
            first = done.first_error().replace(str(sources) + "/", "sources/")
            raise FMUError(f"{path}: no {where} binary, and its sources do not compile: {first}")
    identifier = info.model_identifiers.get("ModelExchange") or next(iter(info.model_identifiers.values()))
    target = work / (identifier + SUFFIX)
    link = [gcc, "-shared", "-o", str(target), *(f"{i}.o" for i in range(len(units))), "-lm"]
    try:
        sandbox.run(link, f"{path}: the linker", cwd=work, limits=LIMITS)
    except sandbox.ToolFailed as exc:
        raise FMUError(f"{path}: no {where} binary, and linking its compiled sources failed: "
                       f"{exc.first_error}") from None
    _check_loads(path, info, target, sources, units)
    return target


def _check_loads(path, info, library: Path, sources: Path, units: list[Path]) -> None:
    """Return nothing when ``library`` loads in a confined process; FMUError with the loader's message otherwise."""
    try:
        sandbox.run([sys.executable, "-I", "-S", "-c", _LOAD, str(library), _ENTRY[info.fmi_version[0]]],
                    f"{path}: loading the compiled binary", limits=sandbox.Limits(cpu_seconds=60, wall_seconds=120))
    except sandbox.ToolFailed as exc:
        message = exc.first_error.removeprefix("error: ").replace(f"{library}: ", "")
        missing = re.search(r"undefined symbol: (\w+)", message)
        hint = _where_defined(missing.group(1), sources, units) if missing else ""
        raise FMUError(f"{path}: no {platform(info)} binary, and the one compiled from its sources does not load: "
                       f"{message}{hint}; export the FMU with a {platform(info)} binary, or with every source its "
                       "binary needs listed in <SourceFiles>") from None


def _where_defined(symbol: str, sources: Path, units: list[Path]) -> str:
    """Return the part of a refusal saying which shipped, unlisted file defines ``symbol``, or that none does."""
    definition = re.compile(rf"^(?:/\*[^\n]*?\*/[ \t]*)?(?!extern\b)[A-Za-z_][\w \t*]*?\b{re.escape(symbol)}"
                            rf"[ \t]*\([^;\n]*$", re.M)
    listed = {u.resolve() for u in units}
    for file in sorted(sources.rglob("*.c")):
        if file.is_file() and file.resolve() not in listed and definition.search(file.read_text(errors="replace")):
            return (f" (sources/{file.relative_to(sources).as_posix()} defines it but is not listed in the model "
                    "description's <SourceFiles>)")
    # OpenModelica writes the libraries its build links into <model>_FMU.libs
    libraries = []
    for file in sorted(sources.parent.glob("binaries/*/*_FMU.libs")) + sorted(sources.glob("*_FMU.libs")):
        libraries += [w for w in file.read_text(errors="replace").split() if w.startswith("-l") and w not in libraries]
    linked = f"; its own build links {' '.join(libraries)}" if libraries else ""
    return f" (no source the FMU ships defines it: it comes from a library the FMU does not ship{linked})"

"""Translation units of an FMU's C sources: ``gcc -E -std=c99`` then pycparser.

pycparser parses C99 but not the GNU dialect of system headers, and recent
releases ship no substitute headers. Sources are therefore preprocessed with
``-nostdinc`` against the small declaration-only headers in ``include/``
(C99 names the interpreter knows: math, memory and string functions, limits),
with ``include/prelude.h`` forced first to define GNU annotations away. Line
markers are kept, so every AST node's ``coord`` names the original file:line.
"""

from __future__ import annotations

import re
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import fmpy
from pycparser import c_ast, c_parser

from fmireach.errors import FMUError
from fmireach.fmu import sandbox
from fmireach.fmu.extract import prune

INCLUDE_DIR = Path(__file__).with_name("include")
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
#: Seconds allowed to the preprocessor per translation unit.
GCC_TIMEOUT = 60
#: What the preprocessor may use per translation unit (its output is one file of at most file_bytes).
_LIMITS = sandbox.Limits(cpu_seconds=GCC_TIMEOUT, wall_seconds=GCC_TIMEOUT, memory_bytes=2**30,
                         file_bytes=64 * 2**20)


@dataclass
class TranslationUnit:
    """One parsed C file: its function definitions, globals, typedefs and tagged types by name."""

    path: str
    ast: c_ast.FileAST
    functions: dict[str, c_ast.FuncDef] = field(default_factory=dict)
    globals: list[c_ast.Decl] = field(default_factory=list)
    typedefs: dict[str, c_ast.Node] = field(default_factory=dict)
    structs: dict[str, c_ast.Node] = field(default_factory=dict)
    enumerators: dict[str, c_ast.Node] = field(default_factory=dict)
    prototypes: set[str] = field(default_factory=set)
    #: Functions whose bodies were left out of the parse as unreachable (``prune``): defined with a stub body.
    pruned: set[str] = field(default_factory=set)


def where(node: c_ast.Node | None) -> str:
    """Return ``file:line`` of an AST node, or ``?`` when pycparser recorded none."""
    coord = getattr(node, "coord", None)
    if coord is None or not coord.file:
        return "?"
    return f"{Path(coord.file).name}:{coord.line}"


def include_dirs(sources: Path, extra: tuple[str, ...] = ()) -> list[Path]:
    """Return ``sources``, its sub-folders and the build's include folders, in search order."""
    dirs = [sources] + sorted(p for p in sources.rglob("*") if p.is_dir())
    dirs += [sources / d for d in extra if (sources / d).is_dir()]
    return list(dict.fromkeys(dirs))


_SYSTEM_INCLUDE = re.compile(r'^\s*#\s*include\s*<([^>]+)>', re.MULTILINE)


def system_headers(sources: Path) -> set[str]:
    """Return the names the sources include as ``<name>`` that neither fmireach's headers nor ``sources`` provide.

    Only regular files inside ``sources`` are read (the include check refuses
    the rest before gcc runs). Sources ``#include`` other ``.c`` files (Dymola's
    ``dsmodel.c`` includes ``ModelicaIO.c``), so those are read too.
    """
    names: set[str] = set()
    for path in [*sources.rglob("*.h"), *sources.rglob("*.c")]:
        if path.is_symlink() or not path.is_file():
            continue
        for name in _SYSTEM_INCLUDE.findall(path.read_text(errors="replace")):
            if ".." in name or name.startswith("/"):
                continue
            if not (INCLUDE_DIR / name).exists() and not (sources / name).exists():
                names.add(name)
    return names


def _empty_headers(names: set[str], folder: Path) -> None:
    """Create an empty stand-in in ``folder`` for each of the system headers ``names``.

    Declarations a model really uses from such a header then fail to parse, naming file:line;
    headers only included (threads, platform APIs of the runtime) cost nothing.
    """
    for name in names:
        target = folder / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.touch()


def preprocess(source: Path, sources: Path, defines: dict[str, str | None], extra_includes: tuple[str, ...] = (),
               stand_ins: set[str] | None = None) -> str:
    """Return the preprocessed text of ``source``; FMUError with gcc's first error line on failure.

    ``stand_ins`` is ``system_headers(sources)`` when the caller has it already.
    """
    with tempfile.TemporaryDirectory(prefix="fmireach-headers-") as folder:
        _empty_headers(system_headers(sources) if stand_ins is None else stand_ins, Path(folder))
        return _run_gcc(source, sources, defines, extra_includes, Path(folder))


def _run_gcc(source: Path, sources: Path, defines: dict[str, str | None], extra_includes: tuple[str, ...],
             stand_ins: Path) -> str:
    gcc = shutil.which("gcc")
    if gcc is None:
        raise FMUError(f"{source.name}: gcc is needed to preprocess FMU sources but is not on PATH")
    command = [gcc, "-E", "-std=c99", "-nostdinc", "-undef", "-D__STDC__=1", "-D__STDC_VERSION__=199901L",
               "-D__linux__=1", "-D__x86_64__=1", "-D__LP64__=1", "-D__GNUC__=4", "-D__GNUC_MINOR__=2",
               "-isystem", str(INCLUDE_DIR), "-include", str(INCLUDE_DIR / "prelude.h")]
    for name, value in defines.items():
        command.append(f"-D{name}" if value is None else f"-D{name}={value}")
    for folder in include_dirs(sources, extra_includes):
        command += ["-I", str(folder)]
    command += ["-I", str(FMI_HEADERS), "-idirafter", str(stand_ins), str(source)]
    trusted = (INCLUDE_DIR, FMI_HEADERS, stand_ins)
    sandbox.check_includes([source], sandbox.search_path(command), sources, trusted)
    try:
        text = sandbox.run(command, f"{source.name}: the preprocessor", limits=_LIMITS)
    except sandbox.ToolFailed as exc:
        raise FMUError(f"{source.name}: cannot preprocess: {exc.first_error.replace(str(sources) + '/', '')}") from None
    sandbox.check_markers(text, [sources, *trusted], sources)
    return text


def _index(unit: TranslationUnit) -> None:
    """Fill the name tables of ``unit`` from its top-level declarations."""
    for ext in unit.ast.ext:
        if isinstance(ext, c_ast.FuncDef):
            unit.functions[ext.decl.name] = ext
            continue
        if isinstance(ext, c_ast.Typedef):
            unit.typedefs[ext.name] = ext.type
        elif isinstance(ext, c_ast.Decl):
            if ext.name is not None and "typedef" not in ext.storage:
                if isinstance(ext.type, c_ast.FuncDecl):
                    unit.prototypes.add(ext.name)
                else:
                    unit.globals.append(ext)
        _index_tags(unit, ext)


def _index_tags(unit: TranslationUnit, node: c_ast.Node) -> None:
    """Record the struct/union and enum definitions nested anywhere in a declaration."""
    for child in _walk(node):
        if isinstance(child, (c_ast.Struct, c_ast.Union)) and child.decls is not None and child.name:
            unit.structs[child.name] = child
        elif isinstance(child, c_ast.Enum) and child.values is not None:
            unit.enumerators.update((e.name, child) for e in child.values.enumerators)


def _walk(node: c_ast.Node):
    """Yield ``node`` and all its descendants."""
    yield node
    for _, child in node.children():
        yield from _walk(child)


def parse_file(source: Path, sources: Path, defines: dict[str, str | None], extra_includes: tuple[str, ...] = (),
               roots: set[str] | None = None) -> TranslationUnit:
    """Return the parsed translation unit of ``source``; FMUError naming file:line on a syntax error.

    With ``roots``, the bodies of functions not reachable from them are left out (see ``parse_files``).
    """
    return parse_files([source], sources, defines, extra_includes, roots)[0]


def _parse_text(text: str, source: Path, sources: Path) -> TranslationUnit:
    """Return the translation unit of the preprocessed ``text`` of ``source``."""
    try:
        ast = c_parser.CParser().parse(text, filename=str(source))
    except c_parser.ParseError as exc:
        message = str(exc).replace(str(sources) + "/", "")
        raise FMUError(f"unsupported C construct: {message} (pycparser cannot parse it)") from None
    unit = TranslationUnit(path=str(source), ast=ast)
    _index(unit)
    return unit


_LINE_MARKER = re.compile(r'^# \d+ "((?:[^"\\]|\\.)*)"', re.MULTILINE)
#: Typedef written between the units of a merged parse, to split its declarations back into units.
_BOUNDARY = "__fmireach_unit_boundary"


def _chunks(text: str) -> list[tuple[str, str]]:
    """Return ``text`` cut at its line markers: (the marker line, the text up to the next marker)."""
    starts = [m.start() for m in _LINE_MARKER.finditer(text)]
    if not starts or starts[0] != 0:
        starts.insert(0, 0)
    ends = starts[1:] + [len(text)]
    return [(text[s:e].split("\n", 1)[0], text[s:e]) for s, e in zip(starts, ends)]


def _merged(texts: list[str]) -> str:
    """Return the units' texts as one, each header chunk already given by an earlier unit left out.

    A chunk (the text between two line markers) is left out only when an earlier
    unit had the same marker and the same text: the same header expanded the
    same way, whose declarations the parse then sees once instead of once per
    unit. Each unit's own code is kept whole.
    """
    seen: set[tuple[str, str]] = set()
    out = []
    for i, text in enumerate(texts):
        mine = set()
        if i:
            out.append(f'\n# 1 "<fmireach>"\ntypedef int {_BOUNDARY}{i};\n')
        for marker, chunk in _chunks(text):
            key = (marker, chunk[len(marker):])
            if key in seen:
                continue
            mine.add(key)
            out.append(chunk)
        seen |= mine
    return "".join(out)


def parse_files(files: list[Path], sources: Path, defines: dict[str, str | None],
                extra_includes: tuple[str, ...] = (), roots: set[str] | None = None) -> list[TranslationUnit]:
    """Return the parsed translation units of ``files``, in order; FMUError naming file:line on a syntax error.

    Generated models come as many units that each include the same runtime
    headers (an OpenModelica model: some twenty files over 1,400 runtime
    declarations). They are parsed as one text in which repeated header
    chunks appear once, then split back into units at boundary markers; the
    units are the same as parsing each file alone, less the repeated header
    declarations in later units (which the ``Program`` shares across units anyway).
    When the merged text does not parse (a header expanded differently in two
    units, say), each file is parsed alone.

    With ``roots`` (the functions the layout's adapter calls), the bodies of
    functions that no kept text names are emptied in that text before it is
    parsed (``prune``), and listed in each unit's ``pruned``. When the pruned
    text does not parse, or a stub is not parsed as the body of the function
    it was written for, the full text is parsed as above.
    """
    stand_ins = system_headers(sources)
    texts = [preprocess(f, sources, defines, extra_includes, stand_ins) for f in files]
    text = _merged(texts) if len(files) > 1 else texts[0] if files else ""
    if roots is not None and files:
        [kept], _ = prune.prune([text], roots)
        try:
            units = _parse_together(kept, files, sources)
        except c_parser.ParseError:
            units = []
        if units and _stubs_in_place(units):
            return units
    if len(files) > 1:
        try:
            return _parse_together(text, files, sources)
        except c_parser.ParseError:
            pass
    return [_parse_text(t, f, sources) for t, f in zip(texts, files)]


def _stubs_in_place(units: list[TranslationUnit]) -> bool:
    """Return whether every stub is parsed as the body of the function it was written for; list those in ``pruned``.

    A stub written for one name but parsed as another function's body means
    the scan misread a declarator; the pruned parse is then not used.
    """
    for unit in units:
        for fn in (ext for ext in unit.ast.ext if isinstance(ext, c_ast.FuncDef)):
            written = prune.stubbed(fn.body)
            if written is not None and written != fn.decl.name:
                return False
            if written is not None:
                unit.pruned.add(written)
    return True


def _parse_together(text: str, files: list[Path], sources: Path) -> list[TranslationUnit]:
    """Return the units of ``files`` from their preprocessed, merged ``text``; ParseError when it does not parse."""
    ast = c_parser.CParser().parse(text, filename=str(files[0]))
    if len(files) == 1:
        unit = TranslationUnit(path=str(files[0]), ast=ast)
        _index(unit)
        return [unit]
    parts: list[list[c_ast.Node]] = [[]]
    for ext in ast.ext:
        if isinstance(ext, c_ast.Typedef) and ext.name.startswith(_BOUNDARY):
            parts.append([])
        else:
            parts[-1].append(ext)
    units = []
    for f, ext in zip(files, parts):
        unit = TranslationUnit(path=str(f), ast=c_ast.FileAST(ext))
        _index(unit)
        units.append(unit)
    return units

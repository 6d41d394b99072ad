"""Safe access to FMU archives: bounded reads, no zip slip, no XML entities.

An FMU is a zip file from an untrusted source. Everything in fmireach that
opens one goes through this module, which refuses, with an ``FMUError`` naming
the file and the cause:

- a file that is not a zip archive, or is truncated or corrupted (bad central
  directory, CRC mismatch);
- a member whose name is absolute, contains ``..``, a backslash or a drive
  letter (zip slip), or is a symbolic link; duplicated member names;
- more than ``MAX_MEMBERS`` members, a member larger than ``MAX_MEMBER_BYTES``
  or a total larger than ``MAX_TOTAL_BYTES`` uncompressed (zip bombs);
- an XML file larger than ``MAX_XML_BYTES``, not well-formed, or carrying a
  DOCTYPE (and therefore entities or external references): FMI schemas never
  need one, and refusing it before any other XML reader sees the file closes
  entity expansion and external-entity attacks.
"""

from __future__ import annotations

import shutil
import stat
import zipfile
import zlib
from pathlib import Path, PurePosixPath

from lxml import etree

from fmireach.errors import FMUError

#: Largest number of members accepted in one FMU.
MAX_MEMBERS = 10_000
#: Largest uncompressed size of one member (bytes).
MAX_MEMBER_BYTES = 256 * 2**20
#: Largest uncompressed size of all members together (bytes).
MAX_TOTAL_BYTES = 1024 * 2**20
#: Largest XML file (modelDescription.xml, buildDescription.xml) read (bytes).
MAX_XML_BYTES = 32 * 2**20

MODEL_DESCRIPTION = "modelDescription.xml"
BUILD_DESCRIPTION = "sources/buildDescription.xml"

_COPY_CHUNK = 2**20
# What decompressing a damaged member raises besides zipfile's own errors: zlib's (a corrupted
# deflate stream is not a BadZipFile), NotImplementedError for a compression method flipped to an unknown one.
_CORRUPT = (zipfile.BadZipFile, zlib.error, NotImplementedError, EOFError, ValueError)


def _member_problem(info: zipfile.ZipInfo) -> str | None:
    """Return why a member may not be extracted, or None when it is safe."""
    name = info.filename
    if "\\" in name:
        return f"member {name!r} contains a backslash"
    path = PurePosixPath(name)
    if path.is_absolute() or (path.parts and ":" in path.parts[0]):
        return f"member {name!r} has an absolute path"
    if ".." in path.parts:
        return f"member {name!r} leaves the archive folder ('..')"
    if stat.S_ISLNK(info.external_attr >> 16):
        return f"member {name!r} is a symbolic link"
    if info.file_size > MAX_MEMBER_BYTES:
        return f"member {name!r} is {info.file_size} bytes uncompressed (limit {MAX_MEMBER_BYTES})"
    return None


def open_fmu(path: str | Path) -> zipfile.ZipFile:
    """Return the FMU opened as a zip file after checking every member's name and size.

    The caller closes it (use it as a context manager).
    """
    path = Path(path)
    if not path.is_file():
        raise FMUError(f"{path}: no such FMU file")
    try:
        archive = zipfile.ZipFile(path)
    except zipfile.BadZipFile as exc:
        raise FMUError(f"{path}: not a valid FMU zip archive (truncated or corrupted: {exc})") from exc
    except OSError as exc:
        raise FMUError(f"{path}: cannot be read ({exc})") from exc
    try:
        _check_members(path, archive.infolist())
    except FMUError:
        archive.close()
        raise
    return archive


def _check_members(path: Path, infos: list[zipfile.ZipInfo]) -> None:
    """Raise FMUError when the member list is unsafe or too large."""
    if len(infos) > MAX_MEMBERS:
        raise FMUError(f"{path}: {len(infos)} members (limit {MAX_MEMBERS})")
    seen: set[str] = set()
    total = 0
    for info in infos:
        problem = _member_problem(info)
        if problem is not None:
            raise FMUError(f"{path}: {problem}; refusing the archive")
        if info.filename in seen:
            raise FMUError(f"{path}: member {info.filename!r} appears twice; refusing the archive")
        seen.add(info.filename)
        total += info.file_size
    if total > MAX_TOTAL_BYTES:
        raise FMUError(f"{path}: {total} bytes uncompressed (limit {MAX_TOTAL_BYTES})")


def read_member(path: str | Path, name: str, limit: int = MAX_MEMBER_BYTES) -> bytes | None:
    """Return the bytes of member ``name`` of the FMU, or None when it has no such member."""
    path = Path(path)
    with open_fmu(path) as archive:
        return _read(path, archive, name, limit)


def _read(path: Path, archive: zipfile.ZipFile, name: str, limit: int) -> bytes | None:
    """Return the bytes of one member (bounded, CRC checked), or None when absent."""
    try:
        info = archive.getinfo(name)
    except KeyError:
        return None
    if info.file_size > limit:
        raise FMUError(f"{path}: {name} is {info.file_size} bytes (limit {limit})")
    try:
        with archive.open(info) as stream:
            data = stream.read(limit + 1)
    except (*_CORRUPT, OSError) as exc:
        raise FMUError(f"{path}: {name} is corrupted ({exc})") from exc
    if len(data) > limit:
        raise FMUError(f"{path}: {name} is larger than {limit} bytes")
    return data


def parse_xml(data: bytes, where: str) -> etree._Element:
    """Return the root element of a safe XML document; refuse DOCTYPE, entities and external references.

    ``where`` names the document in error messages (e.g. "ACC.fmu: modelDescription.xml").
    """
    if len(data) > MAX_XML_BYTES:
        raise FMUError(f"{where}: {len(data)} bytes (limit {MAX_XML_BYTES})")
    # A DOCTYPE is refused before parsing: FMI files never need one, and it is
    # the only way to declare entities or reach external resources.
    if b"<!DOCTYPE" in data or b"<!ENTITY" in data:
        raise FMUError(f"{where}: contains a DOCTYPE or entity declaration, which FMI files never need; refusing it")
    parser = etree.XMLParser(
        resolve_entities=False, no_network=True, load_dtd=False, dtd_validation=False, huge_tree=False
    )
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        # libxml2's messages may span lines; an error is one line
        raise FMUError(f"{where}: not well-formed XML ({' '.join(str(exc).split())})") from exc
    docinfo = root.getroottree().docinfo
    if docinfo.doctype or docinfo.internalDTD is not None or docinfo.externalDTD is not None:
        raise FMUError(f"{where}: contains a DOCTYPE, which FMI files never need; refusing it")
    return root


def check_fmu(path: str | Path) -> etree._Element:
    """Return the root of the checked modelDescription.xml after checking the whole archive.

    Also checks ``sources/buildDescription.xml`` when present, so that a reader
    handed the archive afterwards meets only safe XML.
    """
    path = Path(path)
    with open_fmu(path) as archive:
        data = _read(path, archive, MODEL_DESCRIPTION, MAX_XML_BYTES)
        if data is None:
            raise FMUError(f"{path}: no {MODEL_DESCRIPTION} at the top of the archive; not an FMU")
        root = parse_xml(data, f"{path}: {MODEL_DESCRIPTION}")
        build = _read(path, archive, BUILD_DESCRIPTION, MAX_XML_BYTES)
        if build is not None:
            parse_xml(build, f"{path}: {BUILD_DESCRIPTION}")
    return root


def member_names(path: str | Path) -> tuple[str, ...]:
    """Return the names of the FMU's members (checked, in archive order)."""
    with open_fmu(path) as archive:
        return tuple(archive.namelist())


def extract(path: str | Path, dest: str | Path) -> Path:
    """Return ``dest`` after extracting every member of the FMU into it, safely.

    Every member is checked before anything is written (names, links, sizes);
    bytes written are bounded by the declared sizes and CRC checked.
    """
    path = Path(path)
    dest = Path(dest)
    with open_fmu(path) as archive:
        dest.mkdir(parents=True, exist_ok=True)
        root = dest.resolve()
        for info in archive.infolist():
            target = (root / info.filename).resolve()
            if target != root and root not in target.parents:
                raise FMUError(f"{path}: member {info.filename!r} would be written outside {dest}")
            if info.is_dir():
                target.mkdir(parents=True, exist_ok=True)
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            try:
                with archive.open(info) as source, open(target, "wb") as sink:
                    shutil.copyfileobj(source, sink, _COPY_CHUNK)
            except _CORRUPT as exc:
                raise FMUError(f"{path}: member {info.filename!r} is corrupted ({exc})") from exc
    return dest

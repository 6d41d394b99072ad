"""Archive safety: truncated or corrupted zips, zip slip, links, bombs, XML entities, missing model description."""

import stat
import warnings
import zipfile
from pathlib import Path

import pytest

from fmireach.errors import FMUError
from fmireach.fmu import archive, read_model_description

REPO = Path(__file__).parents[2]
GOOD = REPO / "fmus" / "TORA.fmu"

XML = b'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{1}"/>\n'


def _zip(path: Path, members, compression=zipfile.ZIP_DEFLATED) -> Path:
    """Write a zip whose members are (name or ZipInfo, bytes) pairs, names kept verbatim."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # duplicate names are written on purpose
        with zipfile.ZipFile(path, "w", compression) as zf:
            for name, data in members:
                zf.writestr(name, data)
    return path


def _raises(path: Path, match: str):
    with pytest.raises(FMUError, match=match) as info:
        read_model_description(path)
    assert str(path) in str(info.value)
    return info


def test_missing_file(tmp_path):
    _raises(tmp_path / "none.fmu", "no such FMU file")


def test_not_a_zip(tmp_path):
    path = tmp_path / "text.fmu"
    path.write_text("not a zip at all")
    _raises(path, "not a valid FMU zip archive")


def test_truncated_zip(tmp_path):
    data = GOOD.read_bytes()
    for cut in (len(data) // 2, len(data) - 10):
        path = tmp_path / f"cut{cut}.fmu"
        path.write_bytes(data[:cut])
        _raises(path, "truncated or corrupted")


def test_corrupted_member_data(tmp_path):
    path = _zip(tmp_path / "crc.fmu", [("modelDescription.xml", XML)], zipfile.ZIP_STORED)
    data = bytearray(path.read_bytes())
    at = data.index(b"modelName")
    data[at] ^= 0x20
    path.write_bytes(bytes(data))
    _raises(path, "modelDescription.xml is corrupted")


@pytest.mark.parametrize(
    ("name", "why"),
    [
        ("../evil.txt", r"leaves the archive folder"),
        ("sources/../../evil.txt", r"leaves the archive folder"),
        ("/etc/evil.txt", r"absolute path"),
        ("C:/evil.txt", r"absolute path"),
        ("sources\\..\\evil.txt", r"backslash"),
    ],
)
def test_zip_slip_members_are_refused(tmp_path, name, why):
    path = _zip(tmp_path / "slip.fmu", [("modelDescription.xml", XML), (name, b"x")])
    _raises(path, why)
    dest = tmp_path / "out"
    with pytest.raises(FMUError, match=why):
        archive.extract(path, dest)
    assert not (tmp_path / "evil.txt").exists() and not dest.exists()


def test_symbolic_link_member_is_refused(tmp_path):
    link = zipfile.ZipInfo("sources/link")
    link.external_attr = (stat.S_IFLNK | 0o777) << 16
    path = _zip(tmp_path / "link.fmu", [("modelDescription.xml", XML), (link, b"/etc/passwd")])
    _raises(path, "symbolic link")
    with pytest.raises(FMUError, match="symbolic link"):
        archive.extract(path, tmp_path / "out")


def test_duplicate_member_is_refused(tmp_path):
    path = _zip(tmp_path / "dup.fmu", [("modelDescription.xml", XML), ("modelDescription.xml", XML)])
    _raises(path, "appears twice")


def test_member_size_limits(tmp_path, monkeypatch):
    path = _zip(tmp_path / "big.fmu", [("modelDescription.xml", XML), ("resources/blob", b"\0" * 5000)])
    monkeypatch.setattr(archive, "MAX_MEMBER_BYTES", 4096)
    _raises(path, r"'resources/blob' is 5000 bytes uncompressed \(limit 4096\)")
    monkeypatch.setattr(archive, "MAX_MEMBER_BYTES", 10**6)
    monkeypatch.setattr(archive, "MAX_TOTAL_BYTES", 5000)
    _raises(path, r"bytes uncompressed \(limit 5000\)")
    monkeypatch.setattr(archive, "MAX_TOTAL_BYTES", 10**6)
    monkeypatch.setattr(archive, "MAX_MEMBERS", 1)
    _raises(path, r"2 members \(limit 1\)")


def test_xml_size_limit(tmp_path, monkeypatch):
    path = _zip(tmp_path / "xml.fmu", [("modelDescription.xml", XML)])
    monkeypatch.setattr(archive, "MAX_XML_BYTES", len(XML) - 1)
    _raises(path, "modelDescription.xml is .* bytes")


def test_missing_model_description(tmp_path):
    path = _zip(tmp_path / "nomd.fmu", [("sources/model.c", b"int x;\n")])
    _raises(path, "no modelDescription.xml")


@pytest.mark.parametrize(
    "document",
    [
        # internal entity (billion-laughs style expansion)
        b'<?xml version="1.0"?>\n<!DOCTYPE lol [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">]>\n'
        b'<fmiModelDescription fmiVersion="2.0" modelName="&b;" guid="{1}"/>\n',
        # external entity
        b'<?xml version="1.0"?>\n<!DOCTYPE x [<!ENTITY e SYSTEM "file:///etc/passwd">]>\n'
        b'<fmiModelDescription fmiVersion="2.0" modelName="&e;" guid="{1}"/>\n',
        # external DTD
        b'<?xml version="1.0"?>\n<!DOCTYPE fmiModelDescription SYSTEM "http://example.invalid/x.dtd">\n'
        b'<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{1}"/>\n',
    ],
)
def test_doctype_and_entities_are_refused(tmp_path, document):
    path = _zip(tmp_path / "entity.fmu", [("modelDescription.xml", document)])
    _raises(path, "DOCTYPE")


def test_doctype_in_build_description_is_refused(tmp_path):
    build = b'<?xml version="1.0"?>\n<!DOCTYPE b [<!ENTITY a "x">]>\n<fmiBuildDescription fmiVersion="3.0"/>\n'
    path = _zip(tmp_path / "build.fmu", [("modelDescription.xml", XML), ("sources/buildDescription.xml", build)])
    _raises(path, "buildDescription.xml: contains a DOCTYPE")


def test_malformed_xml(tmp_path):
    path = _zip(tmp_path / "bad.fmu", [("modelDescription.xml", b"<fmiModelDescription fmiVersion='2.0'>")])
    _raises(path, "not well-formed XML")


def test_extract_writes_every_member(tmp_path):
    dest = archive.extract(GOOD, tmp_path / "tora")
    with zipfile.ZipFile(GOOD) as zf:
        for info in zf.infolist():
            assert (dest / info.filename).read_bytes() == zf.read(info)
    assert archive.member_names(GOOD) == tuple(sorted(archive.member_names(GOOD)))


def test_read_member(tmp_path):
    assert archive.read_member(GOOD, "no/such/member") is None
    assert archive.read_member(GOOD, "sources/config.h").startswith(b"#ifndef config_h")
    with pytest.raises(FMUError, match="limit 10"):
        archive.read_member(GOOD, "sources/config.h", limit=10)


def test_member_larger_than_declared_is_cut_and_refused(tmp_path):
    path = _zip(tmp_path / "lie.fmu", [("modelDescription.xml", XML), ("resources/blob", b"x" * 100_000)])
    data = bytearray(path.read_bytes())
    # declare 10 bytes uncompressed in both the local header and the central directory
    local = data.index(b"resources/blob") - 30  # the name follows the 30-byte local header
    assert data[local:local + 4] == b"PK\x03\x04"
    data[local + 22:local + 26] = (10).to_bytes(4, "little")
    central = data.rindex(b"PK\x01\x02")
    data[central + 24:central + 28] = (10).to_bytes(4, "little")
    path.write_bytes(bytes(data))
    dest = tmp_path / "out"
    with pytest.raises(FMUError, match="'resources/blob' is corrupted"):
        archive.extract(path, dest)
    assert (dest / "resources" / "blob").stat().st_size <= 10

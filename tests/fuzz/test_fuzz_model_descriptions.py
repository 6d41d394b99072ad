"""Fuzzing FMUs: mutated model descriptions and archives end in a consistent ModelInfo or one FMUError.

Starting from the FMUs of ``fmus/``: elements and attributes dropped,
duplicated or given bad values (numbers, value references, derivative
indices, versions), DOCTYPEs with entities and external references, XML
truncated or bit-flipped; archives truncated or bit-flipped, members with
zip-slip names, symbolic links, duplicates, oversized members.
"""

from __future__ import annotations

import functools
import math
import stat
import zipfile
from pathlib import Path

import pytest
from fuzz_support import FMUS, TRIED, check_clean, guard
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lxml import etree

from fmireach.errors import FMUError
from fmireach.fmu import archive, read_model_description

SOURCES = sorted(FMUS.glob("*.fmu"))
pytestmark = pytest.mark.skipif(not SOURCES, reason="no FMUs in fmus/")

SUITE = "model descriptions and FMUs"
MD = "modelDescription.xml"
# tmp_path is shared by the examples of one test: each writes the same file anew before reading it.
FUZZ = settings(max_examples=800, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
SWEEP = settings(max_examples=10_000, deadline=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@functools.cache
def _members(source: Path) -> tuple[tuple[zipfile.ZipInfo, bytes], ...]:
    with zipfile.ZipFile(source) as z:
        return tuple((info, z.read(info)) for info in z.infolist())


def _write(path: Path, members) -> Path:
    """Write ``(name or ZipInfo, bytes)`` pairs as a zip at ``path``."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for info, data in members:
            z.writestr(info, data)
    return path


def _with_md(source: Path, md: bytes):
    return [(info, md if info.filename == MD else data) for info, data in _members(source)]


def _md(source: Path) -> bytes:
    return dict((i.filename, d) for i, d in _members(source))[MD]


def _check_info(info) -> None:
    """Assert the consistency a ModelInfo promises."""
    names = {v.name for v in info.variables}
    assert len(info.states) == len(set(info.states))
    for s in info.states:
        assert s in names and info.derivatives[s] in names
    for u in info.inputs:
        assert info.variable(u).causality == "input"
    for p in info.parameters:
        assert info.variable(p).causality == "parameter"
    assert info.fmi_version == "2.0" or info.fmi_version.startswith("3.")
    assert info.model_identifier
    assert info.event_indicator_count >= 0


def _read(path: Path) -> None:
    with guard(SUITE):
        try:
            info = read_model_description(path)
        except Exception as exc:  # the property: only a clean FMUError naming the file
            check_clean(exc, FMUError, str(path))
            return
    _check_info(info)
    TRIED[SUITE + " (valid ModelInfo)"] += 1


BAD_VALUES = st.one_of(
    st.sampled_from(["", " ", "nan", "NaN", "inf", "-inf", "1e999", "-1", "0", "4294967296", "99999999999999999999",
                     "abc", "1.5", "0x10", "true", "2.0", "3.0", "1.0", "3.0-beta", "\u00e9", "x" * 10_000,
                     "der(x)", "a_ego", "time", "input", "output", "parameter", "local", "independent",
                     "continuous", "fixed", "tunable", "discrete", "exact", "calculated", "approx"]),
    st.text(max_size=20).filter(lambda t: all(c == "\t" or c == "\n" or ord(c) >= 32 for c in t)
                                and not any(0xD800 <= ord(c) <= 0xDFFF or ord(c) in (0xFFFE, 0xFFFF) for c in t)),
    st.integers(-(2**70), 2**70).map(str),
)


def _mutate_tree(data, root) -> None:
    elements = list(root.iter())
    element = data.draw(st.sampled_from(elements))
    op = data.draw(st.sampled_from(["drop", "duplicate", "attribute", "drop attribute", "add", "vr"]))
    parent = element.getparent()
    if op == "drop" and parent is not None:
        parent.remove(element)
    elif op == "duplicate" and parent is not None:
        parent.insert(parent.index(element), etree.fromstring(etree.tostring(element)))
    elif op == "drop attribute" and element.attrib:
        del element.attrib[data.draw(st.sampled_from(sorted(element.attrib)))]
    elif op == "add":
        tag = data.draw(st.sampled_from(["ScalarVariable", "Real", "Unknown", "Output", "Derivatives",
                                          "ModelExchange", "Foo", "File", "Integer", "Boolean", "String"]))
        child = etree.SubElement(element, tag)
        for key in data.draw(st.lists(st.sampled_from(["name", "valueReference", "causality", "variability",
                                                        "start", "derivative", "index", "modelIdentifier"]),
                                       max_size=4)):
            child.set(key, data.draw(BAD_VALUES))
    elif op == "vr":
        refs = [e for e in elements if "valueReference" in e.attrib or "derivative" in e.attrib or "index" in e.attrib]
        if refs:
            target = data.draw(st.sampled_from(refs))
            key = next(k for k in ("valueReference", "derivative", "index") if k in target.attrib)
            target.set(key, data.draw(st.one_of(st.integers(-3, 40).map(str), BAD_VALUES)))
    else:
        keys = ["name", "valueReference", "causality", "variability", "start", "fmiVersion", "derivative",
                "index", "initial", "modelIdentifier", "numberOfEventIndicators", "providesDirectionalDerivative"]
        element.set(data.draw(st.sampled_from(sorted(element.attrib) + keys)), data.draw(BAD_VALUES))


@FUZZ
@given(st.data())
def test_mutated_model_descriptions(tmp_path, data):
    source = data.draw(st.sampled_from(SOURCES), label="fmu")
    root = etree.fromstring(_md(source))
    for _ in range(data.draw(st.integers(1, 4), label="mutations")):
        _mutate_tree(data, root)
    path = _write(tmp_path / "mutated.fmu", _with_md(source, etree.tostring(root, xml_declaration=True,
                                                                              encoding="UTF-8")))
    _read(path)


@pytest.mark.slow
@SWEEP
@given(st.data())
def test_mutated_model_descriptions_sweep(tmp_path, data):
    test_mutated_model_descriptions.hypothesis.inner_test(tmp_path, data)


@FUZZ
@given(st.data())
def test_damaged_bytes(tmp_path, data):
    """Truncated or bit-flipped XML inside a sound zip, and truncated or bit-flipped zips."""
    source = data.draw(st.sampled_from(SOURCES), label="fmu")
    whole = data.draw(st.booleans(), label="damage the zip itself")
    blob = bytearray(source.read_bytes() if whole else _md(source))
    if data.draw(st.booleans(), label="truncate"):
        del blob[data.draw(st.integers(0, len(blob))):]
    for _ in range(data.draw(st.integers(0 if blob else 0, 8), label="flips")):
        if blob:
            i = data.draw(st.integers(0, len(blob) - 1))
            blob[i] ^= 1 << data.draw(st.integers(0, 7))
    path = tmp_path / "damaged.fmu"
    if whole:
        path.write_bytes(bytes(blob))
    else:
        _write(path, _with_md(source, bytes(blob)))
    _read(path)


@pytest.mark.slow
@SWEEP
@given(st.data())
def test_damaged_bytes_sweep(tmp_path, data):
    test_damaged_bytes.hypothesis.inner_test(tmp_path, data)


ENTITY_ATTACKS = [
    b'<?xml version="1.0"?>\n<!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;">]>\n',
    b'<?xml version="1.0"?>\n<!DOCTYPE x [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>\n',
    b'<?xml version="1.0"?>\n<!DOCTYPE x SYSTEM "http://127.0.0.1:1/evil.dtd">\n',
    b'<?xml version="1.0"?>\n<!DOCTYPE x [<!ENTITY % p SYSTEM "http://127.0.0.1:1/p.dtd"> %p;]>\n',
    b'<?xml version="1.0"?>\n<!doctype x [<!entity a "b">]>\n',
]


@pytest.mark.parametrize("prologue", ENTITY_ATTACKS)
def test_doctype_entities_and_external_references_are_refused(tmp_path, prologue):
    source = SOURCES[0]
    body = _md(source).split(b"?>", 1)[1]
    if b"xxe" in prologue:
        body = body.replace(b'description="', b'description="&xxe;', 1)
    path = _write(tmp_path / "entities.fmu", _with_md(source, prologue + body))
    with guard(SUITE):
        with pytest.raises(FMUError) as info:
            read_model_description(path)
    check_clean(info.value, FMUError, str(path))


def _member(name: str, mode: int | None = None) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name)
    if mode is not None:
        info.external_attr = mode << 16
    return info


@pytest.mark.parametrize("name, mode, fragment", [
    ("../evil.c", None, "'..'"), ("sources/../../evil.c", None, "'..'"), ("/etc/evil", None, "absolute"),
    ("C:/evil", None, "absolute"), ("sources\\..\\evil", None, "backslash"),
    ("sources/link", stat.S_IFLNK | 0o777, "symbolic link"), (MD, None, "twice"),
])
def test_zip_slip_links_and_duplicates_are_refused(tmp_path, name, mode, fragment):
    source = SOURCES[0]
    members = list(_members(source)) + [(_member(name, mode), b"/etc/passwd")]
    path = tmp_path / "slip.fmu"
    with pytest.warns(UserWarning) if name == MD else _no_warning():
        _write(path, members)
    with pytest.raises(FMUError) as info:
        read_model_description(path)
    check_clean(info.value, FMUError, str(path), fragment)
    with pytest.raises(FMUError):
        archive.extract(path, tmp_path / "out")
    assert not (tmp_path / "evil.c").exists() and not (tmp_path / "out" / "sources" / "link").exists()


class _no_warning:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_oversized_members_and_xml_are_bounded(tmp_path, monkeypatch):
    source = SOURCES[0]
    largest = max(info.file_size for info, _ in _members(source))
    monkeypatch.setattr(archive, "MAX_MEMBER_BYTES", largest)
    big = list(_members(source)) + [("sources/big.c", b"0" * (largest + 1))]
    path = _write(tmp_path / "big.fmu", big)
    with pytest.raises(FMUError) as info:
        read_model_description(path)
    check_clean(info.value, FMUError, str(path), "'sources/big.c'", f"limit {largest}")
    monkeypatch.setattr(archive, "MAX_XML_BYTES", 1000)
    path = _write(tmp_path / "bigxml.fmu", _members(source))
    with pytest.raises(FMUError) as info:
        read_model_description(path)
    check_clean(info.value, FMUError, str(path), "limit 1000")


def test_a_state_listed_twice_is_refused(tmp_path):
    root = etree.fromstring(_md(SOURCES[0]))
    unknown = root.find("ModelStructure/Derivatives/Unknown")
    unknown.addnext(etree.fromstring(etree.tostring(unknown)))
    path = _write(tmp_path / "twice.fmu", _with_md(SOURCES[0], etree.tostring(root)))
    with pytest.raises(FMUError) as info:
        read_model_description(path)
    check_clean(info.value, FMUError, str(path), "has two derivatives")


def _damage(path: Path, name: str, compressed: bytes | None = None, method: int | None = None) -> Path:
    """Overwrite member ``name``'s compressed bytes or its central-directory compression method."""
    blob = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as z:
        info = z.getinfo(name)
    if compressed is not None:
        start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)
        blob[start:start + len(compressed)] = compressed
    if method is not None:
        entry = blob.index(b"PK\x01\x02")
        while blob[entry + 46:entry + 46 + len(name)] != name.encode():
            entry = blob.index(b"PK\x01\x02", entry + 4)
        blob[entry + 10:entry + 12] = method.to_bytes(2, "little")
    path.write_bytes(bytes(blob))
    return path


@pytest.mark.parametrize("member", [MD, "sources/model.c"])
@pytest.mark.parametrize("damage", [{"compressed": b"\xff" * 8}, {"method": 99}])
def test_corrupted_compressed_data_is_an_fmu_error(tmp_path, member, damage):
    # a reserved deflate block type raises zlib.error, an unknown method NotImplementedError: neither is BadZipFile
    path = _damage(_write(tmp_path / "corrupt.fmu", _members(SOURCES[0])), member, **damage)
    with pytest.raises(FMUError) as info:
        read_model_description(path) if member == MD else archive.extract(path, tmp_path / "out")
    check_clean(info.value, FMUError, str(path), "corrupted")


def test_syntax_errors_are_one_line(tmp_path):
    # libxml2 ends some messages with a newline before the position
    path = _write(tmp_path / "nul.fmu", _with_md(SOURCES[0], b"<?xml\x00"))
    with pytest.raises(FMUError) as info:
        read_model_description(path)
    check_clean(info.value, FMUError, str(path), "not well-formed XML")


def test_schema_errors_quoting_newlines_are_one_line(tmp_path):
    root = etree.fromstring(_md(SOURCES[0]))
    root.find("ModelVariables/ScalarVariable").set("valueReference", "\n")
    path = _write(tmp_path / "schema.fmu", _with_md(SOURCES[0], etree.tostring(root)))
    with pytest.raises(FMUError) as info:
        read_model_description(path)
    check_clean(info.value, FMUError, str(path), "valueReference")


def test_not_an_fmu(tmp_path):
    for name, content in (("empty.fmu", b""), ("text.fmu", b"modelDescription.xml"),
                          ("nomd.fmu", None)):
        path = tmp_path / name
        if content is None:
            _write(path, [("sources/model.c", b"int x;")])
        else:
            path.write_bytes(content)
        with pytest.raises(FMUError) as info:
            read_model_description(path)
        check_clean(info.value, FMUError, str(path))
    with pytest.raises(FMUError) as info:
        read_model_description(tmp_path / "missing.fmu")
    check_clean(info.value, FMUError, "missing.fmu")
    with pytest.raises(FMUError) as info:
        read_model_description(tmp_path)
    check_clean(info.value, FMUError, str(tmp_path))


def test_real_fmus_read_consistently():
    for source in SOURCES:
        info = read_model_description(source)
        _check_info(info)
        assert info.states and all(math.isfinite(v) for v in info.parameters.values())


def test_memory_zip_round_trip_keeps_every_member(tmp_path):
    source = SOURCES[0]
    path = _write(tmp_path / "copy.fmu", _members(source))
    with zipfile.ZipFile(path) as z, zipfile.ZipFile(source) as original:
        assert {i.filename: z.read(i) for i in z.infolist()} == \
            {i.filename: original.read(i) for i in original.infolist()}
    assert read_model_description(path).states == read_model_description(source).states

"""Version, error mapping, handle lifetimes."""
import os
import re

import pytest

import cshell
from cshell import _lib
from conftest import ROOT, example


def test_version_is_the_library_and_tool_version(tool):
    assert cshell.__version__ == _lib.lib.cs_version().decode()
    out = tool("--version")
    assert out.returncode == 0 and cshell.__version__ in out.stdout
    make = open(os.path.join(ROOT, "Makefile")).read()
    assert re.search(r"^VERSION := (\S+)$", make, re.M).group(1) == cshell.__version__


def test_malformed_design_raises_parse_error_with_the_library_message(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "cshell.design/1", "nodes": [[0, 0]], "curves": 3}')
    with pytest.raises(cshell.ParseError) as e:
        cshell.Design.load(str(bad))
    assert e.value.code == -5 and e.value.status == "parse"
    assert str(bad) in e.value.message  # "<file>: <json.path>: <problem>"
    assert isinstance(e.value, cshell.Error) and isinstance(e.value, ValueError)


def test_error_message_equals_the_tool_message(tmp_path, tool):
    bad = tmp_path / "syntax.json"
    bad.write_text('{"format": "cshell.design/1", "nodes": [')
    with pytest.raises(cshell.ParseError) as e:
        cshell.Design.load(str(bad))
    out = tool("layout", bad, "-o", tmp_path / "cut.svg")
    assert out.returncode != 0
    assert e.value.message in out.stderr


def test_missing_file_raises_file_error(tmp_path):
    with pytest.raises(cshell.FileError) as e:
        cshell.Linkage.load(str(tmp_path / "none.json"))
    assert e.value.code == -4 and "none.json" in e.value.message
    assert isinstance(e.value, OSError)


def test_invalid_value_raises_invalid_error():
    d = cshell.Design.load(example("designs", "lattice_regular.json"))
    q = d.q
    q[0] = float("nan")
    with pytest.raises(cshell.InvalidError) as e:
        d.format_q(q)
    assert e.value.code == -1
    with pytest.raises(cshell.InvalidError):
        d.sample(q[:-1])
    with pytest.raises(cshell.InvalidError) as e:
        cshell.generate("lattice", nx=1)
    assert "nx" in e.value.message


def test_every_status_maps_to_its_exception():
    for code, cls in [(-1, cshell.InvalidError), (-2, cshell.NoMemoryError), (-3, cshell.NumericError),
                      (-4, cshell.FileError), (-5, cshell.ParseError), (-6, cshell.BackendError),
                      (1, cshell.NotConvergedError), (2, cshell.StalledError), (3, cshell.NotPosdefError)]:
        err = _lib.cs_error(code, b"some message")
        e = _lib.error_from(err)
        assert type(e) is cls and e.code == code and e.message == "some message"
        assert e.status == _lib.lib.cs_status_name(code).decode()


def test_closed_handles_refuse_use_and_close_once():
    with cshell.Design.load(example("designs", "lattice_regular.json")) as d:
        assert d.nnodes == 49
    assert d.closed
    with pytest.raises(cshell.InvalidError, match="after close"):
        d.q
    d.close()  # a second close is a no-op
    assert "closed" in repr(d)

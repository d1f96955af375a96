"""exo_verify.files: a write is complete or absent, and no temporary file outlives it."""

import pytest

from exo_verify.files import atomic_write, replacing


def test_atomic_write_writes_and_leaves_no_temporary_file_after_an_exception(tmp_path):
    path = tmp_path / "out.txt"
    atomic_write(path, "first\n", fsync=True)
    atomic_write(path, "Δ second\n", mode=0o644)
    assert path.read_text(encoding="utf-8") == "Δ second\n" and path.stat().st_mode & 0o777 == 0o644
    with pytest.raises(TypeError):
        atomic_write(path, 123)                        # fails after the temporary file was created
    with pytest.raises(KeyboardInterrupt):
        with replacing(path) as tmp:
            tmp.write_text("half")
            raise KeyboardInterrupt
    assert path.read_text(encoding="utf-8") == "Δ second\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_a_pair_is_moved_only_when_both_are_complete(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.yaml"
    with pytest.raises(RuntimeError):
        with replacing(a) as ta, replacing(b) as tb:
            ta.write_text("a")
            tb.write_text("b")
            raise RuntimeError("the second writer failed")
    assert list(tmp_path.iterdir()) == []
    with replacing(a) as ta, replacing(b) as tb:
        ta.write_text("a")
        tb.write_text("b")
    assert a.read_text() == "a" and b.read_text() == "b" and len(list(tmp_path.iterdir())) == 2

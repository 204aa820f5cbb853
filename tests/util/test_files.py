"""util.files.atomic_write: the target holds its old content or the whole new one, never a part."""

import os
import stat

import pytest

from passive_last_joint.util.files import TMP_SUFFIX, atomic_write


def _leftovers(folder):
    return [p.name for p in folder.iterdir() if p.name.endswith(TMP_SUFFIX)]


def test_the_new_content_replaces_the_old(tmp_path):
    target = tmp_path / "a.csv"
    target.write_text("old\n")
    with atomic_write(target) as fh:
        fh.write(b"new\n")
        assert target.read_text() == "old\n"            # not yet: readers see the old file until the rename
    assert target.read_text() == "new\n" and not _leftovers(tmp_path)


@pytest.mark.parametrize("error", [KeyboardInterrupt, OSError, ValueError])
def test_an_interrupted_write_keeps_the_old_file_and_no_temporary(tmp_path, error):
    target = tmp_path / "a.csv"
    target.write_text("old\n")
    with pytest.raises(error):
        with atomic_write(target) as fh:
            fh.write(b"half a li")
            raise error()
    assert target.read_text() == "old\n" and not _leftovers(tmp_path)


def test_a_new_file_gets_the_usual_permissions(tmp_path):
    umask = os.umask(0o022)
    try:
        with atomic_write(tmp_path / "a.csv") as fh:
            fh.write(b"x")
        with atomic_write(tmp_path / "private", mode=0o600) as fh:
            fh.write(b"x")
    finally:
        os.umask(umask)
    assert stat.S_IMODE((tmp_path / "a.csv").stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "private").stat().st_mode) == 0o600


def test_a_symbolic_link_is_followed(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    with atomic_write(link) as fh:
        fh.write(b"new\n")
    assert link.is_symlink() and real.read_text() == "new\n"


def test_a_device_is_written_in_place():
    with atomic_write("/dev/null") as fh:
        fh.write(b"nothing")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)

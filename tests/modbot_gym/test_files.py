"""modbot_gym.files: writes never through a link, whole or not at all; reads of regular
files only, bounded in size and depth."""

import json
import os

import pytest

from modbot_gym.files import (
    RefusedFileError,
    append_file,
    check_output,
    make_folder,
    read_file,
    read_json,
    replacing,
    write_file,
)


@pytest.fixture
def link(tmp_path):
    """``out/file`` -> ``victim``, a file outside ``out`` that must stay as it is."""
    (tmp_path / "victim").write_text("victim")
    (tmp_path / "out").mkdir()
    path = tmp_path / "out" / "file"
    path.symlink_to(tmp_path / "victim")
    return path


@pytest.mark.parametrize(
    "write",
    [
        lambda path: write_file(path, "text"),
        lambda path: write_file(path, b"bytes"),
        lambda path: write_file(path, lambda file: file.write(b"x")),
        lambda path: append_file(path),
        lambda path: check_output(path),
        lambda path: make_folder(path),
        lambda path: replacing(path).__enter__(),
    ],
    ids=["text", "bytes", "writer", "append", "check", "folder", "replacing"],
)
def test_a_link_where_an_output_goes_is_refused_and_its_target_untouched(link, write):
    with pytest.raises(RefusedFileError, match=f"{link} is a symbolic link"):
        write(link)
    assert (link.parent.parent / "victim").read_text() == "victim"
    assert sorted(p.name for p in link.parent.iterdir()) == ["file"]  # nothing left beside


def test_a_dangling_link_is_refused_too(tmp_path):
    (tmp_path / "gone").symlink_to(tmp_path / "nowhere")
    for write in (lambda p: write_file(p, "x"), append_file):
        with pytest.raises(RefusedFileError, match="symbolic link"):
            write(tmp_path / "gone")
    assert not (tmp_path / "nowhere").exists()


def test_a_write_is_whole_or_not_at_all_and_keeps_the_umask_mode(tmp_path):
    path = write_file(tmp_path / "new" / "deeper" / "a.json", json.dumps({"a": 1}))
    assert json.loads(path.read_text()) == {"a": 1}
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask

    def dies_halfway(file):
        file.write(b"{")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_file(path, dies_halfway)
    assert json.loads(path.read_text()) == {"a": 1}
    assert [p.name for p in path.parent.iterdir()] == ["a.json"]


def test_appending_adds_to_a_regular_file_and_refuses_a_fifo(tmp_path):
    path = tmp_path / "log.csv"
    for row in ("a\n", "b\n"):
        with append_file(path) as file:
            file.write(row)
    assert path.read_text() == "a\nb\n"
    os.mkfifo(tmp_path / "fifo")
    with pytest.raises(RefusedFileError, match="not a regular file"):
        append_file(tmp_path / "fifo")


def test_an_output_is_checked_before_any_work(tmp_path):
    assert check_output(tmp_path / "not" / "yet" / "x.png") == tmp_path / "not" / "yet" / "x.png"
    assert not (tmp_path / "not").exists() and list(tmp_path.iterdir()) == []  # probe removed
    (tmp_path / "afile").write_text("x")
    for path, message in [
        ("", "names no file"),
        (tmp_path, "is a folder"),
        (tmp_path / "afile" / "x.png", "on its way is not a folder"),
        ("/proc/x.png", "cannot write in /proc"),
    ]:
        with pytest.raises(RefusedFileError, match=message):
            check_output(path)


def test_reading_refuses_a_fifo_at_once_and_a_file_over_its_bound(tmp_path):
    os.mkfifo(tmp_path / "fifo")
    with pytest.raises(RefusedFileError, match="fifo is not a regular file"):
        read_file(tmp_path / "fifo", 10)  # would block forever if it were opened
    (tmp_path / "big").write_bytes(b"x" * 11)
    with pytest.raises(RefusedFileError, match=r"too large \(11 bytes, more than 10\)"):
        read_file(tmp_path / "big", 10)
    assert read_file(tmp_path / "big", 11) == b"x" * 11


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[" * 100_000, "nests deeper than 32 levels"),  # RecursionError in json itself
        ("[" * 40 + "]" * 40, "nests deeper than 32 levels"),
        ('{"a": ', "is not JSON"),
        (b"\xff\xfe", "is not UTF-8 text"),
    ],
    ids=["100000-deep", "40-deep", "truncated", "not-utf8"],
)
def test_json_is_refused_in_one_line_beyond_its_depth_or_when_broken(tmp_path, text, message):
    path = tmp_path / "config.json"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(ValueError, match=message) as caught:
        read_json(path)
    assert str(path) in str(caught.value) and "\n" not in str(caught.value)


def test_json_within_its_depth_reads():
    from modbot_gym.files import json_depth, loads_json

    value = {"a": [1, {"b": [2, 3]}], "c": None}
    assert loads_json(json.dumps(value), "x") == value and json_depth(value) == 4


def test_a_file_goes_into_a_linked_folder_the_caller_gave(tmp_path):
    # A link to a folder (logs -> /big/disk/logs) is the caller's choice; only the file
    # itself, or a folder make_folder names inside it, is refused as a link.
    (tmp_path / "disk").mkdir()
    (tmp_path / "logs").symlink_to(tmp_path / "disk")
    write_file(tmp_path / "logs" / "a.txt", "a")
    assert (tmp_path / "disk" / "a.txt").read_text() == "a"
    with pytest.raises(RefusedFileError, match="logs is a symbolic link"):
        make_folder(tmp_path / "logs")

"""Atomic outputs: every file, and every output folder, appears whole or not at all.

- `atomic_file(path)`: a temporary path beside `path`, renamed onto it when the block ends
  without an error, removed otherwise;
- `atomic_write_text(path, text)`: the same for a text;
- `output_folder(out)`: a temporary folder beside `out` to write into; its files are moved
  into `out` when the block ends without an error, and it is removed in every case.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from .errors import ConfigError


def default_mode(directory: bool = False) -> int:
    """The permission bits a plain open()/mkdir() would give under the current umask."""
    mask = os.umask(0)
    os.umask(mask)
    return (0o777 if directory else 0o666) & ~mask


@contextlib.contextmanager
def atomic_file(path: str | Path, *, executable: bool = False) -> Iterator[Path]:
    """Yield a fresh temporary path in the folder of `path` (same suffix, so writers that go
    by the extension pick the right format); rename it onto `path` on success, with the
    permissions a plain open() would give (plus execute bits where `executable`)."""
    path = Path(path)
    fd, name = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=path.parent
    )
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, default_mode(directory=executable))
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write `text` (UTF-8, newlines as given) to `path` through a temporary file and a rename."""
    with atomic_file(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)


def _temporary_folder(out: Path) -> Path:
    """A fresh temporary folder beside `out`."""
    if out.exists() and not out.is_dir():
        raise ConfigError(
            "--out", "a folder", str(out), message=f"{out} exists and is not a folder"
        )
    parent = out.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=parent))
        tmp.chmod(default_mode(directory=True))
        return tmp
    except OSError as exc:
        raise ConfigError(
            "--out",
            "a folder that can be created",
            str(out),
            message=f"cannot create {out} ({exc.strerror})",
        ) from None


def _move_into(tmp: Path, out: Path) -> list[Path]:
    """Move every file of `tmp` into `out` (renames: each file appears whole or not at all)."""
    names = sorted(p.name for p in tmp.iterdir())
    if not out.exists():
        os.rename(tmp, out)
    else:
        for name in names:
            os.replace(tmp / name, out / name)
        tmp.rmdir()
    return [out / n for n in names]


class OutputFolder:
    """The folder being written (`.path`) and, once published, the files written (`.files`)."""

    def __init__(self, path: Path):
        self.path = path
        self.files: list[Path] = []


@contextlib.contextmanager
def output_folder(out: str | Path) -> Iterator[OutputFolder]:
    """Write into `folder.path`; on success its files move into `out` (`folder.files`)."""
    out = Path(out)
    folder = OutputFolder(_temporary_folder(out))
    try:
        yield folder
        folder.files = _move_into(folder.path, out)
    finally:
        if folder.path.exists():
            shutil.rmtree(folder.path, ignore_errors=True)

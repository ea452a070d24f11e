"""Atomic outputs: every file, and every output folder, appears whole or not at all.

- `atomic_file(path)`: a temporary path beside `path`, renamed onto it when the block ends
  without an error, removed otherwise;
- `atomic_write_text(path, text)`: the same for a text;
- `output_folder(out)`: a temporary folder beside `out` to write into; published as `out`
  in one step (an atomic exchange with the old folder, which keeps what this run did not
  write) when the block ends without an error, and removed in every case: an error, Ctrl-C
  or SIGTERM leaves nothing behind.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

from .errors import ConfigError


def default_mode(directory: bool = False) -> int:
    """The permission bits a plain open()/mkdir() would give under the current umask."""
    mask = os.umask(0)
    os.umask(mask)
    return (0o777 if directory else 0o666) & ~mask


_HELD = (signal.SIGINT, signal.SIGTERM)


def _hold_signals():
    """Hold Ctrl-C and SIGTERM until _release_signals: between creating a temporary and
    entering the `try` that removes it, an interruption would leave it behind. Their handlers
    are swapped for one that only notes the signal (a signal mask would not do: with other
    threads running, the process-wide signal goes to one of them, and Python still runs the
    handler at once). Only the main thread can do this; elsewhere nothing is held."""
    if threading.current_thread() is not threading.main_thread():
        return None
    noted: list[tuple[int, object]] = []
    previous = {}
    for signum in _HELD:
        handler = signal.getsignal(signum)
        if handler is not None:  # None: installed outside Python, left alone
            previous[signum] = handler
            signal.signal(signum, lambda s, frame: noted.append((s, frame)))
    return previous, noted


def _release_signals(held) -> None:
    """Put the handlers back and deliver what came meanwhile (their exception rises here)."""
    if held is None:
        return
    previous, noted = held
    handlers = dict(previous)
    previous.clear()  # released once: a second call (from a `finally`) does nothing
    for signum, handler in handlers.items():
        signal.signal(signum, handler)
    while noted:
        signum, frame = noted.pop(0)
        handler = handlers[signum]
        if callable(handler):
            handler(signum, frame)
        elif handler == signal.SIG_DFL:
            signal.raise_signal(signum)


@contextlib.contextmanager
def atomic_file(path: str | Path, *, executable: bool = False) -> Iterator[Path]:
    """Yield a fresh temporary path in the folder of `path` (same suffix, so writers that go
    by the extension pick the right format); rename it onto `path` on success, with the
    permissions a plain open() would give (plus execute bits where `executable`)."""
    path = Path(path)
    held, tmp = _hold_signals(), None
    try:
        fd, name = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=path.parent
        )
        os.close(fd)
        tmp = Path(name)
        _release_signals(held)  # a held interruption arrives here, with tmp to remove
        held = None
        yield tmp
        os.chmod(tmp, default_mode(directory=executable))
        os.replace(tmp, path)
    finally:
        _release_signals(held)
        if tmp is not None and tmp.exists():
            tmp.unlink()


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write `text` (UTF-8, newlines as given) to `path` through a temporary file and a rename."""
    with atomic_file(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)


def check_path(text: str, option: str = "--out") -> Path:
    """An output path a person meant: not empty, no part longer than the file system takes."""
    if not str(text).strip():
        raise ConfigError(option, "a path", text, message="an empty path is not a place to write")
    path = Path(text)
    for part in path.parts:
        if len(os.fsencode(part)) > 255:
            raise ConfigError(
                option,
                "names of at most 255 bytes",
                text,
                message=f"the name {part[:40]}... has {len(os.fsencode(part))} bytes; a file "
                "system takes at most 255",
            )
    return path


def check_file(text: str, option: str, suffixes: tuple[str, ...], expected: str) -> Path:
    """An output file path with one of `suffixes` (lower case, with the dot), not a folder."""
    path = check_path(text, option)
    if path.suffix.lower() not in suffixes or not path.stem:
        raise ConfigError(option, expected, str(path))
    if path.is_dir():
        raise ConfigError(option, "a file path", str(path), message=f"{path} is a folder")
    return path


def make_parent(path: Path, option: str) -> None:
    """The folder of an output file, made where missing and probed for writing."""
    for parent in path.absolute().parents:
        if parent.exists():
            if not parent.is_dir():
                raise ConfigError(
                    option,
                    "a path whose folders are folders",
                    str(path),
                    message=f"cannot write {path}: {parent} is a file, not a folder",
                )
            break
    try:
        path.absolute().parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=path.absolute().parent, prefix=".probe-")
        probe.close()
    except OSError as exc:
        raise ConfigError(
            option,
            "a place that can be written",
            str(path),
            message=f"cannot write {path} ({exc.strerror})",
        ) from None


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
        raise cannot_create(out, exc) from None


def cannot_create(out: Path, exc: OSError) -> ConfigError:
    """The error for an --out folder the system refuses to create (permissions, a file in
    the way, a full disk), naming the folder and the system's reason."""
    return ConfigError(
        "--out",
        "a folder that can be created",
        str(out),
        message=f"cannot create {out} ({exc.strerror})",
    )


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one step (Linux renameat2 RENAME_EXCHANGE); False where the system
    cannot."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    renameat2.argtypes = [
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_uint,
    ]
    result = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    return result == 0


def _move_into(tmp: Path, out: Path) -> list[Path]:
    """Publish the folder `tmp` as `out`: a reader sees the old folder or the new one, never a
    mix. What the old folder holds that this run did not write joins the new one (hard
    links), so nothing is lost; where a name is a folder in one and a file in the other,
    nothing is replaced and ConfigError says which."""
    names = sorted(p.name for p in tmp.iterdir())
    if not out.exists():
        os.rename(tmp, out)
        return [out / n for n in names]
    for name in names:
        old = out / name
        if old.exists() and old.is_dir() != (tmp / name).is_dir():
            raise ConfigError(
                "--out",
                "no folder where a file goes",
                str(old),
                message=f"{old} is a {'folder' if old.is_dir() else 'file'} where this command "
                f"writes a {'file' if old.is_dir() else 'folder'}: nothing was replaced",
            )
    for entry in out.iterdir():
        if entry.name in names or entry.name.startswith("."):
            continue
        target = tmp / entry.name
        if entry.is_dir() and not entry.is_symlink():
            shutil.copytree(entry, target, copy_function=os.link, symlinks=True)
        else:
            try:
                os.link(entry, target, follow_symlinks=False)
            except OSError:
                shutil.copy2(entry, target, follow_symlinks=False)
    if _exchange(tmp, out):
        shutil.rmtree(tmp, ignore_errors=True)  # tmp now holds the old folder
    else:  # no atomic swap here: file by file (each file whole)
        for name in names:
            os.replace(tmp / name, out / name)
        shutil.rmtree(tmp, ignore_errors=True)
    return [out / n for n in names]


class OutputFolder:
    """The folder being written (`.path`) and, once published, the files written (`.files`)."""

    def __init__(self, path: Path):
        self.path = path
        self.files: list[Path] = []


@contextlib.contextmanager
def output_folder(out: str | Path) -> Iterator[OutputFolder]:
    """Write into `folder.path`; on success it is published as `out` (`folder.files`)."""
    out = check_path(str(out))
    held, folder = _hold_signals(), None
    try:
        folder = OutputFolder(_temporary_folder(out))
        _release_signals(held)  # a held interruption arrives here, with the folder to remove
        held = None
        yield folder
        folder.files = _move_into(folder.path, out)
    finally:
        _release_signals(held)
        if folder is not None and folder.path.exists():
            shutil.rmtree(folder.path, ignore_errors=True)

"""Safe output files: checked before any work, written atomically, never through a planted link.

Every file symswim writes goes through :func:`atomic_path` (or the helpers built on it): the data
go to a temporary file created *exclusively* (``O_CREAT | O_EXCL``, so a symlink or file planted
at a predictable name is never followed or overwritten) in the target's own folder, which is then
renamed over the target in one step (``os.replace``). A failure or an interrupt leaves the old
target untouched and removes the temporary file. The final file gets the permissions an ordinary
``open(path, "w")`` would give it (``0o666`` less the process umask), not ``mkstemp``'s ``0o600``.

:func:`check_output` is the pre-flight check the command line runs on every output option before
computing anything: the folder exists and accepts a new file (tried for real, so read-only file
systems and permissions are caught, also as root), the target is not a folder, and a figure's
suffix names a format matplotlib writes.

**Outputs are regular files or new names.** An output path that exists must be a regular file:
:func:`check_output` and :func:`atomic_path` refuse a device (``/dev/stdout``, ``/dev/null``),
a FIFO, a socket and a symbolic link, with one line, *without following the link* (``lstat``):
a link is neither written through nor replaced (replacing ``/dev/stdout`` by a regular file, as
root, broke the system), so give its target or a new name. Only the last component of the path
is checked; a folder on the way may be a link (``/tmp`` is one on some systems). A ``dir`` output
(a sweep's results folder) that is a link is refused likewise.

**Inputs are regular files of bounded size.** :func:`read_bytes` and :func:`read_text`, which
every reader of a user's file goes through, open the file without blocking (``O_NONBLOCK``: a
FIFO would otherwise block the open until a writer comes), check on the opened descriptor that it
is a regular file (a FIFO, ``/dev/zero``, a socket or a folder is refused) and read at most
:func:`input_limit` bytes (``SYMSWIM_INPUT_LIMIT``, default 100 MB: a protocol of about 2.6
million rows; parsing a file takes up to about 15 times its size in memory), refusing a larger
file, or one that grows past the limit while read, before reading it whole.
"""

from __future__ import annotations

import contextlib
import math
import os
import stat
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from .errors import InputError

__all__ = ["atomic_path", "atomic_write_text", "atomic_write_bytes", "save_npz", "jsonable",
           "check_output", "read_text", "read_bytes", "input_limit", "check_special",
           "FIGURE_FORMATS", "INPUT_LIMIT_DEFAULT"]

#: File suffixes matplotlib's Agg, PDF, PS, SVG and PGF back-ends write.
FIGURE_FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff",
                  "webp", "pgf", "raw", "rgba")

#: Default of :func:`input_limit` (bytes): 100 MB, a protocol CSV of about 2.6 million rows.
INPUT_LIMIT_DEFAULT = 100_000_000

_UMASK_LOCK = threading.Lock()


def _umask() -> int:
    with _UMASK_LOCK:
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def _folder(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


def check_special(path: str | Path, what: str = "", *, folder: bool = False) -> None:
    """Refuse (one-line :class:`InputError`) an output path that exists and is not a regular
    file (with ``folder``: not a folder): a device, a FIFO, a socket, a symbolic link (never
    followed: ``lstat``) or, for a file, a folder. A new name passes.

    Parameters
    ----------
    path : str or Path
        The output.
    what : str
        How the message names it (``"--out 'x.json'"``); empty: the path.
    folder : bool
        The output is a folder (a sweep's results): an existing folder passes, a file does not.

    Raises
    ------
    InputError
        The path is not a regular file (or folder) nor a new name.

    Examples
    --------
    >>> check_special("/dev/null", "--out '/dev/null'")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: cannot write --out '/dev/null': it is a character device; ...
    >>> check_special("no/such/name.json")   # a new name
    """
    what = what or repr(str(path))
    try:
        mode = os.lstat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return
    except OSError as exc:
        raise InputError(f"cannot write {what}: {exc.strerror or exc}") from None
    if stat.S_ISREG(mode) and not folder:
        return
    if stat.S_ISDIR(mode):
        if folder:
            return
        raise InputError(f"cannot write {what}: it is a folder")
    if stat.S_ISREG(mode):
        raise InputError(f"cannot write into {what}: it is a file, not a folder")
    fix = ("symswim writes no output through a link nor replaces one: give its target or a new "
           "name" if stat.S_ISLNK(mode) else
           "symswim writes only to a regular file or a new name")
    raise InputError(f"cannot write {what}: it is {_kind(mode)}; {fix}")


@contextlib.contextmanager
def atomic_path(path: str | Path, *, suffix: str | None = None) -> Iterator[Path]:
    """Context manager yielding a fresh temporary path next to ``path``; on a clean exit it
    replaces ``path`` atomically, on an exception it is removed.

    ``suffix`` (default: the target's) keeps writers that choose a format from the suffix
    (matplotlib, ``numpy.savez``) happy. Raises :class:`InputError` with one line when the
    folder does not accept the file or the target exists and is not a regular file
    (:func:`check_special`: a link is refused, not followed nor replaced).

    Parameters
    ----------
    path : str or Path
        The target.
    suffix : str, optional
        Suffix of the temporary file (default: the target's).

    Yields
    ------
    Path
        The temporary file to write (already created, empty).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> work = tempfile.TemporaryDirectory()
    >>> folder = pathlib.Path(work.name)
    >>> with atomic_path(folder / "grid.npz") as tmp:
    ...     np.savez(tmp, x=np.arange(3))
    >>> sorted(p.name for p in folder.iterdir())
    ['grid.npz']
    >>> try:
    ...     with atomic_path(folder / "grid.npz") as tmp:
    ...         raise RuntimeError("interrupted")
    ... except RuntimeError:
    ...     pass
    >>> sorted(p.name for p in folder.iterdir()), len(np.load(folder / "grid.npz")["x"])
    (['grid.npz'], 3)
    >>> work.cleanup()
    """
    path = Path(path)
    folder = _folder(path)
    check_special(path)
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.",
                                   suffix=path.suffix if suffix is None else suffix)
    except OSError as exc:
        raise InputError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        check_special(path)  # again: the writer may have taken long
        os.replace(tmp, path)
    except OSError as exc:
        raise InputError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_path`).

    Parameters
    ----------
    path : str or Path
        The target (replaced if it is a regular file; a symlink, device, FIFO or socket there
        is refused, never followed).
    data : bytes

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as work:
    ...     atomic_write_bytes(pathlib.Path(work) / "raw.bin", b"symswim").read_bytes()
    b'symswim'
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_path`).

    Parameters
    ----------
    path : str or Path
        The target.
    text : str

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as work:
    ...     atomic_write_text(pathlib.Path(work) / "A.toml", 'name = "A"').read_text()
    'name = "A"'
    """
    return atomic_write_bytes(path, text.encode("utf-8"))


def jsonable(obj):
    """``obj`` in plain JSON types: NumPy arrays and scalars become lists and Python numbers,
    tuples lists, NaN and infinities ``null`` (``None``); anything else is returned as it is.

    Parameters
    ----------
    obj : object
        Dicts, lists and tuples are converted element by element.

    Returns
    -------
    object

    Examples
    --------
    >>> jsonable({"x": np.array([1.0, np.nan]), "n": np.int64(3), "ok": np.bool_(True)})
    {'x': [1.0, None], 'n': 3, 'ok': True}
    """
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def input_limit() -> int:
    """The largest input file symswim reads, in bytes: ``SYMSWIM_INPUT_LIMIT`` when set, else
    :data:`INPUT_LIMIT_DEFAULT` (100 MB).

    Returns
    -------
    int

    Raises
    ------
    InputError
        ``SYMSWIM_INPUT_LIMIT`` is set but not a positive number.

    Examples
    --------
    >>> input_limit() == INPUT_LIMIT_DEFAULT or "SYMSWIM_INPUT_LIMIT" in os.environ
    True
    """
    env = os.environ.get("SYMSWIM_INPUT_LIMIT")
    if not env:
        return INPUT_LIMIT_DEFAULT
    try:
        value = float(env)
    except ValueError:
        value = math.nan
    if not (value >= 1 and math.isfinite(value)):
        raise InputError(f"SYMSWIM_INPUT_LIMIT must be a positive number of bytes, got {env!r}")
    return int(value)


_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISLNK, "a symbolic link"),
          (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"))


def _kind(mode: int) -> str:
    """What a file of ``mode`` is, for the messages ("a FIFO (named pipe)")."""
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def _limit_message(name: str, limit: int) -> str:
    return (f"{name} is larger than the input limit of {limit / 1e6:.3g} MB "
            f"(SYMSWIM_INPUT_LIMIT, in bytes, raises it)")


def read_bytes(path: str | Path, what: str = "", *, max_bytes: int | None = None) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``, with a one-line
    :class:`~symswim.errors.InputError` for anything else.

    The file is opened without blocking (``O_NONBLOCK``: a FIFO does not wait for a writer),
    then the opened descriptor must be a regular file (a FIFO, a device such as ``/dev/zero``,
    a socket or a folder is refused) no larger than the limit; at most ``max_bytes + 1`` bytes
    are read, so a file that grows while it is read is refused too.

    Parameters
    ----------
    path : str or Path
    what : str
        What the file is, for the messages (``"rig file"``); empty: the path alone.
    max_bytes : int, optional
        The limit (default :func:`input_limit`).

    Returns
    -------
    bytes

    Raises
    ------
    InputError
        The file cannot be opened, is not a regular file, or is larger than the limit.

    Examples
    --------
    >>> read_bytes("/dev/zero", "rig file")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: cannot read rig file '/dev/zero': it is a character device, ...
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as work:
    ...     f = pathlib.Path(work, "p.csv")
    ...     _ = f.write_bytes(b"t_s,Bx_T,By_T,Bz_T\\n")
    ...     read_bytes(f, "protocol", max_bytes=8)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: protocol '...p.csv' is larger than the input limit of 8e-06 MB ...
    """
    path = Path(path)
    name = f"{what} {str(path)!r}" if what else repr(str(path))
    limit = input_limit() if max_bytes is None else int(max_bytes)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise InputError(f"cannot read {name}: {exc.strerror or exc}") from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode) or st.st_size > limit:
        os.close(fd)
        if st.st_size > limit and stat.S_ISREG(st.st_mode):
            raise InputError(_limit_message(name, limit))
        raise InputError(f"cannot read {name}: it is {_kind(st.st_mode)}, not a regular file")
    with os.fdopen(fd, "rb") as f:
        try:
            data = f.read(limit + 1)
        except OSError as exc:
            raise InputError(f"cannot read {name}: {exc.strerror or exc}") from None
    if len(data) > limit:  # grew while read, or a size the file system does not report
        raise InputError(_limit_message(name, limit))
    return data


def read_text(path: str | Path, what: str = "", *, note: str = "",
              max_bytes: int | None = None) -> str:
    """The text of a UTF-8 file, read by :func:`read_bytes` (a regular file within the input
    limit), with a one-line :class:`~symswim.errors.InputError` for a file that cannot be read
    or is not UTF-8 text.

    Parameters
    ----------
    path : str or Path
    what : str
        What the file is, for the messages (``"group file"``: "cannot read group file
        'x.toml': ..."); empty: the path alone.
    note : str
        Appended to the not-UTF-8 message (e.g. ``"; a swimmer file is TOML"``).
    max_bytes : int, optional
        The size limit (default :func:`input_limit`).

    Returns
    -------
    str
        The whole text (the file is read once).

    Raises
    ------
    InputError
        The file cannot be read, is not a regular file within the limit, or is not UTF-8 text.

    Examples
    --------
    >>> read_text("no/such/file.csv", "step-out file")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: cannot read step-out file 'no/such/file.csv': No such file ...
    """
    path = Path(path)
    data = read_bytes(path, what, max_bytes=max_bytes)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        name = f"{what} {str(path)!r}" if what else repr(str(path))
        raise InputError(f"{name} is not UTF-8 text (byte {exc.start}){note}") from None
    return text.replace("\r\n", "\n").replace("\r", "\n")  # universal newlines, as open()


def save_npz(path: str | Path, **arrays) -> Path:
    """Write ``arrays`` to the NumPy archive ``path`` atomically (see :func:`atomic_path`).

    Parameters
    ----------
    path : str or Path
        The target (replaced if it exists).
    **arrays : array_like
        The arrays, by the name they get in the archive.

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as work:
    ...     target = save_npz(pathlib.Path(work) / "grid.npz", Ma=[0.0, 0.5], count=[2, 4])
    ...     sorted(np.load(target).files), np.load(target)["count"].tolist()
    (['Ma', 'count'], [2, 4])
    """
    path = Path(path)
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez(tmp, **arrays)
    return path


def _probe_folder(folder: Path, what: str) -> None:
    if not folder.exists():
        raise InputError(f"cannot write {what}: the folder {str(folder)!r} does not exist")
    if not folder.is_dir():
        raise InputError(f"cannot write {what}: {str(folder)!r} is not a folder")
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".symswim-probe.")
    except OSError as exc:
        raise InputError(f"cannot write {what}: {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(tmp)


def check_output(path: str | Path, kind: str = "file", *, option: str = "") -> Path:
    """Check, before any work, that ``path`` can be written; one-line :class:`InputError` if not.

    Parameters
    ----------
    path : str or Path
        The output the user asked for.
    kind : {"file", "figure", "npz", "dir"}
        ``figure``: the suffix must be a format of :data:`FIGURE_FORMATS`; ``npz``: the suffix
        must be ``.npz`` (numpy would append it otherwise); ``dir``: a folder that is created
        if missing (its nearest existing ancestor must accept it), never an existing file.
    option : str
        The option's name, for the message (``--plot``).

    Returns
    -------
    Path
        ``path`` (nothing is written; a ``dir`` is not created yet).

    Raises
    ------
    InputError
        The path cannot be written, with the reason.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> work = tempfile.TemporaryDirectory()
    >>> folder = pathlib.Path(work.name)
    >>> check_output(folder / "regimes.png", "figure", option="--plot").name
    'regimes.png'
    >>> check_output(folder / "regimes.txt", "figure", option="--plot")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: cannot write --plot '...regimes.txt': the suffix must name ... .txt
    >>> check_output(folder / "missing" / "out.json", option="--out")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: cannot write --out '...out.json': the folder ... does not exist
    >>> work.cleanup()
    """
    path = Path(path)
    what = f"{option} {str(path)!r}".strip() if option else repr(str(path))
    if str(path) == "":
        raise InputError(f"{option or 'the output'}: empty path")
    if kind == "dir":
        check_special(path, what, folder=True)
        probe = path
        while not probe.exists():
            probe = _folder(probe)
            if probe == probe.parent and not probe.exists():  # pragma: no cover
                break
        _probe_folder(probe, what)
        return path
    check_special(path, what)
    suffix = path.suffix.lower().lstrip(".")
    if kind == "figure" and suffix not in FIGURE_FORMATS:
        raise InputError(f"cannot write {what}: the suffix must name a figure format "
                         f"({', '.join(FIGURE_FORMATS[:6])}, ...), got "
                         f"{('.' + suffix) if suffix else 'none'}")
    if kind == "npz" and suffix != "npz":
        raise InputError(f"cannot write {what}: the file name must end in .npz")
    _probe_folder(_folder(path), what)
    return path

"""All-or-nothing writing of a set of output files.

:class:`AtomicFileSet` hands out temporary paths next to the final ones; only
when every file has been written (the ``with`` block ends without an exception)
are they renamed into place with :func:`os.replace`.  A failure anywhere removes
the temporary files and leaves whatever was already in the folder untouched.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path
from types import TracebackType

__all__ = ["AtomicFileSet"]


class AtomicFileSet:
    """Context manager writing several files into ``directory`` atomically.

    Parameters
    ----------
    directory : str or Path
        Output folder, created if missing.

    Examples
    --------
    >>> with AtomicFileSet(outdir) as files:            # doctest: +SKIP
    ...     np.savetxt(files.temporary("a.csv"), data)
    >>> files.written["a.csv"]                          # doctest: +SKIP
    PosixPath('.../a.csv')
    """

    def __init__(self, directory: str | os.PathLike) -> None:
        self.directory = Path(directory)
        self._pending: dict[str, Path] = {}
        #: final name -> final path, filled when the block succeeds
        self.written: dict[str, Path] = {}

    def __enter__(self) -> AtomicFileSet:
        self.directory.mkdir(parents=True, exist_ok=True)
        return self

    def temporary(self, name: str) -> Path:
        """A new temporary path in the folder that becomes ``name`` on success.

        Parameters
        ----------
        name : str
            Final file name (no folders).
        """
        if Path(name).name != name:
            raise ValueError(f"output file name {name!r} must not contain a folder")
        if name in self._pending:
            raise ValueError(f"output file {name!r} requested twice")
        while True:
            tmp = self.directory / f".{name}.{secrets.token_hex(6)}.tmp"
            try:
                # mode 0o666 minus the umask, like a plainly created file
                # (tempfile.mkstemp would make it private, 0o600)
                fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            except FileExistsError:
                continue
            os.close(fd)
            self._pending[name] = tmp
            return tmp

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        try:
            if exc_type is None:
                for name, tmp in self._pending.items():
                    final = self.directory / name
                    os.replace(tmp, final)
                    self.written[name] = final
        finally:
            for tmp in self._pending.values():
                if tmp.exists():
                    tmp.unlink()
            self._pending.clear()

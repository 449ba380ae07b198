"""An emulated serial device on a pseudo-terminal: the pty, its optional link, its thread.

A subclass serves the master side in :meth:`PtyDevice._serve`, returning once
``self._stopping`` is set or ``self._wake_r`` turns readable (:meth:`PtyDevice.stop` writes
to it). The slave (``/dev/pts/N``, raw mode) is what a master opens: :attr:`device`, or the
symlink ``link_path`` when one is given.
"""

from __future__ import annotations

import contextlib
import errno
import os
import threading
import tty
from types import TracebackType
from typing import Self

from hexa.errors import TransportError


class PtyDevice:
    """A device behind a pty, served by a thread of its own between start and stop.

    ``lock`` is held while the device handles a request: take it to inspect or change the
    device's state from another thread.
    """

    thread_name = "hexa-pty-device"

    def __init__(self, link_path: str | None = None) -> None:
        self.link_path = link_path
        self.lock = threading.Lock()
        self.device: str | None = None
        """The slave device (``/dev/pts/N``) while serving."""
        self._master = self._slave = -1
        self._wake_r = self._wake_w = -1
        self._thread: threading.Thread | None = None
        self._stopping = threading.Event()

    def start(self) -> None:
        """Open the pty, make the link, start serving. Raises :class:`TransportError` naming
        the link path when it cannot be created (exists as a regular file, missing directory)."""
        if self._thread is not None:
            return
        master, slave = os.openpty()
        tty.setraw(slave)
        os.set_blocking(master, False)
        device = os.ttyname(slave)
        if self.link_path is not None:
            try:
                _make_link(device, self.link_path)
            except OSError as exc:
                os.close(master)
                os.close(slave)
                message = f"cannot create link: {exc.strerror}"
                raise TransportError(message, port=self.link_path) from None
        self._master, self._slave, self.device = master, slave, device
        self._wake_r, self._wake_w = os.pipe()
        self._stopping.clear()
        self._thread = threading.Thread(target=self._serve, name=self.thread_name, daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop serving, close the pty and remove the link; idempotent."""
        if self._thread is None:
            return
        self._stopping.set()
        os.write(self._wake_w, b"\0")
        self._thread.join()
        self._thread = None
        for fd in (self._master, self._slave, self._wake_r, self._wake_w):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._master = self._slave = self._wake_r = self._wake_w = -1
        link = self.link_path
        with contextlib.suppress(OSError):
            if link is not None and os.path.islink(link) and os.readlink(link) == self.device:
                os.unlink(link)
        self.device = None

    def __enter__(self) -> Self:
        self.start()
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.stop()

    def _serve(self) -> None:
        raise NotImplementedError

    def _send(self, data: bytes) -> None:
        # OSError (full buffer included): nobody drains the line; the bytes are lost
        with contextlib.suppress(OSError):
            os.write(self._master, data)


def _make_link(device: str, link_path: str) -> None:
    """Point ``link_path`` at ``device``, replacing a stale symlink but never a real file."""
    if os.path.lexists(link_path) and not os.path.islink(link_path):
        raise FileExistsError(errno.EEXIST, "exists and is not a symlink")
    tmp = f"{link_path}.{os.getpid()}.tmp"
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)
    os.symlink(device, tmp)
    os.replace(tmp, link_path)

"""An asyncio server in a daemon thread of its own, for the view's and the Foxglove guard's
servers: started and waited for, its bind error raised in the caller, stopped on close."""

from __future__ import annotations

import asyncio
import threading

__all__ = ["ServerThread"]


class ServerThread:
    """A base whose :meth:`_main` serves (in the thread's loop) until :meth:`close`.

    A subclass calls :meth:`_start` last in its constructor; its ``_main`` binds, then awaits
    :meth:`_until_closed`. An error before that (a port taken) is raised by ``_start``.
    """

    def _start(self, name: str, where: str) -> None:
        """Run :meth:`_main` in a thread called ``name``; ``OSError`` if it cannot serve."""
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._stop: asyncio.Event | None = None
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()
        self._ready.wait(30)
        if self._error is not None:
            raise OSError(f"cannot serve {where}: {self._error}") from None

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_until_complete(self._main())
        except BaseException as exc:  # reported to the constructor
            self._error = exc
            self._ready.set()

    async def _main(self) -> None:
        """Bind and serve; await :meth:`_until_closed` once bound."""
        raise NotImplementedError

    async def _until_closed(self) -> None:
        """Tell the constructor the server is up, then wait for :meth:`close`."""
        self._stop = asyncio.Event()
        self._ready.set()
        await self._stop.wait()

    def close(self) -> None:
        """Stop serving; idempotent."""
        if self._stop is not None and self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._stop.set)
            self._thread.join(10)
        self._stop = None

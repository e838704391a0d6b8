"""A guard in front of the Foxglove SDK's WebSocket server, for the checks the SDK has no hook for.

``foxglove.start_server`` checks only a handshake's subprotocol: it has no option or callback
for ``Host``, ``Origin`` or a token. So the SDK's server is started on a free loopback port
with TLS, under a certificate made for this run (:func:`run_certificate`) that nothing trusts
but this guard: a page in a browser that finds that port cannot finish the TLS handshake (a
browser lets no page accept an unknown certificate, and the server speaks only ``wss://``).
:class:`Guard` serves the address and port asked for, checks every handshake
(:class:`~habsom.live.access.Access`), refuses with 403, and relays each accepted client to
the SDK's server over its own connection, message for message, in both directions (the SDK
still keeps each client's subscriptions and drops the oldest messages of a slow one).
"""

from __future__ import annotations

import asyncio
import datetime
import ipaddress
import ssl
import time
from collections.abc import Callable
from http import HTTPStatus
from typing import Any

from habsom.live._serving import ServerThread
from habsom.live.access import Access

__all__ = ["DRAIN_S", "SUBPROTOCOL", "Guard", "run_certificate"]

#: The Foxglove WebSocket protocol's subprotocol, as the SDK names it.
SUBPROTOCOL = "foxglove.sdk.v1"
_UPSTREAM = "127.0.0.1"
#: Seconds a closing guard waits for its relays to pass on what they have.
DRAIN_S = 2.0


def run_certificate() -> tuple[bytes, bytes]:
    """A self-signed certificate for ``127.0.0.1`` and its key (PEM; the key PKCS#8), valid
    two days, made now: the SDK's server shows it and the guard trusts only it."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    key = ec.generate_private_key(ec.SECP256R1())
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "habsom foxglove (this run)")])
    now = datetime.datetime.now(datetime.UTC)
    san = x509.SubjectAlternativeName([x509.IPAddress(ipaddress.ip_address(_UPSTREAM))])
    cert = (
        x509.CertificateBuilder()
        .subject_name(name)
        .issuer_name(name)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=2))
        .add_extension(san, critical=False)
        .sign(key, hashes.SHA256())
    )
    pem = cert.public_bytes(serialization.Encoding.PEM)
    private = key.private_bytes(
        serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption()
    )
    return pem, private


class Guard(ServerThread):
    """Serve ``access.host``, check each handshake, relay to ``wss://127.0.0.1:upstream_port``.

    Parameters
    ----------
    access : Access
        The rules (its port: the one to bind; 0: any free one).
    upstream_port : int
        The SDK's server.
    certificate : bytes
        The SDK's server's certificate (PEM), the only one trusted upstream.

    Raises
    ------
    OSError
        The port cannot be bound.
    """

    def __init__(self, access: Access, *, upstream_port: int, certificate: bytes) -> None:
        self.access = access
        self._upstream = f"wss://{_UPSTREAM}:{upstream_port}"
        self._ssl = ssl.create_default_context(cadata=certificate.decode("ascii"))
        self._relays: set[asyncio.Task[Any]] = set()
        self._last_sent = time.monotonic()
        self._start("habsom-foxglove", f"Foxglove on {access.host}:{access.port}")

    @property
    def port(self) -> int:
        """The port served."""
        return self.access.port

    async def _main(self) -> None:
        from websockets.asyncio.server import serve
        from websockets.typing import Subprotocol

        def process_request(connection: Any, request: Any) -> Any:
            refused = self.access.refusal(request.headers, request.path)
            if refused is not None:
                return connection.respond(HTTPStatus.FORBIDDEN, refused)
            return None

        async with serve(
            self._relay,
            self.access.host,
            self.access.port,
            process_request=process_request,
            subprotocols=[Subprotocol(SUBPROTOCOL)],
            compression=None,
        ) as srv:
            self.access = self.access.bound(int(next(iter(srv.sockets)).getsockname()[1]))
            await self._until_closed()
            if self._relays:  # what the sdk's server sent before it stopped still arrives
                await asyncio.wait(list(self._relays), timeout=DRAIN_S)

    async def _relay(self, down: Any) -> None:
        task = asyncio.current_task()
        assert task is not None
        self._relays.add(task)
        try:
            await self._relay_to(down)
        finally:
            self._relays.discard(task)

    async def _relay_to(self, down: Any) -> None:
        from websockets.asyncio.client import connect
        from websockets.typing import Subprotocol

        async with connect(
            self._upstream,
            ssl=self._ssl,
            subprotocols=[Subprotocol(SUBPROTOCOL)],
            compression=None,
            max_size=None,  # the SDK's own messages
            open_timeout=10,
        ) as up:
            pipes = [
                asyncio.create_task(_pipe(down, up)),
                asyncio.create_task(_pipe(up, down, self._sent)),
            ]
            await asyncio.wait(pipes, return_when=asyncio.FIRST_COMPLETED)
            for task in pipes:
                task.cancel()
            await down.close(1001 if up.close_code is not None else 1000)

    def _sent(self) -> None:
        self._last_sent = time.monotonic()

    def settle(self, quiet_s: float = 0.1) -> None:
        """Wait (at most :data:`DRAIN_S` seconds) until nothing has been relayed for
        ``quiet_s``: what the sdk's server has queued has then reached the clients."""
        deadline = time.monotonic() + DRAIN_S
        while self._relays and time.monotonic() < deadline:
            if time.monotonic() - self._last_sent >= quiet_s:
                return
            time.sleep(quiet_s / 4)

    def close(self) -> None:
        """Stop serving, closing every client (after relaying, for at most :data:`DRAIN_S`
        seconds, what the sdk's server has sent, when it has stopped first); idempotent."""
        super().close()


async def _pipe(src: Any, dst: Any, sent: Callable[[], None] = lambda: None) -> None:
    """Every message of ``src`` to ``dst``, until either closes (``sent`` after each)."""
    from websockets.exceptions import ConnectionClosed

    try:
        async for message in src:
            await dst.send(message)
            sent()
    except ConnectionClosed:
        return

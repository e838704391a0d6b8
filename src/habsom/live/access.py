"""Who may read a server of this machine: the ``Host``, ``Origin`` and token rules of the view
and Foxglove.

A browser lets any page open a WebSocket to ``127.0.0.1``, and a DNS name an attacker
controls can be made to resolve to it (DNS rebinding); neither is stopped by binding
loopback. So each request is checked before it is answered:

- ``Host`` names this server: the bound address, ``localhost``, ``127.0.0.1`` or ``[::1]``,
  with the bound port (anything else is a page that reached us under a foreign name);
- ``Origin``, when a browser sends one, is a page of this server (``http://`` one of those
  names and the bound port) or one of the few origins the server is told to trust (the
  Foxglove app's);
- the token, where there is one, is in the URL's query (``?token=...``).

A server bound to another address than loopback (``allow_remote``) cannot know every name
other machines reach it by, so it accepts any ``Host`` and always needs a token (made here
when none is given): a page that does not know the token reads nothing.
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets
import socket
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from urllib.parse import parse_qs, urlsplit

from habsom.errors import ParameterError

__all__ = ["LOCAL_NAMES", "Access", "is_loopback", "new_token", "remote_warning", "url_host"]

#: The names of this machine a local page may use in ``Host`` and ``Origin``.
LOCAL_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})


def is_loopback(host: str) -> bool:
    """Whether ``host`` is an address (or ``localhost``) only this machine reaches."""
    name = host.strip("[]").lower()
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def url_host(host: str) -> str:
    """``host`` as a URL names it: this machine's name for an address that binds every
    interface (``0.0.0.0``, ``::``), an IPv6 address in brackets."""
    if host in ("0.0.0.0", "::", ""):
        host = socket.gethostname()
    return f"[{host}]" if ":" in host else host


def remote_warning(host: str) -> str | None:
    """What to tell a user whose server binds ``host``: nothing for loopback."""
    if is_loopback(host):
        return None
    return (
        f"warning: {host} serves every machine that reaches this one; only a client with the "
        "token in its URL reads the robot (keep the URL private)"
    )


def new_token() -> str:
    """A fresh random token (URL-safe, 128 bits)."""
    return secrets.token_urlsafe(16)


def _host_port(value: str) -> tuple[str, int | None] | None:
    """``Host``'s name (lower case, IPv6 without brackets) and port (``None``: none given);
    ``None`` when it is not a host."""
    value = value.strip().lower()
    if value.startswith("["):
        name, sep, rest = value[1:].partition("]")
        if not sep or (rest and not rest.startswith(":")):
            return None
        port = rest[1:]
    else:
        name, _, port = value.partition(":")
    if not name or (port and not port.isdigit()):
        return None
    return name, int(port) if port else None


def _values(headers: Mapping[str, str], name: str) -> list[str]:
    """Every value of header ``name`` (a request may repeat one: ``websockets``' headers
    keep them all)."""
    get_all = getattr(headers, "get_all", None)
    if get_all is not None:
        return list(get_all(name))
    return [v for k, v in headers.items() if k.lower() == name.lower()]


@dataclass(frozen=True)
class Access:
    """The rules of one server (see the module's text).

    Attributes
    ----------
    host : str
        The address bound.
    port : int
        The port bound (set once bound; 0 before).
    token : str, optional
        Needed in the URL's query as ``token=...``; always set when ``remote``.
    remote : bool
        Bound to an address other machines reach (any ``Host``; the token is the guard).
    origins : frozenset of str
        Origins accepted beside the server's own pages (``scheme://host[:port]``, lower case).
    """

    host: str = "127.0.0.1"
    port: int = 0
    token: str | None = None
    remote: bool = False
    origins: frozenset[str] = frozenset()

    @classmethod
    def of(
        cls,
        host: str,
        *,
        allow_remote: bool = False,
        token: str | None = None,
        origins: Iterable[str] = (),
    ) -> Access:
        """The rules of a server binding ``host``.

        Raises
        ------
        ParameterError
            ``host`` is not loopback and ``allow_remote`` is not set; an empty token.
        """
        remote = not is_loopback(host)
        if remote and not allow_remote:
            raise ParameterError(
                f"host={host} serves other machines, and any web page shown there could read "
                "the robot: ask for it with `allow_remote`, which then needs a token in the URL"
            )
        if token is not None and not token.strip():
            raise ParameterError("token: give a non-empty token (or none)")
        if remote and token is None:
            token = new_token()
        return cls(host, 0, token, remote, frozenset(o.lower().rstrip("/") for o in origins))

    def bound(self, port: int) -> Access:
        """The same rules, on the port bound."""
        return Access(self.host, port, self.token, self.remote, self.origins)

    def query(self) -> str:
        """What a URL of this server carries: ``?token=...``, or nothing."""
        return f"?token={self.token}" if self.token else ""

    def _names(self) -> frozenset[str]:
        return LOCAL_NAMES | {self.host.strip("[]").lower()}

    def _is_ours(self, name: str, port: int | None) -> bool:
        return (port or 80) == self.port and (self.remote or name in self._names())

    def refusal(self, headers: Mapping[str, str], path: str, *, data: bool = True) -> str | None:
        """Why a request is refused (403), or ``None`` when it may be answered.

        Parameters
        ----------
        headers : mapping
            The request's headers (``Host``, ``Origin``).
        path : str
            The request's path with its query (the token's place).
        data : bool, default=True
            Whether the path gives data (the token is asked only there).
        """
        hosts, origins = _values(headers, "Host"), _values(headers, "Origin")
        host = _host_port(hosts[0]) if len(hosts) == 1 else None
        if host is None or not self._is_ours(*host):
            return "this server answers only under its own address\n"
        if len(origins) > 1 or (origins and not self._origin_ok(origins[0], host[0])):
            return "pages of other sites may not read this server\n"
        if data and self.token is not None:
            given = parse_qs(urlsplit(path).query).get("token", [""])[0]
            if not hmac.compare_digest(given.encode(), self.token.encode()):
                return "this server needs its token in the URL (?token=...)\n"
        return None

    def _origin_ok(self, origin: str, host_name: str) -> bool:
        origin = origin.strip().lower().rstrip("/")
        if origin in self.origins:
            return True
        try:
            parts = urlsplit(origin)
            port = parts.port
        except ValueError:
            return False
        name = parts.hostname or ""
        if parts.scheme != "http" or parts.path or not name:
            return False
        if self.remote:  # a page of this server, under the name the request used
            return name == host_name and (port or 80) == self.port
        return self._is_ours(name, port)

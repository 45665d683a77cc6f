"""The panel on a network: a secret token in the URL, checked by a tiny reverse proxy.

viser 1.1 has no authentication and no public hook for one (its ``process_request`` serves the
static client and is not configurable), so a panel reachable from other machines runs viser on
loopback (a free port) and puts this proxy on the requested ``--host``/``--port``. The proxy is
a byte pipe that authenticates each TCP connection by its first HTTP request, Jupyter-style:

- ``?token=T`` on a page request: answered with a redirect to the same path without the token
  and a cookie ``fsm_balance_token_<port>=T`` (HttpOnly, SameSite=Strict), so the browser's
  later requests (the client's scripts, the websocket upgrade) carry it;
- ``?token=T`` on a websocket upgrade, or the cookie on any request: piped to viser unchanged;
- anything else: ``403 Forbidden`` and the connection closed, before viser sees a byte.

Later requests on an authenticated keep-alive connection are not re-checked: they come from
the same client over the same socket. Tokens are compared with :func:`hmac.compare_digest`.
The token is not TLS: on an untrusted network, tunnel the loopback panel (``ssh -L``) instead.
"""

from __future__ import annotations

import asyncio
import hmac
import secrets
import threading
from http.cookies import CookieError, SimpleCookie
from urllib.parse import parse_qsl, urlencode, urlsplit

HEAD_LIMIT = 64 * 1024  # [bytes] longest request head accepted
HEAD_TIMEOUT = 10.0  # [s] to send the request head
CHUNK = 64 * 1024  # [bytes] per read while piping


def new_token() -> str:
    """A fresh secret: 32 random bytes, URL-safe."""
    return secrets.token_urlsafe(32)


class TokenProxy:
    """Listen on ``host:port``; pipe authenticated connections to ``127.0.0.1:upstream_port``."""

    def __init__(self, host: str, port: int, upstream_port: int, token: str) -> None:
        self.host, self.requested_port, self.upstream_port, self.token = host, int(port), int(upstream_port), token
        self.port = 0  # bound port, after start()
        self._loop = asyncio.new_event_loop()
        self._server: asyncio.base_events.Server | None = None
        self._thread: threading.Thread | None = None

    @property
    def cookie_name(self) -> str:
        return f"fsm_balance_token_{self.port}"  # cookies ignore ports: one name per panel

    def start(self) -> None:
        """Bind (raises :class:`OSError` when the address or port is unavailable), then serve in a thread."""
        self._server = self._loop.run_until_complete(
            asyncio.start_server(self._handle, self.host, self.requested_port, limit=HEAD_LIMIT))
        self.port = int(self._server.sockets[0].getsockname()[1])
        self._thread = threading.Thread(target=self._loop.run_forever, name="fsm_balance-token-proxy", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        if self._thread is None:
            return
        server = self._server

        async def close() -> None:
            if server is not None:
                server.close()
            self._loop.stop()

        asyncio.run_coroutine_threadsafe(close(), self._loop)
        self._thread.join(2.0)
        self._thread = None

    def _authorised(self, target: str, cookie_header: str) -> tuple[bool, bool]:
        """(token in the query, token in the cookie), each checked in constant time."""
        query = dict(parse_qsl(urlsplit(target).query))
        in_query = hmac.compare_digest(query.get("token", ""), self.token)
        in_cookie = False
        try:
            morsel = SimpleCookie(cookie_header).get(self.cookie_name)
        except CookieError:
            morsel = None
        if morsel is not None:
            in_cookie = hmac.compare_digest(morsel.value, self.token)
        return in_query, in_cookie

    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        try:
            head = await asyncio.wait_for(reader.readuntil(b"\r\n\r\n"), HEAD_TIMEOUT)
        except (asyncio.IncompleteReadError, asyncio.LimitOverrunError, asyncio.TimeoutError, ConnectionError):
            writer.close()
            return
        lines = head.decode("latin-1").split("\r\n")
        parts = lines[0].split(" ")
        target = parts[1] if len(parts) == 3 else ""
        headers = {k.strip().lower(): v.strip() for k, _, v in (line.partition(":") for line in lines[1:] if line)}
        in_query, in_cookie = self._authorised(target, headers.get("cookie", ""))
        upgrade = headers.get("upgrade", "").lower() == "websocket"
        if not (in_query or in_cookie):
            await _reply(writer, "403 Forbidden", b"this panel needs its token: open the URL it printed (.../?token=...)\n")
        elif in_query and not upgrade:
            await _reply(writer, "302 Found", b"", {"Location": _without_token(target),
                                                    "Set-Cookie": f"{self.cookie_name}={self.token}; Path=/; HttpOnly; SameSite=Strict"})
        else:
            await self._pipe(head, reader, writer)

    async def _pipe(self, head: bytes, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        try:
            up_reader, up_writer = await asyncio.open_connection("127.0.0.1", self.upstream_port)
        except OSError:
            await _reply(writer, "502 Bad Gateway", b"the panel is not running\n")
            return
        up_writer.write(head)
        await asyncio.gather(_copy(reader, up_writer), _copy(up_reader, writer))


async def _copy(src: asyncio.StreamReader, dst: asyncio.StreamWriter) -> None:
    try:
        while data := await src.read(CHUNK):
            dst.write(data)
            await dst.drain()
    except ConnectionError:
        pass
    finally:
        dst.close()


async def _reply(writer: asyncio.StreamWriter, status: str, body: bytes, headers: dict[str, str] | None = None) -> None:
    extra = "".join(f"{k}: {v}\r\n" for k, v in (headers or {}).items())
    writer.write(f"HTTP/1.1 {status}\r\nContent-Type: text/plain; charset=utf-8\r\nContent-Length: {len(body)}\r\n"
                 f"{extra}Connection: close\r\n\r\n".encode() + body)
    try:
        await writer.drain()
    except ConnectionError:
        pass
    writer.close()


def _without_token(target: str) -> str:
    parts = urlsplit(target)
    query = urlencode([(k, v) for k, v in parse_qsl(parts.query) if k != "token"])
    return (parts.path or "/") + (f"?{query}" if query else "")

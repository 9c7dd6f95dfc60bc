"""The explorer's local server: Panel's Bokeh server, one :class:`Explorer` per session.

Every request's ``Host`` header, and its ``Origin`` when it has one, must name the explorer's
own address (:func:`allowed_hosts`, :func:`request_allowed`; checked by the server itself for
every request, the page and the WebSocket alike, before Bokeh sees it): a page of another site
whose name resolves to 127.0.0.1 (DNS rebinding: ``Host`` and ``Origin`` both
``evil.example:PORT``) gets ``403`` and no session. Bound to ``0.0.0.0`` (``--address``, every
interface, on purpose) any name is accepted.
"""

from __future__ import annotations

import logging
import socket
import sys
from typing import TYPE_CHECKING, TextIO
from urllib.parse import urlsplit

from ..errors import InputError
from ..swimmer import Swimmer

if TYPE_CHECKING:
    from bokeh.server.server import Server

__all__ = ["serve", "free_port", "make_server", "allowed_hosts", "request_allowed",
           "guard_hosts", "WEBSOCKET_MAX_MESSAGE"]

#: The largest WebSocket message the server takes (bytes): 64 MiB, so that an upload of up to
#: about 45 MB (sent base64-encoded) reaches the server and is refused with a message
#: (:data:`symswim.explore.diagram.UPLOAD_LIMIT`) instead of closing the connection (Bokeh's
#: default, 20 MiB, closed it for a 30 MB file, and the page showed nothing).
WEBSOCKET_MAX_MESSAGE = 64 * 2**20

log = logging.getLogger("symswim.explore")


def allowed_hosts(address: str, port: int) -> frozenset[str] | None:
    """The ``host:port`` names a request may use for an explorer bound to ``address:port``
    (``localhost``, ``127.0.0.1`` and the address itself); ``None`` (any) for ``0.0.0.0``.

    Examples
    --------
    >>> sorted(allowed_hosts("127.0.0.1", 5006))
    ['127.0.0.1:5006', 'localhost:5006']
    >>> allowed_hosts("0.0.0.0", 5006) is None
    True
    """
    if address in ("0.0.0.0", "::", ""):
        return None
    names = {address.lower(), "localhost", "127.0.0.1"}
    return frozenset(f"{n}:{int(port)}" for n in names) | (
        frozenset(names) if int(port) == 80 else frozenset())


def request_allowed(host: str | None, origin: str | None, allowed) -> bool:
    """Whether a request with these ``Host`` and ``Origin`` headers may reach the explorer:
    the host must be one of ``allowed`` (:func:`allowed_hosts`), and so must the origin's,
    when there is an origin (a browser sends one with every WebSocket and cross-site request;
    ``null`` is refused).

    Examples
    --------
    >>> ok = allowed_hosts("127.0.0.1", 5006)
    >>> request_allowed("127.0.0.1:5006", "http://localhost:5006", ok)
    True
    >>> request_allowed("evil.example:5006", "http://evil.example:5006", ok)   # rebinding
    False
    >>> request_allowed("127.0.0.1:5006", "http://evil.example", ok)
    False
    """
    if allowed is None:
        return True
    if not host or host.lower() not in allowed:
        return False
    if origin is None:
        return True
    parts = urlsplit(origin)
    return parts.scheme in ("http", "https") and parts.netloc.lower() in allowed


def guard_hosts(app, allowed) -> None:
    """Make the Tornado application ``app`` answer ``403`` to every request that
    :func:`request_allowed` refuses, before any of its handlers (the page, the WebSocket,
    the static files) runs.

    Examples
    --------
    >>> import tornado.web
    >>> app = tornado.web.Application([])
    >>> guard_hosts(app, allowed_hosts("127.0.0.1", 5006))
    >>> app.find_handler.__name__
    'find_handler'
    """
    import tornado.web  # deferred: tornado comes with bokeh, loaded on use

    find = app.find_handler

    def find_handler(request, **kw):
        host, origin = request.host, request.headers.get("Origin")
        if request_allowed(host, origin, allowed):
            return find(request, **kw)
        log.warning("refused a request for %r (Host %r, Origin %r): not this explorer's "
                    "address", request.path, host, origin)
        return app.get_handler_delegate(request, tornado.web.ErrorHandler,
                                        {"status_code": 403})
    app.find_handler = find_handler


def free_port(address: str = "127.0.0.1") -> int:
    """A port that is free on ``address`` now (the OS picks it).

    Parameters
    ----------
    address : str

    Returns
    -------
    int

    Examples
    --------
    >>> 1024 <= free_port() <= 65535
    True
    """
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((address, 0))
        return int(s.getsockname()[1])


def make_server(swimmer: Swimmer, *, port: int = 5006,
                address: str = "127.0.0.1") -> Server:
    """A (not yet started) Bokeh server of the explorer for ``swimmer`` on ``address:port``
    (``port = 0``: a free one). Raises :class:`InputError` if the port cannot be bound (checked
    before Panel is imported, so that the error comes at once).

    Parameters
    ----------
    swimmer : Swimmer
    port : int
    address : str
        An IPv4 address or a host name (``"0.0.0.0"``: every interface, any origin).

    Returns
    -------
    bokeh.server.server.Server
        Call ``start()`` and run its ``io_loop`` (as :func:`serve` does).

    Raises
    ------
    InputError
        A port out of range or taken, an IPv6 literal, or no Panel installed.

    Examples
    --------
    The options are checked before anything is bound (building a server binds its port, so the
    example stops there):

    >>> from symswim import load_swimmer
    >>> make_server(load_swimmer("A"), port=70000)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --port must be in [0, 65535], got 70000
    >>> make_server(load_swimmer("A"), address="::1")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --address must be an IPv4 address or a host name, got '::1'
    """
    if not (0 <= int(port) <= 65535):
        raise InputError(f"--port must be in [0, 65535], got {port}")
    if ":" in address:  # Bokeh's origin check does not take IPv6 literals
        raise InputError(f"--address must be an IPv4 address or a host name, got {address!r}")
    try:
        if int(port) == 0:
            port = free_port(address)
        else:
            with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
                s.bind((address, int(port)))
    except OSError as exc:
        where = f"{address}:{port}" if port else address
        raise InputError(f"cannot listen on {where}: {exc.strerror or exc}") from None
    try:
        import panel as pn
    except ImportError:
        raise InputError("symswim explore needs panel and bokeh (pip install panel)") \
            from None

    from .callbacks import make_page  # deferred: panel and bokeh load on use

    allowed = allowed_hosts(address, int(port))
    origins = ["*"] if allowed is None else sorted(allowed)  # Bokeh's own check as well
    try:
        server = pn.serve({"/": lambda: make_page(swimmer)}, port=int(port), address=address,
                          websocket_origin=origins, show=False, start=False, verbose=False,
                          title=f"symswim explore: {swimmer.name}",
                          websocket_max_message_size=WEBSOCKET_MAX_MESSAGE)
    except OSError as exc:
        raise InputError(f"cannot listen on {address}:{port}: {exc.strerror or exc}") from None
    guard_hosts(server._tornado, allowed)  # Bokeh's Tornado application (no public name)
    return server


def serve(swimmer: Swimmer, *, port: int = 5006, address: str = "127.0.0.1",
          out: TextIO | None = None) -> None:
    """Serve the explorer until interrupted; the first line written to ``out`` (default
    stdout) is the page's address, ``http://ADDRESS:PORT/``.

    Parameters
    ----------
    swimmer : Swimmer
    port, address
        As in :func:`make_server`.
    out : file-like, optional
        Where the address and the serving line are written.

    Raises
    ------
    InputError
        As :func:`make_server`, before anything is printed.

    Examples
    --------
    ``symswim explore A --port 5006`` calls ``serve(load_swimmer("A"), port=5006)``, which runs
    until interrupted; a bad option fails at once:

    >>> import io, logging
    >>> from symswim import load_swimmer
    >>> out = io.StringIO()
    >>> serve(load_swimmer("A"), port=-1, out=out)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --port must be in [0, 65535], got -1
    >>> out.getvalue()
    ''
    >>> log = logging.getLogger("symswim.explore")   # serve set up the server's log: undo it
    >>> log.handlers.clear()
    >>> log.setLevel(logging.NOTSET)
    """
    if not log.handlers:
        h = logging.StreamHandler(sys.stderr)
        h.setFormatter(logging.Formatter("%(asctime)s symswim explore: %(message)s"))
        log.addHandler(h)
        log.setLevel(logging.INFO)
    server = make_server(swimmer, port=port, address=address)
    out = sys.stdout if out is None else out
    print(f"http://{address}:{server.port}/", file=out, flush=True)
    print(f"symswim explore: serving swimmer {swimmer.name}; stop with Ctrl-C", file=out,
          flush=True)
    from .callbacks import FAST, warm_up  # deferred: panel and bokeh load on use

    FAST.submit(warm_up, swimmer)
    server.start()
    try:
        server.io_loop.start()
    finally:
        server.stop()

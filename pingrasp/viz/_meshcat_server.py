"""A meshcat server that listens on 127.0.0.1 only (run as ``python -m pingrasp.viz._meshcat_server``).

meshcat's own server binds its HTTP port on every interface, with no option to change it. This one is
meshcat's ``ZMQWebSocketBridge`` with three changes:

1. its HTTP listener is bound to the loopback address (its ZeroMQ socket already binds 127.0.0.1);
2. every HTTP and websocket request whose ``Host`` (or, for the websocket, ``Origin``) is not a
   loopback name (127.0.0.1, localhost, [::1]) is refused with 403: a page on another site cannot
   reach the viewer through DNS rebinding;
3. it ends when its parent ends, whatever the signal (SIGKILL included): a watchdog thread waits for
   end-of-file on stdin, a pipe whose write end only the parent holds, and also polls the parent's
   pid; on Linux the kernel is asked for SIGTERM on the parent's death as well
   (``PR_SET_PDEATHSIG``).

It prints ``zmq_url=...`` and ``web_url=...`` like meshcat's server, then serves until it is
terminated or orphaned.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from typing import Any
from urllib.parse import urlsplit

import tornado.web
from meshcat.servers.zmqserver import (
    VIEWER_HTML,
    VIEWER_ROOT,
    StaticFileHandlerNoCache,
    WebSocketHandler,
    ZMQWebSocketBridge,
)

from .._processes import die_with_parent

__all__ = ["LOOPBACK", "LoopbackBridge", "is_loopback_host", "main"]

LOOPBACK = "127.0.0.1"

#: Host names a request may carry (without port).
LOOPBACK_NAMES = frozenset(("127.0.0.1", "localhost", "::1", "[::1]"))


def is_loopback_host(value: str | None) -> bool:
    """Whether a Host header (``name[:port]``) or an Origin (``scheme://name[:port]``) is loopback."""
    if not value:
        return False
    try:
        host = urlsplit(value if "//" in value else f"//{value}").hostname
    except ValueError:
        return False
    return host is not None and host.lower() in LOOPBACK_NAMES


class _LoopbackOnly:
    """Refuses requests whose Host is not a loopback name (mixed into tornado handlers)."""

    request: Any  # the tornado handler's

    def prepare(self) -> None:  # tornado calls it before get()
        if not is_loopback_host(self.request.host):
            raise tornado.web.HTTPError(403, "Host must be 127.0.0.1, localhost or [::1]")


class LoopbackWebSocketHandler(_LoopbackOnly, WebSocketHandler):
    """meshcat's websocket, for loopback Hosts and Origins only."""

    def check_origin(self, origin: str) -> bool:
        return is_loopback_host(origin)


class LoopbackStaticHandler(_LoopbackOnly, StaticFileHandlerNoCache):
    """meshcat's static files, for loopback Hosts only."""


class LoopbackBridge(ZMQWebSocketBridge):
    """meshcat's bridge, its tornado application on the loopback address, for loopback names only."""

    def make_app(self) -> tornado.web.Application:
        app = tornado.web.Application(
            [
                (
                    r"/static/(.*)",
                    LoopbackStaticHandler,
                    {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML},
                ),
                (r"/", LoopbackWebSocketHandler, {"bridge": self}),
            ]
        )
        listen = app.listen

        def listen_on_loopback(port: int, **kwargs: Any) -> Any:
            kwargs["address"] = LOOPBACK
            return listen(port, **kwargs)

        setattr(app, "listen", listen_on_loopback)  # noqa: B010 - a method replaced on one object
        return app


def _die_with_parent(parent: int) -> None:
    """End this process as soon as the parent ``parent`` is gone, or its stdin pipe closes (see
    the module docstring)."""
    die_with_parent(parent, signal.SIGTERM)

    def stdin_closed() -> None:
        try:
            while sys.stdin.buffer.read(4096):
                pass
        except (OSError, ValueError):
            pass
        os._exit(0)

    threading.Thread(target=stdin_closed, daemon=True).start()


def main() -> None:
    parent = int(os.environ.get("PINGRASP_PARENT_PID", os.getppid()))
    _die_with_parent(parent)
    bridge = LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:  # pragma: no cover - terminated by the parent
        pass


if __name__ == "__main__":
    main()

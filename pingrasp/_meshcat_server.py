"""A meshcat server that listens on 127.0.0.1 only (run as ``python -m pingrasp._meshcat_server``).

meshcat's own server binds its HTTP port on every interface, with no option to change it. This one is
meshcat's ``ZMQWebSocketBridge`` with the HTTP listener bound to the loopback address; its ZeroMQ
socket already binds 127.0.0.1. It prints ``zmq_url=...`` and ``web_url=...`` like meshcat's server,
then serves until it is terminated.
"""

from __future__ import annotations

from meshcat.servers.zmqserver import ZMQWebSocketBridge

LOOPBACK = "127.0.0.1"


class LoopbackBridge(ZMQWebSocketBridge):
    """meshcat's bridge, its tornado application listening on the loopback address only."""

    def make_app(self):
        app = super().make_app()
        listen = app.listen

        def listen_on_loopback(port, **kwargs):
            kwargs["address"] = LOOPBACK
            return listen(port, **kwargs)

        app.listen = listen_on_loopback
        return app


def main() -> None:
    bridge = LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:  # pragma: no cover - terminated by the parent
        pass


if __name__ == "__main__":
    main()

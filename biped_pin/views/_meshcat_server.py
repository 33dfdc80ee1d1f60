"""A meshcat server that listens on 127.0.0.1 only and exits with its parent (internal).

meshcat's own server binds its web port on every interface and starts in a session of its own,
so it outlives a terminated parent. This one binds the web server and the ZeroMQ socket to the
loopback interface and stops as soon as the process that started it is gone.

Run by :func:`biped_pin.views.visualization.start_server` as
``python -m biped_pin.views._meshcat_server``; it prints ``zmq_url=...`` and ``web_url=...``.
"""

from __future__ import annotations

import contextlib
import os
import sys

LOOPBACK = "127.0.0.1"
PARENT_CHECK_MS = 250  # how often the server looks for its parent [ms]


def main() -> int:
    import tornado.ioloop
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        """meshcat's bridge with the web server bound to the loopback interface."""

        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kwargs: listen(port, address=LOOPBACK, **kwargs)
            return app

    parent = os.getppid()
    bridge = LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)

    def watch_parent() -> None:
        if os.getppid() != parent:  # re-parented: the command that started us has ended
            os._exit(0)

    tornado.ioloop.PeriodicCallback(watch_parent, PARENT_CHECK_MS).start()
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())

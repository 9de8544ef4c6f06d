"""The course's Jupyter server set-up: every kernel WebSocket sends small messages at once (TCP_NODELAY).

A slider message, the kernel's busy/idle statuses and a widget update are frames of a few hundred bytes. The
kernel WebSocket is a plain TCP connection on which jupyter_server never sets TCP_NODELAY, so Nagle's algorithm
holds a small frame back while an earlier one is unacknowledged, and the browser acknowledges late (delayed ACK,
about 40 ms on Linux): a figure then waits for a timer, not for its render.

This module is a jupyter server extension. The install enables it with the file
``{sys.prefix}/etc/jupyter/jupyter_server_config.d/glfx.json``, which jupyter_server reads only to merge
``jpserver_extensions``; on load the extension swaps the server's kernel WebSocket connection class for one that
calls ``set_nodelay(True)`` when a WebSocket connects. ``make lab``, the browser tests and a JupyterHub's
single-user servers all start a ServerApp from the same environment, so all of them load it.

    jupyter lab --GlfxServer.nodelay=False     # the server as jupyter_server ships it (to measure the difference)

``GET {base_url}glfx/api/kernel-websockets`` (authenticated like every Jupyter API) lists the open kernel
WebSockets with the TCP_NODELAY flag read back from each server-side socket, so a test can check the option
that is really set rather than the class that should set it.
"""
from __future__ import annotations

import json
import socket

from traitlets import Bool
from traitlets.config import Configurable
from .i18n import _

EXTENSION = "glfx.jupyter"
API_PATH = "glfx/api/kernel-websockets"


class GlfxServer(Configurable):
    """The course's server settings (command line: ``--GlfxServer.nodelay=False``)."""

    nodelay = Bool(True, config=True,
                   help="Set TCP_NODELAY on every kernel WebSocket, so small messages leave at once instead of "
                        "waiting for the browser's delayed ACK (Nagle's algorithm).")


class NoDelayMixin:
    """Mixed into a kernel WebSocket connection class: TCP_NODELAY on the WebSocket as soon as it connects."""

    def connect(self):
        """Open the kernel channels as the base class does, after turning Nagle's algorithm off on the socket."""
        self.websocket_handler.set_nodelay(True)
        return super().connect()


def nodelay_class(base: type) -> type:
    """The kernel WebSocket connection class `base` with TCP_NODELAY set on connect (itself if it already is)."""
    from jupyter_server.services.kernels.connection.base import BaseKernelWebsocketConnection

    if not (isinstance(base, type) and issubclass(base, BaseKernelWebsocketConnection)):
        raise ValueError(_("nodelay_class needs a subclass of jupyter_server's BaseKernelWebsocketConnection, not "
                           "{base!r}").format(base=base))
    if issubclass(base, NoDelayMixin):
        return base
    return type(f"NoDelay{base.__name__}", (NoDelayMixin, base),
                {"__module__": __name__, "__doc__": f"{base.__name__} with TCP_NODELAY set on connect."})


def socket_nodelay(sock) -> bool:
    """Whether TCP_NODELAY is set on a socket (read back from the operating system)."""
    return bool(sock.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY))


def open_kernel_websockets() -> list[dict]:
    """The open kernel WebSockets of this server: kernel id, connection class and TCP_NODELAY as the socket has it."""
    from jupyter_server.services.kernels.connection.channels import ZMQChannelsWebsocketConnection

    out = []
    for conn in list(ZMQChannelsWebsocketConnection._open_sockets):
        handler = conn.websocket_handler
        ws = getattr(handler, "ws_connection", None)
        stream = getattr(ws, "stream", None)
        sock = getattr(stream, "socket", None)
        out.append({"kernel_id": getattr(handler, "kernel_id", None),
                    "connection_class": f"{type(conn).__module__}.{type(conn).__qualname__}",
                    "tcp_nodelay": None if sock is None else socket_nodelay(sock)})
    return out


def _handlers():
    from jupyter_server.base.handlers import APIHandler
    from tornado import web

    class KernelWebsocketsHandler(APIHandler):
        """GET: the open kernel WebSockets and their TCP_NODELAY flag."""

        @web.authenticated
        def get(self):
            self.finish(json.dumps(open_kernel_websockets()))

    return [(API_PATH, KernelWebsocketsHandler)]


def _jupyter_server_extension_points():
    return [{"module": EXTENSION}]


def _load_jupyter_server_extension(serverapp):
    """Install the no-delay connection class where KernelWebsocketHandler reads it, and the read-back endpoint."""
    from jupyter_server.utils import url_path_join

    web_app = serverapp.web_app
    web_app.add_handlers(".*$", [(url_path_join(web_app.settings["base_url"], path), handler)
                                 for path, handler in _handlers()])
    if not GlfxServer(parent=serverapp).nodelay:
        serverapp.log.info("glfx: kernel WebSockets keep Nagle's algorithm (GlfxServer.nodelay=False)")
        return
    # KernelWebsocketHandler takes the class from the web application's settings on every connection;
    # the ServerApp trait is what the server's shutdown uses to close them all
    cls = nodelay_class(web_app.settings.get("kernel_websocket_connection_class")
                        or serverapp.kernel_websocket_connection_class)
    web_app.settings["kernel_websocket_connection_class"] = cls
    serverapp.kernel_websocket_connection_class = cls
    serverapp.log.info(f"glfx: TCP_NODELAY on every kernel WebSocket ({cls.__name__})")

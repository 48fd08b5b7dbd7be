"""The display's HTTP side: the page, its assets and the state as JSON, standard library only.

GET /                 the page (static/index.html)
GET /static/<file>    its script and style sheet, from the package (no internet needed)
GET /api/state        the page's JSON (roll_monitor.display.state.BridgeState.view)
GET /api/events       the same JSON as Server-Sent Events: on every new status, at most
                      every PUSH_MIN_S, and at least every PUSH_MAX_S (ages keep counting)
Anything else is 404, and every method but GET and HEAD is 405: the page is read-only.
A client that goes away mid-stream ends its own thread only.
"""

from __future__ import annotations

import json
import mimetypes
import time
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources

PUSH_MIN_S = 0.25
PUSH_MAX_S = 1.0
STATIC = {"index.html", "app.js", "style.css"}


def asset(name: str) -> bytes:
    return resources.files("roll_monitor.display").joinpath("static", name).read_bytes()


def make_handler(state, clock=time.monotonic):
    """A request handler class bound to `state` (a BridgeState)."""

    class Handler(BaseHTTPRequestHandler):
        server_version = "roll-monitor-display"
        protocol_version = "HTTP/1.1"

        def log_message(self, format, *args):  # noqa: A002 - the base class's name
            pass  # one line per request would flood the console at 4 Hz

        def do_GET(self):
            try:
                self._get(head=False)
            except (BrokenPipeError, ConnectionResetError, TimeoutError):
                pass  # the browser went away: nothing to answer

        def do_HEAD(self):
            try:
                self._get(head=True)
            except (BrokenPipeError, ConnectionResetError, TimeoutError):
                pass

        def _refuse(self):
            self.send_error(HTTPStatus.METHOD_NOT_ALLOWED, "read-only display")

        do_POST = do_PUT = do_DELETE = do_PATCH = _refuse

        def _get(self, head: bool):
            path = self.path.split("?", 1)[0]
            if path in ("/", "/index.html"):
                self._send(asset("index.html"), "text/html; charset=utf-8", head)
            elif path.startswith("/static/") and path[len("/static/") :] in STATIC:
                name = path[len("/static/") :]
                kind = mimetypes.guess_type(name)[0] or "application/octet-stream"
                self._send(asset(name), f"{kind}; charset=utf-8", head)
            elif path == "/api/state":
                self._send(json.dumps(state.view(clock()), allow_nan=False).encode(), "application/json", head)
            elif path == "/api/events" and not head:
                self._events()
            else:
                self.send_error(HTTPStatus.NOT_FOUND)

        def _send(self, body: bytes, kind: str, head: bool):
            self.send_response(HTTPStatus.OK)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            if not head:
                self.wfile.write(body)

        def _events(self):
            self.send_response(HTTPStatus.OK)
            self.send_header("Content-Type", "text/event-stream")
            self.send_header("Cache-Control", "no-store")
            self.send_header("Connection", "close")
            self.end_headers()
            self.close_connection = True
            seen, sent_s = None, 0.0
            while not self.server.closing:
                now = clock()
                if state.version != seen or now - sent_s >= PUSH_MAX_S:
                    seen, sent_s = state.version, now
                    self.wfile.write(b"data: " + json.dumps(state.view(now), allow_nan=False).encode() + b"\n\n")
                    self.wfile.flush()
                time.sleep(PUSH_MIN_S)

    return Handler


class DisplayServer(ThreadingHTTPServer):
    """One thread per connection (each event stream holds one); threads die with the process."""

    daemon_threads = True
    closing = False

    def close(self) -> None:
        self.closing = True
        self.shutdown()
        self.server_close()


def serve(state, bind: str, port: int) -> DisplayServer:
    """Bind (port 0: any free one; see server_address) and return the server, not yet serving."""
    return DisplayServer((bind, port), make_handler(state))

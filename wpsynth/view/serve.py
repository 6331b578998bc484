"""``wpsynth view --serve``: the pages of a whole file, live, with a picker.

A small HTTP server (Python's ``http.server``, on the loopback interface by default) answers
``/`` with a picker of the file's walks and primitives (kind, duration, energy, ZMP margin) and
``/view/<name>`` with the page :mod:`.page` writes for that motion, made on first request and
kept. Nothing leaves the machine; the pages themselves need no server.
"""

from __future__ import annotations

import html
import threading
import urllib.parse
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

from ..errors import ViewError, WpsynthError
from ..library.database import open_database
from .motion import load_motion, motion_names
from .page import PageBuilder


def picker_html(path: Path, first: str | None = None) -> str:
    """The index page: a list of the file's motions and a frame that shows the chosen one."""
    names = motion_names(path)
    rows = []
    for g in names["walks"]:
        rows.append((g, f"walk {g}"))
    with open_database(path) as db:
        for n in names["primitives"]:
            e = db.entry(n)
            rows.append(
                (
                    n,
                    f"{n}  ({e.kind}, {e.duration:.2f} s, {e.mechanical_energy:.2f} J, "
                    f"ZMP {1000 * e.min_zmp_margin:.1f} mm)",
                )
            )
    first = first or (rows[0][0] if rows else "")
    options = "\n".join(
        f'<option value="{html.escape(n)}"{" selected" if n == first else ""}>'
        f"{html.escape(label)}</option>"
        for n, label in rows
    )
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>wpsynth: {html.escape(path.name)}</title>
<style>
body {{ margin: 0; font: 14px sans-serif; display: flex; height: 100vh; }}
#side {{ width: 330px; display: flex; flex-direction: column; border-right: 1px solid #ccc; }}
#side h1 {{ font-size: 15px; margin: 8px; }}
#pick {{ flex: 1; margin: 0 8px 8px; font: 12px monospace; }}
iframe {{ flex: 1; border: none; }}
</style></head>
<body><div id="side"><h1>{html.escape(str(path))}</h1>
<select id="pick" size="30">{options}</select></div>
<iframe id="view" src="view/{urllib.parse.quote(first)}"></iframe>
<script>
document.getElementById("pick").addEventListener("change", function (e) {{
  document.getElementById("view").src = "view/" + encodeURIComponent(e.target.value);
}});
</script></body></html>
"""


class LibraryServer:
    """Serves the pages of one file (see the module docstring); :meth:`close` ends it."""

    def __init__(
        self,
        path: str | Path,
        host: str = "127.0.0.1",
        port: int = 8000,
        first: str | None = None,
        max_rate: float | None = None,
    ) -> None:
        self.path = Path(path)
        have = motion_names(self.path)
        if first is not None and first not in have["walks"] + have["primitives"]:
            raise ViewError(f"{self.path}: no primitive or walk {first!r} to show first")
        self.index = picker_html(self.path, first).encode()
        self.pages: dict[str, bytes] = {}
        self.max_rate = max_rate
        self.lock = threading.Lock()
        server = self

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self) -> None:  # noqa: N802 - http.server's name
                route = urllib.parse.urlparse(self.path).path
                if route in ("/", "/index.html"):
                    self._send(200, server.index)
                elif route.startswith("/view/"):
                    name = urllib.parse.unquote(route[len("/view/") :])
                    try:
                        self._send(200, server.page(name))
                    except WpsynthError as exc:
                        self._send(404, html.escape(str(exc)).encode(), "text/plain")
                else:
                    self._send(404, b"not found", "text/plain")

            def _send(self, code: int, body: bytes, kind: str = "text/html") -> None:
                self.send_response(code)
                self.send_header("Content-Type", f"{kind}; charset=utf-8")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
                pass

        self._serving = False
        try:
            self.httpd = ThreadingHTTPServer((host, port), Handler)
        except OSError as exc:
            raise ViewError(
                f"--port {port}: cannot serve on {host}:{port}: {exc.strerror}"
            ) from exc
        self.builder = PageBuilder()

    @property
    def url(self) -> str:
        """Address of the picker."""
        host, port = self.httpd.server_address[:2]
        return f"http://{host}:{port}/"

    def page(self, name: str) -> bytes:
        """The page of motion ``name`` (made once)."""
        with self.lock:
            if name not in self.pages:
                motion = load_motion(self.path, name)
                self.pages[name] = self.builder.html(motion, self.max_rate).encode()
            return self.pages[name]

    def serve_forever(self) -> None:
        """Answer requests until interrupted (or :meth:`close` from another thread)."""
        self._serving = True
        try:
            self.httpd.serve_forever()
        finally:
            self._serving = False

    def close(self) -> None:
        """Stop answering and end the meshcat server."""
        if self._serving:
            self.httpd.shutdown()
        self.httpd.server_close()
        self.builder.close()

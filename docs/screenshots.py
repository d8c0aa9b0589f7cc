"""Screenshots of three pages of the built site in headless Chromium.

    mkdocs build --strict && python docs/screenshots.py [--site build/site] [--out build/screenshots]

Serves the built site on a local port and writes ``home.png``, ``env.png`` (the
``PurlPickAndPlace-v0`` page) and ``benchmark.png`` (learners and the benchmark).
"""

from __future__ import annotations

import argparse
import functools
import http.server
import pathlib
import shutil
import subprocess
import threading

PAGES = {"home": ("", 1600), "env": ("envs/PurlPickAndPlace-v0/", 2400),
         "benchmark": ("learners/", 3200)}
"""Screenshot name -> (page path in the site, window height in pixels)."""


def screenshot(url: str, path: pathlib.Path, size: tuple[int, int]) -> None:
    """Render ``url`` in headless Chromium into the PNG ``path``."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        raise FileNotFoundError("chromium not found (apt-get install -y chromium)")
    subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    f"--window-size={size[0]},{size[1]}", f"--screenshot={path}", url],
                   check=True, capture_output=True, timeout=120)


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:
        pass


def main() -> None:
    """Serve the site and screenshot :data:`PAGES`."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--site", type=pathlib.Path, default=pathlib.Path("build/site"))
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("build/screenshots"))
    args = parser.parse_args()
    handler = functools.partial(_QuietHandler, directory=str(args.site))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        for name, (page, height) in PAGES.items():
            path = args.out / f"{name}.png"
            screenshot(f"http://127.0.0.1:{server.server_port}/{page}", path, (1400, height))
            print(path)
    finally:
        server.shutdown()


if __name__ == "__main__":
    main()

"""Check the built site in a real browser: headless Chromium driven by Playwright.

    python docs/_scripts/check_site.py docs/_build/html     # make docs-check

Serves the site on 127.0.0.1 (a free port), opens the index and an environment page, and
from the index follows every link inside the site, breadth first. On every page it visits it
checks that every image has loaded (``naturalWidth > 0``), that no request for one of the
site's own files failed, and that every internal link points to a page that exists and,
if it names an anchor, to an element with that id. Exits 1 listing every problem.

The browser is Debian's ``chromium`` (``/usr/bin/chromium``, or ``CHROMIUM=...``), launched
with the flags a closed network needs; Playwright's own browser downloads are not used.
"""

from __future__ import annotations

import functools
import http.server
import os
import sys
import threading
import time
from collections import deque
from pathlib import Path
from urllib.parse import urldefrag, urlparse

from playwright.sync_api import sync_playwright

CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"]  # fmt: skip
ENV_PAGE = "envs/generated/worm-v0.html"  # must exist, with its animation loaded

IMAGES = "Array.from(document.images).map(i => [i.currentSrc || i.src, i.naturalWidth])"
LINKS = "Array.from(document.querySelectorAll('a[href]')).map(a => a.href)"
IDS = "Array.from(document.querySelectorAll('[id]')).map(e => e.id)"


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:
        pass


def serve(root: Path) -> tuple[http.server.ThreadingHTTPServer, str]:
    handler = functools.partial(QuietHandler, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}/"


class Crawl:
    """The pages visited, the anchors each has, and every problem found."""

    def __init__(self, page, base: str):
        self.page, self.base = page, base
        self.anchors: dict[str, set[str]] = {}
        self.links: list[tuple[str, str]] = []  # (from page, to url)
        self.problems: list[str] = []
        self.images = 0
        page.on("requestfailed", self.request_failed)

    def request_failed(self, request) -> None:
        if request.url.startswith(self.base):
            self.problems.append(f"request failed: {request.url} ({request.failure})")

    def visit(self, url: str) -> list[str]:
        """Open ``url``; check its images; return the internal links on it."""
        response = self.page.goto(url, wait_until="load")
        if response is None or response.status >= 400:
            status = response.status if response else "no response"
            self.problems.append(f"{url}: {status}")
            self.anchors[url] = set()
            return []
        for src, width in self.page.evaluate(IMAGES):
            self.images += 1
            if width == 0:
                self.problems.append(f"{url}: image did not load: {src}")
        self.anchors[url] = set(self.page.evaluate(IDS))
        links = [link for link in self.page.evaluate(LINKS) if link.startswith(self.base)]
        self.links += [(url, link) for link in links]
        return links

    def run(self, start: list[str]) -> None:
        queue = deque(start)
        while queue:
            url = queue.popleft()
            if url in self.anchors:
                continue
            for link in self.visit(url):
                target, _ = urldefrag(link)
                if target not in self.anchors and urlparse(target).path.endswith(("/", ".html")):
                    queue.append(target)

    def check_links(self) -> None:
        for source, link in self.links:
            target, anchor = urldefrag(link)
            if target not in self.anchors:
                continue  # a file, not a page (a download, an image): the server answered
            if anchor and anchor not in self.anchors[target]:
                self.problems.append(f"{source}: broken anchor {link}")


def main(argv: list[str]) -> int:
    root = Path(argv[0] if argv else "docs/_build/html").resolve()
    if not (root / "index.html").exists():
        print(f"{root}/index.html does not exist: run make docs first", file=sys.stderr)
        return 1
    started = time.time()
    server, base = serve(root)
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        crawl = Crawl(browser.new_page(), base)
        crawl.run([base + "index.html", base + ENV_PAGE])
        browser.close()
    server.shutdown()
    crawl.check_links()
    if base + ENV_PAGE not in crawl.anchors or not crawl.anchors[base + ENV_PAGE]:
        crawl.problems.append(f"the environment page {ENV_PAGE} was not found")
    print(f"checked {len(crawl.anchors)} pages, {crawl.images} images and "
          f"{len(crawl.links)} internal links in {time.time() - started:.1f} s")  # fmt: skip
    for problem in crawl.problems:
        print(f"  {problem}")
    return 1 if crawl.problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

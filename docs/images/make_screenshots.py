"""Screenshots of the exam report for docs/images: the top, an ex3 reference card, an ex1 figure.

Usage: ``python docs/images/make_screenshots.py OUT docs/images`` after
``armkit solve -o OUT`` (needs Debian's ``chromium``). The card and the figure are cut out
of OUT/index.html into small pages with the report's own stylesheet.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--no-first-run",
         "--disable-extensions", "--mute-audio", "--disable-dev-shm-usage"]
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


def element(page: str, start: str) -> str:
    """Return the whole element of ``page`` whose opening tag matches the regex ``start``."""
    i = re.search(start, page).start()
    tag = re.match(r"<(\w+)", page[i:]).group(1)
    depth = 0
    for t in re.finditer(rf"<(/?){tag}\b[^>]*>", page[i:]):
        depth += -1 if t.group(1) else 1
        if depth == 0:
            return page[i: i + t.end()]
    raise ValueError(start)


def screenshot(url: str, png: Path, size: tuple[int, int]) -> None:
    """Take a headless Chromium screenshot of ``url`` at a ``size`` window [px]."""
    subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={tempfile.mkdtemp()}",
                    f"--screenshot={png}", f"--window-size={size[0]},{size[1]}", url],
                   check=True, timeout=120, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    print(png, png.stat().st_size, "bytes")


def cut_out(head: str, html: str, png: Path, size: tuple[int, int]) -> None:
    """Screenshot one element on a page of its own (the report's stylesheet, no contents)."""
    page = Path(tempfile.mkdtemp()) / "element.html"
    page.write_text(f'{head}<body><main style="padding:12px 18px">{html}</main></body></html>',
                    encoding="utf-8")
    screenshot(page.as_uri(), png, size)


def main(out: Path, dest: Path) -> None:
    """Write report-top.png, ex3-reference-card.png and ex1-figure.png into ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    report = out / "index.html"
    page = report.read_text(encoding="utf-8")
    head = page[: page.index("<body>")]
    screenshot(report.resolve().as_uri(), dest / "report-top.png", (1280, 900))
    references = element(page, r'<section class="part part-references" id="p-ex3-references">')
    cut_out(head, element(references, r'<div class="ref ref-disagrees">'),
            dest / "ex3-reference-card.png", (1000, 240))
    cut_out(head, element(page, r'<figure class="figure" id="p-ex1-fig1">'),
            dest / "ex1-figure.png", (1000, 820))


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))

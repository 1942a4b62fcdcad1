"""Helpers of the report tests: a fake problem kind, sample results, headless Chromium.

The fake kind stands in for the ``dynamics`` kind so these tests do not depend on the
real kinds: its spec's ``[evaluate] mode`` chooses what ``solve`` does ("ok", "singular"
raises an ArmkitError, "crash" writes a figure and then raises a RuntimeError).
"""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
import time
import zlib
from dataclasses import replace
from pathlib import Path

import numpy as np
import sympy as sp

from armkit.errors import SingularConfigurationError
from armkit.results import Figure, ProblemResult, Reference, Step

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium")
                                        else None)
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run",
                  "--disable-quic", "--disable-dev-shm-usage", "--hide-scrollbars",
                  "--mute-audio", "--disable-extensions"]

SVG = ('<svg xmlns="http://www.w3.org/2000/svg" width="160" height="90" viewBox="0 0 160 90">'
       '<rect width="160" height="90" fill="#eef"/><circle cx="80" cy="45" r="30" fill="#36c"/>'
       "</svg>")


def tiny_png(width: int = 24, height: int = 12) -> bytes:
    """Return a valid RGB PNG, made with the standard library."""
    raw = b"".join(b"\x00" + bytes([200, 80, 40]) * width for _ in range(height))

    def chunk(tag: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + tag + data
                + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw))
            + chunk(b"IEND", b""))


STATEMENT = r"""### Exercise #3

Determine the *Cartesian inertia matrix* $\mathbf{M}_{\mathbf{p}}(\mathbf{q})$ at
$\mathbf{q}^* = (0 \ 3)^T$, using

$$l_1 = 1, \quad d_1 = 0.5, \quad m_1 = 3.$$

- check that $\ddot{\mathbf{p}}$ is parallel to $\mathbf{F}$;
- say why <script>alert(1)</script> is shown as text.
"""


def sample_result(problem_id: str = "ex3", directory: Path | None = None) -> ProblemResult:
    """Return a result with every part the report shows (figures written to ``directory``)."""
    q1, q2, d2, l1 = sp.symbols("q1 q2 d2 l1")
    J = sp.Matrix([[(q2 + d2) * sp.cos(q1) - l1 * sp.sin(q1), sp.sin(q1)],
                   [l1 * sp.cos(q1) + (q2 + d2) * sp.sin(q1), -sp.cos(q1)]])
    figures = []
    if directory is not None:
        folder = directory / "figures"
        folder.mkdir(parents=True, exist_ok=True)
        (folder / f"{problem_id}_disc.svg").write_text(SVG, encoding="utf-8")
        (folder / f"{problem_id}_raster.png").write_bytes(tiny_png())
        figures = [Figure(f"figures/{problem_id}_disc.svg", "A disc, with $r = 30$ px."),
                   Figure(f"figures/{problem_id}_raster.png", "A raster figure.")]
    return ProblemResult(
        id=problem_id, kind="cartesian-inertia", title="RP robot: Cartesian inertia at the tip",
        spec=f"builtin:test/{problem_id}", statement=STATEMENT,
        results={"J": J, "detJ": -(q2 + d2), "Mp_value": 0.5 * np.eye(2), "isotropic": True,
                 "Mp_eigenvalues": [0.5, 0.5],
                 "force_check": [{"force": [1, 0], "acceleration": [2.0, 0.0], "parallel": True}],
                 "controllers": {"switching": {"success_rate": 0.9, "switches": 3}},
                 "note": "the pipe | stays in its cell"},
        findings=["$M_p(q^*) = 0.5 I$ is isotropic.", "J agrees with finite differences."],
        references=[
            Reference("Mp_value", True, "agrees within 1e-12", stated=[[0.5, 0], [0, 0.5]],
                      computed=0.5 * np.eye(2)),
            Reference("detJ", False, "The solution states $-(q_2 + d_2)$ with the opposite "
                      "column order; armkit's J gives $-(q_2+d_2)$ too, so 1 sign differs.",
                      stated=q2 + d2, computed=-(q2 + d2)),
        ],
        steps=[Step("Kinetic energy", "First the kinetic energy of *both* links.",
                    (r"T_1 = \frac{1}{2} (I_1 + m_1 d_1^2) \dot{q}_1^2",)),
               Step("Jacobian", "", (r"\mathbf{J}(\mathbf{q}) = " + sp.latex(J),))],
        figures=figures, summary="Mp(q*) = 0.5 I; 1/2 references agree")


# -------------------------------------------------------------------------------------------
# a fake kind module
# -------------------------------------------------------------------------------------------
def fake_validate(spec):
    spec.table("evaluate").string("mode", choices=("ok", "singular", "crash", "spec-error"))
    return spec


def fake_solve(spec, context):
    mode = spec.data["evaluate"]["mode"]
    context.options.setdefault("seen_quick", []).append(context.quick)
    FAKE_CALLS.append({"id": context.problem_id, "quick": context.quick, "mode": mode})
    task = context.task("fake steps", 3)
    for _ in range(3):
        task.advance()
    task.close()
    figure = context.figures_dir / f"{context.problem_id}_disc.svg"
    figure.write_text(SVG, encoding="utf-8")
    if mode == "singular":
        raise SingularConfigurationError("A D is singular at q = (0, 0, 0)")
    if mode == "spec-error":
        raise spec.error(("evaluate", "mode"), "this value cannot be solved (found while solving)")
    if mode == "crash":
        raise RuntimeError("fake kind crashed half-way")
    result = sample_result(context.problem_id)
    result = replace(result, kind=spec.kind, spec=spec.source, title=spec.title,
                     statement=spec.statement,
                     figures=[Figure(f"figures/{figure.name}", "The fake kind's disc.")],
                     results={**result.results, "quick": context.quick})
    return result


FAKE_CALLS: list[dict] = []


# -------------------------------------------------------------------------------------------
# headless Chromium over the DevTools protocol (pipe transport, standard library only)
# -------------------------------------------------------------------------------------------
class DevTools:
    """A minimal DevTools client over ``--remote-debugging-pipe`` (fds 3 and 4)."""

    def __init__(self, user_data_dir: Path):
        import fcntl

        cmd_r, self._cmd_w = os.pipe()
        self._resp_r, resp_w = os.pipe()
        high_r = fcntl.fcntl(cmd_r, fcntl.F_DUPFD_CLOEXEC, 10)
        high_w = fcntl.fcntl(resp_w, fcntl.F_DUPFD_CLOEXEC, 10)
        os.close(cmd_r)
        os.close(resp_w)

        def child_fds():  # in the child, before exec: the pipe ends become fds 3 and 4
            os.dup2(high_r, 3)
            os.dup2(high_w, 4)

        self.process = subprocess.Popen(
            [CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={user_data_dir}",
             "--remote-debugging-pipe", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            close_fds=False, preexec_fn=child_fds)
        os.close(high_r)
        os.close(high_w)
        self._buffer = b""
        self._next_id = 0
        self.events: list[dict] = []

    def _read_message(self, deadline: float) -> dict:
        import select

        while b"\0" not in self._buffer:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TimeoutError("no answer from Chromium")
            ready, _, _ = select.select([self._resp_r], [], [], remaining)
            if ready:
                chunk = os.read(self._resp_r, 1 << 20)
                if not chunk:
                    raise ConnectionError("Chromium closed the DevTools pipe")
                self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def send(self, method: str, params: dict | None = None, session: str | None = None,
             timeout: float = 20.0) -> dict:
        """Send a command and return its ``result`` (events met meanwhile are kept)."""
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self._cmd_w, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            answer = self._read_message(deadline)
            if answer.get("id") == self._next_id:
                if "error" in answer:
                    raise RuntimeError(f"{method}: {answer['error']}")
                return answer.get("result", {})
            self.events.append(answer)

    def wait_event(self, method: str, timeout: float = 20.0) -> dict:
        """Wait for an event (or return one already seen)."""
        for event in self.events:
            if event.get("method") == method:
                return event
        deadline = time.monotonic() + timeout
        while True:
            event = self._read_message(deadline)
            self.events.append(event)
            if event.get("method") == method:
                return event

    def close(self) -> None:
        """Ask the browser to quit, then make sure it did."""
        try:
            self.send("Browser.close", timeout=5)
        except (OSError, RuntimeError, TimeoutError, ConnectionError):
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        for fd in (self._cmd_w, self._resp_r):
            try:
                os.close(fd)
            except OSError:
                pass


PAGE_PROBE = r"""
(() => {
  const visible = el => !el.closest('details:not([open])');
  const maths = [...document.querySelectorAll('math')].filter(visible);
  const sizes = maths.map(m => {
    const r = m.getBoundingClientRect(); return [r.width, r.height];
  });
  const fracs = [...document.querySelectorAll('mfrac')].filter(visible).map(f => {
    const [num, den] = f.children; if (!num || !den) return false;
    return num.getBoundingClientRect().bottom <= den.getBoundingClientRect().top + 1;
  });
  const imgs = [...document.images].map(i => ({src: i.src.slice(0, 40), complete: i.complete,
                                               w: i.naturalWidth, h: i.naturalHeight}));
  return JSON.stringify({
    mathCount: maths.length,
    mathNamespaceOk: maths.every(m => m.namespaceURI === 'http://www.w3.org/1998/Math/MathML'),
    zeroSizeMath: sizes.filter(([w, h]) => !(w > 0 && h > 0)).length,
    fracCount: fracs.length, fracStacked: fracs.filter(Boolean).length,
    images: imgs, scripts: document.scripts.length,
    violations: window.__cspViolations || [],
    title: document.title, bodyHeight: document.body.scrollHeight,
  });
})()
"""


def probe_page(html_file: Path, user_data_dir: Path, expression: str = PAGE_PROBE,
               width: int = 1280) -> dict:
    """Load ``html_file`` in headless Chromium; return layout facts and network requests.

    ``expression`` (JavaScript returning a JSON string) says which facts; ``width`` is the
    viewport width [px].
    """
    tools = DevTools(user_data_dir)
    try:
        target = tools.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = tools.send("Target.attachToTarget", {"targetId": target, "flatten": True})[
            "sessionId"]
        for domain in ("Network.enable", "Page.enable", "Runtime.enable"):
            tools.send(domain, session=session)
        tools.send("Emulation.setDeviceMetricsOverride",
                   {"width": width, "height": 900, "deviceScaleFactor": 1, "mobile": False},
                   session=session)
        tools.send("Page.addScriptToEvaluateOnNewDocument", {"source": (
            "window.__cspViolations = [];document.addEventListener('securitypolicyviolation',"
            "e => window.__cspViolations.push(e.blockedURI));")}, session=session)
        tools.send("Page.navigate", {"url": html_file.resolve().as_uri()}, session=session)
        deadline = time.monotonic() + 30
        while not any(e.get("method") == "Page.loadEventFired" and e.get("sessionId") == session
                      for e in tools.events):
            tools.wait_event("Page.loadEventFired", timeout=max(0.1, deadline - time.monotonic()))
        time.sleep(0.3)  # let late image decodes and CSP reports land
        answer = tools.send("Runtime.evaluate", {"expression": expression, "returnByValue": True},
                            session=session)
        facts = json.loads(answer["result"]["value"])
        facts["requests"] = [e["params"]["request"]["url"] for e in tools.events
                             if e.get("method") == "Network.requestWillBeSent"]
        facts["failed_requests"] = [e["params"].get("blockedReason")
                                    or e["params"].get("errorText") for e in tools.events
                                    if e.get("method") == "Network.loadingFailed"]
        return facts
    finally:
        tools.close()


READER_PROBE = r"""
(() => {
  const inCode = n => n.parentElement && n.parentElement.closest('code, pre, math, script, style');
  const hidden = n => n.parentElement && n.parentElement.closest('details:not([open])');
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  const texts = [];
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    if (!inCode(n) && !hidden(n) && n.textContent.trim()) texts.push(n.textContent);
  }
  const visibleText = texts.join(' ');
  const width = document.documentElement.clientWidth;
  const scrolls = el => {
    for (let a = el.parentElement; a && a !== document.body; a = a.parentElement) {
      const ox = getComputedStyle(a).overflowX;
      if (ox === 'auto' || ox === 'scroll') return true;
    }
    return false;
  };
  const clipped = [];
  for (const el of document.querySelectorAll('main *')) {
    if (el.closest('details:not([open])')) continue;
    const style = getComputedStyle(el);
    const r = el.getBoundingClientRect();
    if (r.width === 0) continue;
    if (r.right > width + 1 && !scrolls(el)) clipped.push(el.tagName + '.' + el.className);
    if ((style.overflowX === 'hidden' || style.overflowX === 'clip')
        && el.scrollWidth > el.clientWidth + 1) {
      clipped.push('hidden:' + el.tagName + '.' + el.className);
    }
  }
  const figures = [...document.querySelectorAll('figure')].map(f => {
    const cap = f.querySelector('figcaption');
    return cap ? cap.textContent.trim().length : 0;
  });
  const images = [...document.images].map(i => {
    const f = i.closest('figure'); const cap = f && f.querySelector('figcaption');
    return {alt: i.alt.length, caption: cap ? cap.textContent.trim().length : 0};
  });
  const rows = [...document.querySelectorAll('#differences li.difference')].map(li => [
    li.querySelector('.what .pid').textContent.trim(),
    ...[...li.querySelectorAll('.value')].map(v => v.textContent.trim() || v.innerHTML.length),
    li.querySelector('.reason').textContent.trim()]);
  const summaryTop = document.querySelector('main > section').id;
  return JSON.stringify({visibleText, clipped: clipped.slice(0, 20), clippedCount: clipped.length,
    pageWidth: document.documentElement.scrollWidth, width, figures, images, rows, summaryTop,
    rowKeys: [...document.querySelectorAll('#differences li.difference .what .key')].map(
      k => k.getAttribute('title'))});
})()
"""


def screenshot(html_file: Path, png: Path, user_data_dir: Path, size=(1280, 1600)) -> None:
    """Take a screenshot with Chromium's own ``--screenshot`` flag."""
    subprocess.run([CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={user_data_dir}",
                    f"--screenshot={png}", f"--window-size={size[0]},{size[1]}",
                    html_file.resolve().as_uri()],
                   stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   timeout=60, check=True)


def png_size(data: bytes) -> tuple[int, int]:
    """Return the width and height of a PNG from its header."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    return struct.unpack(">II", data[16:24])



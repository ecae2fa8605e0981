"""Headless Chromium for the viewer tests (issue #14): one place for its flags.

WebGL2 in a container without a GPU runs on SwiftShader (ANGLE's CPU backend); Chromium
refuses the automatic fallback to it unless asked (``--enable-unsafe-swiftshader``), and
runs as root only without its sandbox. :func:`chromium` finds the browser (``APPEAR_CHROMIUM``,
else ``chromium`` / ``chromium-browser`` / ``google-chrome`` on PATH) or None; tests skip
when it is None.
"""

from __future__ import annotations

import base64
import io
import os
import re
import shutil
import subprocess
from pathlib import Path

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu-sandbox", "--use-gl=angle", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", "--disable-extensions",
         "--no-first-run", "--no-default-browser-check", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--mute-audio")


def chromium() -> str | None:
    """The Chromium executable, or None."""
    env = os.environ.get("APPEAR_CHROMIUM")
    if env:
        return env if Path(env).exists() else None
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def _run(args, tmp: Path, timeout: float):
    exe = chromium()
    if exe is None:
        raise RuntimeError("no chromium")
    profile = tmp / "chromium-profile"
    profile.mkdir(exist_ok=True)
    env = dict(os.environ, HOME=str(tmp))
    return subprocess.run([exe, *FLAGS, f"--user-data-dir={profile}", *args], capture_output=True,
                          text=True, timeout=timeout, env=env)


def dump_dom(page: Path, fragment: str, tmp: Path, budget_ms: int = 30000, timeout: float = 400):
    """``(dom, stderr)`` of ``chromium --headless --dump-dom`` on ``file://page#fragment``."""
    url = Path(page).resolve().as_uri() + ("#" + fragment if fragment else "")
    r = _run(["--dump-dom", f"--virtual-time-budget={budget_ms}", "--enable-logging=stderr", "--v=0",
              url], tmp, timeout)
    return r.stdout, r.stderr


def screenshot(page: Path, out_png: Path, tmp: Path, size=(1400, 900), budget_ms: int = 20000,
               timeout: float = 400, fragment: str = "") -> str:
    """Screenshot of ``file://page#fragment`` into ``out_png``; returns Chromium's stderr."""
    url = Path(page).resolve().as_uri() + ("#" + fragment if fragment else "")
    r = _run([f"--screenshot={out_png}", f"--window-size={size[0]},{size[1]}", "--hide-scrollbars",
              f"--virtual-time-budget={budget_ms}", "--enable-logging=stderr", "--v=0", url], tmp, timeout)
    return r.stderr


def check_pages(pages, tmp: Path, budget_ms: int = 60000, timeout: float = 400):
    """Check mode of several pages in one browser launch: ``pages`` is a list of ``(page,
    fragment)``; each is loaded in a frame of a batch page and posts its results (the page's
    ``postResults``). Returns ``(results, stderr)``: per page a dict with ``check`` (the data
    URLs, one a line), ``probe`` and ``errors`` (None when the page never answered)."""
    import json

    frames = "".join(f'<iframe width="64" height="64" src="{Path(p).resolve().as_uri()}#{frag}"></iframe>'
                     for p, frag in pages)
    batch = tmp / "batch.html"
    batch.write_text(
        "<!DOCTYPE html><html><body>" + frames + '<pre id="batch"></pre><script>\n'
        "const got = {};\n"
        "window.addEventListener('message', (e) => {\n"
        "  const i = Array.from(window.frames).indexOf(e.source);\n"
        "  if (i < 0 || !e.data || e.data.appear !== 'check') return;\n"
        "  got[i] = e.data;\n"
        "  document.getElementById('batch').textContent = JSON.stringify(got);\n"
        "});\n</script></body></html>", encoding="utf-8")
    dom, err = dump_dom(batch, "", tmp, budget_ms, timeout)
    text = pre_text(dom, "batch")
    got = json.loads(text) if text else {}
    return [got.get(str(i)) for i in range(len(pages))], err


def pre_text(dom: str, ident: str) -> str:
    """Text of ``<pre id="ident">`` in a dumped DOM ('' when empty or absent)."""
    m = re.search(r'<pre id="%s"[^>]*>(.*?)</pre>' % re.escape(ident), dom, re.S)
    if not m:
        return ""
    import html

    return html.unescape(m.group(1)).strip()


def decode_png_data_url(url: str):
    """A ``data:image/png;base64,...`` URL as an RGB uint8 array (Pillow)."""
    import numpy as np
    from PIL import Image

    prefix = "data:image/png;base64,"
    if not url.startswith(prefix):
        raise ValueError(f"not a PNG data URL: {url[:40]!r}")
    img = Image.open(io.BytesIO(base64.b64decode(url[len(prefix):])))
    return np.asarray(img.convert("RGB"))


def console_errors(stderr: str) -> list:
    """Console messages of level error (and uncaught exceptions) in Chromium's log."""
    out = []
    for line in stderr.splitlines():
        if "CONSOLE" in line and ("Uncaught" in line or ":ERROR:" in line or "error" in line.lower()):
            out.append(line)
    return out

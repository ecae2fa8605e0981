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


def dump_dom(page: Path, fragment: str, tmp: Path, budget_ms: int = 30000, timeout: float = 120):
    """``(dom, stderr)`` of ``chromium --headless --dump-dom`` on ``file://page#fragment``."""
    url = Path(page).resolve().as_uri() + ("#" + fragment if fragment else "")
    r = _run(["--dump-dom", f"--virtual-time-budget={budget_ms}", "--enable-logging=stderr", "--v=0",
              url], tmp, timeout)
    return r.stdout, r.stderr


def screenshot(page: Path, out_png: Path, tmp: Path, size=(1400, 900), budget_ms: int = 20000,
               timeout: float = 120, fragment: str = "") -> str:
    """Screenshot of ``file://page#fragment`` into ``out_png``; returns Chromium's stderr."""
    url = Path(page).resolve().as_uri() + ("#" + fragment if fragment else "")
    r = _run([f"--screenshot={out_png}", f"--window-size={size[0]},{size[1]}", "--hide-scrollbars",
              f"--virtual-time-budget={budget_ms}", "--enable-logging=stderr", "--v=0", url], tmp, timeout)
    return r.stderr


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

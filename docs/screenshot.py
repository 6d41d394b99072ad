"""Screenshot of a recording in Rerun's web viewer, served on 127.0.0.1 and rendered by headless Chromium.

    python docs/screenshot.py R.rrd docs/recording.png [--wait 30]
    python docs/screenshot.py R.rrd out.png --timing [--wait 180] [--settle 15]

``rerun R.rrd --web-viewer`` serves the viewer (its wasm ships inside the
``rerun`` binary, so nothing is fetched from the network) and the recording
over gRPC, both bound to 127.0.0.1. Chromium's ``--screenshot`` switch captures
at the page's load event, before the viewer's wasm has been compiled and has
drawn anything; so Chromium runs headless with its DevTools endpoint on
127.0.0.1 and the picture is taken through ``Page.captureScreenshot`` after a
wall-clock wait. Both processes are stopped afterwards.

``--timing`` measures how long the recording takes to show: the page is
recorded frame by frame (``Page.startScreencast``) from the moment it is
opened, until nothing has changed for ``--settle`` seconds and a few frames
or ``--wait`` seconds have passed, and the time of the first frame from which
every frame looks like the last one is printed ("views drawn after T s"). The top bar and
the time panel, which change on their own, are left out of the comparison.
An empty recording measured the same way gives the viewer's own start-up on
the machine.
"""

from __future__ import annotations

import argparse
import asyncio
import base64
import io
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
from pathlib import Path

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--enable-unsafe-swiftshader", "--use-angle=swiftshader"]
#: A frame "looks like" another when at most this share of its 4 x 4 blocks differ by more than
#: BLOCK_TOLERANCE grey levels on average.
SAME_PICTURE, BLOCK_TOLERANCE = 0.002, 10.0
#: Frames after the first of the final picture that --timing waits for besides --settle seconds.
SETTLED_FRAMES = 3


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_http(url: str, seconds: float) -> object:
    deadline = time.monotonic() + seconds
    while True:
        try:
            with urllib.request.urlopen(url, timeout=2) as r:
                return r.read()
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def _wait_port(port: int, seconds: float) -> None:
    """Return once something accepts TCP connections on 127.0.0.1:port (the recording's gRPC server)."""
    deadline = time.monotonic() + seconds
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=2).close()
            return
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def _stop(process: subprocess.Popen) -> None:
    """Return nothing; stop a process started here and its children (its own session's process group)."""
    try:
        os.killpg(process.pid, signal.SIGTERM)
        process.wait(timeout=30)
    except ProcessLookupError:
        pass
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()


class _DevTools:
    """A DevTools connection to one page: ``call`` waits for its answer, screencast frames are kept as they come."""

    def __init__(self, ws):
        self.ws, self.next_id, self.frames = ws, 0, []

    @classmethod
    async def connect(cls, ws_url: str) -> _DevTools:
        from tornado.websocket import websocket_connect

        return cls(await websocket_connect(ws_url, max_message_size=1 << 28))

    async def send(self, method: str, params: dict) -> int:
        self.next_id += 1
        await self.ws.write_message(json.dumps({"id": self.next_id, "method": method, "params": params}))
        return self.next_id

    async def call(self, method: str, params: dict) -> dict:
        """Return the result of one DevTools method."""
        wanted = await self.send(method, params)
        while True:
            msg = await self._read(None)
            if msg.get("id") == wanted:
                return msg.get("result", {})

    async def pump(self, seconds: float) -> None:
        """Return after ``seconds`` of receiving (and acknowledging) screencast frames."""
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            try:
                await self._read(left)
            except asyncio.TimeoutError:
                return

    async def _read(self, timeout: float | None) -> dict:
        raw = await (asyncio.wait_for(self.ws.read_message(), timeout) if timeout else self.ws.read_message())
        if raw is None:
            raise ConnectionError("the DevTools connection closed")
        msg = json.loads(raw)
        if msg.get("method") == "Page.screencastFrame":
            self.frames.append((time.monotonic(), base64.b64decode(msg["params"]["data"])))
            await self.send("Page.screencastFrameAck", {"sessionId": msg["params"]["sessionId"]})
        return msg


async def _screenshot(ws_url: str, width: int, height: int) -> bytes:
    page = await _DevTools.connect(ws_url)
    await page.call("Emulation.setDeviceMetricsOverride", {"width": width, "height": height, "deviceScaleFactor": 1,
                                                           "mobile": False})
    await asyncio.sleep(2.0)  # let the viewer lay itself out at the new size
    png = base64.b64decode((await page.call("Page.captureScreenshot", {"format": "png"}))["data"])
    page.ws.close()
    return png


def _looks_alike(a, b) -> bool:
    """Return whether two pictures (greyscale arrays) show the same, the bars left out.

    Means over blocks of 4 x 4 pixels are compared, so that the noise of JPEG
    encoding (frames and screenshots are encoded differently) is not taken for a
    change, while a line drawn in a block shifts its mean by more than the tolerance.
    """
    import numpy as np

    if a.shape != b.shape:
        return False
    rows = slice(int(0.04 * a.shape[0]) // 4 * 4, int(0.96 * a.shape[0]) // 4 * 4)
    cols = slice(0, a.shape[1] // 4 * 4)

    def blocks(x):
        x = x[rows, cols].astype(np.float64)
        return x.reshape(x.shape[0] // 4, 4, x.shape[1] // 4, 4).mean(axis=(1, 3))

    return float(np.mean(np.abs(blocks(a) - blocks(b)) > BLOCK_TOLERANCE)) <= SAME_PICTURE


def _drawn_since(pictures) -> float | None:
    """Return the time of the first picture from which every one looks like the last (None: no pictures)."""
    if not pictures:
        return None
    final, since = pictures[-1][1], pictures[-1][0]
    for t, picture in reversed(pictures[:-1]):
        if not _looks_alike(picture, final):
            break
        since = t
    return since


async def _timed_load(ws_url: str, url: str, width: int, height: int, wait: float, settle: float
                      ) -> tuple[float | None, float, bytes]:
    """Return the seconds until the views were drawn (None: still changing at ``wait``), the seconds recorded,
    and a screenshot of the last picture."""
    import numpy as np
    from PIL import Image

    page = await _DevTools.connect(ws_url)
    await page.call("Emulation.setDeviceMetricsOverride", {"width": width, "height": height, "deviceScaleFactor": 1,
                                                           "mobile": False})
    await page.call("Page.startScreencast", {"format": "jpeg", "quality": 60, "maxWidth": width // 2,
                                             "maxHeight": height // 2})
    start = time.monotonic()
    await page.send("Page.navigate", {"url": url})
    pictures = []  # (seconds since the page was opened, greyscale frame)
    seen = 0  # screencast frames taken into ``pictures``
    drawn = None

    def picture(data: bytes):
        return np.asarray(Image.open(io.BytesIO(data)).convert("L"), dtype=np.int16)

    while time.monotonic() - start < wait:
        await page.pump(1.0)
        for t, data in page.frames[seen:]:
            pictures.append((t - start, picture(data)))
        seen = len(page.frames)
        if pictures and time.monotonic() - start - pictures[-1][0] > settle / 4:
            # an idle viewer sends no frames: ask for one (it comes once the viewer has drawn it)
            shot = await page.call("Page.captureScreenshot", {"format": "jpeg", "quality": 60, "clip": {
                "x": 0, "y": 0, "width": width, "height": height, "scale": 0.5}})
            pictures.append((time.monotonic() - start, picture(base64.b64decode(shot["data"]))))
        drawn = _drawn_since(pictures)
        # unchanged for ``settle`` seconds and over a few frames: a viewer busy drawing sends none meanwhile
        if drawn is not None and time.monotonic() - start - drawn >= settle and \
                sum(t >= drawn for t, _ in pictures) > SETTLED_FRAMES:
            break
    recorded = time.monotonic() - start
    await page.call("Page.stopScreencast", {})
    png = base64.b64decode((await page.call("Page.captureScreenshot", {"format": "png"}))["data"])
    page.ws.close()
    if drawn is not None and (recorded - drawn < settle or sum(t >= drawn for t, _ in pictures) <= SETTLED_FRAMES):
        drawn = None  # the picture was still changing, or the viewer still busy, when the recording stopped
    return drawn, recorded, png


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("recording", type=Path)
    parser.add_argument("png", type=Path)
    parser.add_argument("--wait", type=float, default=None,
                        help="seconds to let the viewer load and draw (default 30); with --timing, the most to wait "
                             "(default 180)")
    parser.add_argument("--size", default="1600,1000", help="window size WIDTH,HEIGHT")
    parser.add_argument("--timing", action="store_true", help="print how long the views take to be drawn")
    parser.add_argument("--settle", type=float, default=15.0,
                        help="with --timing: seconds without a change after which the views count as drawn")
    args = parser.parse_args(argv)
    wait = args.wait if args.wait is not None else (180.0 if args.timing else 30.0)
    width, height = (int(v) for v in args.size.split(","))
    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if rerun is None or chromium is None:
        print("needs the rerun command (rerun-sdk) and chromium", file=sys.stderr)
        return 2
    web, grpc, devtools = _free_port(), _free_port(), _free_port()
    viewer = subprocess.Popen([rerun, str(args.recording), "--web-viewer", "--bind", "127.0.0.1",
                               "--web-viewer-port", str(web), "--port", str(grpc)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
                              env={**os.environ, "BROWSER": "true"})  # never open a browser of its own
    browser = None
    profile = tempfile.mkdtemp(prefix="chromium-profile-")
    try:
        _wait_http(f"http://127.0.0.1:{web}/", 30)
        _wait_port(grpc, 30)
        source = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc}/proxy", safe="")
        url = f"http://127.0.0.1:{web}/?url={source}"
        browser = subprocess.Popen([chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
                                    f"--window-size={width},{height}", f"--remote-debugging-port={devtools}",
                                    "about:blank" if args.timing else url],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        pages = []
        while not pages:
            pages = [p for p in json.loads(_wait_http(f"http://127.0.0.1:{devtools}/json/list", 30))
                     if p["type"] == "page"]
        ws_url = pages[0]["webSocketDebuggerUrl"]
        if args.timing:
            drawn, recorded, png = asyncio.run(_timed_load(ws_url, url, width, height, wait, args.settle))
            print(f"{args.recording}: views drawn after {drawn:.1f} s" if drawn is not None else
                  f"{args.recording}: views still changing after {recorded:.0f} s")
        else:
            time.sleep(wait)
            png = asyncio.run(_screenshot(ws_url, width, height))
    finally:
        for process in (browser, viewer):
            if process is not None:
                _stop(process)
        shutil.rmtree(profile, ignore_errors=True)
    args.png.write_bytes(png)
    print(f"{args.png}: {len(png)} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())

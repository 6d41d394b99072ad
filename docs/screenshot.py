"""Screenshot of a recording in Rerun's web viewer, served on 127.0.0.1 and rendered by headless Chromium.

    python docs/screenshot.py R.rrd docs/recording.png [--wait 30]

``rerun R.rrd --web-viewer`` serves the viewer (its wasm ships inside the
``rerun`` binary, so nothing is fetched from the network) and the recording
over gRPC, both bound to 127.0.0.1. Chromium's ``--screenshot`` switch captures
at the page's load event, before the viewer's wasm has been compiled and has
drawn anything; so Chromium runs headless with its DevTools endpoint on
127.0.0.1 and the picture is taken through ``Page.captureScreenshot`` after a
wall-clock wait. Both processes are stopped afterwards.
"""

from __future__ import annotations

import argparse
import asyncio
import base64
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


async def _capture(ws_url: str, width: int, height: int) -> bytes:
    from tornado.websocket import websocket_connect

    ws = await websocket_connect(ws_url, max_message_size=1 << 28)
    calls = [("Emulation.setDeviceMetricsOverride", {"width": width, "height": height, "deviceScaleFactor": 1,
                                                      "mobile": False}),
             ("Page.captureScreenshot", {"format": "png"})]
    result = None
    for i, (method, params) in enumerate(calls, start=1):
        await ws.write_message(json.dumps({"id": i, "method": method, "params": params}))
        while True:
            msg = json.loads(await ws.read_message())
            if msg.get("id") == i:
                result = msg
                break
        if i == 1:
            await asyncio.sleep(2.0)  # let the viewer lay itself out at the new size
    ws.close()
    return base64.b64decode(result["result"]["data"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("recording", type=Path)
    parser.add_argument("png", type=Path)
    parser.add_argument("--wait", type=float, default=30.0, help="seconds to let the viewer load and draw")
    parser.add_argument("--size", default="1600,1000", help="window size WIDTH,HEIGHT")
    args = parser.parse_args(argv)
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
        browser = subprocess.Popen([chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
                                    f"--window-size={width},{height}", f"--remote-debugging-port={devtools}",
                                    f"http://127.0.0.1:{web}/?url={source}"],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        pages = []
        while not pages:
            pages = [p for p in json.loads(_wait_http(f"http://127.0.0.1:{devtools}/json/list", 30))
                     if p["type"] == "page"]
        time.sleep(args.wait)
        png = asyncio.run(_capture(pages[0]["webSocketDebuggerUrl"], width, height))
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

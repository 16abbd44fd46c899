#!/usr/bin/env python3
"""Open a roadwear report.html in headless Chromium and check it as rendered.

Chromium is driven over the DevTools protocol on a pipe
(--remote-debugging-pipe: JSON messages ending in NUL on fds 3 and 4), so
nothing beyond the Python standard library is needed. The check fails on
  * a console error, an uncaught exception or an error logged by the browser
    (a resource that failed to load among them);
  * any request that is not the report itself (the page must need no network);
  * an expected table or figure that is missing or empty in the DOM
    (parsed with html.parser), or a figure laid out with no size.
With --screenshot, a PNG of the top of the page is written.

usage: browser_check.py [--chromium PATH] [--screenshot PNG] [--width PX] [--height PX] [--scale S]
                        REPORT.html ID[=ROWS] ...
ID is an element id: `table-…` (with =ROWS, the table's total rows) or `figure-…`.
"""

import argparse
import base64
import json
import os
import pathlib
import select
import shutil
import subprocess
import sys
import tempfile
import time
from html.parser import HTMLParser

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--hide-scrollbars",
    "--remote-debugging-pipe",
]
TIMEOUT_S = 60


class Browser:
    """Chromium with a DevTools pipe; messages are JSON ending in NUL."""

    def __init__(self, exe):
        self.profile = tempfile.mkdtemp(prefix="roadwear-chromium.")
        # fds 3 (we write commands) and 4 (it writes replies) of the child.
        cmd_r, self.cmd_w = os.pipe()
        self.rep_r, rep_w = os.pipe()
        os.set_inheritable(cmd_r, True)
        os.set_inheritable(rep_w, True)

        def fds():
            os.dup2(cmd_r, 3)
            os.dup2(rep_w, 4)

        self.proc = subprocess.Popen(
            [exe, *FLAGS, f"--user-data-dir={self.profile}", "about:blank"],
            preexec_fn=fds,
            close_fds=False,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(cmd_r)
        os.close(rep_w)
        self.buf = b""
        self.next_id = 0
        self.events = []
        self.session = None

    def send(self, method, params=None, session=True):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session and self.session:
            msg["sessionId"] = self.session
        os.write(self.cmd_w, json.dumps(msg).encode() + b"\0")
        want = self.next_id
        while True:
            m = self.read()
            if m.get("id") == want:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            self.events.append(m)

    def read(self, deadline=None):
        deadline = deadline or time.monotonic() + TIMEOUT_S
        while b"\0" not in self.buf:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self.rep_r], [], [], left)[0]:
                raise TimeoutError("no reply from Chromium")
            chunk = os.read(self.rep_r, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the pipe")
            self.buf += chunk
        msg, _, self.buf = self.buf.partition(b"\0")
        return json.loads(msg)

    def wait_event(self, method):
        for i, m in enumerate(self.events):
            if m.get("method") == method:
                return self.events.pop(i)
        deadline = time.monotonic() + TIMEOUT_S
        while True:
            m = self.read(deadline)
            if m.get("method") == method:
                return m
            self.events.append(m)

    def close(self):
        try:
            self.send("Browser.close", session=False)
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self.cmd_w)
        os.close(self.rep_r)
        shutil.rmtree(self.profile, ignore_errors=True)


class Dom(HTMLParser):
    """Tables (id → body rows, data-rows, filled cells) and figures (id → svg elements)."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tables, self.figures = {}, {}
        self.table = self.figure = None
        self.in_body = self.in_td = self.in_svg = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table" and a.get("id"):
            self.table = a["id"]
            self.tables[self.table] = {"rows": 0, "data_rows": int(a.get("data-rows", -1)), "filled": 0, "cells": 0}
        elif tag == "tbody" and self.table:
            self.in_body = True
        elif tag == "tr" and self.in_body:
            self.tables[self.table]["rows"] += 1
        elif tag == "td" and self.in_body:
            self.tables[self.table]["cells"] += 1
            self.in_td = True
        elif tag == "figure" and a.get("id"):
            self.figure = a["id"]
            self.figures[self.figure] = {"svg": 0, "elements": 0, "text": 0}
        elif self.figure and tag == "svg":
            self.figures[self.figure]["svg"] += 1
            self.in_svg = True
        elif self.figure and self.in_svg:
            self.figures[self.figure]["elements"] += 1
            if tag == "text":
                self.figures[self.figure]["text"] += 1

    def handle_endtag(self, tag):
        if tag == "table":
            self.table, self.in_body = None, False
        elif tag == "tbody":
            self.in_body = False
        elif tag == "td":
            self.in_td = False
        elif tag == "figure":
            self.figure = None
        elif tag == "svg":
            self.in_svg = False

    def handle_data(self, data):
        if self.in_td and data.strip():
            self.tables[self.table]["filled"] += 1
            self.in_td = False


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    ap.add_argument("--screenshot")
    ap.add_argument("--width", type=int, default=1280)
    ap.add_argument("--height", type=int, default=1600)
    ap.add_argument("--scale", type=float, default=1.0, help="screenshot scale (0.5: half the pixels each way)")
    ap.add_argument("report")
    ap.add_argument("expect", nargs="+")
    args = ap.parse_args()
    url = pathlib.Path(args.report).resolve().as_uri()
    errors = []

    b = Browser(args.chromium)
    try:
        target = b.send("Target.createTarget", {"url": "about:blank"}, session=False)["targetId"]
        b.session = b.send("Target.attachToTarget", {"targetId": target, "flatten": True}, session=False)["sessionId"]
        for domain in ["Page", "Runtime", "Log", "Network"]:
            b.send(f"{domain}.enable")
        b.send("Emulation.setDeviceMetricsOverride",
               {"width": args.width, "height": args.height, "deviceScaleFactor": 1, "mobile": False})
        b.send("Page.navigate", {"url": url})
        b.wait_event("Page.loadEventFired")
        html = b.send("Runtime.evaluate",
                      {"expression": "document.documentElement.outerHTML", "returnByValue": True})["result"]["value"]
        boxes = b.send("Runtime.evaluate", {
            "expression": "JSON.stringify(Array.from(document.querySelectorAll('figure svg'))"
                          ".map(s => [s.closest('figure').id, s.getBoundingClientRect().width, s.getBoundingClientRect().height]))",
            "returnByValue": True})["result"]["value"]
        if args.screenshot:
            clip = {"x": 0, "y": 0, "width": args.width, "height": args.height, "scale": args.scale}
            shot = b.send("Page.captureScreenshot", {"format": "png", "clip": clip})["data"]
            pathlib.Path(args.screenshot).parent.mkdir(parents=True, exist_ok=True)
            pathlib.Path(args.screenshot).write_bytes(base64.b64decode(shot))
        # Let late messages arrive, then look at every event.
        try:
            b.send("Runtime.evaluate", {"expression": "1"})
        except Exception as e:
            errors.append(f"the page stopped answering: {e}")
        for m in b.events:
            p = m.get("params", {})
            meth = m.get("method")
            if meth == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                errors.append(f"console {p['type']}: {[a.get('value', a.get('description')) for a in p.get('args', [])]}")
            elif meth == "Runtime.exceptionThrown":
                errors.append(f"exception: {p.get('exceptionDetails', {}).get('text')}")
            elif meth == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                errors.append(f"browser log error: {p['entry'].get('text')} {p['entry'].get('url', '')}")
            elif meth == "Network.requestWillBeSent":
                u = p.get("request", {}).get("url", "")
                if u != url and not u.startswith("data:"):
                    errors.append(f"a request out of the report: {u}")
            elif meth == "Network.loadingFailed":
                errors.append(f"a load failed: {p.get('errorText')}")
    finally:
        b.close()

    dom = Dom()
    dom.feed(html)
    sizes = {fid: (w, h) for fid, w, h in json.loads(boxes)}
    for e in args.expect:
        eid, _, rows = e.partition("=")
        if eid.startswith("table-"):
            t = dom.tables.get(eid)
            if t is None:
                errors.append(f"no table #{eid}")
                continue
            # Every row, or a long table's first 200.
            cut = t["data_rows"] > 200 and t["rows"] == 200
            if t["rows"] == 0 or (t["rows"] != t["data_rows"] and not cut):
                errors.append(f"#{eid}: {t['rows']} rows shown of data-rows {t['data_rows']}")
            if rows and t["data_rows"] != int(rows):
                errors.append(f"#{eid}: {t['data_rows']} rows, expected {rows}")
            if t["filled"] < t["cells"] // 2:
                errors.append(f"#{eid}: only {t['filled']} of {t['cells']} cells hold text")
        elif eid.startswith("figure-"):
            f = dom.figures.get(eid)
            if f is None or f["svg"] != 1:
                errors.append(f"no inline <svg> in #{eid}")
                continue
            if f["elements"] < 20 or f["text"] < 3:
                errors.append(f"#{eid}: an empty figure ({f['elements']} elements, {f['text']} texts)")
            w, h = sizes.get(eid, (0, 0))
            if w < 300 or h < 100:
                errors.append(f"#{eid}: laid out at {w:.0f}×{h:.0f} px")
        else:
            errors.append(f"unknown expectation {e}")
    name = pathlib.Path(args.report)
    if errors:
        for e in errors:
            print(f"browser check: {name}: {e}", file=sys.stderr)
        return 1
    print(f"browser check: {name}: {len(dom.tables)} tables, {len(dom.figures)} figures rendered, "
          f"no console errors, no requests out" + (f"; screenshot {args.screenshot}" if args.screenshot else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())

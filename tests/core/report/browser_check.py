#!/usr/bin/env python3
"""The report's pages in a real browser (headless Chromium from Debian).

Runs a small matrix with seeds on the real data (two policies x two seeds;
the explorer, which uses no seed, runs once;
a few val_seen episodes), writes `mic report`, and opens the pages from
disk in Chromium: each loads with no console message (the pages have no
scripts: any message is an error), every link is relative and reaches a
file, the episode page's map has one line per walked hop of the episode's
record, and its screenshot is not blank and shows the trajectory's colour.
Standard library only. Usage:
  browser_check.py --mic build/bin/mic --data ../shared/data [--work DIR]
Without --work it works in a new temporary folder, removed when every check
passed (kept, and named, when one failed).
"""
import argparse
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

CONFIG = """name: browser_check
split: val_seen
max_actions: 15
episodes: {episodes}
defaults:
  perceiver: roasp-clip-labels
  demo_selector: tfidf
  planner: [hli]
matrix:
  policy: [explorer, random]
  seed: [0, 1]
"""
TRAJECTORY_RGB = (0x1F, 0x5F, 0xBF)  # svg.map .traj stroke (core/report/html.cpp)


def fail(msg):
    print("FAIL: " + msg)
    print("(its files are in %s)" % WORK)
    sys.exit(1)


def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kw)
    if p.returncode != 0:
        fail("%s exited %d\n%s\n%s" % (" ".join(cmd), p.returncode, p.stdout[-3000:], p.stderr[-3000:]))
    return p


def chromium(args, page):
    exe = shutil.which("chromium")
    if not exe:
        fail("chromium is not installed (scripts/setup.sh installs the Debian package)")
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr", "--v=0",
           "--window-size=1400,1400", "--user-data-dir=" + os.path.join(WORK, "chromium-profile")] + args
    p = subprocess.run(cmd + ["file://" + os.path.abspath(page)], capture_output=True, text=True, timeout=120)
    if p.returncode != 0:
        fail("chromium on %s exited %d\n%s" % (page, p.returncode, p.stderr[-3000:]))
    console = [l for l in p.stderr.splitlines() if ":CONSOLE" in l]
    if console:
        fail("console messages on %s:\n%s" % (page, "\n".join(console)))
    return p.stdout


def png_pixels(path):
    """(width, height, rows of RGB(A) bytes) of an 8-bit RGB/RGBA PNG."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail(path + " is not a PNG")
    pos, idat, w, h, channels = 8, b"", 0, 0, 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
            if depth != 8 or colour not in (2, 6):
                fail("%s: PNG depth %d colour type %d not handled" % (path, depth, colour))
            channels = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, rows, prev = zlib.decompress(idat), w * channels, [], bytearray(w * channels)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b, c = prev[i], prev[i - channels] if i >= channels else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, channels, rows


def check_links(page, dom):
    hrefs = re.findall(r'href="([^"]*)"', dom)
    for h in hrefs:
        if h.startswith("#"):
            continue
        if "://" in h or h.startswith("/"):
            fail("%s links outside the folder: %s" % (page, h))
        target = os.path.join(os.path.dirname(page), h.split("#")[0])
        if not os.path.isfile(target):
            fail("%s links to %s, which is not there" % (page, h))
    if re.search(r'\ssrc="', dom):
        fail(page + " loads a resource (src=)")
    return len(hrefs)


def check_episode_page(page, record):
    dom = chromium(["--dump-dom"], page)
    check_links(page, dom)
    hops = set(int(k) for k in re.findall(r'class="traj[^"]*" data-hop="(\d+)"', dom))
    want = set(range(1, len(record["trajectory"])))
    if hops != want:
        fail("%s: the map's trajectory hops %s, the record walked %s" % (page, sorted(hops), sorted(want)))
    if dom.count('class="step-no"') == 0 or 'class="start"' not in dom:
        fail(page + ": no step numbers or start marker on the map")
    shot = os.path.join(WORK, "episode.png")
    chromium(["--screenshot=" + shot, "--hide-scrollbars"], page)
    w, h, ch, rows = png_pixels(shot)
    colours, blue = set(), 0
    for row in rows[::2]:
        for x in range(0, w * ch, ch * 2):
            rgb = tuple(row[x:x + 3])
            colours.add(rgb)
            blue += all(abs(rgb[k] - TRAJECTORY_RGB[k]) < 40 for k in range(3))
    if len(colours) < 20:
        fail("%s: the screenshot is blank (%d colours)" % (page, len(colours)))
    if blue < 20:
        fail("%s: the trajectory's colour is not on screen (%d pixels)" % (page, blue))
    print("ok %s: %d hops, %d colours, %d trajectory pixels" % (os.path.basename(page), len(hops), len(colours), blue))


def main():
    global WORK
    ap = argparse.ArgumentParser()
    ap.add_argument("--mic", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--work", help="the folder to work in (emptied first); default: a new temporary one")
    ap.add_argument("--episodes", type=int, default=8)
    a = ap.parse_args()
    if a.work:
        WORK = os.path.abspath(a.work)
        shutil.rmtree(WORK, ignore_errors=True)
        os.makedirs(WORK)
    else:
        WORK = tempfile.mkdtemp(prefix="mic_browser_check_")
    cfg = os.path.join(WORK, "browser_check.yaml")
    open(cfg, "w").write(CONFIG.format(episodes=a.episodes))
    out, cache = os.path.join(WORK, "out"), os.path.join(WORK, "cache")
    run([a.mic, "run", cfg, "--out", out, "--data", a.data, "--cache-dir", cache, "--jobs", "2"])
    run([a.mic, "report", out, "--cache-dir", cache])
    report = os.path.join(out, "report")

    manifest = json.load(open(os.path.join(out, "experiment.json")))
    pages = [os.path.join(report, "index.html"), os.path.join(report, "analysis.html")]
    for page in pages:
        dom = chromium(["--dump-dom"], page)
        print("ok %s: %d links" % (os.path.basename(page), check_links(page, dom)))
    index = open(pages[0]).read()
    if index.count(">episodes</a>") != len(manifest["cells"]):
        fail("index.html does not link every cell's page")
    analysis = open(pages[1]).read()
    # (the error bars' lengths are the unit tests' business: here the seeds may agree)
    # The explorer declares no use of the seed (mic::kUsesSeed): it runs once,
    # so only the random walk is a group of 2 seeds.
    if analysis.count("(mean ± std over 2 seeds)") != 1 or "<rect class='outcome " not in analysis:
        fail("analysis.html has no chart for the random walk's seed group, or one for the seedless explorer, "
             "or no outcome chart")

    # The longest walk of the first cell, and a side-by-side page.
    folder = manifest["cells"][0]["folder"]
    records = [json.loads(l) for l in open(os.path.join(out, folder, "episodes.jsonl"))]
    record = max(records, key=lambda r: len(r["trajectory"]))
    cell_page = os.path.join(report, "cells", folder, "index.html")
    check_links(cell_page, open(cell_page).read().replace("'", '"'))  # its links (no need for a browser here)
    check_episode_page(os.path.join(report, "cells", folder, record["instr_id"] + ".html"), record)
    side = [os.path.join(d, f) for d, _, fs in os.walk(os.path.join(report, "compare")) for f in fs if d.count("--")]
    if not side:
        fail("no side-by-side episode page under compare/ (the random and explorer cells solved the same episodes?)")
    dom = chromium(["--dump-dom"], side[0])
    check_links(side[0], dom)
    if dom.count('<section class="panel">') != 2:
        fail(side[0] + " does not show two cells")
    print("ok %s" % os.path.relpath(side[0], report))
    if not a.work:
        shutil.rmtree(WORK, ignore_errors=True)


if __name__ == "__main__":
    main()

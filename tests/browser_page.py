"""The viewer in a real browser: Debian's headless Chromium with SwiftShader,
driven by selenium. Checks what a person would see and do, and prints one
JSON object of findings for tests/web_browser.rs to judge.

    browser_page.py watch URL CONTROL [SCREENSHOT]  # during `hrrtc demo --view`
    browser_page.py drive URL CONTROL               # keys move the part

CONTROL is the daemon's control endpoint; the daemon's own status, asked
over ZeroMQ as any client would, is what the page is compared with.
"""

import io
import json
import sys
import time

import numpy as np
from PIL import Image
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains

from hrrtc_client import Control

BACKGROUND = (0x14, 0x17, 0x1C)


def browser():
    o = webdriver.ChromeOptions()
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
              "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
              "--window-size=1280,800", "--force-device-scale-factor=1"):
        o.add_argument(a)
    o.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)


class Daemon:
    """get_status over the control socket (PROTOCOL.md section 10), through
    the project's client package (clients/python)."""

    def __init__(self, endpoint):
        self.control = Control(endpoint, timeout=3.0)

    def status(self):
        return self.control.request("get_status")


def wait(what, condition, seconds, show=None):
    until = time.monotonic() + seconds
    while time.monotonic() < until:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise SystemExit(f"timed out waiting for {what}" + (f": {show()}" if show else ""))


def pixels(driver):
    return np.asarray(Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB")).astype(int)


def after_frames(driver, n=2):
    """Waits until the page has drawn n more frames, so the canvas shows
    what was set."""
    start = driver.execute_script("return window.hrrtc.frames || 0")
    wait("frames", lambda: driver.execute_script("return window.hrrtc.frames || 0") >= start + n, 30)


def console_errors(driver):
    return [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def hud(driver, name):
    return driver.find_element("id", f"hud-{name}").text


# Loses one roadmap delta in three between the page's WebSocket and the
# page, counted in window.hrrtc.lost.
LOSE_DELTAS = """
const c = window.hrrtc.connection, deliver = c.onMessage;
window.hrrtc.lost = 0;
let k = 0;
c.onMessage = (topic, msg) => {
  if (topic === 'roadmap' && k++ % 3 === 2) { window.hrrtc.lost++; return; }
  deliver(topic, msg);
};
"""


def open_page(driver, url):
    # One frame a second: SwiftShader draws in software, on the cores the
    # planner and the page's own messages need.
    driver.get(url + "?fps=1")
    wait("the scene", lambda: driver.execute_script("return window.hrrtc && window.hrrtc.scene"), 60)


def watch(url, control, screenshot):
    d, daemon, out = browser(), Daemon(control), {}
    try:
        open_page(d, url)
        after_frames(d)
        # The obstacles' region differs from the background; the corners of
        # the window, outside the scene's bounds, do not.
        img = pixels(d)
        rects = d.execute_script("return window.hrrtc.view.obstacleRects()")
        inside = []
        for r in rects:
            l, t = max(int(r["left"]), 0), max(int(r["top"]), 0)
            rr, b = min(int(r["right"]), img.shape[1]), min(int(r["bottom"]), img.shape[0])
            region = img[t:b, l:rr]
            if region.size:
                inside.append(float((np.abs(region - BACKGROUND).sum(axis=2) > 30).mean()))
        corner = img[300:340, 1200:1270]
        out["obstacles"] = len(rects)
        out["obstacle_fill"] = inside
        out["corner_fill"] = float((np.abs(corner - BACKGROUND).sum(axis=2) > 30).mean())


        # While the planner runs, the HUD's node count follows the daemon's.
        # The deadlines are for a loaded machine, where a software-rendered
        # frame at ?fps=1 can take seconds: they bound a hang, not a speed.
        # While the planner runs, one roadmap delta in three is lost before
        # the page sees it, as when the gateway's mailbox for a slow tab
        # overflows (a software-rendered tab on a loaded machine). Throttling
        # the page's network does not do it here: Chromium and the loopback
        # socket buffer some 10 MB, as much as the whole demo's roadmap. The
        # page must notice the gaps and catch up from get_roadmap pages.
        d.execute_script(LOSE_DELTAS)
        samples = []
        for look in range(15):
            before = daemon.status()
            if before["solved"]:
                break
            shown = wait("the HUD to catch up", lambda: (
                lambda v: v if v.isdigit() and int(v) >= before["nodes"] else None)(hud(d, "nodes")), 20,
                lambda: f"HUD {hud(d, 'nodes')}, daemon {before['nodes']} then {daemon.status()['nodes']}")
            after = daemon.status()
            samples.append([before["nodes"], int(shown), after["nodes"]])
        out["hud_samples"] = samples
        final = wait("the solution", lambda: (lambda s: s if s["solved"] else None)(daemon.status()), 120)
        out["final_nodes"] = final["nodes"]
        out["hud_final"] = int(wait("the HUD's final count", lambda: (
            lambda v: v if v == str(final["nodes"]) else None)(hud(d, "nodes")), 30,
            lambda: f"HUD {hud(d, 'nodes')}, daemon {final['nodes']}"))
        out["hud_state"] = hud(d, "state")
        wait("the path", lambda: d.execute_script("return window.hrrtc.path"), 10)
        # Every node and edge of the daemon's roadmap held, the missed ones
        # from get_roadmap pages; then the lines with and without.
        held = ("const r = window.hrrtc.roadmap.held; "
                "return r.nodes === arguments[0] && r.edges === arguments[1]")
        wait("the roadmap", lambda: d.execute_script(held, final["nodes"], final["edges"]), 60,
             lambda: f'page {d.execute_script("return [window.hrrtc.roadmap.held, window.hrrtc.errors]")}, '
                     f'daemon {final["nodes"]} nodes, {final["edges"]} edges')
        out["deltas"] = d.execute_script("return window.hrrtc.deltas")
        out["lost"] = d.execute_script("return window.hrrtc.lost")
        out["final_edges"] = final["edges"]
        out["edges_drawn"] = d.execute_script("return window.hrrtc.roadmap.edges")
        after_frames(d)
        with_roadmap = pixels(d)
        d.execute_script("window.hrrtc.roadmap.lines.visible = false")
        after_frames(d)
        without = pixels(d)
        d.execute_script("window.hrrtc.roadmap.lines.visible = true")
        after_frames(d)
        out["roadmap_pixels"] = float((np.abs(with_roadmap - without).sum(axis=2) > 30).mean())
        if screenshot:
            d.save_screenshot(screenshot)
        out["errors"] = console_errors(d) + d.execute_script("return window.hrrtc.errors")

        # A page opened after the solve gets the whole roadmap from pages.
        open_page(d, url)
        wait("the late page's roadmap", lambda: d.execute_script(held, final["nodes"], final["edges"]), 60,
             lambda: f'page {d.execute_script("return [window.hrrtc.roadmap.held, window.hrrtc.errors]")}, '
                     f'daemon {final["nodes"]} nodes, {final["edges"]} edges')
        out["late_edges_drawn"] = d.execute_script("return window.hrrtc.roadmap.edges")
        out["errors"] += console_errors(d) + d.execute_script("return window.hrrtc.errors")
    finally:
        d.quit()
    print(json.dumps(out))


def drive(url, control):
    d, daemon, out = browser(), Daemon(control), {}
    try:
        open_page(d, url)
        start = d.execute_script("return window.hrrtc.mouse.position.toArray()")
        before = daemon.status()
        ActionChains(d).key_down("d").pause(2.0).key_up("d").perform()
        # The page keeps holding the device after the key is up.
        time.sleep(0.5)
        after = daemon.status()
        out["moved"] = d.execute_script("return window.hrrtc.mouse.position.x") - start[0]
        out["feedback_x"] = d.execute_script(
            "return window.hrrtc.feedback && window.hrrtc.feedback.pose.position[0]")
        out["start_x"] = start[0]
        out["hud_driving"] = hud(d, "driving")
        out["hud_link"] = hud(d, "link")
        for k in ("device_states",):
            out[k] = after[k] - before[k]
        out["web_device_states"] = after["web"]["device_states"] - before["web"]["device_states"]
        out["operator_drawn"] = after["sources"]["operator"]["drawn"] - before["sources"]["operator"]["drawn"]
        out["contact_drawn"] = after["sources"]["contact"]["drawn"] - before["sources"]["contact"]["drawn"]
        out["unchanged"] = after["sources"]["unchanged"] - before["sources"]["unchanged"]
        out["mode"] = d.execute_script("return window.hrrtc.feedback && window.hrrtc.feedback.mode")
        out["link"] = after["link"]
        out["errors"] = console_errors(d) + d.execute_script("return window.hrrtc.errors")
    finally:
        d.quit()
    print(json.dumps(out))


if __name__ == "__main__":
    mode, url, control = sys.argv[1:4]
    if mode == "watch":
        watch(url, control, sys.argv[4] if len(sys.argv) > 4 else None)
    else:
        drive(url, control)

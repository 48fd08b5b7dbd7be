"""roll-monitor display: the page state (pure), the read-only server, and the page in a real
browser (headless Chromium) while the real node replays a bundled bag over localhost DDS."""

import json
import math
import os
import queue
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from roll_monitor.display.fields import FIELDS, INPUT_AGES, PARTS
from roll_monitor.display.server import serve
from roll_monitor.display.state import SOURCE_WORDS, BridgeState, Status, shown

REPO = Path(__file__).resolve().parents[1]
BAG = REPO / "bags" / "head_sea_parametric.mcap"
# Screenshots go to a temporary folder; ROLL_MONITOR_SCREENSHOTS=docs/img refreshes the ones in docs/.
IMG = Path(os.environ.get("ROLL_MONITOR_SCREENSHOTS") or tempfile.mkdtemp(prefix="roll_monitor_display_"))
DOMAIN = 10 + (os.getpid() + 67) % 90  # private DDS domain (test_node: +0, +1; test_demo: +45)
RATE = 40.0  # the 600 s voyage in 15 s
LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


# -- the state, pure ------------------------------------------------------------------------------
def _statuses(roll="1.5", amplitude="4.0", level=0):
    return [
        Status("stability", 0, "T0 22.46 s", {"natural_period_s": "22.4612", "gm_m": "n/a"}),
        Status("roll", level, "roll amplitude 4.0 deg", {"roll_deg": roll, "roll_amplitude_deg": amplitude}),
        Status("inputs", 0, "all inputs fresh", {"imu_age_s": "0.3", "speed_age_s": "45"}),
    ]


def test_state_formats_fixed_decimals_and_says_why_gm_is_missing():
    state = BridgeState(stale_after_s=5.0)
    state.update(_statuses(), received_s=100.0, stamp_s=1000.0)
    view = state.view(101.0)
    assert view["fields"]["t0_s"] == "22.46" and view["fields"]["gm_m"] == "n/a"
    assert view["why"] == {"t0": "", "gm": "T0 22.46 s"}
    assert view["levels"]["roll"] == {"level": "OK", "message": "roll amplitude 4.0 deg"}
    assert view["levels"]["resonance"]["level"] == "STALE"  # never received: not shown as OK
    # IMU 0.3 s old is fresh; speed 45 s old is past inputs.timeout_s (30 s): greyed.
    assert {row["name"]: row["state"] for row in view["inputs"]}["IMU"] == "OK"
    assert {row["name"]: row["state"] for row in view["inputs"]}["speed"] == "STALE"
    assert shown("inf", 2) == "∞" and shown("nan", 2) == "n/a" and shown("garbage", 1) == "n/a"


def test_warnings_give_each_reason_its_own_line_events_in_words():
    state = BridgeState()
    state.update(
        [
            Status(
                "resonance",
                2,
                "parametric ERROR: Te 11.19 s; T0 is a prior; "
                "parametric_onset: amplitude 1.1 deg growing x1.19 per cycle",
                {},
            ),
            Status("roll", 1, "roll_limit: roll amplitude 15.9 deg", {}),
        ],
        received_s=1.0,
        stamp_s=1.0,
    )
    assert [(w["part"], w["level"], w["message"]) for w in state.view(1.0)["warnings"]] == [
        ("resonance", "ERROR", "parametric ERROR: Te 11.19 s"),
        ("resonance", "ERROR", "parametric onset: amplitude 1.1 deg growing x1.19 per cycle"),
        ("resonance", "ERROR", "T0 is a prior"),
        ("stability", "STALE", "no status from the node yet"),  # never heard: not silently OK
        ("advisory", "STALE", "no status from the node yet"),
        ("inputs", "STALE", "no status from the node yet"),
        ("roll", "WARN", "roll limit: roll amplitude 15.9 deg"),
    ]
    state.update(
        [
            Status("advisory", 2, "recommend heading 005 deg; T0 is a prior", {}),
            Status("inputs", 2, "no IMU data for 3.0 s", {}),
        ],
        received_s=1.0,
        stamp_s=1.0,
    )
    assert [w["message"] for w in state.view(1.0)["warnings"]][:4] == [
        "parametric ERROR: Te 11.19 s",
        "recommend heading 005 deg",
        "no IMU data for 3.0 s",
        "parametric onset: amplitude 1.1 deg growing x1.19 per cycle",
    ]  # headlines, then events


def test_state_goes_stale_when_the_node_falls_silent():
    state = BridgeState(stale_after_s=5.0)
    state.update(_statuses(level=1), received_s=100.0, stamp_s=1000.0)
    assert state.view(104.9)["levels"]["roll"]["level"] == "WARN" and not state.view(104.9)["stale"]
    late = state.view(105.1)
    assert late["stale"] and late["levels"]["roll"]["level"] == "STALE"
    assert "it last said WARN: roll amplitude 4.0 deg" in late["levels"]["roll"]["message"]
    assert {row["state"] for row in late["inputs"]} <= {"STALE", "none"}


def test_trend_keeps_fifteen_minutes_one_point_a_second_and_restarts_when_time_goes_back():
    state = BridgeState()
    for i in range(2001):  # 2 Hz statuses for 1000 s
        state.update(_statuses(roll=str(math.sin(i / 10))), received_s=i * 0.5, stamp_s=1000.0 + i * 0.5)
    trend = state.view(1000.0)["trend"]
    assert trend["t"][0] >= -900.0 and trend["t"][-1] == 0.0
    assert len(trend["t"]) == 901  # one per second over the 900 s window, both ends included
    state.update(_statuses(), received_s=1001.0, stamp_s=10.0)  # a new replay starts
    assert state.view(1001.0)["trend"]["t"] == [0.0]


def test_a_late_latched_copy_never_overwrites_a_fresh_status():
    state = BridgeState(stale_after_s=5.0)
    state.update([Status("resonance", 2, "parametric ERROR", {})], received_s=10.0, stamp_s=1.0)
    state.update([Status("resonance", 0, "older latched copy", {})], received_s=10.1, latched=True)
    assert state.view(10.2)["levels"]["resonance"]["message"] == "parametric ERROR"
    state.update([Status("resonance", 1, "latched, the node ticks no more", {})], received_s=16.0, latched=True)
    assert state.view(16.1)["levels"]["resonance"]["level"] == "WARN"


# -- the server: read-only, local --------------------------------------------------------------------
def test_server_serves_the_page_and_state_and_refuses_to_change_anything():
    state = BridgeState()
    state.update(_statuses(), received_s=time.monotonic(), stamp_s=1000.0)
    server = serve(state, "127.0.0.1", 0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}"
    try:
        assert b"<title>Roll monitor</title>" in urllib.request.urlopen(base + "/").read()
        assert b"EventSource" in urllib.request.urlopen(base + "/static/app.js").read()
        assert json.loads(urllib.request.urlopen(base + "/api/state").read())["fields"]["t0_s"] == "22.46"
        for method, path, code in (
            ("POST", "/api/state", 405),
            ("PUT", "/", 405),
            ("DELETE", "/", 405),
            ("GET", "/static/../fields.py", 404),
            ("GET", "/static/nope.js", 404),
        ):
            with pytest.raises(urllib.error.HTTPError) as refused:
                urllib.request.urlopen(
                    urllib.request.Request(base + path, data=b"x" if method != "GET" else None, method=method)
                )
            assert refused.value.code == code, (method, path)
        # A browser that goes away mid-stream ends its own stream only.
        stream = urllib.request.urlopen(base + "/api/events", timeout=5)
        assert stream.readline().startswith(b"data: {")
        stream.close()
        time.sleep(0.6)  # the server's next push meets the closed socket
        assert json.loads(urllib.request.urlopen(base + "/api/state").read())["fields"]["t0_s"] == "22.46"
    finally:
        server.close()


def test_malformed_statuses_show_as_unknown_not_as_a_crash():
    state = BridgeState()
    state.update(
        [
            Status("roll", 7, "", {"roll_deg": "", "roll_amplitude_deg": "1e400"}),
            Status("inputs", 0, "x", {"imu_age_s": "-nan"}),
            Status("not_ours", 0, "", {}),
        ],
        received_s=1.0,
        stamp_s=float("nan"),
    )
    view = state.view(1.0)
    assert view["levels"]["roll"]["level"] == "STALE"  # a level byte out of range is not OK
    assert view["fields"]["roll_deg"] == "n/a" and view["fields"]["roll_amplitude_deg"] == "∞"
    assert {row["name"]: row["state"] for row in view["inputs"]}["IMU"] == "none"
    json.dumps(view, allow_nan=False)  # strict JSON for the browser


def test_display_binds_to_localhost_unless_told():
    from roll_monitor.cli import build_parser

    assert build_parser().parse_args(["display"]).bind == "127.0.0.1"
    assert build_parser().parse_args(["display", "--bind", "10.0.0.5"]).bind == "10.0.0.5"
    with pytest.raises(SystemExit):
        build_parser().parse_args(["display", "--bind", "bridge"])


# -- the page in a real browser, the real node, real DDS -----------------------------------------------
def chromium() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        pytest.skip("no Chromium for the browser test: install it with `apt-get install chromium` (Debian/Ubuntu)")
    pytest.importorskip("playwright.sync_api", reason="playwright is in the test extra: pip install -e '.[test]'")
    return path


class Diagnostics:
    """The test's own /diagnostics subscriber (what the node said, by stamp) and a /clock publisher."""

    def __init__(self):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock

        self.context = Context()
        rclpy.init(context=self.context, domain_id=DOMAIN)
        self.node = rclpy.create_node("test_display_listener", context=self.context)
        self.by_stamp, self.keys = {}, {part: set() for part in PARTS}
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 100)
        self.clock = self.node.create_publisher(Clock, "/clock", 10)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.stopping = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while not self.stopping.is_set():
            self.executor.spin_once(timeout_sec=0.1)

    def _on_diagnostics(self, msg):
        statuses = {}
        for s in msg.status:
            part = s.name.removeprefix("roll_monitor: ")
            statuses[part] = (
                s.level[0] if isinstance(s.level, bytes) else int(s.level),
                s.message,
                {kv.key: kv.value for kv in s.values},
            )
            if part in self.keys:
                self.keys[part].update(statuses[part][2])
        self.by_stamp[msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9] = statuses

    def tick_clock(self, t_s: float):
        from rosgraph_msgs.msg import Clock

        message = Clock()
        message.clock.sec, message.clock.nanosec = int(t_s), int(round((t_s % 1.0) * 1e9)) % 1_000_000_000
        self.clock.publish(message)

    def close(self):
        import rclpy

        self.stopping.set()
        self.thread.join()  # before executor and node go (see roll_monitor.display.subscriber)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


READ_PAGE = """() => {
  const text = (q) => [...document.querySelectorAll(q)];
  const fields = {};
  for (const n of text('[data-field]')) fields[n.dataset.field] = n.textContent;
  for (const n of text('[data-level-of]')) fields[n.dataset.levelOf] = n.textContent;
  const ages = {};
  for (const n of text('#inputs tr')) ages[n.dataset.input] = n.children[1].textContent;
  const levels = {};
  for (const n of text('.level')) levels[n.dataset.part] = n.querySelector('.lv').textContent;
  const inputs = {};
  for (const n of text('#inputs tr')) inputs[n.dataset.input] = n.dataset.state;
  const boxes = text('.box, .level, [data-field], #warnings').map((n) => {
    const r = n.getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; });
  return {stamp: document.body.dataset.stamp, stale: document.body.dataset.stale, fields, levels, inputs, ages, boxes,
          t0_source: document.getElementById('t0src').textContent,
          advice: document.getElementById('advice').textContent,
          trend: Number(document.getElementById('rollpath')?.dataset.points || 0),
          warnings: text('#warnlist li').map((n) => n.textContent)};
}"""


def decimals(text: str) -> int:
    return len(text.split(".")[1]) if "." in text else 0


def assert_page_matches(page: dict, said: dict):
    """Levels and every numeric field on the page agree with what the node said at that stamp,
    to the last digit shown (half a unit of it)."""
    for part in PARTS:
        assert page["levels"][part] == LEVELS[said[part][0]], (part, page["levels"][part], said[part][1])
    for name, (age_field, _) in INPUT_AGES.items():
        page["fields"].setdefault(age_field, page["ages"][name])
    on_page = [name for name in FIELDS if name in page["fields"]]
    assert len(on_page) >= 26, on_page  # every number and level tag in the boxes
    for name in on_page:
        field = FIELDS[name]
        text, sent = page["fields"][name], said[field.part][2].get(field.key, "n/a")
        if field.decimals is None:
            assert text == sent, (name, text, sent)
            continue
        try:
            value = float(sent)
        except ValueError:
            assert text == "n/a", (name, text, sent)
            continue
        if math.isinf(value):
            assert text in ("∞", "-∞"), (name, text)
        else:
            assert abs(float(text) - value) <= 0.5 * 10 ** -decimals(text) + 1e-9, (name, text, sent)
    source = said["stability"][2]["period_source"]
    assert page["t0_source"] == SOURCE_WORDS.get(source, source)
    advisory = said["advisory"][2]
    if "recommended_heading_deg" in advisory and advisory["recommended_heading_deg"] != advisory["current_heading_deg"]:
        assert page["advice"].startswith(
            f"Recommend {float(advisory['recommended_heading_deg']):03.0f}° at "
            f"{float(advisory['recommended_speed_kn']):.1f} kn"
        ), page["advice"]


@pytest.fixture
def display_process():
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "roll_monitor.cli.display",
            "--bag",
            str(BAG),
            "--rate",
            f"{RATE:g}",
            "--port",
            "0",
            "--domain-id",
            str(DOMAIN),
            "--stale-after",
            "2",
        ],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines = queue.Queue()
    threading.Thread(target=lambda: [lines.put(line) for line in process.stdout], daemon=True).start()
    yield process, lines
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(15)
        except subprocess.TimeoutExpired:
            process.kill()


def wait_line(lines: queue.Queue, start: str, timeout_s: float) -> str:
    deadline = time.monotonic() + timeout_s
    seen = []
    while time.monotonic() < deadline:
        try:
            line = lines.get(timeout=0.2)
        except queue.Empty:
            continue
        seen.append(line)
        if line.startswith(start):
            return line
    raise AssertionError(f"no line starting {start!r} in {timeout_s} s; got:\n{''.join(seen)}")


def test_page_in_chromium_matches_diagnostics_keeps_updating_and_shows_stale(display_process):
    from playwright.sync_api import sync_playwright

    executable = chromium()
    IMG.mkdir(parents=True, exist_ok=True)
    process, lines = display_process
    listener = Diagnostics()
    url = wait_line(lines, "roll-monitor display: http://", 30).split()[2]
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=executable, args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(url + "?palette=night")
            wait_line(lines, "node up", 30)

            # During the playback: the page against the node's own /diagnostics, stamp by stamp.
            matched, stamps, trend_points, layout, parametric_shot, onset_shot = 0, set(), [], None, False, False
            finished = threading.Event()
            threading.Thread(
                target=lambda: (wait_line(lines, "playback finished", 60), finished.set()), daemon=True
            ).start()
            while not finished.is_set():
                shown_now = page.evaluate(READ_PAGE)
                if shown_now["stamp"]:
                    stamp = float(shown_now["stamp"])
                    stamps.add(stamp)
                    trend_points.append(shown_now["trend"])
                    said = listener.by_stamp.get(stamp)
                    if said is not None and shown_now["stale"] == "false":
                        assert_page_matches(shown_now, said)
                        matched += 1
                        layout = layout or shown_now["boxes"]
                        assert shown_now["boxes"] == layout, "the layout moved as values changed"
                        if matched == 12:  # the same page on a tablet, portrait, mid-voyage
                            tablet = browser.new_page(viewport={"width": 768, "height": 1024})
                            tablet.goto(url + "?palette=day")
                            tablet.wait_for_function("document.body.dataset.stale === 'false'", timeout=10_000)
                            tablet.screenshot(path=str(IMG / "display_tablet_day.png"), full_page=True)
                            tablet.close()
                        # The parametric warning: its first sight, then again once the roll grows (onset).
                        growing = shown_now["fields"]["onset_level"] != "OK"
                        if shown_now["fields"]["parametric_level"] == "ERROR" and (
                            not parametric_shot or (growing and not onset_shot)
                        ):
                            assert shown_now["levels"]["resonance"] == "ERROR"
                            assert any("parametric ERROR" in w for w in shown_now["warnings"])
                            page.screenshot(path=str(IMG / "display_parametric_warning.png"))
                            parametric_shot, onset_shot = True, growing
                time.sleep(0.3)
            assert matched >= 10, f"only {matched} page views matched a /diagnostics stamp"
            assert len(stamps) >= 10, "the page stopped updating"
            assert trend_points[-1] > trend_points[0] and trend_points[-1] >= 300  # 1 point per voyage second
            assert parametric_shot, "the head-sea bag never showed its parametric warning"
            # Every key the page reads is one the node publishes (a renamed key fails here).
            missing = [(f.part, f.key) for f in FIELDS.values() if f.key not in listener.keys[f.part]]
            assert not missing, f"keys the node no longer publishes: {missing}"
            page.screenshot(path=str(IMG / "display_night.png"))

            page.click("#palette")
            assert page.evaluate("document.body.dataset.palette") == "day"
            page.screenshot(path=str(IMG / "display_day.png"))

            # The IMU stops, the node's clock goes on: /clock from here, 5x, without the bag.
            t_s = max(listener.by_stamp) + 1.5  # past the player's last /clock: time never goes back
            deadline = time.monotonic() + 20
            while True:
                t_s += 0.5
                listener.tick_clock(t_s)
                time.sleep(0.1)
                shown_now = page.evaluate(READ_PAGE)
                said = listener.by_stamp.get(float(shown_now["stamp"] or "nan"))
                if (
                    said is not None
                    and said["inputs"][0] == 2
                    and shown_now["stale"] == "false"
                    and float(said["inputs"][2]["imu_age_s"]) > 2.5
                ):  # clear of node.imu_timeout_s
                    break
                assert time.monotonic() < deadline, "the node never said the IMU stopped"
            assert "no IMU data for" in said["inputs"][1]
            assert_page_matches(shown_now, said)
            assert shown_now["levels"]["inputs"] == "ERROR"
            assert shown_now["inputs"]["IMU"] == "STALE", (shown_now["ages"], said["inputs"])
            assert shown_now["inputs"]["speed"] == "OK"  # still within inputs.timeout_s (30 s)
            assert any("no IMU data for" in w for w in shown_now["warnings"])
            page.screenshot(path=str(IMG / "display_imu_stopped_day.png"))

            # Then the node falls silent (no clock): after --stale-after 2 s everything is STALE.
            page.wait_for_function("document.body.dataset.stale === 'true'", timeout=10_000)
            shown_now = page.evaluate(READ_PAGE)
            assert set(shown_now["levels"].values()) == {"STALE"}
            assert set(shown_now["inputs"].values()) <= {"STALE", "none"}
            assert shown_now["boxes"] == layout
            page.click("#palette")
            page.screenshot(path=str(IMG / "display_stale_night.png"))

            browser.close()
    finally:
        listener.close()
    process.send_signal(signal.SIGINT)
    assert process.wait(15) == 0

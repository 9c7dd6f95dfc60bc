"""Tests of ``symswim explore`` (issue 17).

Two layers:

* without a browser (fast): the helpers, the command's bad-input table, and one
  :class:`~symswim.explore.callbacks.Explorer` session driven directly (its handlers are
  coroutines), checked against independent library calls;
* in a real browser: Debian's headless Chromium driven by Playwright for Python against a
  ``symswim explore A`` server started in a subprocess (the issue's acceptance tests: a real
  mouse click on the diagram at A's point (0.015, 0.01) lists 8 equilibria, 2 stable; the
  keyboard path; a bad upload and an out-of-range input show the CLI's one-line message and the
  server keeps answering; a long computation does not block a point query; moving a slider
  redraws the diagram). Skipped only when /usr/bin/chromium is missing (``.ci/run`` installs
  it).
"""

from __future__ import annotations

import asyncio
import os
import re
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

import symswim
from symswim import load_swimmer, solve
from symswim.cli import main
from symswim.errors import InputError

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
_has_chromium = pytest.mark.skipif(
    not os.path.exists(CHROMIUM),
    reason=f"Debian's chromium is not installed at {CHROMIUM} (.ci/run installs it with apt-get)")


def needs_chromium(test):
    """A browser test: needs Debian's chromium, and is ``slow`` (a server and a browser start;
    the inner loop ``-m "not slow"`` leaves them to CI)."""
    return pytest.mark.slow(_has_chromium(test))

#: Bad swimmer files: each must give the same one-line message on the page as on the CLI.
BAD_FILES = {
    "not_toml": b"name = 'x'\nmagnetisation = [1, 0, 0\n",
    "no_magnetisation": b"name = 'x'\n[drag]\nD11 = [[1,0,0],[0,1,0],[0,0,1]]\n",
    "short_magnetisation": b"name = 'x'\nmagnetisation = [1, 0]\n[mobility]\n"
                           b"M12 = [[0,0,0],[0,0,0],[0,0,0]]\nM22 = [[1,0,0],[0,1,0],[0,0,1]]\n",
    "drag_incomplete": b"name = 'x'\nmagnetisation = [1, 0, 0]\n[drag]\nD11 = 1\n",
    "unknown_key": b"name = 'x'\ncolour = 'red'\nmagnetisation = [1, 0, 0]\n",
}


def _cli_error(argv, capsys) -> str:
    """The one stderr line of a failing CLI call (exit code 2)."""
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


# ---------------------------------------------------------------------------------------------
# Without a browser
# ---------------------------------------------------------------------------------------------

def test_angles_round_trip():
    from symswim.explore.callbacks import angles_of, direction_of

    rng = np.random.default_rng(1)
    for m in rng.normal(size=(20, 3)):
        m = m / np.linalg.norm(m)
        np.testing.assert_allclose(direction_of(*angles_of(m)), m, atol=1e-12)
    np.testing.assert_allclose(direction_of(0, 0), [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(direction_of(90, 90), [0, 1, 0], atol=1e-15)


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_upload_messages_are_the_cli_messages(case, tmp_path, capsys):
    from symswim.explore.callbacks import swimmer_from_upload

    path = tmp_path / f"{case}.toml"
    path.write_bytes(BAD_FILES[case])
    cli = _cli_error(["invariants", str(path)], capsys)
    with pytest.raises(InputError) as info:
        swimmer_from_upload(BAD_FILES[case], path.name)
    assert f"symswim: error: {info.value}" == cli.replace(str(path), path.name)


def test_upload_of_a_good_file_round_trips():
    from symswim.explore.callbacks import swimmer_from_upload

    a = load_swimmer("A")
    b = swimmer_from_upload(a.to_toml().encode(), "A.toml")
    np.testing.assert_array_equal(a.M22, b.M22)
    np.testing.assert_array_equal(a.magnetisation, b.magnetisation)
    for bad, msg in ((b"", "empty"), (b"\xff\xfe\x00", "UTF-8")):
        with pytest.raises(InputError, match=msg):
            swimmer_from_upload(bad, "x.toml")


@pytest.mark.parametrize("content, fragment", [
    (b"x = " + b"[" * 100000 + b"]" * 100000, "not valid TOML (nested too deeply for the parser)"),
    (b"x = " + b"{a = " * 50000 + b"1" + b"}" * 50000, "nested too deeply for the parser"),
    (b"x = " + b"9" * 5000, "not valid TOML (Exceeds the limit (4300 digits)"),
    (b"#" * 7_000_000, "7 MB, more than the upload limit of 1 MB"),
])
def test_upload_bombs_and_large_files_are_one_line(content, fragment):
    """Issue 32: TOML bombs showed an internal error; a 7 MB upload was parsed for 27 s."""
    from symswim.explore.callbacks import swimmer_from_upload
    from symswim.explore.session import one_line

    t = time.perf_counter()
    with pytest.raises(InputError) as info:
        swimmer_from_upload(content, "bomb.toml")
    assert time.perf_counter() - t < 2.0
    line = one_line(info.value)
    assert fragment in line and "internal error" not in line and "\n" not in line


def test_an_upload_is_parsed_off_the_event_loop(monkeypatch):
    """The upload handler awaits the parse in the upload thread: the loop serves every other
    session meanwhile (shown here: a ticker on the loop advances while a slow parse runs)."""
    import threading

    from symswim.explore import swimmer_view
    from symswim.explore.callbacks import Explorer

    seen = {}
    real = swimmer_view.swimmer_from_upload

    def slow_parse(content, filename):
        seen["thread"] = threading.current_thread().name
        time.sleep(0.5)
        return real(content, filename)
    monkeypatch.setattr(swimmer_view, "swimmer_from_upload", slow_parse)
    ex = Explorer(load_swimmer("A"))

    class Event:
        new = load_swimmer("B").to_toml().encode()

    async def scenario():
        ticks = 0

        async def ticker():
            nonlocal ticks
            while True:
                await asyncio.sleep(0.02)
                ticks += 1
        task = asyncio.get_running_loop().create_task(ticker())
        ex.page.upload.filename = "B.toml"
        await ex._on_upload(Event())
        task.cancel()
        return ticks

    ticks = asyncio.run(scenario())
    assert seen["thread"].startswith("symswim-upload") and ticks >= 10
    assert any(k.startswith("upload: B.toml") for k in ex.swimmers)


@pytest.mark.parametrize("host, origin, ok", [
    ("127.0.0.1:5006", None, True),
    ("localhost:5006", "http://127.0.0.1:5006", True),
    ("evil.example:5006", "http://evil.example:5006", False),  # DNS rebinding
    ("evil.example:5006", None, False),
    ("127.0.0.1:5006", "http://evil.example:5006", False),
    ("127.0.0.1:5006", "null", False),
    ("127.0.0.1:5007", None, False),
    (None, None, False),
])
def test_host_and_origin_are_checked_against_the_explorers_address(host, origin, ok):
    from symswim.explore.server import allowed_hosts, request_allowed

    assert request_allowed(host, origin, allowed_hosts("127.0.0.1", 5006)) is ok
    assert request_allowed(host, origin, allowed_hosts("0.0.0.0", 5006)) is True


@pytest.mark.parametrize("argv", [
    ["explore", "no-such-swimmer"],
    ["explore", "A", "--magnetisation=1,2"],
    ["explore", "A", "--magnetisation=nope"],
    ["explore", "A", "--port=-1"],
    ["explore", "A", "--port", "70000"],
    ["explore", "A", "--port", "http"],
    ["explore", "A", "--address", "::1"],
])
def test_explore_bad_input(argv, capsys):
    line = _cli_error(argv, capsys)
    assert line.startswith("symswim")


@pytest.mark.parametrize("case", ["port in use", "bad address"])
def test_explore_cannot_listen(case):
    """Binding errors are one line and exit code 2 (in a subprocess: a bug would serve)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        extra = ["--port", str(port)] if case == "port in use" else ["--address", "no.such.host."]
        r = subprocess.run([sys.executable, "-m", "symswim", "explore", "A", *extra],
                           capture_output=True, text=True, timeout=120, env=_env())
    assert r.returncode == 2
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("symswim: error: cannot listen on "), err
    assert r.stdout == ""


def test_session_without_browser():
    """One session driven through its handlers; every number checked against the library."""
    from symswim.explore.callbacks import GRID, Explorer, index_rgba, regime_rgba

    sw = load_swimmer("A")
    ex = Explorer(sw)
    p = ex.page

    async def scenario():
        await ex.start()
        img = p.regime_source.data["image"][0]
        assert img.shape == (GRID[1], GRID[0])
        assert len(p.fold_source.data["xs"]) > 0 and len(p.hopf_source.data["xs"]) > 0
        # the colour under A's point is the colour of the regime there
        d = ex.data.diagram
        i = int(np.argmin(np.abs(d.cos_psi - 0.01)))
        j = int(np.argmin(np.abs(d.Ma - 0.015)))
        ref = solve(sw, Ma=float(d.Ma[j]), cos_psi=float(d.cos_psi[i]))
        rgba, _ = regime_rgba(d)
        assert d.labels[i, j] == f"{ref.stable_count}/{ref.count}"
        assert img[i, j] == rgba[i, j]

        await ex.show_point(0.015, 0.01)
        assert "8 equilibria, 2 stable" in p.answer.object
        assert len(p.table_source.data["theta"]) == 8
        assert len(p.eq_source.data["theta"]) == 8
        ref = solve(sw, Ma=0.015, cos_psi=0.01)
        np.testing.assert_allclose(sorted(p.eq_source.data["theta"]),
                                   sorted(e.theta for e in ref))
        # the chart's shade under each equilibrium is its stability index (the shade's copies
        # 2 pi apart are placed so that theta in [-pi, pi] is covered)
        src = p.index_source.data
        for e in ref:
            k = next(c for c, x0 in enumerate(src["x"]) if x0 <= e.theta <= x0 + src["dw"][c])
            im = src["image"][k]
            j = int((e.theta - src["x"][k]) / src["dw"][k] * im.shape[1])
            i = int((e.phi - src["y"][k]) / src["dh"][k] * im.shape[0])
            assert im[i, j] == index_rgba(ex.data.surface)[i, j]
            assert ex.data.surface.index[i, j] == e.index
        # the drawn path of the chosen (fastest stable) equilibrium advances at its v_ax
        e = ref[ex.chosen]
        assert e.stable and abs(e.v_ax) == max(abs(q.v_ax) for q in ref.stable)
        z = np.asarray(p.path_source.data["z"])
        t_end = 3 * 2 * np.pi / 0.015
        assert ex.path_t_end == t_end
        assert z[-1] / t_end == pytest.approx(e.v_ax, rel=1e-6)
        x, y = np.asarray(p.path_source.data["x"]), np.asarray(p.path_source.data["y"])
        r = np.hypot(x - x.mean(), y - y.mean())
        assert np.median(r) == pytest.approx(e.radius, rel=0.05)

        # another row of the table: its path is drawn instead
        other = next(k for k in range(ref.count) if k != ex.chosen)
        ex._on_select("indices", [ex.chosen], [other])
        await asyncio.gather(*ex._tasks)
        assert ex.chosen == other
        assert p.eq_source.data["size"][other] > p.eq_source.data["size"][(other + 1) % 8]
        z = np.asarray(p.path_source.data["z"])
        assert z[-1] / ex.path_t_end == pytest.approx(ref[other].v_ax, rel=1e-6)

        # out of range: the CLI's message on the page, nothing else changed
        await ex.show_point(-1.0, 0.0)
        assert "symswim: error: Ma must be &gt;= 0" in p.message.object
        assert "8 equilibria, 2 stable" in p.answer.object

        # a transition needs a bistable point: a monostable one gives the one-line message
        await ex.show_point(0.005, 0.15)
        assert ex.eqs.stable_count < 2
        await ex._on_transition(None)
        assert "a transition needs a bistable point" in p.message.object

        # fastest stable driving at cos psi = 0: the same optimum as the library's
        await ex._on_driving(None)
        from symswim.optimise import optimal_driving

        best = optimal_driving(sw, cos_psi=0.0).best
        assert p.driving_source.data["x"][0] == pytest.approx(best.Ma, rel=1e-6)
        assert f"v_ax = {best.v_ax:.6g}" in p.driving_text.object

        # a magnetisation from the sliders gives another swimmer and another diagram
        before = img.copy()
        p.polar.value = 120.0
        await ex._on_angles(None)
        np.testing.assert_allclose(ex.swimmer.magnetisation,
                                   _direction(120.0, p.azimuth.value), atol=1e-12)
        assert not np.array_equal(p.regime_source.data["image"][0], before)

    asyncio.run(scenario())


def test_session_physical_units():
    """A swimmer with a [physical] table: SI columns, the field frequency on the diagram's top
    axis and in the answer, each compared with the scaling written out by hand
    (t_c = eta l^3 / (|m| B), velocity unit |m| B / (eta l^2))."""
    from symswim.explore.callbacks import Explorer, swimmer_from_upload
    from symswim.swimmer import Physical
    from symswim.units import format_quantity

    ell, moment, eta, B = 10e-6, 1e-12, 1.0016e-3, 5e-3
    a = load_swimmer("A").with_physical(Physical(length=ell, moment=moment))
    sw = swimmer_from_upload(a.to_toml().encode(), "A-physical.toml")  # the TOML round trip
    ex = Explorer(sw)
    p = ex.page
    assert p.field.visible

    async def scenario():
        await ex.start()
        p.field.value = "5mT"
        await ex._on_field(None)
        await ex.show_point(0.015, 0.01)
        ref = solve(sw, Ma=0.015, cos_psi=0.01)
        unit_v = moment * B / (eta * ell**2)
        got = p.table_source.data["v_ax (SI)"]
        assert got == [format_quantity(e.v_ax * unit_v, "speed") for e in ref]
        assert p.table_source.data["pitch (SI)"] == [format_quantity(e.pitch * ell, "length")
                                                    for e in ref]
        f = 0.015 * moment * B / (eta * ell**3) / (2 * np.pi)
        assert f"field frequency {format_quantity(f, 'frequency')}" in p.answer.object
        fr = p.diagram.extra_x_ranges["frequency"]
        assert p.frequency_axis.visible
        assert fr.end == pytest.approx(ex.data.diagram.Ma[-1] * moment * B / (eta * ell**3)
                                       / (2 * np.pi), rel=1e-12)
        z = np.asarray(p.path_source.data["z"])  # path in micrometres
        assert z[-1] == pytest.approx(ref[ex.chosen].v_ax * 3 * 2 * np.pi / 0.015 * ell * 1e6,
                                      rel=1e-4)
        p.field.value = "5 parsec"
        await ex._on_field(None)
        assert "symswim: error:" in p.message.object

    asyncio.run(scenario())


def _direction(polar, azimuth):
    a, b = np.radians(polar), np.radians(azimuth)
    return np.array([np.sin(a) * np.cos(b), np.sin(a) * np.sin(b), np.cos(a)])


@pytest.mark.slow
def test_session_transition_and_basins():
    """The long computations through the handlers: an optimal transition (verified by
    simulation in the library) and a basin portrait, drawn on the page."""
    from symswim.explore.callbacks import Explorer

    ex = Explorer(load_swimmer("A"))
    p = ex.page

    async def scenario():
        await ex.start()
        await ex.show_point(0.015, 0.01)
        await ex._on_transition(None)
        assert "Optimal transition to the slower branch" in p.transition_text.object
        assert "verified" in p.transition_text.object and "NOT" not in p.transition_text.object
        t = np.asarray(p.trans_control.data["t"])
        assert np.all(np.diff(t) >= 0) and len(p.trans_vax.data["v_ax"]) > 10
        p.n_basins.value = 60
        await ex._on_basins(None)
        assert "Basins at Ma = 0.015" in p.basin_text.object
        assert len(p.basin_lines.data["xs"]) == 40

    asyncio.run(scenario())


# ---------------------------------------------------------------------------------------------
# In a real browser
# ---------------------------------------------------------------------------------------------

def _env():
    root = str(Path(symswim.__file__).resolve().parents[1])
    env = dict(os.environ)
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    port = _free_port()
    log = tmp_path_factory.mktemp("explore") / "server.log"
    with open(log, "w") as err:
        proc = subprocess.Popen([sys.executable, "-m", "symswim", "explore", "A", "--port",
                                 str(port)], stdout=subprocess.PIPE, stderr=err, text=True,
                                env=_env())
    try:
        first = proc.stdout.readline().strip()
        deadline = time.monotonic() + 60
        while True:
            try:
                with urllib.request.urlopen(first, timeout=5) as r:
                    if r.status == 200:
                        break
            except (OSError, ValueError):
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"explorer did not serve: {log.read_text()}") from None
                time.sleep(0.2)
        yield {"address": first, "port": port, "proc": proc, "log": log}
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)
        proc.stdout.close()


def _raw_request(port, head: str) -> str:
    """The status line of the answer to the raw HTTP request ``head``."""
    with socket.create_connection(("127.0.0.1", port), timeout=20) as c:
        c.sendall(head.encode())
        return c.recv(4096).decode("latin-1").split("\r\n", 1)[0]


@pytest.mark.slow
def test_a_rebound_host_gets_no_page_and_no_websocket(server):
    """Issue 32: with Host and Origin both ``evil.example:PORT`` (DNS rebinding) the
    WebSocket was accepted and ``GET /`` returned a session: both are 403 now; the explorer's
    own names still serve."""
    port = server["port"]
    ws = ("GET /ws HTTP/1.1\r\nHost: {h}\r\nOrigin: http://{h}\r\nUpgrade: websocket\r\n"
          "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
          "Sec-WebSocket-Version: 13\r\n\r\n")
    page = "GET / HTTP/1.1\r\nHost: {h}\r\nConnection: close\r\n\r\n"
    evil = f"evil.example:{port}"
    assert " 403 " in _raw_request(port, page.format(h=evil))
    assert " 403 " in _raw_request(port, ws.format(h=evil))
    assert " 200 " in _raw_request(port, page.format(h=f"localhost:{port}"))
    assert " 200 " in _raw_request(port, page.format(h=f"127.0.0.1:{port}"))
    assert server["proc"].poll() is None


#: JavaScript: page coordinates of a data point of the regime diagram (Bokeh's own scales).
PIXEL_JS = """([x, y]) => {
  const m = Bokeh.documents[0].get_model_by_name('regime-diagram');
  const v = Bokeh.index.find_one(m);
  const c = v.canvas_view.el.getBoundingClientRect();
  return [c.left + v.frame.x_scale.compute(x), c.top + v.frame.y_scale.compute(y)];
}"""
#: JavaScript: a checksum of the regime image (changes when the diagram is redrawn).
IMAGE_JS = """() => {
  const d = Bokeh.documents[0];
  const s = d && d.get_model_by_name('regime-source');
  if (!s || !s.data.image || s.data.image.length == 0) return null;
  const im = s.data.image[0]; let h = im.length;
  for (let i = 0; i < im.length; i += 3) h = (h * 31 + im[i]) % 1000000007;
  return h;
}"""


#: JavaScript: a checksum of the fold curves on the diagram.
FOLDS_JS = """() => {
  const s = Bokeh.documents[0].get_model_by_name('fold-source');
  let h = s.data.xs.length;
  for (const x of s.data.xs) for (let i = 0; i < x.length; i += 5)
    h = (h * 31 + Math.round(x[i] * 1e9)) % 1000000007;
  return h;
}"""


@pytest.fixture(scope="module")
def page(server):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        pg = browser.new_page(viewport={"width": 1300, "height": 1400})
        pg.set_default_timeout(30_000)
        pg.goto(server["address"])
        pg.wait_for_function(f"() => ({IMAGE_JS})() !== null")
        yield pg
        browser.close()


def _answer(page, text):
    page.get_by_text(text).first.wait_for()


def _show(page, Ma, cos_psi):
    page.get_by_label("Ma", exact=True).fill(str(Ma))
    page.get_by_label("cos psi", exact=True).fill(str(cos_psi))
    page.get_by_role("button", name="Show", exact=True).click()


def _message(page):
    loc = page.locator(".symswim-message")
    loc.wait_for()
    return loc.inner_text().strip()


@needs_chromium
def test_first_line_is_the_address(server):
    assert re.fullmatch(r"http://127\.0\.0\.1:(\d+)/", server["address"])
    assert server["address"].endswith(f":{server['port']}/")


@needs_chromium
def test_click_on_the_diagram_lists_the_equilibria(page):
    """A real mouse click on the canvas at A's point (0.015, 0.01): 8 equilibria, 2 stable
    (paper section 4.5; the same as ``symswim equilibria A --Ma=0.015 --cos-psi=0.01``)."""
    x, y = page.evaluate(PIXEL_JS, [0.015, 0.01])
    page.mouse.click(x, y)
    _answer(page, "8 equilibria, 2 stable")
    assert float(page.get_by_label("Ma", exact=True).input_value()) == pytest.approx(0.015,
                                                                                    abs=2e-4)
    assert float(page.get_by_label("cos psi", exact=True).input_value()) == pytest.approx(
        0.01, abs=2e-3)
    from playwright.sync_api import expect

    expect(page.locator(".slick-row")).to_have_count(8)
    n = page.evaluate("() => Bokeh.documents[0].get_model_by_name('equilibria-source')"
                      ".data.theta.length")
    assert n == 8


@needs_chromium
def test_keyboard_point(page):
    ref = solve(load_swimmer("A"), Ma=0.005, cos_psi=0.15)
    assert (ref.count, ref.stable_count) != (8, 2)
    _show(page, 0.005, 0.15)
    _answer(page, f"{ref.count} equilibria, {ref.stable_count} stable")
    _show(page, 0.015, 0.01)
    _answer(page, "8 equilibria, 2 stable")


@needs_chromium
def test_out_of_range_input_shows_the_cli_message(page, capsys):
    cli = _cli_error(["equilibria", "A", "--Ma=0.01", "--cos-psi=1.5"], capsys)
    _show(page, 0.01, 1.5)
    assert _message(page) == cli
    _show(page, 0.015, 0.01)  # the server goes on answering
    _answer(page, "8 equilibria, 2 stable")


@needs_chromium
def test_bad_upload_shows_the_cli_message(page, tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_bytes(BAD_FILES["drag_incomplete"])
    cli = _cli_error(["invariants", str(path)], capsys).replace(str(path), path.name)
    page.set_input_files("input[type=file]", files=[
        {"name": "bad.toml", "mimeType": "application/toml", "buffer": path.read_bytes()}])
    deadline = time.monotonic() + 30
    while _message(page) != cli and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _message(page) == cli
    _show(page, 0.005, 0.15)  # the server goes on answering, for the same swimmer A
    ref = solve(load_swimmer("A"), Ma=0.005, cos_psi=0.15)
    _answer(page, f"{ref.count} equilibria, {ref.stable_count} stable")


@needs_chromium
def test_a_large_upload_gets_its_message(page):
    """Issue 32: a 30 MB upload showed nothing after a minute (Bokeh closed the connection at
    20 MiB) and a 7 MB one was parsed on the event loop for 27 s: now the size message comes
    within a minute of the browser having the file (measured by hand: 10 s for 30 MB, 3 s for
    7 MB, while static files were served within 1.05 s throughout; Playwright's own transfer
    of the file into the page takes 40-100 s here and is not counted), and the page goes on
    answering."""
    page.set_input_files("input[type=file]", files=[
        {"name": "huge.toml", "mimeType": "application/toml", "buffer": b"#" * 30_000_000}])
    deadline = time.monotonic() + 60
    while "upload limit" not in _message(page) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert _message(page) == ("symswim: error: huge.toml: 30 MB, more than the upload limit of "
                              "1 MB (a swimmer file is a few kB)")
    _show(page, 0.005, 0.15)
    ref = solve(load_swimmer("A"), Ma=0.005, cos_psi=0.15)
    _answer(page, f"{ref.count} equilibria, {ref.stable_count} stable")


@needs_chromium
def test_long_computation_does_not_block_a_point(page):
    """A point is answered while a basin portrait runs. The portrait must outlast the point by
    far. Session 8's right-hand side made the basins' batch step about 3 times faster (76
    against 227 us per step of 400 trajectories); 300 orientations now take 0.9 s, and a CI
    run answered the point after the portrait had ended. 60,000 take 6.4 s alone (116 MB),
    the point 6 ms."""
    page.get_by_label("random orientations").fill("60000")
    _show(page, 0.015, 0.01)
    _answer(page, "8 equilibria, 2 stable")
    page.get_by_role("button", name="Basin portrait").click()
    page.get_by_text("basin portrait: running").wait_for()
    _show(page, 0.005, 0.15)
    ref = solve(load_swimmer("A"), Ma=0.005, cos_psi=0.15)
    _answer(page, f"{ref.count} equilibria, {ref.stable_count} stable")
    assert page.get_by_text("Basins at Ma").count() == 0  # still running meanwhile
    page.get_by_text("Basins at Ma = 0.015").wait_for(timeout=90_000)


@needs_chromium
def test_slider_redraws_the_diagram(page):
    before, folds = page.evaluate(IMAGE_JS), page.evaluate(FOLDS_JS)
    handle = page.locator(".noUi-handle").first
    box = handle.bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.down()
    page.mouse.move(cx + 50, cy, steps=5)
    page.mouse.up()
    page.wait_for_function(f"() => ({IMAGE_JS})() !== {before}")
    page.wait_for_function(f"() => ({FOLDS_JS})() !== {folds}")  # the curves follow
    page.get_by_text("diagram computed in").wait_for()


@needs_chromium
def test_good_upload_with_physical_data(page):
    """Upload of a valid swimmer with a [physical] table: it is picked, the field input and
    the frequency axis appear, the table gains SI columns (after the slider test: a new
    swimmer resets the magnetisation)."""
    from symswim.swimmer import Physical

    sw = load_swimmer("A").with_physical(Physical(length=10e-6, moment=1e-12))
    page.set_input_files("input[type=file]", files=[
        {"name": "A-physical.toml", "mimeType": "application/toml",
         "buffer": sw.to_toml().encode()}])
    page.get_by_text("loaded A-physical.toml").wait_for()
    page.get_by_label("field magnitude B (physical units)").wait_for()
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('regime-diagram')"
                           ".above.some(a => a.visible)")
    _show(page, 0.015, 0.01)
    _answer(page, "8 equilibria, 2 stable")
    page.get_by_text("field frequency").first.wait_for()
    page.get_by_text("v_ax (SI)").wait_for()


"""piezocrawl serve's JSON API, on a real server started for the module (a subprocess
running ``python -m piezocrawl serve`` on a free loopback port).

The answers are checked against the package called directly (``solve``,
``simulate_gait``, the CLI's own error text) and against a closed form (an unpowered
strip lies flat: each actuator carries its own weight); the hostile inputs must get a
4xx JSON message and leave the server answering; 200 concurrent requests must all be
answered.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import socket
import subprocess
import sys
import time
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("starlette")
pytest.importorskip("uvicorn")
httpx = pytest.importorskip("httpx")

import piezocrawl  # noqa: E402
from piezocrawl import load_robot, solve  # noqa: E402
from piezocrawl.config import preset_path, robot_from_dict  # noqa: E402
from piezocrawl.errors import ConfigError  # noqa: E402
from piezocrawl.gait import paper_gait, simulate_gait  # noqa: E402
from piezocrawl.serve.inputs import field_lines  # noqa: E402

# one worker runs these and the browser tests under pytest-xdist: one shared server
pytestmark = pytest.mark.xdist_group("serve")

PAPER_ON = [300.0, 300.0, 1000.0, 300.0, 300.0]
START_TIMEOUT = 900.0
"""Seconds the server may take to answer its first solve: on a fresh install its
worker compiles the kernels first (90 s on the quiet two-core machine with a second
compile beside it; a CI run at load 8 on 24 Dec needed more than the 180 s allowed
before). The worker's own limit applies to each step of its start
(``workers.START_TIME_LIMIT``), so this is the only bound on the whole start."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(options, env):
    """``(proc, url)`` of a server started on a free port; a port taken between
    ``free_port`` and the server's bind (another worker, another program) gets a new
    port, up to three times."""
    for attempt in range(3):
        port = free_port()
        proc = subprocess.Popen(
            [sys.executable, "-m", "piezocrawl", "serve", "--port", str(port), *options],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )
        url = f"http://127.0.0.1:{port}"
        try:
            if _wait_until_answering(proc, url, retry_on_taken_port=attempt < 2):
                return proc, url
        except BaseException:
            _stop(proc)
            raise
    raise AssertionError("unreachable")


def _wait_until_answering(proc, url: str, retry_on_taken_port: bool) -> bool:
    """True once the server answers a solve; False if it exited because its port was
    taken (and a retry is allowed)."""
    deadline = time.monotonic() + START_TIMEOUT
    while True:
        if proc.poll() is not None:
            err = proc.stderr.read()
            if retry_on_taken_port and "address already in use" in err.lower():
                return False
            raise RuntimeError(f"server exited {proc.returncode}: {err}")
        try:
            r = httpx.post(url + "/api/state", json={"voltages": PAPER_ON}, timeout=60)
            if r.status_code == 200:
                return True
        except httpx.TransportError:
            pass
        if time.monotonic() > deadline:
            raise RuntimeError("server did not answer in time")
        time.sleep(0.3)


def _stop(proc) -> None:
    proc.terminate()
    try:
        proc.wait(15)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(5)


@contextlib.contextmanager
def running_server(*options: str):
    """``python -m piezocrawl serve --port P OPTIONS`` until the block ends; yields its
    URL once the first solve has been answered (the worker is warm)."""
    env = dict(os.environ)
    src = str(Path(piezocrawl.__file__).resolve().parents[1])
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    proc, url = _start(options, env)
    try:
        yield url
    finally:
        _stop(proc)


_SHARED: dict = {}


@pytest.fixture(scope="session")
def server():
    """One server for the session, shared with the browser tests (which import this
    fixture): started on first use, stopped when the last user's session ends."""
    if "url" not in _SHARED:
        _SHARED["context"] = running_server()
        _SHARED["url"] = _SHARED["context"].__enter__()
        _SHARED["users"] = 0
    _SHARED["users"] += 1
    yield _SHARED["url"]
    _SHARED["users"] -= 1
    if _SHARED["users"] == 0:
        _SHARED.pop("url")
        _SHARED.pop("context").__exit__(None, None, None)


def post(url: str, path: str, body) -> httpx.Response:
    return httpx.post(url + path, json=body, timeout=60)


# ---------------------------------------------------------------------------- answers
def test_health(server):
    r = httpx.get(server + "/api/health", timeout=10)
    assert r.status_code == 200 and r.json()["status"] == "ok"


def test_state_is_the_solvers(server):
    """The readings of a state with a payload are ``solve``'s for the same inputs."""
    masses = [[-0.25, 0.005], [0.1, 0.002]]
    body = {"voltages": [0, 250, 800, 100, 300], "masses": masses}
    d = post(server, "/api/state", body).json()
    eq = solve(load_robot("paper"), body["voltages"], masses=[tuple(m) for m in masses])
    assert d["success"] and d["status"] == 0
    np.testing.assert_allclose(d["actuator_forces_N"], eq.actuator_contact_force,
                               rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(d["y_m"], eq.height(np.array(d["x_m"])), rtol=0, atol=1e-12)
    np.testing.assert_allclose(d["end_clearance_m"], eq.end_clearance, rtol=0, atol=1e-12)
    assert d["contraction_m"] == pytest.approx(eq.contraction, rel=1e-9)
    assert sum(d["actuator_forces_N"]) == pytest.approx(eq.weight, rel=1e-9)


def test_unpowered_strip_lies_flat_on_its_weight(server):
    """Closed form: at 0 V the strip lies flat, every actuator carrying its own weight
    (mass per area x area x g), and nothing is raised."""
    robot = load_robot("paper")
    d = post(server, "/api/state", {"voltages": [0] * 5}).json()
    expected = robot.actuator_masses() * robot.gravity
    np.testing.assert_allclose(d["actuator_forces_N"], expected, rtol=1e-9)
    assert max(abs(y) for y in d["y_m"]) < 1e-12
    assert d["asymmetry"]["raised_end"] is None


def test_model_voltages_and_incline(server):
    """Model voltages are converted as the robot converts them; an incline solves with
    gravity's normal part (g cos theta)."""
    robot = load_robot("paper")
    model = robot.physical_to_model(PAPER_ON).tolist()
    d = post(server, "/api/state", {"model_voltages": model, "incline_deg": 20}).json()
    np.testing.assert_allclose(d["voltages_V"], PAPER_ON, rtol=1e-12)
    eq = solve(robot, PAPER_ON, g=robot.gravity * np.cos(np.radians(20)))
    assert d["weight_N"] == pytest.approx(eq.weight, rel=1e-12)
    np.testing.assert_allclose(d["actuator_forces_N"], eq.actuator_contact_force,
                               rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(
    "ground, kwargs",
    [
        ({"kind": "rig"}, {}),
        ({"kind": "foundation", "modulus": 1e8}, {}),
    ],
    ids=["rig", "foundation"],
)
def test_grounds_are_the_solvers(server, ground, kwargs):
    from piezocrawl.ground import Foundation, paper_rig

    expected_ground = paper_rig() if ground["kind"] == "rig" else Foundation(1e8)
    v = [0, 300, 1000, 300, 300]
    d = post(server, "/api/state", {"voltages": v, "ground": ground}).json()
    eq = solve(load_robot("paper"), v, ground=expected_ground)
    np.testing.assert_allclose(d["actuator_forces_N"], eq.actuator_contact_force,
                               rtol=1e-9, atol=1e-12)
    if ground["kind"] == "rig":
        np.testing.assert_allclose(d["platform_forces_N"], eq.platform_forces, rtol=1e-9,
                                   atol=1e-12)
        assert len(d["ground"]["platforms"]) == 5


PROFILE_TEXT = "-300:0,-20:0,-20:0.4,300:0.4"  # a 0.4 mm step left of the centre


def test_a_profile_ground_is_the_solvers_and_is_drawn(server):
    from piezocrawl.ground import Profile

    # the same floor written as the solver's Profile (m), not through parse_profile
    floor = Profile((-0.3, -0.02, -0.02, 0.3), (0.0, 0.0, 0.0004, 0.0004))
    v = [0, 300, 1000, 300, 300]
    d = post(server, "/api/state", {"voltages": v, "ground": {"kind": "profile",
                                                              "text": PROFILE_TEXT}}).json()
    eq = solve(load_robot("paper"), v, ground=floor)
    np.testing.assert_allclose(d["actuator_forces_N"], eq.actuator_contact_force,
                               rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(d["y_m"], eq.height(np.asarray(d["x_m"])), atol=1e-12)
    assert d["ground"] == {"kind": "profile", "profile": [[-0.3, 0.0], [-0.02, 0.0],
                                                          [-0.02, 0.0004], [0.3, 0.0004]]}
    # the strip rests on the floor: above it everywhere, on it where a contact is
    assert np.all(np.asarray(d["y_m"]) >= floor(np.asarray(d["x_m"])) - 1e-12)
    assert any(c["x_start_m"] > -0.02 for c in d["contacts"])  # on the raised part


@pytest.mark.parametrize(
    ("text", "field"),
    [("-300:0,300", "profile vertex 2"), ("-100:0,100:0", "covers -100 .. 100 mm"),
     ("-300:0,nan:1,300:0", "profile vertex 2 x"), ("300:0,-300:0", "positions must not"),
     ("-250:0,0:1e308,250:0", "allowed +-100 mm")],
    ids=["no height", "short", "nan", "decreasing", "huge"],
)
def test_a_bad_profile_is_refused_naming_the_vertex(server, text, field):
    r = post(server, "/api/state", {"voltages": [0] * 5,
                                    "ground": {"kind": "profile", "text": text}})
    assert r.status_code == 422 and field in r.json()["error"], r.json()


def test_gait_is_simulate_gaits(server):
    d = post(server, "/api/gait", {"gait": "forward", "cycles": 2, "mu": 0.3}).json()
    robot = load_robot("paper")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = simulate_gait(robot, paper_gait(robot), cycles=2, mu=0.3)
    assert d["steady_per_cycle_m"] == pytest.approx(res.steady_per_cycle, rel=1e-9)
    assert [s["anchor"] for s in d["steps"]] == [s.anchor for s in res.steps]
    assert len(d["frames"]) == 5 and d["frames"][0]["label"] == "rest"


def test_a_gait_on_a_profile_is_simulate_gaits_and_carries_the_floor(server):
    from piezocrawl.ground import Profile

    floor = Profile((-0.3, -0.02, -0.02, 0.3), (0.0, 0.0, 0.0004, 0.0004))
    d = post(server, "/api/gait", {"gait": "forward", "cycles": 1, "mode": "ideal",
                                   "ground": {"kind": "profile", "text": PROFILE_TEXT}}).json()
    robot = load_robot("paper")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = simulate_gait(robot, paper_gait(robot), cycles=1, mode="ideal", ground=floor)
    assert d["steady_per_cycle_m"] == pytest.approx(res.steady_per_cycle, rel=1e-9)
    assert d["ground"]["profile"][2] == [-0.02, 0.0004]


def test_custom_gait_is_a_gait_files(server, tmp_path):
    """A step table sent as JSON moves the robot as the same table in a gait file."""
    from piezocrawl.gait import load_gait

    robot = load_robot("paper")
    steps = [{"label": f"s{k}", "voltages": list(map(float, row))}
             for k, row in enumerate(paper_gait(robot, "backward").states)]
    d = post(server, "/api/gait", {"gait": {"steps": steps}, "mode": "ideal", "cycles": 1}).json()
    (tmp_path / "g.toml").write_text(
        "".join(f'[[steps]]\nlabel = "{s["label"]}"\nvoltages = {s["voltages"]}\n' for s in steps))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = simulate_gait(robot, load_gait(robot, tmp_path / "g.toml"), cycles=1, mode="ideal")
    assert d["steady_per_cycle_m"] == pytest.approx(res.steady_per_cycle, rel=1e-9)
    assert d["steady_per_cycle_m"] < 0  # backward


def test_robot_typo_is_worded_as_the_cli_words_it(server, tmp_path, monkeypatch, capsys):
    """The API's message is the CLI's (``piezocrawl shape --robot robot.toml``) without
    its ``piezocrawl: error:`` prefix, and the field's line is the line of the typo."""
    from piezocrawl.cli import main

    text = preset_path("paper").read_text().replace('length = "10 cm"', 'lenght = "10 cm"', 2)
    text = text.replace('lenght = "10 cm"', 'length = "10 cm"', 1)  # only the second
    monkeypatch.chdir(tmp_path)
    Path("robot.toml").write_text(text)
    assert main(["shape", "--robot", "robot.toml", "--volts", "0,0,0,0,0"]) == 2
    cli = capsys.readouterr().err.strip().removeprefix("piezocrawl: error: ")
    r = post(server, "/api/robot", {"robot": {"toml": text, "name": "robot.toml"}})
    assert r.status_code == 422
    assert r.json()["error"] == cli
    fields = {f["field"]: f for f in r.json()["fields"]}
    typo_line = 1 + text.splitlines().index('lenght = "10 cm"')
    assert fields["segments[1].lenght"]["line"] == typo_line
    assert all(f["message"] in cli for f in fields.values())


def test_a_misspelt_top_level_field_is_placed(server):
    """``widht``: two errors, the missing ``width`` (no line holds it) and the unknown
    ``widht`` on its line (this request once hung the server's event loop)."""
    text = preset_path("paper").read_text().replace("width =", "widht =")
    r = post(server, "/api/robot", {"robot": {"toml": text, "name": "robot.toml"}})
    fields = {f["field"]: f["line"] for f in r.json()["fields"]}
    assert r.status_code == 422
    assert fields == {"width": None, "widht": 1 + text.splitlines().index(
        next(t for t in text.splitlines() if t.startswith("widht")))}


def test_field_lines_of_a_hand_written_file():
    text = 'name = "x"\n[laminates.mfc]\nmodulus_model = "a"\n[[laminates.mfc.layers]]\n' \
           'thickness = 1\n[[laminates.mfc.layers]]\nthickness = 2\n[[segments]]\nlength = 3\n'
    lines = field_lines(text)
    assert lines["name"] == 1 and lines["laminates.mfc.modulus_model"] == 3
    assert lines["laminates.mfc.layers[1].thickness"] == 7 and lines["segments[0].length"] == 9


def test_uploaded_robot_is_solved(server):
    """A robot sent as text (here a copy of the datasheet preset with a 5 g end mass in
    its file) is the one solved."""
    text = preset_path("datasheet").read_text()
    text += '\n[[payloads]]\nposition = "250 mm"\nmass = "5 g"\n'
    robot = robot_from_dict(tomllib.loads(text))
    body = {"robot": {"toml": text, "name": "mine.toml"}, "voltages": [100, 0, 500, 0, 200]}
    d = post(server, "/api/state", body).json()
    eq = solve(robot, body["voltages"])
    np.testing.assert_allclose(d["actuator_forces_N"], eq.actuator_contact_force, rtol=1e-9,
                               atol=1e-12)


# ---------------------------------------------------------------------------- hostile
BIG = 300 * 1024
HOSTILE = {
    "NaN literal": (b'{"voltages": [NaN, 0, 0, 0, 0]}', 400),
    "Infinity literal": (b'{"voltages": [Infinity, 0, 0, 0, 0]}', 400),
    "not JSON": (b"{voltages: 3", 400),
    "not UTF-8": (b"\xff\xfe\x00binary", 400),
    "JSON array": (b"[1, 2, 3]", 400),
    "huge body": (b'{"voltages": [' + b"1," * (BIG // 2) + b"1]}", 413),
    "voltages a string": ({"voltages": "300,300"}, 422),
    "voltage a string": ({"voltages": [300, "x", 0, 0, 0]}, 422),
    "voltage a bool": ({"voltages": [True, 0, 0, 0, 0]}, 422),
    "too few voltages": ({"voltages": [1, 2]}, 422),
    "many voltages": ({"voltages": [0] * 5000}, 422),
    "out of rating": ({"voltages": [0, 0, 2000, 0, 0]}, 422),
    "unknown field": ({"voltages": [0] * 5, "voltage": 3}, 422),
    "masses not a list": ({"voltages": [0] * 5, "masses": {"a": 1}}, 422),
    "too many masses": ({"voltages": [0] * 5, "masses": [[0, 0.001]] * 500}, 422),
    "negative mass": ({"voltages": [0] * 5, "masses": [[0, -0.001]]}, 422),
    "mass off the strip": ({"voltages": [0] * 5, "masses": [[3.0, 0.001]]}, 422),
    "nested arrays": ({"voltages": [[[[0]]]] * 5}, 422),
    "incline out of range": ({"voltages": [0] * 5, "incline_deg": 89}, 422),
    "unknown ground": ({"voltages": [0] * 5, "ground": {"kind": "moon"}}, 422),
    "zero modulus": ({"voltages": [0] * 5, "ground": {"kind": "foundation", "modulus": 0}}, 422),
    "bad platforms": ({"voltages": [0] * 5, "ground": {"kind": "platforms", "text": "1:2:3:4"}},
                      422),
    "samples huge": ({"voltages": [0] * 5, "samples": 10**9}, 422),
    "unknown preset": ({"robot": {"preset": "nope"}, "voltages": [0] * 5}, 422),
    "robot a string": ({"robot": "paper", "voltages": [0] * 5}, 422),
    "robot toml not TOML": ({"robot": {"toml": "[[[", "name": "r.toml"}, "voltages": []}, 422),
    "robot toml too long": ({"robot": {"toml": "#" * 70000}, "voltages": []}, 413),
    "robot name a path": ({"robot": {"toml": "", "name": "../../etc/passwd"}}, 422),
    # an integer past float's range (math.isfinite raises on it) and a body nested deeper
    # than Python's parser recurses: both were a 500 (found by review)
    "integer of 401 digits": (b'{"voltages": [1' + b"0" * 400 + b', 0, 0, 0, 0]}', 422),
    "incline of 401 digits": (b'{"voltages": [0, 0, 0, 0, 0], "incline_deg": 1' + b"0" * 400
                              + b"}", 422),
    "nested 5000 deep": (b'{"robot": ' + b"[" * 5000 + b"]" * 5000 + b"}", 400),
}
GAIT_HOSTILE = {
    "cycles too many": {"cycles": 1000},
    "mu negative": {"mu": -1},
    "mu static below mu": {"mu": 0.5, "mu_static": 0.1},
    "gait unknown": {"gait": "sideways"},
    "gait steps too many": {"gait": {"steps": [{"voltages": [0] * 5}] * 100}},
    "gait step out of rating": {"gait": {"steps": [{"voltages": [0] * 5},
                                                   {"voltages": [0, 0, 9000, 0, 0]}]}},
    "gait csv bad header": {"gait": {"csv": "a,b\n1,2\n"}},
    "mode unknown": {"mode": "magic"},
    "gait step voltage of 401 digits": {
        "gait": {"steps": [{"voltages": [0] * 5}, {"voltages": [10**400, 0, 0, 0, 0]}]}},
    "gait toml voltage of 401 digits": {
        "gait": {"toml": "[[steps]]\nvoltages = [0, 0, 0, 0, 0]\n[[steps]]\nvoltages = [1"
                 + "0" * 400 + ", 0, 0, 0, 0]\n"}},
}


@pytest.mark.parametrize("name", HOSTILE)
def test_hostile_state_gets_a_4xx_json_message(server, name):
    body, status = HOSTILE[name]
    path = "/api/robot" if name.startswith("robot ") and "voltages" not in body else "/api/state"
    content = body if isinstance(body, bytes) else json.dumps(body).encode()
    r = httpx.post(server + path, content=content, timeout=60,
                   headers={"content-type": "application/json"})
    assert r.status_code == status, r.text
    message = r.json()["error"]
    assert isinstance(message, str) and message and "Traceback" not in r.text


@pytest.mark.parametrize("name", GAIT_HOSTILE)
def test_hostile_gait_gets_a_4xx_json_message(server, name):
    r = post(server, "/api/gait", GAIT_HOSTILE[name])
    assert r.status_code == 422, r.text
    assert r.json()["error"] and "Traceback" not in r.text


def test_errors_name_the_field_and_the_range(server):
    r = post(server, "/api/state", {"voltages": [0, 0, 2000, 0, 0]})
    assert r.json()["field"] == "voltages[2]"
    assert "-500 V .. 1500 V" in r.json()["error"]
    r = post(server, "/api/state", {"voltages": [0] * 5, "incline_deg": 89})
    assert r.json()["field"] == "incline_deg" and "-45 .. 45 deg" in r.json()["error"]


def test_wrong_methods_and_paths_are_json(server):
    for r in (httpx.get(server + "/api/state"), httpx.get(server + "/api/nothing"),
              httpx.get(server + "/api/robot?preset=nope"), httpx.get(server + "/static/../x")):
        assert 400 <= r.status_code < 500 and "Traceback" not in r.text
    assert httpx.get(server + "/api/health").status_code == 200


# ---------------------------------------------------------------------------- load
def test_200_concurrent_state_requests_are_all_answered(server):
    """200 requests at once (voltages varied, so that each is a real solve), each
    bounded by a 120 s client time-out; all answered 200, the server healthy after."""
    rng = np.random.default_rng(13)
    bodies = [{"voltages": [float(v) for v in rng.uniform(0, 300, 5)], "samples": 51}
              for _ in range(200)]

    async def run():
        limits = httpx.Limits(max_connections=200, max_keepalive_connections=0)
        async with httpx.AsyncClient(timeout=120, limits=limits) as client:
            return await asyncio.gather(
                *(client.post(server + "/api/state", json=b) for b in bodies),
                return_exceptions=True)

    answers = asyncio.run(run())
    failures = [a for a in answers if isinstance(a, Exception) or a.status_code != 200]
    assert not failures, failures[:3]
    assert all(a.json()["success"] for a in answers)
    assert httpx.get(server + "/api/health", timeout=10).status_code == 200
    assert post(server, "/api/state", {"voltages": PAPER_ON}).json()["success"]


@pytest.mark.slow  # a second server: ~10-20 s to start
def test_a_solve_over_its_time_limit_is_stopped_and_the_server_lives():
    """A gait limit of 1 ms: the gait is refused with 504 and the time limit named;
    the worker is restarted and the next solve is answered. (50 ms until 24 Dec, when
    the paper gait of 3 cycles took ~18 ms on the two-core machine and was answered.)"""
    with running_server("--gait-time-limit", "0.001") as url:
        r = post(url, "/api/gait", {"cycles": 3})
        assert r.status_code == 504 and "time limit of 0.001 s" in r.json()["error"]
        assert httpx.get(url + "/api/health").json()["restarts"] == 1
        assert post(url, "/api/state", {"voltages": PAPER_ON}).json()["success"]


# ---------------------------------------------------------------------------- CLI
def test_serve_without_the_extra_exits_2(monkeypatch, capsys):
    import piezocrawl.serve as serve
    from piezocrawl.cli import main

    monkeypatch.setattr(serve, "missing_dependencies", lambda: ["uvicorn"])
    assert main(["serve"]) == 2
    err = capsys.readouterr().err
    assert 'pip install "piezocrawl[serve]"' in err and "missing: uvicorn" in err


@pytest.mark.slow  # a fresh interpreter importing the command line: ~7-18 s here
def test_serve_without_the_extra_exits_2_in_a_fresh_interpreter():
    code = ("import sys; sys.modules['starlette'] = None; sys.modules['uvicorn'] = None\n"
            "from piezocrawl.cli import main; sys.exit(main(['serve']))")
    env = dict(os.environ)
    env["PYTHONPATH"] = str(Path(piezocrawl.__file__).resolve().parents[1])
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=120)
    assert r.returncode == 2
    assert 'pip install "piezocrawl[serve]"' in r.stderr


def test_serve_warns_off_loopback_and_checks_the_robot(monkeypatch, capsys, tmp_path):
    import piezocrawl.serve as serve
    from piezocrawl.cli import main

    calls = []
    monkeypatch.setattr(serve, "run", lambda **kw: calls.append(kw))
    assert main(["serve", "--host", "0.0.0.0", "--preset", "datasheet"]) == 0
    assert "warning: --host 0.0.0.0" in capsys.readouterr().err
    assert calls[0]["host"] == "0.0.0.0" and calls[0]["robot"] == {"preset": "datasheet"}
    assert main(["serve"]) == 0 and capsys.readouterr().err == ""
    bad = tmp_path / "bad.toml"
    bad.write_text(preset_path("paper").read_text().replace("width", "widht"))
    assert main(["serve", "--robot", str(bad)]) == 2
    err = capsys.readouterr().err
    with pytest.raises(ConfigError) as exc:
        load_robot(str(bad))
    assert err.strip() == f"piezocrawl: error: {exc.value}"
    assert len(calls) == 2

"""The head-node part of README's "Running campaigns on several machines" recipe, run for real.

Ray 2.61 (the version `.[ray]` pins) starts clusters with token authentication: `ray start --head` stops
until `ray get-auth-token --generate` has written ~/.ray/auth_token, and a machine without that token cannot
join or connect. Everything here runs with HOME and Ray's temp folder in fresh temporary folders, so the
user's ~/.ray and /tmp/ray are untouched and no other Ray on this machine sees this cluster.
"""

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

pytest.importorskip("ray")  # an optional extra; CI installs only '.[dev]'

# A tiny campaign through the project's runner (`--backend ray`), as `drake-grasp reproduce` runs one. Its
# task and spec live in __main__, so Ray ships them by value to the cluster's workers.
CAMPAIGN = """
import json, sys
from dataclasses import dataclass
from pathlib import Path

import ray
from drake_grasp.campaigns.campaign import Output, run_campaign

@dataclass(frozen=True)
class Spec:
    trial: int

def square(spec):
    record = {"trial": spec.trial, "square": spec.trial ** 2, "cluster": ray.get_runtime_context().gcs_address}
    return Output(record, {f"notes/trial{spec.trial}.txt": "done\\n"})

def failed(spec, reason):
    return {"trial": spec.trial, "outcome": "error", "reason": reason}

print(json.dumps(run_campaign(square, [Spec(i) for i in range(3)], Path(sys.argv[1]), failed, backend="ray")))
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _run(argv, env, **options) -> subprocess.CompletedProcess:
    return subprocess.run(argv, env=env, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=60,
                          **options)


def _stop(group: int) -> None:
    """`ray stop` for this test's cluster only: `ray stop` ends every Ray process on the machine by name,
    other users' clusters and other test runs included. `ray start` ran in its own session, so its daemons
    (GCS, raylet, agents) share its process group; the workers, in groups of their own, end with the raylet."""
    for sig, wait in ((signal.SIGTERM, 2.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(group, sig)
        except ProcessLookupError:
            return
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline:
            try:
                os.killpg(group, 0)
            except ProcessLookupError:
                return
            time.sleep(0.1)


def test_head_node_recipe_with_token_authentication(tmp_path):
    bin_dir = Path(sys.executable).parent
    ray_cli = shutil.which("ray", path=str(bin_dir)) or shutil.which("ray")
    if ray_cli is None:
        pytest.skip("no `ray` command next to this Python or on PATH")
    home = tmp_path / "home"
    home.mkdir()
    # Short, so that Ray's socket paths under it stay within the 107-character limit on Unix sockets.
    ray_tmp = tempfile.mkdtemp(prefix="ray-recipe-")
    env = {k: v for k, v in os.environ.items()
           if k not in ("RAY_ADDRESS", "RAY_AUTH_MODE", "RAY_AUTH_TOKEN", "RAY_AUTH_TOKEN_PATH")}
    env.update(HOME=str(home), RAY_TMPDIR=ray_tmp, PATH=f"{bin_dir}{os.pathsep}{env.get('PATH', '')}")
    port = _free_port()
    address = f"127.0.0.1:{port}"
    head = [ray_cli, "start", "--head", "--port", str(port), "--node-ip-address", "127.0.0.1", "--num-cpus", "1",
            "--include-dashboard=false", "--disable-usage-stats"]
    groups = []

    def start_head() -> subprocess.CompletedProcess:
        started = subprocess.Popen(head, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, text=True, start_new_session=True)
        groups.append(started.pid)
        output, _ = started.communicate(timeout=60)
        return subprocess.CompletedProcess(head, started.returncode, output)

    try:
        # Without a token the head does not start: the recipe's first step is needed.
        refused = start_head()
        assert refused.returncode != 0
        assert "no authentication token was found" in refused.stdout
        assert not (home / ".ray" / "auth_token").exists()

        generated = _run([ray_cli, "get-auth-token", "--generate"], env)
        assert generated.returncode == 0, generated.stdout + generated.stderr
        token = home / ".ray" / "auth_token"
        assert token.is_file() and token.read_text().strip()

        started = start_head()
        assert started.returncode == 0, started.stdout
        assert "Ray runtime started" in started.stdout

        # The campaign runner reaches the head at RAY_ADDRESS (the recipe's `RAY_ADDRESS=HEAD:6379
        # drake-grasp ...`), and, on the head machine itself, without it (the cluster of `ray start --head`).
        for name, extra in (("with_address", {"RAY_ADDRESS": address}), ("without_address", {})):
            out = tmp_path / name
            job = _run([sys.executable, "-c", CAMPAIGN, str(out)], {**env, **extra})
            assert job.returncode == 0, job.stderr[-3000:]
            records = json.loads(job.stdout.strip().splitlines()[-1])
            # The head's GCS (it reports the machine's own IP, so match on the port).
            assert [(r["trial"], r["square"], r["cluster"].rsplit(":", 1)[1]) for r in records] == [
                (0, 0, str(port)), (1, 1, str(port)), (2, 4, str(port))]
            assert (out / "notes" / "trial2.txt").read_text() == "done\n"

        # A machine that lacks the token cannot use the cluster: the recipe copies it to every node.
        elsewhere = tmp_path / "elsewhere"
        elsewhere.mkdir()
        stranger = _run([sys.executable, "-c", "import ray; ray.init()"],
                        {**env, "HOME": str(elsewhere), "RAY_ADDRESS": address})
        assert stranger.returncode != 0
        assert "AuthenticationError" in stranger.stderr and "has no token" in stranger.stderr
    finally:
        for group in groups:
            _stop(group)
        shutil.rmtree(ray_tmp, ignore_errors=True)

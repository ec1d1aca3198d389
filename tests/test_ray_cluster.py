"""`cqp-env sweep --backend ray --address` on a cluster whose nodes share no folder with the driver: a head with no CPUs
and two worker nodes, each in its own mount namespace with an empty tmpfs over the test's folder (which holds --out
and the frames cache), so that every task runs on a node that cannot see them. Every result must land in the driver's
--out once, equal to the local backend's; then one worker node is killed while it prepares frames, and the sweep must
still complete with the same results. The cluster has its own auth token and temp dirs; the test stops only the
processes it started."""
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from cqp_env.runs.runner import sweep, sweep_tasks
from test_runner import assert_same_results, results

pytest.importorskip("ray")
psutil = pytest.importorskip("psutil")

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = """\
name: tiny_frames
segments:
  - {name: street, source: "synthetic:urban-traffic?resolution=0.17", frames: 2, seed: 5}
  - {name: zone, source: "synthetic:pedestrian-zone?resolution=0.17", frames: 2, seed: 6}
env: {B: 1, iterations: 8}
learners: [frozen, adagrad]
seeds: [0, 1]
recovery_frames: 2
"""
RUNS = 4  # two learners × two seeds


def _unshare_refused() -> str | None:
    """Why worker nodes cannot get their own mount namespace here, or None when they can."""
    if shutil.which("unshare") is None:
        return "no unshare command"
    probe = subprocess.run(["unshare", "-m", "true"], capture_output=True, text=True)
    return None if probe.returncode == 0 else f"`unshare -m` refused: {probe.stderr.strip() or probe.returncode}"


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class Cluster:
    """A head (no CPUs) and worker nodes started with `ray start --block`, each in its own process group."""

    def __init__(self, hidden: Path):
        self.hidden = hidden
        self.base = Path(tempfile.mkdtemp(prefix="cqpray", dir="/tmp"))  # short: Ray's socket paths must fit
        token = self.base / "token"
        token.write_text(secrets.token_hex(32))
        self.env = {k: v for k, v in os.environ.items() if k not in ("CQP_ENV_CACHE", "RAY_ADDRESS")}
        self.env.update(RAY_AUTH_MODE="token", RAY_AUTH_TOKEN_PATH=str(token), PYTHONPATH=os.pathsep.join(sys.path))
        self.port = _free_port()
        self.address = f"127.0.0.1:{self.port}"
        self.nodes = {}

    def start(self):
        ray = str(Path(sys.executable).parent / "ray")
        self._spawn("head", [ray, "start", "--head", "--num-cpus=0", f"--port={self.port}",
                             "--node-ip-address=127.0.0.1", "--include-dashboard=false"])
        self._wait_for_nodes(1)
        for name in ("a", "b"):
            command = [ray, "start", f"--address={self.address}", "--num-cpus=1", "--node-ip-address=127.0.0.1"]
            # the node's own view of the filesystem: the driver's folder hidden under an empty tmpfs
            script = (f"mount -t tmpfs none {self.hidden} && exec " + " ".join(command + self._node_options(name)))
            self._spawn(name, ["unshare", "-m", "--propagation", "private", "sh", "-c", script], own_options=False)
        self._wait_for_nodes(3)

    def _node_options(self, name):
        return [f"--temp-dir={self.base / name}", "--block", "--disable-usage-stats"]

    def _spawn(self, name, command, own_options=True):
        command = command + (self._node_options(name) if own_options else [])
        log = open(self.base / f"{name}.log", "w")
        self.nodes[name] = subprocess.Popen(command, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                            start_new_session=True)

    def _wait_for_nodes(self, count, timeout=90):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            listed = subprocess.run([sys.executable, "-c", NODES], env={**self.env, "RAY_ADDRESS": self.address},
                                    capture_output=True, text=True)
            if listed.returncode == 0 and int(listed.stdout.split()[-1]) >= count:
                return
            for name, process in self.nodes.items():
                assert process.poll() is None, f"ray node {name} exited: {(self.base / f'{name}.log').read_text()}"
            time.sleep(1)
        raise AssertionError(f"the cluster did not reach {count} nodes in {timeout} s")

    def node_cache(self, name) -> Path:
        """Where a worker node's tasks keep prepared frames (its Ray temp dir's cqp-env-cache)."""
        return self.base / name / "cqp-env-cache"

    def kill(self, name):
        """SIGKILL a node: its `ray start` process, its process group and every process below it."""
        process = self.nodes.pop(name)
        try:
            family = [process.pid] + [child.pid for child in psutil.Process(process.pid).children(recursive=True)]
        except psutil.NoSuchProcess:
            family = [process.pid]
        for pid in family:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        process.wait()

    def stop(self):
        for name in [n for n in self.nodes if n != "head"] + ["head"]:
            if name in self.nodes:
                self.kill(name)
        shutil.rmtree(self.base, ignore_errors=True)


NODES = "import ray; ray.init(log_to_driver=False); print(len([n for n in ray.nodes() if n['Alive']]))"


def _sweep_command(cluster, scenario, out):
    return subprocess.Popen([sys.executable, "-m", "cqp_env.cli", "sweep", str(scenario), "--out", str(out),
                             "--backend", "ray", "--address", cluster.address],
                            cwd=ROOT, env=cluster.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _check_landed(out, local):
    """Every run in `out` exactly once, readable, equal to the local backend's; nothing half-written or set aside."""
    found = results(out)
    assert len(found) == RUNS
    assert_same_results(local, found)
    assert not list(Path(out).rglob("*.tmp*")) and not list(Path(out).rglob("superseded")) \
        and not list(Path(out).rglob("corrupt"))


def test_a_sweep_on_a_cluster_without_a_shared_folder_lands_every_result_once_and_survives_a_lost_node(tmp_path):
    refused = _unshare_refused()
    if refused:
        pytest.skip(f"worker nodes need their own mount namespace to hide the driver's folder: {refused}")
    driver = tmp_path / "driver"  # --out and the frames cache of the cluster's sweeps: hidden from the workers
    driver.mkdir()
    scenario = driver / "tiny_frames.yaml"
    scenario.write_text(SCENARIO)
    sweep(sweep_tasks([scenario], None, None, tmp_path / "local"), backend="local", workers=1, progress=False)
    local = results(tmp_path / "local")
    assert len(local) == RUNS

    cluster = Cluster(driver)
    try:
        cluster.start()
        first = _sweep_command(cluster, scenario, driver / "out")
        output = first.communicate(timeout=240)[0]
        assert first.returncode == 0, output
        _check_landed(driver / "out", local)
        assert f"{RUNS} runs finished" in output and "object store peak" in output, output
        assert list((driver / "out" / ".cache" / "prepared").glob("*/frame_000001.npz")), \
            "the driver's frames cache holds the frames the workers prepared"

        # again, from empty caches, and node b killed while it prepares a frame set
        for name in ("a", "b"):
            shutil.rmtree(cluster.node_cache(name), ignore_errors=True)
        second = _sweep_command(cluster, scenario, driver / "again")
        prepared = cluster.node_cache("b") / "prepared"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and second.poll() is None:
            folders = [p.parent for p in prepared.glob("*/frame_000000.npz")]
            if any(not (folder / "manifest.json").exists() for folder in folders):
                break
            time.sleep(0.02)
        assert second.poll() is None, f"node b never prepared a frame set: {second.communicate()[0]}"
        cluster.kill("b")
        output = second.communicate(timeout=240)[0]
        assert second.returncode == 0, output
        _check_landed(driver / "again", local)
    finally:
        cluster.stop()

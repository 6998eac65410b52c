"""The Python package against the command lines it stands beside: the same bits, the same
decisions, the same messages. Needs the release binaries (GAITMAP_BIN, default target/release
of the repository), as CI builds them before it builds the wheel."""

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import gaitmap

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("GAITMAP_BIN", ROOT / "target" / "release"))


def run(*args):
    done = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def refused(*args):
    done = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    assert done.returncode != 0
    return done.stderr


@pytest.fixture(scope="module")
def small_map(tmp_path_factory):
    """A 100-niche map of 1-s walks built by gaitmap-master: (archive, centroid file)."""
    d = tmp_path_factory.mktemp("map")
    run(BIN / "gaitmap-master", "run", "--niches", "100", "--budget", "8000", "--batch-size",
        "200", "--duration", "1", "--out", d / "run", "--cvt-cache", d / "cache", "--no-http")
    return d / "run" / "archive_8000.dat", d / "run" / "centroids_100_6.dat"


def batch(tmp_path, genomes, *flags):
    """gaitmap-adapt batch's JSON lines for `genomes`."""
    path = tmp_path / "genomes.csv"
    path.write_text("".join(",".join(repr(float(g)) for g in row) + "\n" for row in genomes))
    out = run(BIN / "gaitmap-adapt", "batch", path, *flags)
    return [json.loads(line) for line in out.splitlines()]


@pytest.mark.parametrize("failed", [(), (1, 4)])
def test_evaluate_gives_the_command_lines_bits(tmp_path, small_map, failed):
    walkers = gaitmap.Map.load(small_map[0]).genomes
    genomes = np.vstack([np.random.default_rng(7).random((60, 32)), walkers])
    flags = ["--duration", "1"] + (["--failed-legs", ",".join(map(str, failed))] if failed else [])
    expected = batch(tmp_path, genomes, *flags)
    got = gaitmap.evaluate(genomes, failed_legs=failed, duration=1.0)
    assert len(got) == len(expected) == len(genomes)
    assert got.outcome == [e["outcome"] for e in expected]
    assert list(got.step) == [-1 if e["step"] is None else e["step"] for e in expected]
    assert list(got.speed) == [e["speed_m_per_s"] for e in expected]
    assert got.duty_factors.tolist() == [e["descriptor"] for e in expected]
    assert np.all(got.performance == got.speed * 1.0)
    # Without failed legs the map's own elites walk as they did when the map was built.
    if not failed:
        assert "completed" in got.outcome and "infeasible" in got.outcome
        walked = got.performance[60:]
        assert walked.tolist() == gaitmap.Map.load(small_map[0]).performance.tolist()


def test_evaluate_with_one_thread_or_many_gives_the_same():
    genomes = np.random.default_rng(3).random((40, 32))
    one = gaitmap.evaluate(genomes, threads=1, duration=0.5)
    two = gaitmap.evaluate(genomes, threads=2, duration=0.5)
    assert one.outcome == two.outcome and one.speed.tolist() == two.speed.tolist()


def test_bad_input_is_refused_with_the_command_lines_message(tmp_path):
    short = ",".join(["0.5"] * 31)
    cli = refused(BIN / "gaitmap-adapt", "eval", "--genome", short)
    with pytest.raises(ValueError) as err:
        gaitmap.evaluate(np.full((2, 31), 0.5))
    reason = str(err.value).split(": ", 1)[1]
    assert str(err.value).startswith("genome 0: ") and reason in cli, (err.value, cli)

    cli = refused(BIN / "gaitmap-adapt", "eval", "tripod", "--failed-legs", "7")
    with pytest.raises(ValueError) as err:
        gaitmap.evaluate(np.full((1, 32), 0.5), failed_legs=[7])
    assert str(err.value) in cli and "leg 7" in str(err.value)

    junk = tmp_path / "junk.dat"
    junk.write_text("this is not a map\n")
    cli = refused(BIN / "gaitmap-adapt", "run", "--map", junk, "--failed-legs", "1")
    with pytest.raises(ValueError) as err:
        gaitmap.Map.load(junk)
    assert str(err.value) in cli, (err.value, cli)


def test_cvt_equals_the_masters_centroid_file(tmp_path):
    path = tmp_path / "c.dat"
    run(BIN / "gaitmap-master", "cvt", "--niches", "200", "--samples", "20000", "--seed", "5",
        "--out", path)
    expected = [[float(v) for v in line.split()] for line in path.read_text().splitlines()]
    got = gaitmap.cvt(200, 20000, 5)
    assert got.shape == (200, 6)
    assert got.tolist() == expected


def test_a_map_reads_into_arrays_and_writes_back_byte_for_byte(tmp_path, small_map):
    archive, centroids = small_map
    text = np.loadtxt(archive, ndmin=2)
    plain = gaitmap.Map.load(archive)
    whole = gaitmap.Map.load(archive, centroids)
    assert len(plain) == len(whole) == len(text) > 5
    assert plain.cvt_centroids is None and whole.cvt_centroids.shape == (100, 6)
    assert whole.niche_count == 100 and plain.niche_count == len(text)
    # Rows in niche order; the file lists them in the order they were filled.
    by_centroid = {tuple(row[1:7]): row for row in text}
    for m in (plain, whole):
        rows = np.array([by_centroid[tuple(c)] for c in m.centroids])
        assert m.performance.tolist() == rows[:, 0].tolist()
        assert m.descriptors.tolist() == rows[:, 7:13].tolist()
        assert m.genomes.tolist() == rows[:, 13:].tolist()
    assert whole.cvt_centroids[whole.niches].tolist() == whole.centroids.tolist()

    whole.save(tmp_path / "again.dat")
    assert (tmp_path / "again.dat").read_bytes() == archive.read_bytes()
    whole.save(tmp_path / "map.bin", format="binary")
    binary = gaitmap.Map.load(tmp_path / "map.bin")
    assert binary.niches.tolist() == whole.niches.tolist()
    assert binary.genomes.tolist() == whole.genomes.tolist()
    with pytest.raises(ValueError, match="centroid file"):
        plain.save(tmp_path / "no.bin", format="binary")


def test_the_stub_names_what_the_module_has():
    """docs/python-api.md is generated from the stub: every name it documents must exist."""
    import ast
    stub = ast.parse((ROOT / "python" / "gaitmap" / "_gaitmap.pyi").read_text())
    for node in stub.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)) and not node.name.startswith("_"):
            if node.name == "Trial":
                continue  # a TypedDict of the stub only: what `ask` returns is a plain dict
            assert hasattr(gaitmap, node.name), node.name
            if isinstance(node, ast.ClassDef):
                for member in node.body:
                    name = getattr(member, "name", None) or getattr(getattr(member, "target", None), "id", None)
                    if name and not name.startswith("_"):
                        assert hasattr(getattr(gaitmap, node.name), name), f"{node.name}.{name}"


def test_a_map_built_from_arrays_is_the_map_file_they_came_from(tmp_path, small_map):
    archive, centroids = small_map
    whole = gaitmap.Map.load(archive, centroids)
    cvt = np.loadtxt(centroids, ndmin=2)
    # With the niches given, and placed by their descriptors: both the map file's map.
    for niches in (whole.niches, None):
        built = gaitmap.Map.from_arrays(cvt, whole.performance, whole.descriptors, whole.genomes,
                                        niches=niches)
        assert built.niches.tolist() == whole.niches.tolist()
        assert built.genomes.tolist() == whole.genomes.tolist()
        assert built.cvt_centroids.tolist() == cvt.tolist()
        built.save(tmp_path / "built.bin", format="binary")
        assert gaitmap.Map.load(tmp_path / "built.bin").performance.tolist() == \
            whole.performance.tolist()
    # Placed by descriptor, the better of two elites for one niche is kept.
    twice = gaitmap.Map.from_arrays(cvt, [0.1, 0.3], whole.descriptors[[0, 0]],
                                    whole.genomes[[0, 1]])
    assert len(twice) == 1 and twice.performance.tolist() == [0.3]
    assert twice.genomes.tolist() == [whole.genomes[1].tolist()]
    with pytest.raises(ValueError, match="given twice"):
        gaitmap.Map.from_arrays(cvt, [0.1, 0.2], whole.descriptors[:2], whole.genomes[:2],
                                niches=[3, 3])
    with pytest.raises(ValueError, match="not one of the 100 centroids"):
        gaitmap.Map.from_arrays(cvt, [0.1], whole.descriptors[:1], whole.genomes[:1],
                                niches=[100])
    with pytest.raises(ValueError, match="descriptors have 5 columns"):
        gaitmap.Map.from_arrays(cvt, [0.1], whole.descriptors[:1, :5], whole.genomes[:1])
    with pytest.raises(ValueError, match="genome 0"):
        gaitmap.Map.from_arrays(cvt, [0.1], whole.descriptors[:1], whole.genomes[:1] + 2)


@pytest.mark.parametrize("preset", ["mailer2021", "cully2015"])
def test_mboa_decides_as_gaitmap_adapt_does(small_map, preset):
    archive, centroids = small_map
    report = json.loads(run(BIN / "gaitmap-adapt", "run", "--map", archive, "--centroids",
                            centroids, "--failed-legs", "1,4", "--duration", "1", "--preset",
                            preset, "--json"))
    mboa = gaitmap.Mboa(gaitmap.Map.load(archive, centroids), preset=preset)
    while (trial := mboa.ask()) is not None:
        assert mboa.ask()["candidate"] == trial["candidate"], "asking twice gives the same trial"
        walked = gaitmap.evaluate(trial["genome"][None, :], failed_legs=[1, 4], duration=1.0)
        mboa.tell(float(walked.performance[0]))
    assert mboa.stopped and mboa.stop_reason == report["stop_text"]
    assert [(c, n, m) for c, n, m in mboa.trials] == [
        (t["candidate"], t["niche"], t["measured"]) for t in report["all_trials"]]
    assert mboa.best()[1] == report["best"]["niche"]
    with pytest.raises(ValueError, match="ask"):
        mboa.tell(0.1)


def test_mboa_refuses_what_it_cannot_use(small_map):
    with pytest.raises(ValueError, match="preset"):
        gaitmap.Mboa(gaitmap.Map.load(small_map[0]), preset="nature2016")
    mboa = gaitmap.Mboa(gaitmap.Map.load(small_map[0]))
    mboa.ask()
    with pytest.raises(ValueError, match="finite"):
        mboa.tell(float("nan"))


def test_pyribs_fills_a_cvt_archive_of_gaitmaps_centroids_with_gaitmaps_evaluations(small_map):
    ribs = pytest.importorskip("ribs")
    from ribs.archives import CVTArchive
    from ribs.emitters import GaussianEmitter
    from ribs.schedulers import Scheduler

    map_ = gaitmap.Map.load(*small_map)
    archive = CVTArchive(solution_dim=32, centroids=map_.cvt_centroids, ranges=[(0.0, 1.0)] * 6)
    emitters = [GaussianEmitter(archive, sigma=0.05, initial_solutions=map_.genomes,
                                bounds=[(0.0, 1.0)] * 32, batch_size=100, seed=1)]
    scheduler = Scheduler(archive, emitters)
    for _ in range(10):
        solutions = scheduler.ask()
        walked = gaitmap.evaluate(solutions, duration=1.0)
        scheduler.tell(walked.performance, walked.duty_factors)
    assert len(archive) > 5
    assert archive.stats.obj_max > 0, "the archive's best gait walks"

    # A finished gaitmap map in a pyribs archive over the same centroids: the same niches.
    loaded = CVTArchive(solution_dim=32, centroids=map_.cvt_centroids, ranges=[(0.0, 1.0)] * 6)
    loaded.add(map_.genomes, map_.performance, map_.descriptors)
    data = loaded.data()
    assert len(loaded) == len(map_)
    assert sorted(data["objective"].tolist()) == sorted(map_.performance.tolist())
    indices = loaded.index_of(map_.descriptors)
    assert len(set(indices.tolist())) == len(map_)
    assert ribs.__version__ == "0.12.0"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def cluster(tmp_path):
    """A gaitmap-master backend with a token and 2 one-thread workers on loopback:
    (url, token, the master's log file, the worker processes)."""
    token = "a-test-token-of-some-length"
    env = dict(os.environ, GAITMAP_TOKEN=token)
    port = free_port()
    log = tmp_path / "master.log"
    with open(log, "w") as out:
        master = subprocess.Popen([str(BIN / "gaitmap-master"), "backend", "--listen",
                                   f"127.0.0.1:{port}"], stdout=out, stderr=out, env=env)
    url = f"http://127.0.0.1:{port}"
    workers = [subprocess.Popen([str(BIN / "gaitmap-worker"), "--master", url, "--threads", "1",
                                 "--name", f"w{i}"], stderr=subprocess.DEVNULL, env=env)
               for i in range(2)]
    deadline = time.time() + 60
    while log.read_text().count("worker joined") < 2:
        assert time.time() < deadline, log.read_text()
        assert master.poll() is None, log.read_text()
        time.sleep(0.1)
    yield url, token, log, workers
    for p in workers + [master]:
        p.kill()
        p.wait()


def test_a_cluster_walks_as_in_process_when_a_worker_dies_mid_batch(cluster, small_map):
    url, token, log, workers = cluster
    elites = gaitmap.Map.load(small_map[0]).genomes
    genomes = np.vstack([np.tile(elites, (300 // len(elites) + 1, 1))[:300],
                         np.random.default_rng(5).random((100, 32))])
    with pytest.raises(PermissionError, match="token"):
        gaitmap.Cluster(url).evaluate(genomes[:2])
    remote = gaitmap.Cluster(url, token=token)
    answer = {}
    started = time.time()
    walking = threading.Thread(target=lambda: answer.update(
        walks=remote.evaluate(genomes, failed_legs=[3], duration=2.0)))
    walking.start()
    time.sleep(0.5)
    workers[0].kill()
    walking.join()
    took = time.time() - started
    assert "re-dispatched" in log.read_text(), "the killed worker held chunks of the batch"
    here = gaitmap.evaluate(genomes, failed_legs=[3], duration=2.0)
    got = answer["walks"]
    assert len(got) == len(genomes)
    assert got.outcome == here.outcome
    assert got.step.tolist() == here.step.tolist()
    assert got.performance.tolist() == here.performance.tolist()
    assert got.duty_factors.tolist() == here.duty_factors.tolist()
    assert "completed" in got.outcome
    print(f"{len(genomes)} genomes walked on the cluster in {took:.1f} s, a worker killed at 0.5 s")

    # The map-building walk, on the one worker left, and the in-process messages.
    both = remote.evaluate(genomes[-50:])
    assert both.outcome == gaitmap.evaluate(genomes[-50:]).outcome
    for bad, match in [(dict(genomes=np.full((2, 31), 0.5)), "32 genes"),
                       (dict(genomes=genomes[:2], failed_legs=[7]), "leg 7"),
                       (dict(genomes=genomes[:2], duration=0.0), "duration")]:
        with pytest.raises(ValueError, match=match) as in_cluster:
            remote.evaluate(**bad)
        with pytest.raises(ValueError) as in_process:
            gaitmap.evaluate(**bad)
        assert str(in_cluster.value) == str(in_process.value)


def test_an_unreachable_cluster_is_a_connection_error():
    with pytest.raises(ConnectionError, match="cannot reach the master"):
        gaitmap.Cluster(f"http://127.0.0.1:{free_port()}")


def test_ctrl_c_stops_a_wait_for_a_cluster_without_workers(tmp_path):
    port = free_port()
    log = tmp_path / "master.log"
    with open(log, "w") as out:
        master = subprocess.Popen([str(BIN / "gaitmap-master"), "backend", "--listen",
                                   f"127.0.0.1:{port}"], stdout=out, stderr=out)
    try:
        script = ("import gaitmap, numpy as np, sys\n"
                  f"c = gaitmap.Cluster('http://127.0.0.1:{port}')\n"
                  "print('waiting', flush=True)\n"
                  "try:\n"
                  "    c.evaluate(np.full((20, 32), 0.5))\n"
                  "except KeyboardInterrupt:\n"
                  "    print('interrupted', flush=True)\n")
        deadline = time.time() + 60
        while "serving gRPC" not in log.read_text():
            assert time.time() < deadline and master.poll() is None, log.read_text()
            time.sleep(0.1)
        client = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
        assert client.stdout.readline().strip() == "waiting"
        time.sleep(1.0)
        client.send_signal(signal.SIGINT)
        out, _ = client.communicate(timeout=10)
        assert out.strip() == "interrupted"
    finally:
        master.kill()
        master.wait()


def test_any_array_like_is_genomes_and_random_walkers_walk():
    walkers = gaitmap.random_walkers(2, seed=3, batch=1000)
    assert walkers.shape[1] == 32 and len(walkers) >= 2
    assert gaitmap.random_walkers(2, seed=3, batch=1000).tolist() == walkers.tolist()
    exact = gaitmap.evaluate(walkers)
    assert set(exact.outcome) == {"completed"}
    # A list of lists and float32 are converted as numpy converts them.
    assert gaitmap.evaluate(walkers.tolist()).performance.tolist() == exact.performance.tolist()
    single = walkers.astype(np.float32)
    assert gaitmap.evaluate(single).performance.tolist() == \
        gaitmap.evaluate(single.astype(np.float64)).performance.tolist()


def test_the_qdax_example_builds_a_map_and_adapts_it():
    pytest.importorskip("qdax")
    out = run(sys.executable, ROOT / "python" / "examples" / "qdax_map_elites.py",
              "--niches", "100", "--iterations", "2", "--batch", "100")
    lines = out.splitlines()
    assert lines[0].endswith("random genomes that walk"), out
    assert [l.split(":")[0] for l in lines[1:3]] == ["iteration   1", "iteration   2"], out
    assert "M-BOA found niche" in lines[-1], out

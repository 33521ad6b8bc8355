"""Windows, frames and Dask (issue 16): a crop is the whole render's pixels, stitched windows
are the whole image, frames are their cameras' renders, a pickled scene renders the same bits,
and tiles or frames rendered on a two-process Dask cluster equal the single-process render —
also when a worker is killed in the middle. Bad input: a clear error, nothing written."""
import os
import pickle
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import bundletrace as bt

ROOT = os.path.join(os.path.dirname(__file__), "..", "..", "..")
CORNELL = os.path.join(ROOT, "scenes", "cornell", "scene.xml")
PILLARS = os.path.join(ROOT, "scenes", "pillars", "scene.xml")


def cornell(size=48):
    s = bt.load_scene(CORNELL)
    s.set_camera([278, 273, -800], [278, 273, -799], fov=39.3076, width=size, height=size)
    return s


CAMERAS = [
    {"position": [278, 273, -800], "look_at": [278, 273, 0]},
    {"position": [150, 300, -700], "look_at": [278, 250, 200], "fov": 45},
    {"position": [400, 200, -750], "look_at": [278, 273, 0], "up": [0.1, 1, 0]},
]


def test_a_crop_is_the_whole_renders_pixels_for_both_integrators():
    s = cornell()
    for kw in [dict(max_bounces=2, quality="low"), dict(integrator="reference", spp=4)]:
        whole = bt.render(s, **kw)
        part = bt.render(s, crop=(5, 11, 30, 20), **kw)
        assert part.shape == (20, 30, 3)
        assert np.array_equal(part, whole[11:31, 5:35])
    img, aovs = bt.render(s, aovs=["albedo", "depth"], crop=(40, 0, 8, 48))
    full, faovs = bt.render(s, aovs=["albedo", "depth"])
    assert np.array_equal(img, full[:, 40:48])
    assert np.array_equal(aovs["depth"], faovs["depth"][:, 40:48])


def test_windows_stitch_into_the_whole_image():
    s = cornell(40)
    whole = bt.render(s, max_bounces=2, quality="low")
    out = np.zeros_like(whole)
    for y in range(0, 40, 13):
        for x in range(0, 40, 17):
            w, h = min(17, 40 - x), min(13, 40 - y)
            out[y:y + h, x:x + w] = bt.render(s, max_bounces=2, quality="low", crop=(x, y, w, h))
    assert np.array_equal(out, whole)


def test_the_windows_of_a_distributed_render_cover_the_image_once():
    from bundletrace.distributed import _grid

    for w, h, tile, workers in [(48, 48, 16, 2), (100, 37, 32, 3), (5, 5, 8, 2), (64, 64, 1, 2)]:
        seen = np.zeros((h, w), int)
        for x, y, cw, ch in _grid(w, h, tile, workers):
            assert cw > 0 and ch > 0
            seen[y:y + ch, x:x + cw] += 1
        assert (seen == 1).all(), (w, h, tile, workers)


def test_a_crop_outside_the_image_is_refused():
    s = cornell(32)
    for crop in [(30, 0, 5, 5), (0, 0, 0, 4), (0, 31, 4, 2)]:
        with pytest.raises(ValueError, match="crop"):
            bt.render(s, crop=crop)


def test_frames_are_their_cameras_renders(tmp_path):
    s = cornell(32)
    for c in CAMERAS:
        t = cornell(32)
        up = c.get("up", [0, 1, 0])
        t.set_camera(c["position"], c["look_at"], up=up, fov=c.get("fov", 39.3076), width=32, height=32)
        assert np.array_equal(bt.render(s, camera=c, quality="low"), bt.render(t, quality="low"))
    path = tmp_path / "path.json"
    path.write_text('{"camera": %s}' % str(CAMERAS).replace("'", '"'))
    assert bt.load_camera_path(str(path)) == [
        {k: (float(v) if k == "fov" else [float(x) for x in v]) for k, v in c.items()} for c in CAMERAS
    ]
    with pytest.raises(ValueError, match="camera"):
        bt.render(s, camera={"position": [0, 0, 0], "look_at": [0, 0, 0]})
    with pytest.raises(ValueError, match="unknown key"):
        bt.render(s, camera={"position": [0, 0, 1], "look_at": [0, 0, 0], "lookat": 1})


def test_a_pickled_scene_renders_the_same_bits():
    s = cornell(24)
    t = pickle.loads(pickle.dumps(s))
    assert (t.triangle_count, t.light_count, t.size) == (s.triangle_count, s.light_count, s.size)
    assert np.array_equal(bt.render(t, max_bounces=2, quality="low"), bt.render(s, max_bounces=2, quality="low"))


def test_the_cli_crops_and_frames_as_python_does(tmp_path):
    exe = os.path.join(ROOT, "target", "release", "bundletrace")
    if not os.path.exists(exe):
        pytest.skip("the CLI is built by crates/python/test.sh")
    s = cornell(32)
    out = tmp_path / "c.pfm"
    subprocess.run([exe, "render", CORNELL, "--width", "32", "--crop", "3,4,20,10", "-q", "-o", str(out)], check=True)
    img = read_pfm(out)
    assert np.array_equal(img, bt.render(s, crop=(3, 4, 20, 10)))
    path = tmp_path / "path.toml"
    path.write_text("".join(
        "[[camera]]\nposition = %s\nlook_at = %s\n%s\n" % (c["position"], c["look_at"],
                                                           f"fov = {c['fov']}" if "fov" in c else "")
        for c in CAMERAS[:2]))
    subprocess.run([exe, "render", CORNELL, "--width", "32", "--cameras", str(path), "-q",
                    "-o", str(tmp_path / "f_%02d.pfm")], check=True)
    for k, c in enumerate(bt.load_camera_path(str(path))):
        assert np.array_equal(read_pfm(tmp_path / f"f_{k:02d}.pfm"), bt.render(s, camera=c))
    r = subprocess.run([exe, "render", CORNELL, "--width", "32", "--crop", "30,0,5,5", "-o", str(tmp_path / "x.png")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "crop" in r.stderr and not (tmp_path / "x.png").exists()


def read_pfm(path):
    with open(path, "rb") as f:
        assert f.readline().strip() == b"PF"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4").reshape(h, w, 3)
    return data[::-1].astype(np.float32)


dask = pytest.importorskip("dask.distributed")


@pytest.fixture(scope="module")
def cluster():
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        with Client(c) as client:
            yield c, client


def test_tiles_and_frames_on_dask_are_the_single_process_render(cluster):
    from bundletrace import distributed

    _, client = cluster
    s = cornell(48)
    info = {}
    img = distributed.render_tiles(client, s, tile=16, stats=info, max_bounces=2, quality="low")
    assert np.array_equal(img, bt.render(s, max_bounces=2, quality="low"))
    # 9 tiles of 16², the last two per worker quartered: 5 + 16 tasks.
    assert info["tasks"] == 5 + 16
    # Sent once per worker, not per task.
    assert info["scene_bytes_sent"] == 2 * len(pickle.dumps(s))
    img, aovs = distributed.render_tiles(client, s, tile=20, aovs=["albedo"])
    full, faovs = bt.render(s, aovs=["albedo"])
    assert np.array_equal(img, full) and np.array_equal(aovs["albedo"], faovs["albedo"])
    frames = distributed.render_frames(client, s, CAMERAS, quality="low")
    for f, c in zip(frames, CAMERAS):
        assert np.array_equal(f, bt.render(s, camera=c, quality="low"))


def test_a_worker_killed_in_the_middle_leaves_the_result_whole(cluster):
    from bundletrace import distributed

    _, client = cluster
    s = bt.load_scene(PILLARS)
    s.set_camera([0, 4.7, 8], [0, 0, 0], fov=55, width=128, height=128)
    kw = dict(quality="2,48,4,3")
    expected = bt.render(s, **kw)
    pids = client.run(os.getpid)
    tasks = 64
    seen = {}

    def finished(dask_scheduler=None):
        return sum(1 for k, t in dask_scheduler.tasks.items()
                   if "_render_part" in str(k) and t.state == "memory")

    def kill_one():
        # Once some tiles are done and most are not, kill a worker outright (SIGKILL: no
        # goodbye to the scheduler; its nanny starts a new one).
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            n = client.run_on_scheduler(finished)
            if n >= 4:
                seen["at"] = n
                os.kill(sorted(pids.values())[0], signal.SIGKILL)
                return
            time.sleep(0.05)

    t = threading.Thread(target=kill_one)
    t.start()
    img = distributed.render_tiles(client, s, tile=16, **kw)
    t.join()
    assert "at" in seen and seen["at"] < tasks, seen
    assert np.array_equal(img, expected)
    client.wait_for_workers(2, timeout=60)


def test_a_worker_without_bundletrace_is_named(cluster):
    from bundletrace import distributed

    from dask.distributed import Client

    c, _ = cluster
    # A new client (workers are checked once per client); the package made unimportable on
    # the workers (a fresh process would simply lack it).
    with Client(c) as client:
        client.run(lambda: sys.modules.__setitem__("bundletrace", None))
        try:
            with pytest.raises(ValueError, match="cannot import bundletrace"):
                distributed.render_tiles(client, cornell(16), tile=8)
        finally:
            client.run(lambda: sys.modules.pop("bundletrace", None))


def test_an_unreachable_scheduler_is_exit_2_and_nothing_written(tmp_path):
    from bundletrace import distributed

    out = tmp_path / "never.exr"
    code = distributed.main([CORNELL, "-o", str(out), "--scheduler", "tcp://127.0.0.1:9", "--timeout", "1", "-q"])
    assert code == 2 and not out.exists()
    with pytest.raises(OSError, match="cannot reach the Dask scheduler"):
        distributed.connect("tcp://127.0.0.1:9", timeout=1)


def test_the_command_line_module_writes_tiles_and_frames(cluster, tmp_path):
    from bundletrace import distributed

    c, _ = cluster
    addr = c.scheduler_address
    out = tmp_path / "whole.pfm"
    assert distributed.main([CORNELL, "-o", str(out), "--scheduler", addr, "--tile", "64", "-q"]) == 0
    assert np.array_equal(read_pfm(out), bt.render(bt.load_scene(CORNELL)))
    path = tmp_path / "p.json"
    path.write_text('[{"position": [278, 273, -800], "look_at": [278, 273, 0]}]')
    assert distributed.main([CORNELL, "-o", str(tmp_path / "f%03d.pfm"), "--cameras", str(path),
                             "--scheduler", addr, "-q"]) == 0
    assert (tmp_path / "f000.pfm").exists()
    bad = tmp_path / "bad.png"
    assert distributed.main([CORNELL, "-o", str(bad), "--scheduler", addr, "--tile", "0", "-q"]) == 2
    assert not bad.exists()

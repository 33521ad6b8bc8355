"""Tiles and frames of bundletrace renders on a Dask cluster, with the bits of one process.

Every bundletrace image is deterministic and its tiles are independent: a window of the image
rendered anywhere (``bt.render(scene, crop=...)``) holds exactly the pixels of the whole render,
and a frame of a camera path (``bt.render(scene, camera=...)``) exactly the pixels of that
frame rendered alone. This module spreads that work over ``dask.distributed`` workers:

    from dask.distributed import Client
    import bundletrace as bt
    from bundletrace import distributed

    client = Client("tcp://scheduler:8786")
    scene = bt.load_scene("scenes/cornell/scene.xml")
    image = distributed.render_tiles(client, scene, tile=128, max_bounces=2)
    frames = distributed.render_frames(client, scene, bt.load_camera_path("path.json"))

* The scene is sent to each worker once (``client.scatter(..., broadcast=True)``; a scene
  pickles exactly), not with every task; each worker prepares it (BSP tree) on its first task
  and keeps it for the others.
* Tasks are windows of the image (``tile`` pixels a side, on the whole image's grid) or
  frames; a task whose worker dies is run again elsewhere by the scheduler, so a lost worker
  costs time, not pixels.
* Progress: the scheduler's dashboard (``client.dashboard_link``) and, with
  ``progress=True``, a bar on the terminal.

From the command line (the ``bundletrace`` binary has no Python in it, so the cluster is
reached from this module):

    python -m bundletrace.distributed SCENE -o out.exr --scheduler tcp://host:8786 [--tile 128]
    python -m bundletrace.distributed SCENE -o frame_%04d.exr --cameras path.json --scheduler ...

Errors (a scheduler that cannot be reached, a worker without bundletrace, a crop outside the
image) are ``ValueError`` / ``OSError`` with a message saying what to fix; the command exits
with code 2 and writes nothing (outputs are written to a temporary file and renamed).
"""

import argparse
import os
import pickle
import sys
import time
import weakref

import numpy as np

from . import _bundletrace as _bt

__all__ = ["connect", "check_workers", "share", "render_tiles", "render_frames", "main"]


def connect(address, timeout=10):
    """A ``dask.distributed.Client`` for the scheduler at ``address``, or an ``OSError``
    saying it cannot be reached."""
    try:
        from dask.distributed import Client
    except ImportError as e:  # pragma: no cover - the extra is not installed
        raise ImportError(
            "bundletrace.distributed needs dask.distributed: pip install 'bundletrace[dask]'"
        ) from e
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError) as e:
        raise OSError(f"cannot reach the Dask scheduler at {address}: {e}") from e


# Per client, the workers already found fit (a worker that joins later is checked then).
_checked = weakref.WeakKeyDictionary()


def check_workers(client):
    """The number of workers, after checking that each can import bundletrace (the same
    version as here); a ``ValueError`` naming the workers that cannot. Each worker is asked
    once per client."""
    workers = client.scheduler_info().get("workers", {})
    if not workers:
        raise ValueError("the Dask cluster has no workers: start some with dask-worker SCHEDULER")
    known = _checked.setdefault(client, set())
    new = [w for w in workers if w not in known]
    if not new:
        return len(workers)
    found = client.run(_probe, workers=new, on_error="return")
    bad = {w: r for w, r in found.items() if isinstance(r, BaseException) or r != _bt.__version__}
    if bad:
        lines = []
        for w, r in sorted(bad.items()):
            if isinstance(r, BaseException):
                lines.append(f"{w}: cannot import bundletrace ({type(r).__name__}: {r})")
            else:
                lines.append(f"{w}: bundletrace {r}, expected {_bt.__version__}")
        raise ValueError(
            "workers without bundletrace: install it on each (pip install bundletrace[dask], the "
            "same version as the client):\n  " + "\n  ".join(lines)
        )
    known.update(found)
    return len(workers)


def _make_probe():
    # A function of no importable module, so that cloudpickle sends it by value: it imports
    # bundletrace on the worker, and a worker without the package answers with the
    # ImportError instead of failing to unpickle the task.
    ns = {"__name__": "bundletrace_probe"}
    exec(
        "def probe():\n"
        "    import importlib\n"
        "    return importlib.import_module('bundletrace').__version__\n",
        ns,
    )
    return ns["probe"]


_probe = _make_probe()


def share(client, scene):
    """Sends ``scene`` to every worker once; returns (its future, bytes sent in all)."""
    size = len(pickle.dumps(scene))
    future = client.scatter(scene, broadcast=True, hash=False)
    workers = len(client.scheduler_info().get("workers", {}))
    return future, size * workers


def _worker_threads():
    """The worker's thread count (a task renders on that many threads unless told)."""
    try:
        from dask.distributed import get_worker

        w = get_worker()
        n = getattr(w, "nthreads", None) or getattr(getattr(w, "state", None), "nthreads", None)
        return int(n) if n else None
    except (ImportError, ValueError, AttributeError):
        return None


def _render_part(scene, kwargs, crop, camera):
    kwargs = dict(kwargs)
    if kwargs.get("threads") is None:
        kwargs["threads"] = _worker_threads()
    return _bt.render(scene, crop=crop, camera=camera, **kwargs)


def _grid(width, height, tile, workers=1):
    """Windows of ``tile`` pixels a side covering the image, in the order to submit them; the
    last two per worker are quartered, so that the render ends on small tasks and no worker
    waits long for the last one (any window renders the whole image's bits)."""
    parts = [
        (x, y, min(tile, width - x), min(tile, height - y))
        for y in range(0, height, tile)
        for x in range(0, width, tile)
    ]
    tail = min(2 * workers, len(parts) - 1) if tile > 1 else 0
    if tail <= 0:
        return parts
    head, last = parts[:-tail], parts[-tail:]
    small = []
    for x, y, w, h in last:
        hw, hh = (w + 1) // 2, (h + 1) // 2
        for qx, qw in ((x, hw), (x + hw, w - hw)):
            for qy, qh in ((y, hh), (y + hh, h - hh)):
                if qw > 0 and qh > 0:
                    small.append((qx, qy, qw, qh))
    return head + small


def _wait(client, futures, progress, label):
    """The futures' results in order, with a progress bar on stderr."""
    from dask.distributed import as_completed

    done, n, t0 = 0, len(futures), time.monotonic()
    for _ in as_completed(futures):
        done += 1
        if progress:
            bar = "#" * (40 * done // n)
            sys.stderr.write(f"\r{label} [{bar:<40}] {done}/{n} {time.monotonic() - t0:.1f}s")
            sys.stderr.flush()
    if progress:
        sys.stderr.write("\n")
    return client.gather(futures)


def _check_kwargs(kwargs):
    for k in ("crop", "camera", "return_stats"):
        if k in kwargs:
            raise ValueError(f"{k}=: set by bundletrace.distributed itself; not a render option here")


def render_tiles(client, scene, tile=128, progress=False, stats=None, **kwargs):
    """Renders ``scene`` as tiles of ``tile`` pixels a side on ``client``'s workers and
    stitches them: the same array (and, with ``aovs``, the same ``(image, {aov: array})``)
    as ``bt.render(scene, **kwargs)``, bit for bit. ``stats``: a dict that receives the
    bytes sent with the scene, the tasks and the seconds."""
    _check_kwargs(kwargs)
    if not isinstance(tile, int) or tile < 1:
        raise ValueError(f"tile {tile!r}: expected a whole number of pixels, at least 1")
    t0 = time.monotonic()
    workers = check_workers(client)
    width, height = scene.size
    shared, sent = share(client, scene)
    parts = _grid(width, height, tile, workers)
    futures = [
        client.submit(_render_part, shared, kwargs, crop, None, pure=False, retries=1)
        for crop in parts
    ]
    results = _wait(client, futures, progress, "tiles")
    aovs = kwargs.get("aovs") or []
    image = np.zeros((height, width, 3), dtype=np.float32)
    layers = {a: np.zeros((height, width, 3), dtype=np.float32) for a in aovs}
    for (x, y, w, h), r in zip(parts, results):
        img, maps = (r[0], r[1]) if aovs else (r, {})
        image[y : y + h, x : x + w] = img
        for a in aovs:
            layers[a][y : y + h, x : x + w] = maps[a]
    if stats is not None:
        stats.update(scene_bytes_sent=sent, tasks=len(parts), seconds=time.monotonic() - t0)
    return (image, layers) if aovs else image


def render_frames(client, scene, cameras, progress=False, stats=None, **kwargs):
    """Renders one frame of ``scene`` per camera of ``cameras`` (dicts as
    ``bt.load_camera_path`` gives them) on ``client``'s workers: the list of what
    ``bt.render(scene, camera=c, **kwargs)`` returns for each, bit for bit."""
    _check_kwargs(kwargs)
    cameras = list(cameras)
    if not cameras:
        raise ValueError("no camera: expected at least one frame")
    t0 = time.monotonic()
    check_workers(client)
    shared, sent = share(client, scene)
    futures = [
        client.submit(_render_part, shared, kwargs, None, dict(c), pure=False, retries=1)
        for c in cameras
    ]
    results = _wait(client, futures, progress, "frames")
    if stats is not None:
        stats.update(scene_bytes_sent=sent, tasks=len(cameras), seconds=time.monotonic() - t0)
    return results


def _write_atomic(path, image):
    root, ext = os.path.splitext(path)
    tmp = f"{root}.partial-{os.getpid()}{ext}"
    try:
        _bt.write(tmp, image)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def main(argv=None):
    """``python -m bundletrace.distributed``: exit code 0 on success, 2 on bad input."""
    ap = argparse.ArgumentParser(
        prog="python -m bundletrace.distributed",
        description="Render a bundletrace scene's tiles or frames on a Dask cluster.",
    )
    ap.add_argument("scene")
    ap.add_argument("-o", "--output", required=True, help="image file (.png, .exr, .pfm); a pattern like frame_%%04d.exr with --cameras")
    ap.add_argument("--scheduler", required=True, help="the Dask scheduler's address, e.g. tcp://host:8786")
    ap.add_argument("--tile", type=int, default=128, help="tile side in pixels (default 128)")
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for the scheduler (default 10)")
    ap.add_argument("--cameras", help="a camera path (.toml or .json): one frame per camera")
    ap.add_argument("--integrator", default="bundle")
    ap.add_argument("--quality", default="default")
    ap.add_argument("--spp", type=int)
    ap.add_argument("--max-bounces", type=int)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, help="threads per task (default: the worker's thread count)")
    ap.add_argument("-q", "--quiet", action="store_true")
    a = ap.parse_args(argv)
    kwargs = dict(integrator=a.integrator, quality=a.quality, spp=a.spp, max_bounces=a.max_bounces,
                  seed=a.seed, threads=a.threads)
    try:
        if os.path.splitext(a.output)[1].lower() not in (".png", ".exr", ".pfm"):
            raise ValueError(f"{a.output}: unknown image format: expected a file ending in .png, .exr or .pfm")
        scene = _bt.load_scene(a.scene)
        cameras = _bt.load_camera_path(a.cameras) if a.cameras else None
        client = connect(a.scheduler, timeout=a.timeout)
        try:
            info = {}
            if cameras is None:
                image = render_tiles(client, scene, tile=a.tile, progress=not a.quiet, stats=info, **kwargs)
                _write_atomic(a.output, image)
            else:
                frames = render_frames(client, scene, cameras, progress=not a.quiet, stats=info, **kwargs)
                for k, image in enumerate(frames):
                    _write_atomic(str(_bt.frame_file(a.output, k)), image)
            if not a.quiet:
                print(f"{info['tasks']} tasks in {info['seconds']:.2f} s; scene sent once per worker, "
                      f"{info['scene_bytes_sent']:,} bytes in all", file=sys.stderr)
        finally:
            client.close()
    except (ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Helpers shared by the benchmark scripts in bench/."""
import os
import platform

import numpy as np


def cpu_name():
    """The processor's model name, for the tables' machine line."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine():
    """'MODEL (N cores)'."""
    return f"{cpu_name()} ({os.cpu_count()} cores)"


def replace_section(path, marker, section):
    """Puts `section` (text starting with "<!-- MARKER" and ending with "<!-- /MARKER -->\\n")
    into the markdown file `path` in place of the section with the same markers, or at its end.
    """
    text = open(path).read() if os.path.exists(path) else (
        "# Performance\n\nTables written by the scripts in `bench/`; each section names its script.\n\n")
    start, end = text.find(f"<!-- {marker}"), text.find(f"<!-- /{marker} -->")
    if start >= 0 and end >= 0:
        text = text[:start] + section + text[end + len(f"<!-- /{marker} -->\n"):]
    else:
        text = text.rstrip("\n") + "\n\n" + section
    with open(path, "w") as f:
        f.write(text)


def read_pfm(path):
    """A PFM image (as bundletrace writes it) as a float64 array, row 0 at the top."""
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(b"\n", 3)
    w, h = map(int, parts[1].split())
    scale = float(parts[2])
    a = np.frombuffer(parts[3][: w * h * 12], dtype="<f4" if scale < 0 else ">f4").reshape(h, w, 3)
    return a[::-1].astype(np.float64)


MITSUBA_VARIANT = "llvm_ad_rgb"
os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")
_scenes = {}


def mitsuba_render(xml, spp, seed=0):
    """Mitsuba 3 at its strongest on this machine: the LLVM variant with the `stratified`
    sampler (whatever sampler the file names). Returns (seconds, image): the time runs from
    the render call until the pixels exist (the LLVM variant evaluates lazily) and excludes
    loading the scene and compiling its kernels (a 1-spp render when it is first loaded)."""
    import time

    import mitsuba as mi

    mi.set_variant(MITSUBA_VARIANT)
    if xml not in _scenes:
        mi.file_resolver().append(os.path.dirname(os.path.abspath(xml)))
        text = open(xml).read().replace('<sampler type="independent">', '<sampler type="stratified">')
        _scenes[xml] = mi.load_string(text)
        np.array(mi.render(_scenes[xml], spp=1, seed=seed))
    t = time.perf_counter()
    img = np.array(mi.render(_scenes[xml], spp=spp, seed=seed), dtype=np.float64)
    return time.perf_counter() - t, img


def mitsuba_at_equal_rmse(xml, target, spp, runs, keep):
    """Mitsuba's time to reach RMSE `target` on `xml`: the median time of `runs` renders at
    `spp` for each of two seeds, its noise from their difference (over the pixels `keep`), and
    RMSE ∝ 1/√spp. Returns (seconds at equal RMSE, spp needed, seconds at `spp`)."""
    import statistics

    ms = []
    for seed in (1, 2):
        ts, img = [], None
        for _ in range(runs):
            dt, img = mitsuba_render(xml, spp, seed)
            ts.append(dt)
        ms.append((statistics.median(ts), img))
    mt = statistics.median([m[0] for m in ms])
    need = spp * noise_var(ms[0][1], ms[1][1], keep) / (target * target)
    return mt * need / spp, need, mt


def noise_var(a, b, keep):
    """One image's noise variance from two independent images (over the pixels `keep`)."""
    return float((((a - b)[keep]) ** 2).mean() / 2.0)

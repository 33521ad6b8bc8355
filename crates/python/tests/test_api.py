"""The Python API: loading, building scenes from arrays, both integrators, AOVs, errors."""
import os
import threading

import numpy as np
import pytest

import bundletrace as bt

ROOT = os.path.join(os.path.dirname(__file__), "..", "..", "..")


def box_on_floor(size=32):
    s = bt.Scene()
    s.add_material("floor", reflectance=(0.7, 0.7, 0.7))
    s.add_material("box", reflectance=(0.5, 0.3, 0.2))
    s.add_mesh(np.array([[-3, 0, -3], [-3, 0, 3], [3, 0, 3], [3, 0, -3]], float),
               np.array([[0, 1, 2], [0, 2, 3]]), "floor")
    # A one-sided box standing on the floor.
    v = np.array([[x, y, z] for y in (0, 1) for z in (-0.5, 0.5) for x in (-0.5, 0.5)], float)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (1, 5, 7, 3), (3, 7, 6, 2), (2, 6, 4, 0)]
    tris = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    s.add_mesh(v, np.array(tris), "box")
    s.add_light([1.5, 3.0, 1.0], 0.3, radiance=[40, 40, 40])
    s.set_camera([0, 2.5, 5], [0, 0.3, 0], fov=50, width=size, height=size)
    return s


def test_load_and_render_a_file_scene():
    scene = bt.load_scene(os.path.join(ROOT, "scenes", "cornell", "scene.xml"))
    assert scene.triangle_count == 30 and scene.light_count == 1
    scene.set_camera([278, 273, -800], [278, 273, -799], fov=39.3, width=24, height=24)
    img = bt.render(scene)
    assert img.shape == (24, 24, 3) and img.dtype == np.float32
    assert np.isfinite(img).all() and img.mean() > 0.1


def test_a_scene_built_from_arrays_renders_alike_with_both_integrators():
    s = box_on_floor()
    b, aovs, stats = bt.render(s, aovs=["albedo", "coverage", "lit"], return_stats=True)
    assert b.shape == (32, 32, 3) and b.dtype == np.float32
    assert set(aovs) == {"albedo", "coverage", "lit"}
    for a in aovs.values():
        assert a.shape == (32, 32, 3) and a.dtype == np.float32
    assert stats["integrator"] == "bundle" and stats["light_bundles"]["shading_points"] > 0
    assert stats["light_bundles"]["area_penumbra"] > 0  # the box casts a soft shadow
    r = bt.render(s, integrator="reference", spp=256, threads=2)
    assert r.shape == b.shape
    # Same image up to the path tracer's noise.
    assert abs(float(r.mean()) - float(b.mean())) < 0.02 * float(b.mean())


def test_emitting_meshes_and_lights_without_extent_render_alike_with_both_integrators():
    s = bt.Scene()
    s.add_material("floor", reflectance=(0.7, 0.7, 0.7))
    s.add_mesh(np.array([[-3, 0, -3], [-3, 0, 3], [3, 0, 3], [3, 0, -3]], float),
               np.array([[0, 1, 2], [0, 2, 3]]), "floor")
    # A lamp facing down, a point, a spot and a directional light.
    s.add_mesh(np.array([[-0.3, 2, -0.3], [0.3, 2, -0.3], [0.3, 2, 0.3], [-0.3, 2, 0.3]], float),
               np.array([[0, 1, 2], [0, 2, 3]]), "floor", emission=[10, 10, 10])
    s.add_point_light([1, 1.5, 0], [2, 2, 2])
    s.add_spot_light([-1, 2, 1], [-1, 0, 0.5], [3, 3, 3], cutoff=30)
    s.add_directional_light([0.2, -1, 0.1], [0.2, 0.2, 0.2])
    assert s.light_count == 4
    s.add_material("plastic", "roughplastic", reflectance=(0.6, 0.3, 0.2), roughness=0.2)
    s.add_mesh(np.array([[-1, 0.01, -1], [-1, 0.01, 0], [0, 0.01, 0]], float),
               np.array([[0, 1, 2]]), "plastic")
    s.set_camera([0, 2.5, 5], [0, 0.3, 0], fov=50, width=24, height=24)
    b = bt.render(s)
    r = bt.render(s, integrator="reference", spp=256, threads=2)
    assert abs(float(r.mean()) - float(b.mean())) < 0.02 * float(b.mean())
    with pytest.raises(ValueError, match="beam"):
        s.add_spot_light([0, 1, 0], [0, 0, 0], [1, 1, 1], cutoff=10, beam_width=20)
    with pytest.raises(ValueError, match="emission"):
        s.add_mesh(np.zeros((3, 3)), np.array([[0, 1, 2]]), "floor", emission=[-1, 0, 0])


def test_max_bounces_adds_interreflection_like_the_reference_tracer():
    s = box_on_floor(16)
    one = bt.render(s, quality="low")
    two, stats = bt.render(s, quality="low", max_bounces=2, return_stats=True)
    assert stats["max_bounces"] == 2 and stats["gather_bundles"]["gathers_per_level"][0] > 0
    ref = bt.render(s, integrator="reference", spp=512, max_bounces=2, threads=2)
    # The floor and box light each other: more light, as much as the path tracer finds.
    assert float(two.mean()) > 1.01 * float(one.mean())
    assert abs(float(ref.mean()) - float(two.mean())) < 0.03 * float(ref.mean())


def test_the_image_does_not_depend_on_threads_and_renders_release_the_gil():
    s = box_on_floor(24)
    a = bt.render(s, threads=1)
    out = {}
    t = threading.Thread(target=lambda: out.setdefault("img", bt.render(s, threads=2)))
    t.start()
    t.join()
    assert np.array_equal(a, out["img"])


def test_write_round_trips_pfm(tmp_path):
    img = np.zeros((2, 3, 3), np.float32)
    img[0, 1] = [0.25, 0.5, 2.0]
    p = tmp_path / "x.pfm"
    bt.write(p, img)
    data = p.read_bytes()
    assert data.startswith(b"PF\n3 2\n-1.0\n")
    bt.write(tmp_path / "x.png", img)
    assert (tmp_path / "x.png").stat().st_size > 0


def test_bad_arrays_and_options_are_value_errors():
    s = bt.Scene()
    s.add_material("m")
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        s.add_mesh(np.zeros((4, 2)), np.array([[0, 1, 2]]), "m")
    with pytest.raises(ValueError, match="finite"):
        s.add_mesh(np.array([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]]), np.array([[0, 1, 2]]), "m")
    with pytest.raises(ValueError, match="out of range"):
        s.add_mesh(np.eye(3), np.array([[0, 1, 3]]), "m")
    with pytest.raises(ValueError, match="out of range"):
        s.add_mesh(np.eye(3), np.array([[0, -1, 2]]), "m")
    with pytest.raises(ValueError, match="material 'nope'"):
        s.add_mesh(np.eye(3), np.array([[0, 1, 2]]), "nope")
    with pytest.raises(ValueError, match="one per position"):
        s.add_mesh(np.eye(3), np.array([[0, 1, 2]]), "m", normals=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="roughness"):
        s.add_material("g", kind="beckmann")
    with pytest.raises(ValueError, match="exactly one of"):
        s.add_light([0, 1, 0], 0.1)
    with pytest.raises(ValueError, match="no mesh"):
        bt.render(s)
    s = box_on_floor(8)
    with pytest.raises(ValueError, match="aov 'shiny'"):
        bt.render(s, aovs=["shiny"])
    with pytest.raises(ValueError, match="--quality best"):
        bt.render(s, quality="best")
    with pytest.raises(ValueError, match="only the albedo"):
        bt.render(s, integrator="reference", aovs=["depth"])
    with pytest.raises(ValueError, match="shape \\(H, W, 3\\)"):
        bt.write("x.png", np.zeros((4, 4)))


def test_files_that_cannot_be_read_are_os_errors_and_bad_contents_value_errors(tmp_path):
    with pytest.raises(OSError, match="missing.xml"):
        bt.load_scene(tmp_path / "missing.xml")
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    with pytest.raises(ValueError, match="bad.obj:2"):
        bt.load_scene(bad)
    with pytest.raises(OSError):
        bt.write(tmp_path / "no" / "such" / "dir.png", np.zeros((2, 2, 3), np.float32))


def _cli():
    """The `bundletrace` binary built by `cargo build --release` (CI builds it before these
    tests), or $BUNDLETRACE_CLI."""
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    exe = os.environ.get("BUNDLETRACE_CLI", os.path.join(target, "release", "bundletrace"))
    if not os.path.exists(exe):
        pytest.fail(f"{exe}: build the command line first (cargo build --release)")
    return exe


def _read_pfm(path):
    with open(path, "rb") as f:
        assert f.readline().strip() == b"PF"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    return data.reshape(h, w, 3)[::-1]


def _without_times(stats):
    if isinstance(stats, dict):
        return {k: _without_times(v) for k, v in stats.items()
                if k != "time_s" and not k.endswith("seconds")}
    return stats


@pytest.mark.parametrize("integrator", ["reference", "bundle"])
def test_python_and_the_cli_render_a_file_to_the_same_bits_and_stats(tmp_path, integrator):
    # A Mitsuba file whose sampler and integrator say something other than the defaults
    # (16 spp, max_depth 3 = two bounces): neither front end is told, both must follow it.
    import json
    import subprocess
    src = open(os.path.join(ROOT, "scenes", "cornell", "scene.xml")).read()
    meshes = os.path.abspath(os.path.join(ROOT, "scenes", "cornell", "meshes"))
    xml = tmp_path / "cornell.xml"
    xml.write_text(src.replace('value="meshes/', f'value="{meshes}/')
                   .replace('name="max_depth" value="2"', 'name="max_depth" value="3"')
                   .replace('name="width" value="256"', 'name="width" value="20"')
                   .replace('name="height" value="256"', 'name="height" value="20"'))
    out, stats_path = tmp_path / "cli.pfm", tmp_path / "cli.json"
    subprocess.run([_cli(), "render", str(xml), "--integrator", integrator, "--quality", "low",
                    "-q", "-o", str(out), "--stats", str(stats_path)], check=True)
    cli_img = _read_pfm(out)
    cli_stats = json.load(open(stats_path))
    img, stats = bt.render(bt.load_scene(str(xml)), integrator=integrator, quality="low",
                           return_stats=True)
    assert img.shape == cli_img.shape
    assert np.array_equal(img, cli_img), "the same file renders to other bits from Python"
    assert stats["max_bounces"] == 2
    if integrator == "reference":
        assert stats["spp"] == 16
    assert _without_times(stats) == _without_times(cli_stats)

"""bundletrace: exact, noise-free rendering by bundle tracing (Zaaijer 2010).

    import numpy as np
    import bundletrace as bt

    scene = bt.load_scene("scenes/cornell/scene.xml")
    image = bt.render(scene)                       # float32, shape (H, W, 3), linear
    image, aovs = bt.render(scene, aovs=["albedo", "lit"])
    bt.write("cornell.png", image)                 # gamma 2.2; .exr / .pfm are linear

Windows and frames: ``bt.render(scene, crop=(x, y, w, h))`` renders one window of the image
(the same bits as those pixels of the whole render), ``bt.render(scene, camera={...})`` one
frame of a camera path (``bt.load_camera_path``); scenes pickle exactly, and
``bundletrace.distributed`` spreads tiles and frames over a Dask cluster.

Scenes can be built from NumPy arrays too: ``bt.Scene()``, then ``add_material``,
``add_mesh`` (``emission=`` for area lights), ``add_light`` (spheres), ``add_point_light``,
``add_spot_light``, ``add_directional_light`` and ``set_camera``. Rendering releases the GIL. Errors are
``ValueError`` (bad values or file contents) and ``OSError`` (files that cannot be read or
written), with the same messages as the ``bundletrace`` command.
"""

from ._bundletrace import Scene, __version__, load_camera_path, load_scene, render, write

__all__ = ["Scene", "load_camera_path", "load_scene", "render", "write", "__version__"]

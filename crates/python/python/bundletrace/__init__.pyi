from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike]
_Vec3 = Sequence[float]

class Scene:
    """Meshes, materials, sphere lights and a pinhole camera."""

    def __init__(self) -> None: ...
    def add_material(
        self,
        name: str,
        kind: str = "diffuse",
        reflectance: Tuple[float, float, float] = (0.8, 0.8, 0.8),
        roughness: Optional[float] = None,
        two_sided: bool = False,
    ) -> int:
        """Adds a material: "diffuse", "beckmann" (roughness = alpha), "mirror", "facet"
        (roughness = sigma) or "roughplastic" (Mitsuba's, roughness = alpha, default 0.1).
        Returns its index."""
    def add_mesh(
        self,
        positions: npt.ArrayLike,
        triangles: npt.ArrayLike,
        material: str,
        normals: Optional[npt.ArrayLike] = None,
        emission: Optional[_Vec3] = None,
    ) -> None:
        """Adds a mesh: positions (N, 3), triangles (M, 3) indices, optional normals (N, 3);
        with emission, its front faces emit that radiance (an area light)."""
    def add_light(
        self,
        center: _Vec3,
        radius: float,
        radiance: Optional[_Vec3] = None,
        power: Optional[_Vec3] = None,
    ) -> None:
        """Adds a sphere light by radiance, or by power (L = power / (4 pi^2 r^2))."""
    def add_point_light(self, position: _Vec3, intensity: _Vec3) -> None:
        """Adds a point light (intensity in W/sr): hard shadows, unseen by the camera."""
    def add_spot_light(
        self,
        position: _Vec3,
        look_at: _Vec3,
        intensity: _Vec3,
        cutoff: float = 20.0,
        beam_width: Optional[float] = None,
    ) -> None:
        """Adds a spot light with Mitsuba's falloff (degrees; beam_width default 3/4 cutoff)."""
    def add_directional_light(self, direction: _Vec3, irradiance: _Vec3) -> None:
        """Adds a directional light travelling along direction."""
    def set_camera(
        self,
        position: _Vec3,
        look_at: _Vec3,
        up: _Vec3 = ...,
        fov: float = 45.0,
        width: int = 512,
        height: int = 512,
    ) -> None:
        """Sets the pinhole camera (fov: horizontal, degrees)."""
    @property
    def triangle_count(self) -> int: ...
    @property
    def light_count(self) -> int: ...
    @property
    def size(self) -> Tuple[int, int]: ...
    @property
    def warnings(self) -> List[str]: ...

def load_scene(path: _Path) -> Scene:
    """Loads a .toml, Mitsuba 3 .xml, .obj, .gltf or .glb scene."""

def load_camera_path(path: _Path) -> List[Dict[str, Any]]:
    """The cameras of a camera path (.toml / .json) as dicts for render(camera=...)."""

def render(
    scene: Scene,
    integrator: str = "bundle",
    spp: Optional[int] = None,
    max_bounces: Optional[int] = None,
    aovs: Sequence[str] = (),
    threads: Optional[int] = None,
    quality: str = "default",
    seed: int = 0,
    return_stats: bool = False,
    crop: Optional[Tuple[int, int, int, int]] = None,
    camera: Optional[Dict[str, Any]] = None,
) -> Any:
    """Renders: the image (float32, (H, W, 3)); with aovs, (image, {name: array}); with
    return_stats, a statistics dict appended (the layout of `bundletrace render --stats`).
    crop=(x, y, w, h): that window only, bit for bit the whole render's pixels.
    camera={"position", "look_at", "up"?, "fov"?}: through that camera (a frame).
    spp: the reference tracer's samples per pixel; max_bounces: reflections per path for both
    integrators (1 = direct light; mirrors, glossy and diffuse interreflection above); both
    None take the scene file's (Mitsuba sample_count, max_depth), else 64 and 1, as the
    command line does. quality: as the command's --quality, e.g. "low" or "1,32,4,2,8,16"."""

def write(path: _Path, image: npt.ArrayLike, gamma: float = 2.2, exposure: float = 0.0) -> None:
    """Writes an (H, W, 3) image: .png (gamma), .exr or .pfm (linear)."""

//! # bundletrace for Python
//!
//! The native module `bundletrace._bundletrace` behind the `bundletrace` package: scenes loaded
//! from files or built from NumPy arrays, rendered by the bundle integrator or the reference
//! path tracer into float32 arrays of shape (H, W, 3). The GIL is released while rendering.
//! Errors are `ValueError` (bad values, bad files' contents) or `OSError` (files that cannot
//! be read or written), with the CLI's messages.

use std::path::{Path, PathBuf};

use bt_core::aov::Aov;
use bt_core::shading::Quality;
use film::{Film, ToneMap};
use glam::DVec3;
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use scene::{Bsdf, Camera, Material, Mesh, RenderHints, Rgb, SceneDesc, SphereLight};

fn value_error(m: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(m.to_string())
}

/// A scene: meshes, materials, sphere lights and a pinhole camera.
#[pyclass(name = "Scene", module = "bundletrace")]
#[derive(Clone)]
struct PyScene {
    desc: SceneDesc,
    /// The validated scene with what renders need (BSP tree, BVH), built on the first render
    /// and kept for the next ones (frames, windows) until the scene changes.
    prepared: std::sync::OnceLock<bt_render::Prepared>,
}

impl PyScene {
    fn of(desc: SceneDesc) -> Self {
        Self {
            desc,
            prepared: std::sync::OnceLock::new(),
        }
    }

    /// The scene as it changes: what was prepared for it is dropped.
    fn desc_mut(&mut self) -> &mut SceneDesc {
        self.prepared = std::sync::OnceLock::new();
        &mut self.desc
    }

    /// The validated scene, prepared once.
    fn prepared(&self) -> PyResult<&bt_render::Prepared> {
        if let Some(p) = self.prepared.get() {
            return Ok(p);
        }
        let mut desc = self.desc.clone();
        desc.validate().map_err(value_error)?;
        if desc.meshes.is_empty() {
            return Err(value_error(
                "the scene has no mesh: expected add_mesh before render",
            ));
        }
        Ok(self.prepared.get_or_init(|| bt_render::Prepared::new(desc)))
    }
}

/// `a` as a C-contiguous 2-D float64 (or int64) array of shape (N, 3), via `numpy.asarray`.
fn rows3<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    dtype: &str,
    what: &str,
) -> PyResult<Vec<[T; 3]>> {
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("ascontiguousarray", (a, dtype))
        .map_err(|e| value_error(format!("{what}: expected an array of numbers: {e}")))?;
    let arr = arr
        .cast::<PyArrayDyn<T>>()
        .map_err(|_| value_error(format!("{what}: expected a {dtype} array")))?;
    let shape = arr.shape().to_vec();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(value_error(format!(
            "{what}: expected an array of shape (N, 3), got {shape:?}"
        )));
    }
    let ro = arr.readonly();
    let flat = ro.as_slice().map_err(value_error)?;
    Ok(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

fn vec3(v: [f64; 3], what: &str) -> PyResult<DVec3> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(DVec3::from_array(v))
    } else {
        Err(value_error(format!(
            "{what} {v:?}: expected finite numbers"
        )))
    }
}

#[pymethods]
impl PyScene {
    /// An empty scene with a default camera at (0, 0, 5) looking at the origin, 512 × 512.
    #[new]
    fn new() -> Self {
        Self::of(SceneDesc {
            file: PathBuf::from("<python>"),
            meshes: Vec::new(),
            materials: Vec::new(),
            lights: Vec::new(),
            camera: Camera::look_at(
                DVec3::new(0.0, 0.0, 5.0),
                DVec3::ZERO,
                DVec3::Y,
                45.0,
                512,
                512,
            )
            .expect("fixed frame"),
            hints: RenderHints::default(),
            warnings: Vec::new(),
            punctual: Vec::new(),
        })
    }

    /// The scene as bytes, for pickling (Dask, multiprocessing): every number exactly, so
    /// that an unpickled scene renders the same bits.
    fn __getstate__(&self) -> PyResult<Vec<u8>> {
        serde_json::to_vec(&self.desc).map_err(value_error)
    }

    /// The scene from [`PyScene::__getstate__`]'s bytes.
    fn __setstate__(&mut self, state: Vec<u8>) -> PyResult<()> {
        let desc: SceneDesc =
            serde_json::from_slice(&state).map_err(|e| value_error(format!("scene state: {e}")))?;
        *self.desc_mut() = desc;
        Ok(())
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> Bound<'py, pyo3::types::PyTuple> {
        pyo3::types::PyTuple::empty(py)
    }

    /// Adds a material: `kind` is "diffuse" (`reflectance`), "beckmann" (`reflectance` as the
    /// specular factor, `roughness` = α), "mirror" (`reflectance`), "facet" (`reflectance`,
    /// `roughness` = σ), "plastic" (Mitsuba's: `reflectance` of the base under a smooth coat
    /// of index 1.49) or "roughplastic" (Mitsuba's: `reflectance` of the base, `roughness` =
    /// the coat's α, default 0.1). Returns its index.
    #[pyo3(signature = (name, kind="diffuse", reflectance=(0.8, 0.8, 0.8), roughness=None, two_sided=false))]
    fn add_material(
        &mut self,
        name: &str,
        kind: &str,
        reflectance: (f64, f64, f64),
        roughness: Option<f64>,
        two_sided: bool,
    ) -> PyResult<usize> {
        if self.desc.materials.iter().any(|m| m.name == name) {
            return Err(value_error(format!(
                "material '{name}' exists already: expected a new name"
            )));
        }
        let r = Rgb::new(reflectance.0, reflectance.1, reflectance.2);
        let rough = |what: &str| -> PyResult<f64> {
            match roughness {
                Some(a) if a > 0.0 && a.is_finite() => Ok(a),
                other => Err(value_error(format!(
                    "material '{name}': roughness {other:?}: expected a positive {what}"
                ))),
            }
        };
        let bsdf = match kind {
            "diffuse" => Bsdf::Diffuse { reflectance: r },
            "mirror" => Bsdf::Mirror { reflectance: r },
            "beckmann" => Bsdf::Beckmann {
                specular: r,
                alpha: rough("alpha")?,
            },
            "facet" => Bsdf::Facet {
                reflectance: r,
                sigma: rough("sigma")?,
            },
            // Mitsuba's `roughplastic` with its defaults: a diffuse base of `reflectance` under
            // a Beckmann coat (roughness = alpha, default 0.1) of index 1.49.
            "roughplastic" => Bsdf::rough_plastic(
                r,
                Rgb::ONE,
                roughness.map_or(Ok(0.1), |_| rough("alpha"))?,
                1.49 / 1.000277,
                false,
            ),
            "plastic" => Bsdf::plastic(r, Rgb::ONE, 1.49 / 1.000277, false),
            _ => {
                return Err(value_error(format!(
                "material kind '{kind}': expected diffuse, beckmann, mirror, facet, plastic or roughplastic"
            )))
            }
        };
        self.desc_mut().materials.push(Material {
            name: name.to_string(),
            bsdf,
            two_sided,
            textures: Default::default(),
        });
        Ok(self.desc.materials.len() - 1)
    }

    /// Adds a triangle mesh: `positions` (N, 3) floats, `triangles` (M, 3) vertex indices
    /// (counter-clockwise is the front), the name of a material added before, and optional
    /// per-vertex `normals` (N, 3) for smooth shading; `emission`: the radiance its front
    /// faces emit (the mesh is then an area light).
    #[pyo3(signature = (positions, triangles, material, normals=None, emission=None))]
    fn add_mesh(
        &mut self,
        py: Python<'_>,
        positions: &Bound<'_, PyAny>,
        triangles: &Bound<'_, PyAny>,
        material: &str,
        normals: Option<&Bound<'_, PyAny>>,
        emission: Option<[f64; 3]>,
    ) -> PyResult<()> {
        let emission = match emission {
            Some(e) if e.iter().any(|&x| !(x.is_finite() && x >= 0.0)) => {
                return Err(value_error(format!(
                    "emission {e:?}: expected finite values >= 0"
                )))
            }
            Some(e) if e.iter().any(|&x| x > 0.0) => Some(DVec3::from_array(e)),
            _ => None,
        };
        let m = self
            .desc
            .materials
            .iter()
            .position(|x| x.name == material)
            .ok_or_else(|| value_error(format!("material '{material}': expected the name of a material added with add_material")))?;
        let p: Vec<[f64; 3]> = rows3(py, positions, "float64", "positions")?;
        if let Some(bad) = p.iter().position(|v| v.iter().any(|x| !x.is_finite())) {
            return Err(value_error(format!(
                "positions row {bad}: expected finite numbers, got {:?}",
                p[bad]
            )));
        }
        let t: Vec<[i64; 3]> = rows3(py, triangles, "int64", "triangles")?;
        if let Some((row, &v)) = t.iter().enumerate().find_map(|(k, r)| {
            r.iter()
                .find(|&&i| i < 0 || i as usize >= p.len())
                .map(|v| (k, v))
        }) {
            return Err(value_error(format!(
                "triangles row {row}: index {v} out of range: expected 0 to {} (the number of positions − 1)",
                p.len() as i64 - 1
            )));
        }
        let n = match normals {
            None => None,
            Some(a) => {
                let n: Vec<[f64; 3]> = rows3(py, a, "float64", "normals")?;
                if n.len() != p.len() {
                    return Err(value_error(format!(
                        "normals: {} rows: expected one per position ({})",
                        n.len(),
                        p.len()
                    )));
                }
                if n.iter().flatten().any(|x| !x.is_finite()) {
                    return Err(value_error("normals: expected finite numbers"));
                }
                Some(n.into_iter().map(DVec3::from_array).collect())
            }
        };
        let name = format!("mesh {}", self.desc.meshes.len());
        self.desc_mut().meshes.push(Mesh {
            name,
            positions: p.into_iter().map(DVec3::from_array).collect(),
            normals: n,
            triangles: t.into_iter().map(|r| r.map(|i| i as u32)).collect(),
            material: m,
            emission,
            uvs: None,
        });
        Ok(())
    }

    /// Adds a sphere light by its `radiance`, or by its total `power` (L = Φ / (4π² r²)).
    #[pyo3(signature = (center, radius, radiance=None, power=None))]
    fn add_light(
        &mut self,
        center: [f64; 3],
        radius: f64,
        radiance: Option<[f64; 3]>,
        power: Option<[f64; 3]>,
    ) -> PyResult<()> {
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(value_error(format!(
                "light radius {radius}: expected a positive number"
            )));
        }
        let radiance = match (radiance, power) {
            (Some(l), None) => vec3(l, "radiance")?,
            (None, Some(p)) => SphereLight::radiance_from_power(vec3(p, "power")?, radius),
            _ => {
                return Err(value_error(
                    "light: expected exactly one of radiance= or power=",
                ))
            }
        };
        self.desc_mut().lights.push(SphereLight {
            center: vec3(center, "light center")?,
            radius,
            radiance,
        });
        Ok(())
    }

    /// Adds a point light of radiant `intensity` (W/sr per channel): hard shadows, not seen
    /// by the camera.
    fn add_point_light(&mut self, position: [f64; 3], intensity: [f64; 3]) -> PyResult<()> {
        let light = scene::PunctualLight::Point {
            position: vec3(position, "position")?,
            intensity: vec3(intensity, "intensity")?,
        };
        self.desc_mut().punctual.push(light);
        Ok(())
    }

    /// Adds a spot light at `position` aimed at `look_at`, with Mitsuba's falloff: full within
    /// `beam_width` degrees of its axis (default ¾ of `cutoff`), none beyond `cutoff`.
    #[pyo3(signature = (position, look_at, intensity, cutoff=20.0, beam_width=None))]
    fn add_spot_light(
        &mut self,
        position: [f64; 3],
        look_at: [f64; 3],
        intensity: [f64; 3],
        cutoff: f64,
        beam_width: Option<f64>,
    ) -> PyResult<()> {
        let beam = beam_width.unwrap_or(0.75 * cutoff);
        if !(beam > 0.0 && beam <= cutoff && cutoff <= 180.0) {
            return Err(value_error(format!(
                "spot light: cutoff {cutoff}° and beam width {beam}°: expected 0 < beam_width <= cutoff <= 180"
            )));
        }
        let (p, t) = (vec3(position, "position")?, vec3(look_at, "look_at")?);
        if p == t {
            return Err(value_error("spot light: look_at equals position"));
        }
        let light = scene::PunctualLight::Spot {
            position: p,
            axis: (t - p).normalize(),
            intensity: vec3(intensity, "intensity")?,
            beam_width: beam.to_radians(),
            cutoff: cutoff.to_radians(),
        };
        self.desc_mut().punctual.push(light);
        Ok(())
    }

    /// Adds a directional light: light travelling along `direction`, giving `irradiance` to a
    /// surface facing it.
    fn add_directional_light(&mut self, direction: [f64; 3], irradiance: [f64; 3]) -> PyResult<()> {
        let d = vec3(direction, "direction")?;
        if d.length_squared() == 0.0 {
            return Err(value_error("directional light: the direction is zero"));
        }
        let light = scene::PunctualLight::Directional {
            direction: d.normalize(),
            irradiance: vec3(irradiance, "irradiance")?,
        };
        self.desc_mut().punctual.push(light);
        Ok(())
    }

    /// Sets the pinhole camera: position, the point looked at, the up direction, the
    /// horizontal field of view in degrees, and the image size.
    #[pyo3(signature = (position, look_at, up=[0.0, 1.0, 0.0], fov=45.0, width=512, height=512))]
    fn set_camera(
        &mut self,
        position: [f64; 3],
        look_at: [f64; 3],
        up: [f64; 3],
        fov: f64,
        width: u32,
        height: u32,
    ) -> PyResult<()> {
        let cam = Camera::look_at(
            vec3(position, "position")?,
            vec3(look_at, "look_at")?,
            vec3(up, "up")?,
            fov,
            width,
            height,
        )
        .ok_or_else(|| value_error("camera: position, look_at and up do not make a frame (look_at equals position, or up is parallel to the view)"))?;
        self.desc_mut().camera = cam;
        Ok(())
    }

    /// The number of triangles.
    #[getter]
    fn triangle_count(&self) -> usize {
        self.desc.triangle_count()
    }

    /// The number of lights: sphere lights and emitting meshes.
    #[getter]
    fn light_count(&self) -> usize {
        self.desc.light_count()
    }

    /// The image size (width, height).
    #[getter]
    fn size(&self) -> (u32, u32) {
        (self.desc.camera.width, self.desc.camera.height)
    }

    /// The loader's warnings.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.desc.warnings.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({} triangles, {} materials, {} lights, {}×{})",
            self.desc.triangle_count(),
            self.desc.materials.len(),
            self.desc.light_count(),
            self.desc.camera.width,
            self.desc.camera.height
        )
    }
}

/// Loads a scene file (.toml, .xml for Mitsuba 3, .obj, .gltf, .glb).
#[pyfunction]
fn load_scene(path: PathBuf) -> PyResult<PyScene> {
    match scene::load_scene(&path) {
        Ok(desc) => Ok(PyScene::of(desc)),
        Err(e) if !path.is_file() => Err(PyOSError::new_err(e.to_string())),
        Err(e) => Err(value_error(e)),
    }
}

fn film_to_numpy<'py>(py: Python<'py>, f: &Film) -> Bound<'py, PyAny> {
    let flat: Vec<f32> = f.pixels.iter().flatten().copied().collect();
    let arr =
        numpy::ndarray::Array3::from_shape_vec((f.height as usize, f.width as usize, 3), flat)
            .expect("a film holds width × height pixels");
    arr.into_pyarray(py).into_any()
}

/// A camera given as a dict, as a camera path writes it.
fn camera_entry(d: &Bound<'_, PyDict>) -> PyResult<scene::camera_path::Entry> {
    for k in d.keys() {
        let k: String = k.extract()?;
        if !["position", "look_at", "up", "fov"].contains(&k.as_str()) {
            return Err(value_error(format!(
                "camera: unknown key '{k}': expected position, look_at, up, fov"
            )));
        }
    }
    let get = |k: &str| -> PyResult<Option<[f64; 3]>> {
        d.get_item(k)?.map(|v| v.extract::<[f64; 3]>()).transpose()
    };
    let need =
        |k: &str| get(k)?.ok_or_else(|| value_error(format!("camera: expected '{k}': [x, y, z]")));
    Ok(scene::camera_path::Entry {
        position: need("position")?,
        look_at: need("look_at")?,
        up: get("up")?,
        fov: d.get_item("fov")?.map(|v| v.extract()).transpose()?,
    })
}

/// The cameras of a camera path file (.toml or .json, as `bundletrace render --cameras`
/// reads it) as dicts for `render(camera=...)`: position, look_at, and up and fov where the
/// file gives them.
#[pyfunction]
fn load_camera_path<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let entries = scene::camera_path::load_entries(&path).map_err(|e| {
        if path.is_file() {
            value_error(e)
        } else {
            PyOSError::new_err(e.to_string())
        }
    })?;
    entries
        .iter()
        .map(|e| {
            let d = PyDict::new(py);
            d.set_item("position", e.position)?;
            d.set_item("look_at", e.look_at)?;
            if let Some(u) = e.up {
                d.set_item("up", u)?;
            }
            if let Some(f) = e.fov {
                d.set_item("fov", f)?;
            }
            Ok(d)
        })
        .collect()
}

/// The output file of frame `index` for the pattern `pattern`, as `bundletrace render
/// --cameras` names it: `%d` / `%0Nd` replaced by the index, else `_NNNN` before the extension.
#[pyfunction]
fn frame_file(pattern: PathBuf, index: usize) -> PathBuf {
    scene::camera_path::frame_file(&pattern, index)
}

/// Renders `scene`. Returns the image, a float32 array of shape (H, W, 3) of linear
/// radiance; with `aovs`, `(image, {name: array})`; with `return_stats`, a statistics dict is
/// appended to what is returned. `spp` and `max_bounces` left as `None` take the scene file's
/// (Mitsuba `sample_count`, `max_depth`), else 64 and 1 — the settings and the statistics of
/// `bundletrace render` on the same file, through the same entry point (`bt_render`).
///
/// `crop=(x, y, w, h)` renders that window of the image only (an array of shape (h, w, 3)),
/// bit for bit the same pixels as the whole render. `camera={"position": ..., "look_at": ...,
/// "up": ..., "fov": ...}` renders through another camera (a frame of a camera path; `up`
/// and `fov` default to the scene camera's, the size is the scene's). What the scene needs
/// for rendering (BSP tree, BVH) is built on its first render and kept for the next ones.
#[pyfunction]
#[pyo3(signature = (scene, integrator="bundle", spp=None, max_bounces=None, aovs=Vec::new(), threads=None, quality="default", seed=0, return_stats=false, crop=None, camera=None))]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    scene: &PyScene,
    integrator: &str,
    spp: Option<u32>,
    max_bounces: Option<u32>,
    aovs: Vec<String>,
    threads: Option<usize>,
    quality: &str,
    seed: u64,
    return_stats: bool,
    crop: Option<(u32, u32, u32, u32)>,
    camera: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let prepared = scene.prepared()?;
    let desc = prepared.desc();
    let base = &scene.desc.camera;
    let camera = match camera {
        None => base.clone(),
        Some(d) => camera_entry(d)?
            .camera(base)
            .map_err(|m| value_error(format!("camera: {m}")))?,
    };
    let crop = crop.map(|(x, y, width, height)| film::Crop {
        x,
        y,
        width,
        height,
    });
    let aov_kinds: Vec<Aov> = aovs
        .iter()
        .map(|n| {
            Aov::from_name(n)
                .ok_or_else(|| value_error(format!("aov '{n}': expected one of {}", Aov::names())))
        })
        .collect::<PyResult<_>>()?;
    let request = bt_render::Request {
        integrator: bt_render::Integrator::from_name(integrator).map_err(value_error)?,
        outputs: std::iter::once(None)
            .chain(aov_kinds.iter().map(|&a| Some(a)))
            .collect(),
        quality: Quality::parse(quality).map_err(value_error)?,
        spp,
        max_bounces,
        seed,
        threads,
        crop,
    };
    bt_render::check_memory(desc, &request, None).map_err(value_error)?;
    let controls = bt_render::Controls::default();
    let rendered = py
        .detach(|| prepared.render(&camera, &request, &controls))
        .map_err(value_error)?;
    let (films, stats) = (rendered.films, rendered.stats);
    let image = film_to_numpy(py, &films[0]);
    let mut out: Vec<Bound<'py, PyAny>> = vec![image];
    if !aovs.is_empty() {
        let d = PyDict::new(py);
        for (name, f) in aovs.iter().zip(&films[1..]) {
            d.set_item(name, film_to_numpy(py, f))?;
        }
        out.push(d.into_any());
    }
    if return_stats {
        let json = py.import("json")?;
        out.push(json.call_method1("loads", (stats.to_string(),))?);
    }
    if out.len() == 1 {
        Ok(out.remove(0))
    } else {
        Ok(pyo3::types::PyTuple::new(py, out)?.into_any())
    }
}

/// Writes an image array of shape (H, W, 3) to `path`: .png (8-bit, `exposure` stops, then
/// gamma `gamma`, thesis §4.3), .exr or .pfm (linear float).
#[pyfunction]
#[pyo3(signature = (path, image, gamma=2.2, exposure=0.0))]
fn write(
    py: Python<'_>,
    path: PathBuf,
    image: &Bound<'_, PyAny>,
    gamma: f64,
    exposure: f64,
) -> PyResult<()> {
    if film::OutputFormat::from_path(&path).is_none() {
        return Err(value_error(format!(
            "{}: unknown image format: expected a file ending in .png, .exr or .pfm",
            path.display()
        )));
    }
    if !(gamma > 0.0 && gamma.is_finite()) {
        return Err(value_error(format!(
            "gamma {gamma}: expected a positive number"
        )));
    }
    let np = py.import("numpy")?;
    let arr = np.call_method1("ascontiguousarray", (image, "float32"))?;
    let arr = arr
        .cast::<PyArrayDyn<f32>>()
        .map_err(|_| value_error("image: expected a float32 array"))?;
    let shape = arr.shape().to_vec();
    if shape.len() != 3 || shape[2] != 3 || shape[0] == 0 || shape[1] == 0 {
        return Err(value_error(format!(
            "image: expected an array of shape (H, W, 3), got {shape:?}"
        )));
    }
    let ro = arr.readonly();
    let flat = ro.as_slice().map_err(value_error)?;
    let mut f = Film::new(shape[1] as u32, shape[0] as u32);
    for (p, c) in f.pixels.iter_mut().zip(flat.chunks_exact(3)) {
        *p = [c[0], c[1], c[2]];
    }
    let tone = ToneMap {
        gamma,
        exposure,
        srgb: false,
    };
    film::write_image(&f, Path::new(&path), &tone).map_err(|e| PyOSError::new_err(e.to_string()))
}

/// The native module.
#[pymodule]
fn _bundletrace(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScene>()?;
    m.add_function(wrap_pyfunction!(load_scene, m)?)?;
    m.add_function(wrap_pyfunction!(load_camera_path, m)?)?;
    m.add_function(wrap_pyfunction!(frame_file, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(write, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

//! Mitsuba 3 scene files (XML), the subset that maps onto bundletrace's scene model.
//!
//! | element | supported | notes |
//! |---|---|---|
//! | `scene`, `default`, `$param` | yes | `$name` is replaced in every attribute value |
//! | `integrator` | `path`, `volpath`, `direct` | `max_depth = N + 1` becomes `max_bounces = N`; `direct` is `max_bounces = 1` |
//! | `sensor` | `perspective` | `fov`, `fov_axis` (`x`, `y`, `diagonal`, `smaller`, `larger`), `to_world` |
//! | `film` | `hdrfilm` | `width`, `height`, `rfilter` (rendered as a box filter whatever its type) |
//! | `sampler` | any type | `sample_count` |
//! | `shape` | `obj`, `ply`, `serialized`, `rectangle`, `cube`, `disk`, `cylinder`, `sphere` | `filename`, `face_normals`, `flip_normals`, `to_world`, `shape_index` (`serialized`, [`crate::serialized`]); a `sphere` with an `area` emitter is a sphere light, without one it is tessellated; a `disk` is tessellated into a 256-gon, a `cylinder` (`p0`, `p1`, `radius`) into 128 quads with smooth normals |
//! | `bsdf` | `diffuse`, `roughconductor`, `conductor`, `plastic`, `roughplastic`, `twosided` | see [`parse_bsdf`](self) for the mapping; `plastic` and `roughplastic` as Mitsuba defines them ([`crate::plastic`]), with `int_ior`/`ext_ior` as numbers or Mitsuba's names |
//! | `texture` | `bitmap` (`filename`: PNG, JPEG, EXR; `filter_type`, `wrap_mode`, `raw`, `to_uv`), `checkerboard` (`color0`, `color1` as colours, `to_uv`); nested in a BSDF or at the top level with an `id` and `<ref name=… id=…>` | for `diffuse` `reflectance`, `roughconductor` `specular_reflectance` and `alpha`, `conductor` `specular_reflectance`, `roughplastic` `diffuse_reflectance` and `specular_reflectance` ([`crate::texture`]); UVs from `obj` (`vt`, flipped as Mitsuba flips them), `ply` (`u v`, `s t`), `rectangle` |
//! | `rgb`, `float`, `spectrum` | colours | a `spectrum` is one constant, a `wavelength:value` list or a `filename` (Mitsuba's `.spd`: lines of wavelength and value), converted to linear sRGB as Mitsuba's RGB variants do ([`crate::spectrum`]) |
//! | `emitter` | `area`, inside a shape or at the top level with an `id` referenced by shapes; `point`, `spot`, `directional` at the top level | `area`: `radiance`; on a mesh shape it emits from the front faces (one-sided, as Mitsuba). `point`: `position` or `to_world`, `intensity`. `spot`: `to_world`, `intensity`, `cutoff_angle`, `beam_width`. `directional`: `direction` or `to_world`, `irradiance`. Other emitters are errors |
//! | `transform` | `translate`, `rotate`, `scale`, `matrix`, `lookat` | composed in document order |
//! | `ref`, `id` | yes | for BSDFs and area emitters |
//! | `path` | at the top level | a folder (relative to the scene's) searched for included and mesh files before the scene's folder, the last first |
//! | `include` | at the top level | `filename` relative to the scene's folder (else the including file's); its `<scene>`'s elements are spliced in; errors name the included file and line |
//!
//! An unsupported plugin type is an error naming it; a property bundletrace does not use is
//! named in a warning. Errors name the file and line.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3, DVec4};
use roxmltree::{Document, Node};

use crate::source::Source;
use crate::transform::TransformBuilder;
use crate::values::parse_numbers;
use crate::{
    shapes, Bsdf, Camera, Location, Material, Mesh, PunctualLight, RenderHints, Rgb, SceneDesc,
    SceneError, SphereLight,
};

/// Loads a Mitsuba 3 XML scene from disk.
pub fn load(path: &Path) -> Result<SceneDesc, SceneError> {
    let text = Source::Disk.read_text(path)?;
    parse(&text, path, &Source::Disk)
}

/// The most nested `<include>`s followed (a cycle is an error before that).
const MAX_INCLUDE_DEPTH: usize = 16;

fn parse_doc<'t>(text: &'t str, path: &Path) -> Result<Document<'t>, SceneError> {
    Document::parse(text).map_err(|e| {
        let p = e.pos();
        SceneError::new(
            path,
            Location::LineCol(p.row as usize, p.col as usize),
            format!("not well-formed XML: {e}"),
        )
    })
}

/// The file a scene names (`<include filename>`, a mesh's `filename`), as Mitsuba's file
/// resolver finds it: in the folders of the `<path>` elements (the last first), then the
/// scene's folder, then the naming file's; where it exists in none, the scene folder's.
fn find_file(search: &[PathBuf], dir: &Path, from: &Path, file: &str) -> PathBuf {
    let local = from.parent().unwrap_or(Path::new(".")).join(file);
    search
        .iter()
        .rev()
        .map(|d| d.join(file))
        .chain([dir.join(file), local])
        .find(|p| p.is_file())
        .unwrap_or_else(|| dir.join(file))
}

/// The folders of `doc`'s top-level `<path value=…>` elements, relative to `dir`.
fn search_paths(doc: &Document, dir: &Path) -> Vec<PathBuf> {
    doc.root_element()
        .children()
        .filter(|c| c.is_element() && c.tag_name().name() == "path")
        .filter_map(|c| c.attribute("value"))
        .map(|v| dir.join(v))
        .collect()
}

/// Parses Mitsuba 3 XML text; referenced files are read through `source`, relative to the
/// folder of `path`. `<include filename=…>` at the top level of a scene splices in the
/// `<scene>` of that file (errors in it name it and its lines).
pub fn parse(text: &str, path: &Path, source: &Source) -> Result<SceneDesc, SceneError> {
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    // Every file reached through <include>, read once, before any is interpreted.
    let mut files: Vec<(PathBuf, String)> = vec![(path.to_path_buf(), text.to_string())];
    let mut search: Vec<PathBuf> = Vec::new();
    let mut k = 0;
    while k < files.len() {
        let (from, text) = files[k].clone();
        let doc = parse_doc(&text, &from)?;
        search.extend(search_paths(&doc, &dir));
        for inc in doc
            .root_element()
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == "include")
        {
            let line = doc.text_pos_at(inc.range().start).row as usize;
            let Some(file) = inc.attribute("filename") else {
                return Err(SceneError::at_line(
                    &from,
                    line,
                    "<include> needs a 'filename'",
                ));
            };
            let p = find_file(&search, &dir, &from, file);
            if files.iter().any(|(q, _)| *q == p) {
                // Already read: a cycle if it includes what includes it; checked below.
                continue;
            }
            if files.len() > 64 * MAX_INCLUDE_DEPTH {
                return Err(SceneError::at_line(
                    &from,
                    line,
                    "too many <include>d files",
                ));
            }
            let t = source.read_text(&p).map_err(|e| {
                SceneError::at_line(&from, line, format!("<include> '{file}': {e}"))
            })?;
            files.push((p, t));
        }
        k += 1;
    }
    let docs: Vec<Document> = files
        .iter()
        .map(|(p, t)| parse_doc(t, p))
        .collect::<Result<_, _>>()?;
    let paths: Vec<PathBuf> = files.iter().map(|(p, _)| p.clone()).collect();
    let mut ctx = Ctx {
        docs: &docs,
        paths: &paths,
        search,
        path,
        dir,
        source,
        params: HashMap::new(),
        warnings: Vec::new(),
        named: HashMap::new(),
        materials: Vec::new(),
        emitters: HashMap::new(),
        textures: HashMap::new(),
    };
    let root = docs[0].root_element();
    if root.tag_name().name() != "scene" {
        return Err(ctx.err(
            root,
            format!(
                "root element <{}>: expected <scene>",
                root.tag_name().name()
            ),
        ));
    }
    ctx.scene(root)
}

/// Property nodes of a plugin by name, with a record of which ones were read.
struct Props<'a, 'i> {
    nodes: Vec<(String, Node<'a, 'i>)>,
    used: HashSet<String>,
}

impl<'a, 'i> Props<'a, 'i> {
    /// The node of property `name`, without marking it read.
    fn peek(&self, name: &str) -> Option<Node<'a, 'i>> {
        self.nodes.iter().find(|(k, _)| k == name).map(|(_, n)| *n)
    }

    fn get(&mut self, name: &str) -> Option<Node<'a, 'i>> {
        let n = self.nodes.iter().find(|(k, _)| k == name).map(|(_, n)| *n);
        if n.is_some() {
            self.used.insert(name.to_string());
        }
        n
    }
}

const PROPERTY_TAGS: &[&str] = &[
    "float",
    "integer",
    "boolean",
    "string",
    "rgb",
    "spectrum",
    "point",
    "vector",
    "transform",
    "texture",
];

struct Ctx<'a, 'i> {
    /// The scene file's document, then those of the files it includes.
    docs: &'a [Document<'i>],
    /// Their paths.
    paths: &'a [PathBuf],
    /// Folders named by `<path>` elements, searched for files before the scene's folder.
    search: Vec<PathBuf>,
    /// The scene file.
    path: &'a Path,
    dir: PathBuf,
    source: &'a Source,
    params: HashMap<String, String>,
    warnings: Vec<String>,
    /// BSDFs with an `id`, as material indices.
    named: HashMap<String, usize>,
    materials: Vec<Material>,
    /// Top-level emitters with an id (referenced by shapes).
    emitters: HashMap<String, Node<'a, 'i>>,
    /// Top-level textures with an id (referenced by BSDFs).
    textures: HashMap<String, Node<'a, 'i>>,
}

struct SensorOut {
    camera: Camera,
    spp: Option<u32>,
}

impl<'a, 'i> Ctx<'a, 'i> {
    fn line(&self, node: Node) -> usize {
        node.document().text_pos_at(node.range().start).row as usize
    }

    /// The file `node` is in (the scene file, or one it includes).
    fn file_of(&self, node: Node) -> &'a Path {
        self.docs
            .iter()
            .position(|d| std::ptr::eq(d, node.document()))
            .map_or(self.path, |k| self.paths[k].as_path())
    }

    fn err(&self, node: Node, msg: impl Into<String>) -> SceneError {
        SceneError::at_line(self.file_of(node), self.line(node), msg)
    }

    /// The top-level elements of `root` with every `<include>` replaced by the elements of
    /// the included `<scene>`, in order.
    fn top_level(&self, root: Node<'a, 'i>, depth: usize) -> Result<Vec<Node<'a, 'i>>, SceneError> {
        let mut out = Vec::new();
        for c in root.children().filter(|c| c.is_element()) {
            if c.tag_name().name() != "include" {
                out.push(c);
                continue;
            }
            if depth >= MAX_INCLUDE_DEPTH {
                return Err(self.err(c, "<include>s nested too deep (a file includes itself?)"));
            }
            let file = c.attribute("filename").unwrap_or_default();
            let p = find_file(&self.search, &self.dir, self.file_of(c), file);
            let Some(k) = self.paths.iter().position(|q| *q == p) else {
                return Err(self.err(c, format!("<include> '{file}': not found")));
            };
            let inner = self.docs[k].root_element();
            if inner.tag_name().name() != "scene" {
                return Err(self.err(
                    inner,
                    format!(
                        "root element <{}>: expected <scene>",
                        inner.tag_name().name()
                    ),
                ));
            }
            out.extend(self.top_level(inner, depth + 1)?);
        }
        Ok(out)
    }

    fn warn(&mut self, node: Node, msg: impl AsRef<str>) {
        let w = format!(
            "{}:{}: {}",
            self.file_of(node).display(),
            self.line(node),
            msg.as_ref()
        );
        self.warnings.push(w);
    }

    /// An attribute with `$param` substitution.
    fn attr(&self, node: Node, name: &str) -> Result<Option<String>, SceneError> {
        let Some(raw) = node.attribute(name) else {
            return Ok(None);
        };
        let mut out = String::new();
        let mut rest = raw;
        while let Some(i) = rest.find('$') {
            out.push_str(&rest[..i]);
            let tail = &rest[i + 1..];
            let end = tail
                .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(tail.len());
            let key = &tail[..end];
            let value = self.params.get(key).ok_or_else(|| {
                self.err(
                    node,
                    format!(
                        "parameter '${key}' has no value: expected a <default name=\"{key}\" .../>"
                    ),
                )
            })?;
            out.push_str(value);
            rest = &tail[end..];
        }
        out.push_str(rest);
        Ok(Some(out))
    }

    fn required_attr(&self, node: Node, name: &str) -> Result<String, SceneError> {
        self.attr(node, name)?.ok_or_else(|| {
            self.err(
                node,
                format!("<{}> needs a '{name}' attribute", node.tag_name().name()),
            )
        })
    }

    fn props(&self, node: Node<'a, 'i>) -> Result<Props<'a, 'i>, SceneError> {
        let mut nodes = Vec::new();
        for c in node.children().filter(|c| c.is_element()) {
            if PROPERTY_TAGS.contains(&c.tag_name().name()) {
                nodes.push((self.required_attr(c, "name")?, c));
            } else if c.tag_name().name() == "ref" {
                // A named reference to a top-level texture is that texture as the property.
                if let (Some(name), Some(id)) = (self.attr(c, "name")?, self.attr(c, "id")?) {
                    if let Some(&t) = self.textures.get(&id) {
                        nodes.push((name, t));
                    }
                }
            }
        }
        Ok(Props {
            nodes,
            used: HashSet::new(),
        })
    }

    fn warn_unused(&mut self, props: &Props, what: &str) {
        for (name, n) in &props.nodes {
            if !props.used.contains(name) {
                let msg =
                    format!("{what}: property '{name}' is not used by bundletrace and was ignored");
                self.warn(*n, msg);
            }
        }
    }

    fn number(&self, node: Node, text: &str) -> Result<f64, SceneError> {
        text.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.err(node, format!("'{text}' is not a finite number")))
    }

    fn float(
        &self,
        props: &mut Props,
        name: &str,
        default: Option<f64>,
    ) -> Result<f64, SceneError> {
        match props.get(name) {
            Some(n) => {
                if !matches!(n.tag_name().name(), "float" | "integer") {
                    return Err(self.err(
                        n,
                        format!("'{name}' is a <{}>: expected <float>", n.tag_name().name()),
                    ));
                }
                let v = self.required_attr(n, "value")?;
                self.number(n, &v)
            }
            None => default.ok_or_else(|| {
                SceneError::new(
                    self.path,
                    Location::None,
                    format!("missing property '{name}'"),
                )
            }),
        }
    }

    /// An index of refraction: a `<float>`, or a `<string>` naming a material of Mitsuba's
    /// table ([`IORS`]).
    fn ior(&self, props: &mut Props, name: &str, default: f64) -> Result<f64, SceneError> {
        match props.peek(name) {
            Some(n) if n.tag_name().name() == "string" => {
                props.get(name);
                let v = self.required_attr(n, "value")?;
                IORS.iter()
                    .find(|(k, _)| *k == v.trim())
                    .map(|&(_, x)| x)
                    .ok_or_else(|| {
                        let names: Vec<&str> = IORS.iter().map(|(k, _)| *k).collect();
                        self.err(
                            n,
                            format!(
                                "unknown index of refraction '{v}': expected a number or one of {}",
                                names.join(", ")
                            ),
                        )
                    })
            }
            _ => {
                let v = self.float(props, name, Some(default))?;
                if v > 0.0 {
                    Ok(v)
                } else {
                    Err(self.err(
                        props
                            .peek(name)
                            .unwrap_or_else(|| self.docs[0].root_element()),
                        format!("{name} = {v}: expected a positive index of refraction"),
                    ))
                }
            }
        }
    }

    fn integer(&self, props: &mut Props, name: &str) -> Result<Option<i64>, SceneError> {
        let Some(n) = props.get(name) else {
            return Ok(None);
        };
        let v = self.required_attr(n, "value")?;
        v.trim().parse::<i64>().map(Some).map_err(|_| {
            self.err(
                n,
                format!("'{v}' is not an integer: expected <integer name=\"{name}\" value=\"N\"/>"),
            )
        })
    }

    fn boolean(&self, props: &mut Props, name: &str) -> Result<bool, SceneError> {
        let Some(n) = props.get(name) else {
            return Ok(false);
        };
        let v = self.required_attr(n, "value")?;
        match v.trim() {
            "true" | "True" | "1" => Ok(true),
            "false" | "False" | "0" => Ok(false),
            other => Err(self.err(
                n,
                format!("'{other}' is not a boolean: expected true or false"),
            )),
        }
    }

    fn string(
        &self,
        props: &mut Props<'a, 'i>,
        name: &str,
    ) -> Result<Option<(String, Node<'a, 'i>)>, SceneError> {
        let Some(n) = props.get(name) else {
            return Ok(None);
        };
        Ok(Some((self.required_attr(n, "value")?, n)))
    }

    /// A colour property: `<rgb>`, `<float>`, or `<spectrum>` (one constant, or a
    /// wavelength:value list converted to linear sRGB as Mitsuba's RGB variants convert it,
    /// [`crate::spectrum`]: a reflectance, or a radiance when `kind` says so).
    fn colour_of(
        &mut self,
        props: &mut Props,
        name: &str,
        default: f64,
        kind: crate::spectrum::Kind,
    ) -> Result<Rgb, SceneError> {
        if let Some(n) = props.peek(name) {
            if n.tag_name().name() == "spectrum" {
                // A spectrum file (Mitsuba's `.spd`): lines of "wavelength value", `#` comments.
                let v = match self.attr(n, "filename")? {
                    Some(f) => {
                        let path = find_file(&self.search, &self.dir, self.file_of(n), &f);
                        let text = self
                            .source
                            .read_text(&path)
                            .map_err(|e| self.err(n, format!("{e}")))?;
                        let mut pairs = Vec::new();
                        for (k, line) in text.lines().enumerate() {
                            let line = line.split('#').next().unwrap_or("").trim();
                            if line.is_empty() {
                                continue;
                            }
                            let fields: Vec<&str> = line.split_whitespace().collect();
                            let [w, x] = fields.as_slice() else {
                                return Err(SceneError::at_line(
                                    &path,
                                    k + 1,
                                    format!("'{line}': expected a wavelength and a value"),
                                ));
                            };
                            pairs.push(format!("{w}:{x}"));
                        }
                        if pairs.is_empty() {
                            return Err(self.err(
                                n,
                                format!("spectrum file '{f}' holds no wavelength:value pairs"),
                            ));
                        }
                        pairs.join(", ")
                    }
                    None => self.required_attr(n, "value")?,
                };
                if v.contains(':') {
                    props.get(name);
                    let (w, vals) = crate::spectrum::parse(&v)
                        .map_err(|m| self.err(n, format!("spectrum '{name}': {m}")))?;
                    let (rgb, clamped) = crate::spectrum::to_srgb(&w, &vals, kind);
                    if clamped {
                        self.warn(
                            n,
                            format!("spectrum '{name}': clamped into the sRGB gamut as Mitsuba does ({rgb})"),
                        );
                    }
                    return Ok(rgb);
                }
            }
        }
        self.colour(props, name, default)
    }

    fn colour(&self, props: &mut Props, name: &str, default: f64) -> Result<Rgb, SceneError> {
        let was_read = props.used.contains(name);
        let Some(n) = props.get(name) else {
            return Ok(Rgb::splat(default));
        };
        let tag = n.tag_name().name();
        if tag == "texture" && was_read {
            // Read as a texture already ([`Ctx::texture_of`]); the constant is not used.
            return Ok(Rgb::splat(default));
        }
        if tag == "texture" {
            return Err(self.err(
                n,
                format!(
                    "'{name}' is a texture: textures are not supported, expected <rgb> or <float>"
                ),
            ));
        }
        let v = self.required_attr(n, "value")?;
        let nums = parse_numbers(&v).filter(|x| x.iter().all(|v| v.is_finite()));
        match (tag, nums.as_deref()) {
            ("rgb" | "float" | "spectrum", Some([g])) => Ok(Rgb::splat(*g)),
            ("rgb", Some([r, g, b])) => Ok(Rgb::new(*r, *g, *b)),
            ("spectrum", _) => Err(self.err(
                n,
                format!(
                    "spectrum '{v}': only a single constant value is supported, expected <rgb>"
                ),
            )),
            _ => Err(self.err(
                n,
                format!(
                    "'{name}' = '{v}': expected <rgb value=\"r, g, b\"/> or <float value=\"v\"/>"
                ),
            )),
        }
    }

    fn point(&self, n: Node) -> Result<DVec3, SceneError> {
        if let Some(v) = self.attr(n, "value")? {
            return match parse_numbers(&v).as_deref() {
                Some([x, y, z]) if x.is_finite() && y.is_finite() && z.is_finite() => {
                    Ok(DVec3::new(*x, *y, *z))
                }
                Some([s]) if s.is_finite() => Ok(DVec3::splat(*s)),
                _ => Err(self.err(n, format!("'{v}': expected three numbers \"x, y, z\""))),
            };
        }
        let mut p = DVec3::ZERO;
        for (k, a) in ["x", "y", "z"].iter().enumerate() {
            if let Some(v) = self.attr(n, a)? {
                p[k] = self.number(n, &v)?;
            }
        }
        Ok(p)
    }

    fn vec_attr(&self, n: Node, name: &str, default: DVec3) -> Result<DVec3, SceneError> {
        match self.attr(n, name)? {
            None => Ok(default),
            Some(v) => match parse_numbers(&v).as_deref() {
                Some([x, y, z]) if x.is_finite() && y.is_finite() && z.is_finite() => {
                    Ok(DVec3::new(*x, *y, *z))
                }
                _ => Err(self.err(
                    n,
                    format!("{name}=\"{v}\": expected three numbers \"x, y, z\""),
                )),
            },
        }
    }

    fn xyz_attrs(&self, n: Node, default: f64) -> Result<Option<DVec3>, SceneError> {
        let mut any = false;
        let mut p = DVec3::splat(default);
        for (k, a) in ["x", "y", "z"].iter().enumerate() {
            if let Some(v) = self.attr(n, a)? {
                p[k] = self.number(n, &v)?;
                any = true;
            }
        }
        Ok(any.then_some(p))
    }

    fn transform(&self, n: Node) -> Result<DMat4, SceneError> {
        let mut b = TransformBuilder::default();
        for op in n.children().filter(|c| c.is_element()) {
            match op.tag_name().name() {
                "translate" => {
                    let t = match self.xyz_attrs(op, 0.0)? {
                        Some(t) => t,
                        None => self.vec_attr(op, "value", DVec3::ZERO)?,
                    };
                    b.translate(t);
                }
                "scale" => {
                    let s = match (self.xyz_attrs(op, 1.0)?, self.attr(op, "value")?) {
                        (Some(s), _) => s,
                        (None, Some(v)) => match parse_numbers(&v).as_deref() {
                            Some([s]) => DVec3::splat(*s),
                            Some([x, y, z]) => DVec3::new(*x, *y, *z),
                            _ => return Err(self.err(op, format!("scale value=\"{v}\": expected one or three numbers"))),
                        },
                        (None, None) => return Err(self.err(op, "<scale> needs x, y, z or value")),
                    };
                    if !s.is_finite() {
                        return Err(self.err(op, "scale is not finite"));
                    }
                    b.scale(s);
                }
                "rotate" => {
                    let axis = match self.xyz_attrs(op, 0.0)? {
                        Some(a) => a,
                        None => self.vec_attr(op, "value", DVec3::ZERO)?,
                    };
                    let angle = self.number(op, &self.required_attr(op, "angle")?)?;
                    if !b.rotate(axis, angle) {
                        return Err(self.err(op, "<rotate> axis is zero: expected x, y, z attributes"));
                    }
                }
                "matrix" => {
                    let v = self.required_attr(op, "value")?;
                    let m = match parse_numbers(&v).as_deref() {
                        Some(m) if m.len() == 16 && m.iter().all(|x| x.is_finite()) => DMat4::from_cols_array(&[
                            m[0], m[4], m[8], m[12], m[1], m[5], m[9], m[13], m[2], m[6], m[10], m[14], m[3], m[7], m[11], m[15],
                        ]),
                        Some(m) if m.len() == 9 && m.iter().all(|x| x.is_finite()) => DMat4::from_cols(
                            DVec4::new(m[0], m[3], m[6], 0.0),
                            DVec4::new(m[1], m[4], m[7], 0.0),
                            DVec4::new(m[2], m[5], m[8], 0.0),
                            DVec4::W,
                        ),
                        _ => return Err(self.err(op, format!("matrix value: expected 16 (or 9) numbers in row-major order, found '{v}'"))),
                    };
                    if m.row(3) != DVec4::W {
                        return Err(self.err(op, "projective matrices are not supported: expected an affine matrix (last row 0 0 0 1)"));
                    }
                    b.then(m);
                }
                "lookat" => {
                    let origin = self.vec_attr(op, "origin", DVec3::ZERO)?;
                    let target = self.vec_attr(op, "target", DVec3::Z)?;
                    let up = self.vec_attr(op, "up", DVec3::Y)?;
                    if !b.look_at(origin, target, up) {
                        return Err(self.err(op, "<lookat>: origin equals target, or up is parallel to the view direction"));
                    }
                }
                other => return Err(self.err(op, format!("<{other}> in a transform: expected translate, rotate, scale, matrix or lookat"))),
            }
        }
        Ok(b.matrix)
    }

    fn to_world(&self, props: &mut Props) -> Result<DMat4, SceneError> {
        match props.get("to_world") {
            Some(n) if n.tag_name().name() == "transform" => self.transform(n),
            Some(n) => Err(self.err(n, "'to_world' must be a <transform>")),
            None => Ok(DMat4::IDENTITY),
        }
    }

    fn plugin_type(&self, n: Node) -> Result<String, SceneError> {
        self.required_attr(n, "type")
    }

    fn scene(&mut self, root: Node<'a, 'i>) -> Result<SceneDesc, SceneError> {
        let top = self.top_level(root, 0)?;
        // Defaults first (they may be used anywhere), then named BSDFs, then everything else.
        for &c in top.iter().filter(|c| c.tag_name().name() == "default") {
            let name = self.required_attr(c, "name")?;
            let value = self.required_attr(c, "value")?;
            self.params.entry(name).or_insert(value);
        }
        for &c in top.iter().filter(|c| c.tag_name().name() == "emitter") {
            let t = self.plugin_type(c)?;
            match (t.as_str(), self.attr(c, "id")?) {
                ("area", Some(id)) => {
                    self.emitters.insert(id, c);
                }
                ("area", None) => return Err(self.err(c, "an area emitter at the top level needs an 'id' to be referenced by shapes (or goes inside a <shape>)")),
                ("point" | "spot" | "directional", _) => {}
                (other, _) => return Err(self.err(c, format!("emitter type '{other}' is not supported: expected 'area' emitters on shapes, or point, spot or directional"))),
            }
        }
        for &c in top.iter().filter(|c| c.tag_name().name() == "texture") {
            let Some(id) = self.attr(c, "id")? else {
                return Err(self.err(
                    c,
                    "a <texture> at the top level needs an 'id' to be referenced by BSDFs",
                ));
            };
            self.textures.insert(id, c);
        }
        for &c in top.iter().filter(|c| c.tag_name().name() == "bsdf") {
            let Some(id) = self.attr(c, "id")? else {
                return Err(self.err(
                    c,
                    "a <bsdf> at the top level needs an 'id' to be referenced by shapes",
                ));
            };
            let m = self.parse_bsdf(c, &id)?;
            self.materials.push(m);
            self.named.insert(id, self.materials.len() - 1);
        }
        let mut hints = RenderHints::default();
        let mut sensor = None;
        let mut meshes = Vec::new();
        let mut lights = Vec::new();
        let mut punctual = Vec::new();
        for &c in &top {
            match c.tag_name().name() {
                "emitter" => {
                    if let Some(l) = self.punctual(c)? {
                        punctual.push(l);
                    }
                }
                "default" | "bsdf" | "path" | "texture" => {}
                "integrator" => hints.max_bounces = self.integrator(c)?,
                "sensor" => {
                    if sensor.is_some() {
                        self.warn(c, "more than one <sensor>: the first is used");
                        continue;
                    }
                    sensor = Some(self.sensor(c)?);
                }
                "shape" => self.shape(c, &mut meshes, &mut lights)?,
                other => return Err(self.err(c, format!("<{other}> is not supported in a scene: expected integrator, sensor, shape, bsdf, texture, default, path or include"))),
            }
        }
        let sensor =
            sensor.ok_or_else(|| self.err(root, "no <sensor>: expected a perspective sensor"))?;
        hints.spp = sensor.spp;
        Ok(SceneDesc {
            file: self.path.to_path_buf(),
            meshes,
            materials: std::mem::take(&mut self.materials),
            lights,
            camera: sensor.camera,
            hints,
            warnings: std::mem::take(&mut self.warnings),
            punctual,
        })
    }

    /// A top-level `point`, `spot` or `directional` emitter (`None` for an `area` one, which
    /// shapes reference).
    fn punctual(&mut self, n: Node<'a, 'i>) -> Result<Option<PunctualLight>, SceneError> {
        let t = self.plugin_type(n)?;
        let mut props = self.props(n)?;
        let label = format!("emitter '{t}'");
        let light = match t.as_str() {
            "point" => {
                let m = self.to_world(&mut props)?;
                let position = match props.get("position") {
                    Some(p) => self.point(p)?,
                    None => m.transform_point3(DVec3::ZERO),
                };
                let intensity = self.colour_of(
                    &mut props,
                    "intensity",
                    1.0,
                    crate::spectrum::Kind::Radiance,
                )?;
                PunctualLight::Point {
                    position,
                    intensity,
                }
            }
            "spot" => {
                let m = self.to_world(&mut props)?;
                let intensity = self.colour_of(
                    &mut props,
                    "intensity",
                    1.0,
                    crate::spectrum::Kind::Radiance,
                )?;
                let cutoff = self.float(&mut props, "cutoff_angle", Some(20.0))?;
                let beam = self.float(&mut props, "beam_width", Some(0.75 * cutoff))?;
                PunctualLight::Spot {
                    position: m.transform_point3(DVec3::ZERO),
                    axis: m.transform_vector3(DVec3::Z),
                    intensity,
                    beam_width: beam.to_radians(),
                    cutoff: cutoff.to_radians(),
                }
            }
            "directional" => {
                let m = self.to_world(&mut props)?;
                let direction = match props.get("direction") {
                    Some(d) => self.point(d)?,
                    None => m.transform_vector3(DVec3::Z),
                };
                let irradiance = self.colour_of(
                    &mut props,
                    "irradiance",
                    1.0,
                    crate::spectrum::Kind::Radiance,
                )?;
                PunctualLight::Directional {
                    direction,
                    irradiance,
                }
            }
            _ => return Ok(None),
        };
        self.warn_unused(&props, &label);
        Ok(Some(light))
    }

    fn integrator(&mut self, n: Node<'a, 'i>) -> Result<Option<u32>, SceneError> {
        let t = self.plugin_type(n)?;
        let mut props = self.props(n)?;
        let bounces = match t.as_str() {
            "path" | "volpath" => match self.integer(&mut props, "max_depth")? {
                None => {
                    self.warn(n, "max_depth not given (Mitsuba's default is unlimited): using the renderer's default bounce limit");
                    None
                }
                Some(-1) => {
                    self.warn(n, "max_depth = -1 (unlimited): using the renderer's default bounce limit");
                    None
                }
                Some(d) if d >= 1 => Some((d - 1) as u32),
                Some(d) => return Err(self.err(n, format!("max_depth = {d}: expected -1 or a positive integer"))),
            },
            "direct" => Some(1),
            other => return Err(self.err(n, format!("integrator type '{other}' is not supported: expected 'path' (or 'volpath', 'direct')"))),
        };
        self.warn_unused(&props, "integrator");
        Ok(bounces)
    }

    fn sensor(&mut self, n: Node<'a, 'i>) -> Result<SensorOut, SceneError> {
        let t = self.plugin_type(n)?;
        if t != "perspective" {
            return Err(self.err(
                n,
                format!("sensor type '{t}' is not supported: expected 'perspective'"),
            ));
        }
        let mut props = self.props(n)?;
        let fov = self
            .float(&mut props, "fov", None)
            .map_err(|_| self.err(n, "the sensor needs a <float name=\"fov\">"))?;
        let axis = self.string(&mut props, "fov_axis")?;
        let m = self.to_world(&mut props)?;
        let (mut width, mut height, mut spp) = (768u32, 576u32, None);
        let mut saw_filter = false;
        for c in n.children().filter(|c| c.is_element()) {
            match c.tag_name().name() {
                "film" => {
                    let ft = self.plugin_type(c)?;
                    if ft != "hdrfilm" {
                        self.warn(c, format!("film type '{ft}' is read as 'hdrfilm'"));
                    }
                    let mut fp = self.props(c)?;
                    for (name, slot) in [("width", &mut width), ("height", &mut height)] {
                        if let Some(v) = self.integer(&mut fp, name)? {
                            *slot = u32::try_from(v).map_err(|_| {
                                self.err(c, format!("film {name} = {v}: expected a size in pixels"))
                            })?;
                        }
                    }
                    for r in c
                        .children()
                        .filter(|r| r.is_element() && r.tag_name().name() == "rfilter")
                    {
                        saw_filter = true;
                        let rt = self.plugin_type(r)?;
                        if rt != "box" {
                            self.warn(
                                r,
                                format!(
                                    "rfilter '{rt}': bundletrace renders with an exact box filter"
                                ),
                            );
                        }
                    }
                    self.warn_unused(&fp, "film");
                }
                "sampler" => {
                    let mut sp = self.props(c)?;
                    if let Some(v) = self.integer(&mut sp, "sample_count")? {
                        spp = Some(u32::try_from(v).ok().filter(|&s| s > 0).ok_or_else(|| {
                            self.err(
                                c,
                                format!("sample_count = {v}: expected a positive integer"),
                            )
                        })?);
                    }
                    self.warn_unused(&sp, "sampler");
                }
                _ => {}
            }
        }
        if !saw_filter {
            self.warn(n, "no <rfilter> (Mitsuba's default is gaussian): bundletrace renders with an exact box filter");
        }
        if width == 0 || height == 0 {
            return Err(self.err(
                n,
                format!("film size {width}×{height}: expected width and height of at least 1"),
            ));
        }
        let (w, h) = (f64::from(width), f64::from(height));
        let tan = |deg: f64| (deg.to_radians() * 0.5).tan();
        let axis_name = axis.as_ref().map_or("x".to_string(), |(s, _)| s.clone());
        let tan_x = match axis_name.as_str() {
            "x" => tan(fov),
            "y" => tan(fov) * w / h,
            "diagonal" => tan(fov) * w / (w * w + h * h).sqrt(),
            "smaller" => {
                if w <= h {
                    tan(fov)
                } else {
                    tan(fov) * w / h
                }
            }
            "larger" => {
                if w >= h {
                    tan(fov)
                } else {
                    tan(fov) * w / h
                }
            }
            other => {
                return Err(self.err(
                    axis.map_or(n, |(_, a)| a),
                    format!("fov_axis '{other}': expected x, y, diagonal, smaller or larger"),
                ))
            }
        };
        let fov_x = 2.0 * tan_x.atan().to_degrees();
        let position = m.transform_point3(DVec3::ZERO);
        let forward = m.transform_vector3(DVec3::Z).try_normalize();
        let up = m.transform_vector3(DVec3::Y).try_normalize();
        let right = m.transform_vector3(-DVec3::X).try_normalize();
        let (Some(forward), Some(up), Some(right)) = (forward, up, right) else {
            return Err(self.err(n, "the sensor's to_world transform is degenerate"));
        };
        self.warn_unused(&props, "sensor");
        Ok(SensorOut {
            camera: Camera {
                position,
                forward,
                right,
                up,
                fov_x_deg: fov_x,
                width,
                height,
            },
            spp,
        })
    }

    /// A texture property (`<texture type="bitmap|checkerboard">`, nested or by `<ref>`), if
    /// property `name` is one; marked read. See [`crate::texture`] for the conventions.
    fn texture_of(
        &mut self,
        props: &mut Props<'a, 'i>,
        name: &str,
    ) -> Result<Option<crate::texture::Texture>, SceneError> {
        use crate::texture::{Filter, Image, Texture, UvTransform, Wrap};
        let Some(n) = props
            .peek(name)
            .filter(|n| n.tag_name().name() == "texture")
        else {
            return Ok(None);
        };
        props.get(name);
        let t = self.plugin_type(n)?;
        let mut tp = self.props(n)?;
        let mut tex = match t.as_str() {
            "bitmap" => {
                let (file, fnode) = self
                    .string(&mut tp, "filename")?
                    .ok_or_else(|| self.err(n, "a bitmap texture needs a 'filename'"))?;
                let raw = self.boolean(&mut tp, "raw")?;
                let path = find_file(&self.search, &self.dir, self.file_of(fnode), &file);
                let image = Image::load(&path, raw)
                    .map_err(|e| self.err(fnode, format!("bitmap '{}': {e}", path.display())))?;
                let filter = match self.string(&mut tp, "filter_type")? {
                    None => Filter::Bilinear,
                    Some((f, _)) if f == "bilinear" => Filter::Bilinear,
                    Some((f, _)) if f == "nearest" => Filter::Nearest,
                    Some((f, node)) => {
                        return Err(self.err(
                            node,
                            format!("filter_type '{f}': expected bilinear or nearest"),
                        ))
                    }
                };
                let wrap = match self.string(&mut tp, "wrap_mode")? {
                    None => Wrap::Repeat,
                    Some((w, _)) if w == "repeat" => Wrap::Repeat,
                    Some((w, _)) if w == "mirror" => Wrap::Mirror,
                    Some((w, _)) if w == "clamp" => Wrap::Clamp,
                    Some((w, node)) => {
                        return Err(self.err(
                            node,
                            format!("wrap_mode '{w}': expected repeat, mirror or clamp"),
                        ))
                    }
                };
                // Mitsuba's `format`: always RGB here.
                tp.get("format");
                let mut tex = Texture::image(&path.display().to_string(), image, filter);
                tex.wrap = [wrap; 2];
                tex
            }
            "checkerboard" => {
                for c in ["color0", "color1"] {
                    if tp.peek(c).is_some_and(|x| x.tag_name().name() == "texture") {
                        return Err(self.err(
                            n,
                            format!("checkerboard '{c}' is a texture: expected <rgb> or <float>"),
                        ));
                    }
                }
                let c0 =
                    self.colour_of(&mut tp, "color0", 0.4, crate::spectrum::Kind::Reflectance)?;
                let c1 =
                    self.colour_of(&mut tp, "color1", 0.2, crate::spectrum::Kind::Reflectance)?;
                Texture::checkerboard(c0, c1)
            }
            other => {
                return Err(self.err(
                    n,
                    format!(
                        "texture type '{other}' is not supported: expected bitmap or checkerboard"
                    ),
                ))
            }
        };
        if let Some(tn) = tp.get("to_uv") {
            let m = self.transform(tn)?;
            // The 2D affine part of the 4 × 4 matrix on (u, v, 0, 1).
            tex.transform = UvTransform([
                [m.x_axis.x, m.y_axis.x, m.w_axis.x],
                [m.x_axis.y, m.y_axis.y, m.w_axis.y],
            ]);
        }
        let what = format!("texture '{t}'");
        self.warn_unused(&tp, &what);
        Ok(Some(tex))
    }

    /// Parses a BSDF element (possibly `twosided`) into a material named `name`.
    ///
    /// `diffuse` → diffuse (`reflectance`, default 0.5); `roughconductor` → beckmann (`alpha`,
    /// default 0.1, `specular_reflectance`), Fresnel = 1 as with `material="none"`;
    /// `conductor` → mirror (`specular_reflectance`); `roughplastic` → roughplastic (`alpha`
    /// default 0.1, `diffuse_reflectance` 0.5, `specular_reflectance` 1, `int_ior` 1.49,
    /// `ext_ior` 1.000277, `nonlinear`); `plastic` → plastic (the same but `alpha`; a colour
    /// for `specular_reflectance`); `twosided` makes its child two-sided.
    fn parse_bsdf(&mut self, n: Node<'a, 'i>, name: &str) -> Result<Material, SceneError> {
        let t = self.plugin_type(n)?;
        if t == "twosided" {
            let inner: Vec<_> = n
                .children()
                .filter(|c| c.is_element() && matches!(c.tag_name().name(), "bsdf" | "ref"))
                .collect();
            let [child] = inner.as_slice() else {
                return Err(self.err(
                    n,
                    "<bsdf type=\"twosided\"> needs exactly one nested <bsdf>",
                ));
            };
            let mut m = if child.tag_name().name() == "ref" {
                let id = self.required_attr(*child, "id")?;
                let k = *self
                    .named
                    .get(&id)
                    .ok_or_else(|| self.err(*child, format!("no bsdf with id '{id}'")))?;
                self.materials[k].clone()
            } else {
                self.parse_bsdf(*child, name)?
            };
            m.name = name.to_string();
            m.two_sided = true;
            return Ok(m);
        }
        let mut props = self.props(n)?;
        let mut textures = crate::texture::MaterialTextures::default();
        let bsdf = match t.as_str() {
            "diffuse" => {
                textures.reflectance = self.texture_of(&mut props, "reflectance")?;
                Bsdf::Diffuse { reflectance: self.colour_of(&mut props, "reflectance", 0.5, crate::spectrum::Kind::Reflectance)? }
            }
            "roughconductor" | "conductor" => {
                // The conductor's complex index: a preset by name, or `eta` and `k`; Mitsuba 3's
                // default is `none` (eta 0, k 1: Fresnel = 1).
                let preset = match self.string(&mut props, "material")? {
                    Some((m, _)) if m == "none" => None,
                    Some((m, node)) => Some(
                        CONDUCTORS
                            .iter()
                            .find(|(name, _, _)| *name == m)
                            .map(|&(_, e, k)| (Rgb::from_array(e), Rgb::from_array(k)))
                            .ok_or_else(|| {
                                let names: Vec<&str> = CONDUCTORS.iter().map(|c| c.0).collect();
                                self.err(node, format!("conductor material '{m}' is unknown: expected none or one of {}", names.join(", ")))
                            })?,
                    ),
                    None => None,
                };
                let given = if props.peek("eta").is_some() || props.peek("k").is_some() {
                    let eta = self.colour_of(&mut props, "eta", 0.0, crate::spectrum::Kind::Reflectance)?;
                    let k = self.colour_of(&mut props, "k", 1.0, crate::spectrum::Kind::Reflectance)?;
                    Some((eta, k))
                } else {
                    None
                };
                let ext = self.ior(&mut props, "ext_eta", 1.0)?;
                let fresnel = given.or(preset).map(|(e, k)| (e / ext, k / ext));
                let specular_texture = self.texture_of(&mut props, "specular_reflectance")?;
                let specular = self.colour_of(&mut props, "specular_reflectance", 1.0, crate::spectrum::Kind::Reflectance)?;
                if t == "conductor" {
                    // A mirror's reflectance is its texture (a conductor's specular factor).
                    match fresnel {
                        Some((eta, k)) => {
                            textures.specular = specular_texture;
                            Bsdf::Conductor { specular, eta, k }
                        }
                        None => {
                            textures.reflectance = specular_texture;
                            Bsdf::Mirror { reflectance: specular }
                        }
                    }
                } else {
                    if let Some((d, node)) = self.string(&mut props, "distribution")? {
                        if d != "beckmann" {
                            self.warn(node, format!("microfacet distribution '{d}' rendered as 'beckmann'"));
                        }
                    }
                    let alpha = match (props.get("alpha_u"), props.get("alpha_v")) {
                        (Some(_), _) | (_, Some(_)) => {
                            let u = self.float(&mut props, "alpha_u", Some(0.1))?;
                            let v = self.float(&mut props, "alpha_v", Some(0.1))?;
                            if u != v {
                                self.warn(n, format!("anisotropic roughness ({u}, {v}) rendered as isotropic alpha = {}", 0.5 * (u + v)));
                            }
                            0.5 * (u + v)
                        }
                        _ => {
                            textures.alpha = self.texture_of(&mut props, "alpha")?.map(|texture| {
                                crate::texture::ScalarTexture { texture, channel: 0, factor: 1.0, squared: false }
                            });
                            if textures.alpha.is_some() { 0.1 } else { self.float(&mut props, "alpha", Some(0.1))? }
                        }
                    };
                    textures.specular = specular_texture;
                    match fresnel {
                        Some((eta, k)) => Bsdf::RoughConductor { specular, alpha, eta, k },
                        None => Bsdf::Beckmann { specular, alpha },
                    }
                }
            }
            "roughplastic" => {
                if let Some((d, node)) = self.string(&mut props, "distribution")? {
                    if d != "beckmann" {
                        self.warn(node, format!("microfacet distribution '{d}' rendered as 'beckmann'"));
                    }
                }
                let alpha = self.float(&mut props, "alpha", Some(0.1))?;
                if !(alpha > 0.0 && alpha.is_finite()) {
                    return Err(self.err(n, format!("alpha = {alpha}: expected a positive roughness")));
                }
                let int_ior = self.ior(&mut props, "int_ior", 1.49)?;
                let ext_ior = self.ior(&mut props, "ext_ior", 1.000277)?;
                if int_ior == ext_ior {
                    return Err(self.err(n, "int_ior equals ext_ior: expected two different indices of refraction"));
                }
                textures.reflectance = self.texture_of(&mut props, "diffuse_reflectance")?;
                textures.specular = self.texture_of(&mut props, "specular_reflectance")?;
                let diffuse = self.colour_of(&mut props, "diffuse_reflectance", 0.5, crate::spectrum::Kind::Reflectance)?;
                let specular = self.colour_of(&mut props, "specular_reflectance", 1.0, crate::spectrum::Kind::Reflectance)?;
                let nonlinear = self.boolean(&mut props, "nonlinear")?;
                // Read by Mitsuba's sampler only.
                props.get("sample_visible");
                Bsdf::rough_plastic(diffuse, specular, alpha, int_ior / ext_ior, nonlinear)
            }
            "plastic" => {
                let int_ior = self.ior(&mut props, "int_ior", 1.49)?;
                let ext_ior = self.ior(&mut props, "ext_ior", 1.000277)?;
                if int_ior == ext_ior {
                    return Err(self.err(n, "int_ior equals ext_ior: expected two different indices of refraction"));
                }
                textures.reflectance = self.texture_of(&mut props, "diffuse_reflectance")?;
                if self.texture_of(&mut props, "specular_reflectance")?.is_some() {
                    return Err(self.err(n, "a textured specular_reflectance on plastic is not supported: expected a colour (the diffuse_reflectance may be a texture)"));
                }
                let diffuse = self.colour_of(&mut props, "diffuse_reflectance", 0.5, crate::spectrum::Kind::Reflectance)?;
                let specular = self.colour_of(&mut props, "specular_reflectance", 1.0, crate::spectrum::Kind::Reflectance)?;
                let nonlinear = self.boolean(&mut props, "nonlinear")?;
                Bsdf::plastic(diffuse, specular, int_ior / ext_ior, nonlinear)
            }
            other => {
                return Err(self.err(n, format!("bsdf type '{other}' is not supported: expected diffuse, roughconductor, conductor, plastic, roughplastic or twosided")))
            }
        };
        let what = format!("bsdf '{t}'");
        self.warn_unused(&props, &what);
        Ok(Material {
            name: name.to_string(),
            bsdf,
            two_sided: false,
            textures,
        })
    }

    /// The material of a shape: a nested `<bsdf>`, a `<ref>`, or Mitsuba's default (diffuse 0.5).
    fn shape_material(&mut self, n: Node<'a, 'i>, label: &str) -> Result<usize, SceneError> {
        let mut found = None;
        for c in n.children().filter(|c| c.is_element()) {
            match c.tag_name().name() {
                "bsdf" => {
                    let name = self
                        .attr(c, "id")?
                        .unwrap_or_else(|| format!("{label} bsdf"));
                    let m = self.parse_bsdf(c, &name)?;
                    self.materials.push(m);
                    found = Some(self.materials.len() - 1);
                }
                "ref" => {
                    let id = self.required_attr(c, "id")?;
                    if self.emitters.contains_key(&id) && !self.named.contains_key(&id) {
                        // The shape's emitter ([`Ctx::shape`]).
                        continue;
                    }
                    let k = *self.named.get(&id).ok_or_else(|| {
                        self.err(
                            c,
                            format!(
                                "no bsdf with id '{id}': expected a top-level <bsdf id=\"{id}\">"
                            ),
                        )
                    })?;
                    found = Some(k);
                }
                _ => {}
            }
        }
        Ok(match found {
            Some(k) => k,
            None => {
                self.materials.push(Material {
                    name: format!("{label} default bsdf"),
                    bsdf: Bsdf::Diffuse {
                        reflectance: Rgb::splat(0.5),
                    },
                    two_sided: false,
                    textures: Default::default(),
                });
                self.materials.len() - 1
            }
        })
    }

    fn shape(
        &mut self,
        n: Node<'a, 'i>,
        meshes: &mut Vec<Mesh>,
        lights: &mut Vec<SphereLight>,
    ) -> Result<(), SceneError> {
        let t = self.plugin_type(n)?;
        let label = format!("shape '{t}' (line {})", self.line(n));
        let mut props = self.props(n)?;
        // The emitter: nested, or a <ref> to a top-level one.
        let emitter = n.children().find_map(|c| match c.tag_name().name() {
            "emitter" if c.is_element() => Some(c),
            "ref" if c.is_element() => c
                .attribute("id")
                .filter(|id| !self.named.contains_key(*id))
                .and_then(|id| self.emitters.get(id).copied()),
            _ => None,
        });
        if let Some(e) = emitter {
            let et = self.plugin_type(e)?;
            if et != "area" {
                return Err(self.err(
                    e,
                    format!("emitter type '{et}' inside a shape: expected 'area'"),
                ));
            }
        }
        // Its radiance (Mitsuba's default 1), read once per shape that uses it.
        let radiance = match emitter {
            Some(e) => {
                let mut ep = self.props(e)?;
                let r =
                    self.colour_of(&mut ep, "radiance", 1.0, crate::spectrum::Kind::Radiance)?;
                self.warn_unused(&ep, "area emitter");
                Some(r)
            }
            None => None,
        };
        let mut mesh = match t.as_str() {
            "sphere" => {
                let m = self.to_world(&mut props)?;
                let center = match props.get("center") {
                    Some(c) => self.point(c)?,
                    None => DVec3::ZERO,
                };
                let radius = self.float(&mut props, "radius", Some(1.0))?;
                let world_center = m.transform_point3(center);
                let axes = [DVec3::X, DVec3::Y, DVec3::Z].map(|a| m.transform_vector3(a).length());
                if (axes[0] - axes[1]).abs() > 1e-9 * axes[0] || (axes[0] - axes[2]).abs() > 1e-9 * axes[0] {
                    return Err(self.err(n, "a sphere's to_world must scale uniformly: ellipsoids are not supported"));
                }
                let world_radius = radius * axes[0];
                if let Some(radiance) = radiance {
                    self.warn_unused(&props, &label);
                    lights.push(SphereLight { center: world_center, radius: world_radius, radiance });
                    return Ok(());
                }
                self.warn(n, "a sphere without an emitter is tessellated into 1280 triangles");
                let mut s = shapes::icosphere(&label, 3);
                s.transform(&(DMat4::from_translation(world_center) * DMat4::from_scale(DVec3::splat(world_radius))));
                s
            }
            "obj" | "ply" | "serialized" => {
                let (file, fnode) = self.string(&mut props, "filename")?.ok_or_else(|| self.err(n, format!("shape '{t}' needs a <string name=\"filename\">")))?;
                let p = find_file(&self.search, &self.dir, self.file_of(fnode), &file);
                let mut flat = false;
                let mut mesh = if t == "obj" {
                    let text = self.source.read_text(&p).map_err(|e| self.err(fnode, format!("{e}")))?;
                    crate::obj::parse_obj(&text, &p)?.merged(&file)
                } else {
                    let bytes = self.source.read_bytes(&p).map_err(|e| self.err(fnode, format!("{e}")))?;
                    if t == "ply" {
                        crate::ply::parse_ply(&bytes, &p, &file)?
                    } else {
                        let index = self.integer(&mut props, "shape_index")?.unwrap_or(0);
                        let index = usize::try_from(index).map_err(|_| self.err(n, format!("shape_index {index}: expected 0 or more")))?;
                        let (m, f) = crate::serialized::parse_serialized(&bytes, &p, &file, index)?;
                        flat = f;
                        m
                    }
                };
                let face_normals = self.boolean(&mut props, "face_normals")? || flat;
                if face_normals {
                    mesh.normals = None;
                }
                let m = self.to_world(&mut props)?;
                mesh.transform(&m);
                // Mitsuba smooths a mesh loaded without normals unless `face_normals` is set.
                if mesh.normals.is_none() && !face_normals {
                    mesh.compute_vertex_normals();
                }
                mesh
            }
            "cylinder" => {
                let p0 = match props.get("p0") { Some(c) => self.point(c)?, None => DVec3::ZERO };
                let p1 = match props.get("p1") { Some(c) => self.point(c)?, None => DVec3::Z };
                let radius = self.float(&mut props, "radius", Some(1.0))?;
                let axis = p1 - p0;
                if !(radius > 0.0 && radius.is_finite() && axis.length_squared() > 0.0) {
                    return Err(self.err(n, "a cylinder needs a positive radius and p0 ≠ p1"));
                }
                let turn = glam::DQuat::from_rotation_arc(DVec3::Z, axis.normalize());
                let place = DMat4::from_translation(p0) * DMat4::from_quat(turn) * DMat4::from_scale(DVec3::new(radius, radius, axis.length()));
                let m = self.to_world(&mut props)?;
                self.warn(n, format!("a cylinder is tessellated into {} quads (smooth normals)", shapes::CYLINDER_SEGMENTS));
                let mut mesh = shapes::cylinder(&label, shapes::CYLINDER_SEGMENTS);
                mesh.transform(&(m * place));
                mesh
            }
            "rectangle" | "cube" | "disk" => {
                let mut mesh = match t.as_str() {
                    "cube" => shapes::cube(&label),
                    "disk" => shapes::disk(&label, shapes::DISK_SEGMENTS),
                    _ => shapes::rectangle(&label),
                };
                let m = self.to_world(&mut props)?;
                mesh.transform(&m);
                mesh
            }
            other => {
                return Err(self.err(n, format!("shape type '{other}' is not supported: expected obj, ply, serialized, rectangle, cube, disk, cylinder or sphere")))
            }
        };
        if self.boolean(&mut props, "flip_normals")? {
            mesh.flip();
        }
        mesh.material = self.shape_material(n, &label)?;
        mesh.emission = radiance;
        if mesh.name.is_empty() {
            mesh.name = label.clone();
        }
        self.warn_unused(&props, &label);
        meshes.push(mesh);
        Ok(())
    }
}

/// Mitsuba's named indices of refraction (its `ior.h`), for `int_ior` and `ext_ior`.
const IORS: &[(&str, f64)] = &[
    ("vacuum", 1.0),
    ("helium", 1.000036),
    ("hydrogen", 1.000132),
    ("air", 1.000277),
    ("carbon dioxide", 1.00045),
    ("water", 1.333),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.52045),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.47),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.575),
    ("diamond", 2.419),
];

/// Mitsuba 3's conductor presets (`material`), as its RGB variants hold them: `eta` and `k`
/// per channel, printed by Mitsuba 3.6 (`mi.traverse` of a `conductor` with each preset).
#[allow(clippy::excessive_precision)]
const CONDUCTORS: &[(&str, [f64; 3], [f64; 3])] = &[
    (
        "a-C",
        [2.9440457820892334, 2.2271363735198975, 1.968161702156067],
        [0.8874648809432983, 0.7992985248565674, 0.8152899742126465],
    ),
    (
        "Ag",
        [
            0.15527619421482086,
            0.11672795563936234,
            0.13838763535022736,
        ],
        [4.828354358673096, 3.122222423553467, 2.1469011306762695],
    ),
    (
        "Al",
        [1.6575008630752563, 0.8804047107696533, 0.521244466304779],
        [9.223811149597168, 6.26950216293335, 4.8370041847229],
    ),
    (
        "AlAs",
        [3.6052958965301514, 3.232937812805176, 2.2163186073303223],
        [0.0006794373039156199, 0.0, 0.007512709125876427],
    ),
    (
        "AlSb",
        [0.0, 4.139374732971191, 4.669254302978516],
        [0.0, 0.09400907903909683, 1.300570011138916],
    ),
    (
        "Au",
        [0.14303597807884216, 0.3753070831298828, 1.4420453310012817],
        [3.982996940612793, 2.38555645942688, 1.6033592224121094],
    ),
    (
        "Be",
        [4.185012340545654, 3.1850292682647705, 2.7840611934661865],
        [3.835465908050537, 3.010122299194336, 2.8689939975738525],
    ),
    (
        "Cr",
        [4.3696675300598145, 2.9165053367614746, 1.6549046039581299],
        [5.206546783447266, 4.231306076049805, 3.7546987533569336],
    ),
    (
        "CsI",
        [2.144899606704712, 1.7023189067840576, 1.6624271869659424],
        [0.0, 0.0, 0.0],
    ),
    (
        "Cu",
        [0.2010054737329483, 0.9237495064735413, 1.1022154092788696],
        [3.913262128829956, 2.453045129776001, 2.14208984375],
    ),
    (
        "Cu2O",
        [3.5517725944519043, 2.9498696327209473, 2.751875400543213],
        [0.11420702189207077, 0.19389685988426208, 0.6061338782310486],
    ),
    (
        "CuO",
        [3.2475409507751465, 2.447805166244507, 2.210219621658325],
        [0.5210895538330078, 0.5700307488441467, 0.7221789360046387],
    ),
    (
        "d-C",
        [2.7087197303771973, 2.3188257217407227, 2.2288975715637207],
        [0.0, 0.0, 0.0],
    ),
    (
        "Hg",
        [2.3989386558532715, 1.4400279521942139, 0.9095703959465027],
        [6.327587127685547, 4.371924877166748, 3.4217636585235596],
    ),
    (
        "HgTe",
        [4.7790398597717285, 3.231196165084839, 2.6599011421203613],
        [1.6316126585006714, 1.5808104276657104, 1.7292873859405518],
    ),
    (
        "Ir",
        [3.0862998962402344, 2.08219051361084, 1.6179145574569702],
        [5.592153072357178, 4.0670881271362305, 3.2673120498657227],
    ),
    (
        "K",
        [
            0.06404318660497665,
            0.046409767121076584,
            0.038184914737939835,
        ],
        [2.1041996479034424, 1.3489400148391724, 0.9131258726119995],
    ),
    (
        "Li",
        [0.2657909393310547, 0.19561831653118134, 0.22094862163066864],
        [3.5401549339294434, 2.3111233711242676, 1.668607234954834],
    ),
    (
        "MgO",
        [2.0895838737487793, 1.6507234573364258, 1.5948790311813354],
        [4.332695226899608e-12, 0.0, 2.4986457347608848e-11],
    ),
    (
        "Mo",
        [4.483973979949951, 3.5251307487487793, 2.776310443878174],
        [4.1114373207092285, 3.4208269119262695, 3.1506073474884033],
    ),
    (
        "Na_palik",
        [
            0.06026935577392578,
            0.056140948086977005,
            0.061988431960344315,
        ],
        [3.1792733669281006, 2.11249041557312, 1.5790411233901978],
    ),
    (
        "Nb",
        [3.420073986053467, 2.790093183517456, 2.395629405975342],
        [3.441394567489624, 2.737666130065918, 2.5797457695007324],
    ),
    (
        "Ni_palik",
        [2.367304563522339, 1.6633731126785278, 1.4670780897140503],
        [4.498811721801758, 3.0501530170440674, 2.3454391956329346],
    ),
    (
        "Rh",
        [2.5857934951782227, 1.8602163791656494, 1.5542633533477783],
        [6.782260417938232, 4.702987194061279, 3.9760730266571045],
    ),
    (
        "Se",
        [4.058311462402344, 2.842935085296631, 2.8208534717559814],
        [0.75404953956604, 0.6384435296058655, 0.5218075513839722],
    ),
    (
        "SiC",
        [3.1723415851593018, 2.5259716510772705, 2.479370594024658],
        [7.537663577750209e-07, 0.0, 1.0192530680797063e-05],
    ),
    (
        "SnTe",
        [4.52424955368042, 1.9816449880599976, 1.2815912961959839],
        [0.0, 0.0, 0.0],
    ),
    (
        "Ta",
        [2.062721014022827, 2.3929388523101807, 2.6279287338256836],
        [2.4083597660064697, 1.7414864301681519, 1.9470278024673462],
    ),
    (
        "Te",
        [7.390233516693115, 4.482104778289795, 2.637105941772461],
        [3.2560222148895264, 3.5270588397979736, 3.2920541763305664],
    ),
    (
        "ThF4",
        [1.8307136297225952, 1.4422285556793213, 1.3876476287841797],
        [0.0, 0.0, 0.0],
    ),
    (
        "TiC",
        [3.700528383255005, 2.8374221324920654, 2.582287073135376],
        [3.2656350135803223, 2.3515892028808594, 2.17279052734375],
    ),
    (
        "TiN",
        [1.6484496593475342, 1.1505160331726074, 1.3798234462738037],
        [3.368328094482422, 1.943498134613037, 1.1020677089691162],
    ),
    (
        "TiO2",
        [3.4566099643707275, 2.8017358779907227, 2.905174970626831],
        [0.00010526483674766496, 0.0, 0.0006528865196742117],
    ),
    (
        "VC",
        [3.6575660705566406, 2.7527360916137695, 2.5326719284057617],
        [3.068300724029541, 2.1986873149871826, 1.9631927013397217],
    ),
    (
        "V_palik",
        [4.277582168579102, 3.512948751449585, 2.7610714435577393],
        [3.4913008213043213, 2.8894548416137695, 3.1115219593048096],
    ),
    (
        "VN",
        [2.8656022548675537, 2.1191890239715576, 1.9400911331176758],
        [3.0322425365448, 2.0561156272888184, 1.6163063049316406],
    ),
    (
        "W",
        [4.370816707611084, 3.300246477127075, 2.9984073638916016],
        [3.500640630722046, 2.6048738956451416, 2.27323317527771],
    ),
];

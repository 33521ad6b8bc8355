//! The command line as typed: parsed by clap, not yet checked against the scene.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// bundletrace: exact, noise-free rendering by bundle tracing (Zaaijer 2010).
#[derive(Parser, Debug)]
#[command(name = "bundletrace", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene to one or more images.
    Render(RenderArgs),
    /// Print what a scene contains: triangles, lights, materials, bounds, camera.
    Info(InfoArgs),
    /// Compare an image with a reference: RMSE, relative MSE, largest error, means, and
    /// optionally a false-colour difference image.
    Compare(CompareArgs),
}

/// `bundletrace compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The image to measure (.exr, .pfm linear; .png as stored 8-bit values / 255).
    pub image: PathBuf,
    /// The reference, of the same size.
    pub reference: PathBuf,
    /// Write a false-colour difference image (black = equal, white = `--scale` or more;
    /// masked pixels grey).
    #[arg(short, long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Difference shown as white in the difference image [default: the largest difference].
    #[arg(long)]
    pub scale: Option<f64>,
    /// Leave out pixels where the reference exceeds this value in some channel (lights seen
    /// directly), and those within --mask-grow pixels of them.
    #[arg(long, value_name = "VALUE")]
    pub mask_above: Option<f32>,
    /// How many pixels around a masked pixel are masked too.
    #[arg(long, default_value_t = 2, value_name = "PIXELS")]
    pub mask_grow: u32,
    /// Print the figures as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Which integrator renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Integrator {
    /// Bundle tracing (the thesis's method): exact, noise-free direct light with soft
    /// shadows, mirrors, and every AOV. Diffuse and glossy interreflection by gather bundles (finite sums) up to --max-bounces.
    Bundle,
    /// The reference Monte Carlo path tracer (the oracle).
    Reference,
}

/// `bundletrace render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Scene file (.toml, .xml for Mitsuba 3, .obj); the built-in box-in-box scene if omitted.
    pub scene: Option<PathBuf>,
    /// Output image (.png with gamma, .exr or .pfm linear); may be given several times.
    #[arg(
        short,
        long = "output",
        value_name = "FILE",
        default_value = "render.png"
    )]
    pub outputs: Vec<PathBuf>,
    /// Write an AOV instead of the shaded image to the -o at the same position (the first
    /// --aov goes to the first -o, ...): albedo, normal, depth, coverage, bundles, shadow or
    /// lit. The bundle integrator renders all of them exactly; the reference tracer renders
    /// albedo.
    #[arg(long = "aov", value_name = "NAME")]
    pub aovs: Vec<String>,
    /// Integrator.
    #[arg(long, value_enum, default_value_t = Integrator::Bundle)]
    pub integrator: Integrator,
    /// Accuracy of the bundle integrator: low, default, high, or GRID,SIDES,GLOSSY,REFINE — shading
    /// points per pixel side, vertices of a light's silhouette polygon, finite-sum cells per
    /// side over a light for glossy materials, levels of adaptive refinement of a pixel piece; optionally ,GATHER,NODES[,CURVE] — cells per side of a gather bundle's face and gather points per scene diagonal, for light reflected more than once, and the percentage a gather lattice's interpolation may err by before it is refined (0: never) (default = 1,32,4,2,8,16,7; low = 1,16,2,0,4,8,0; high = 2,96,8,4,16,32,5).
    #[arg(long, default_value = "default")]
    pub quality: String,
    /// Samples per pixel for the reference tracer [default: the scene's, else 64].
    #[arg(long)]
    pub spp: Option<u32>,
    /// Reflections per path: 1 = direct light only (Mitsuba's max_depth = N + 1)
    /// [default: the scene's, else 1].
    #[arg(long)]
    pub max_bounces: Option<u32>,
    /// Image width in pixels (the height follows the aspect ratio unless given).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels.
    #[arg(long)]
    pub height: Option<u32>,
    /// Worker threads [default: all cores]. The image does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Render only the window X,Y,W,H of the image (columns X..X+W, rows Y..Y+H, in pixels of
    /// the whole image): the outputs are W×H and equal those pixels of the whole render bit
    /// for bit, so windows rendered apart stitch into the whole image.
    #[arg(long, value_name = "X,Y,W,H")]
    pub crop: Option<String>,
    /// Render one frame per camera of this camera path (.toml or .json: [[camera]] tables with
    /// position, look_at and optionally up and fov; docs/scene-format.md): each -o is a
    /// pattern (`frame_%04d.exr`; without a %d, `_NNNN` is added before the extension). The
    /// scene is prepared once for all frames.
    #[arg(long, value_name = "FILE")]
    pub cameras: Option<PathBuf>,
    /// Random seed of the reference tracer.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Display gamma for PNG output: I_c = I_l^(1/gamma) (thesis §4.3).
    #[arg(long, default_value_t = 2.2)]
    pub gamma: f64,
    /// Use the exact sRGB curve for PNG output instead of the gamma power law.
    #[arg(long)]
    pub srgb: bool,
    /// Exposure in stops for PNG output (values are multiplied by 2^exposure).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f64,
    /// Stop rendering after this many seconds: image tiles not finished by then are black
    /// (the limit is heard inside tiles: per confined bundle, pixel group and gather face, or
    /// per pixel for the reference tracer); the outputs are still written, the command says
    /// so and exits with code 3.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub time_limit: Option<f64>,
    /// Refuse, before allocating, a render estimated to need more memory than this many GiB
    /// [default: 80% of the machine's memory].
    #[arg(long, value_name = "GIB", allow_hyphen_values = true)]
    pub max_memory: Option<f64>,
    /// Write render statistics (counts, times per stage) as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub stats: Option<PathBuf>,
    /// Write the bundle tree (thesis Figure 3: camera bundles, confined bundles, reflected
    /// and gather bundles, parent to child) as a Graphviz DOT file; for small scenes and
    /// images (at most 20000 bundles are kept). Bundle integrator only.
    #[arg(long, value_name = "FILE.dot")]
    pub bundle_graph: Option<PathBuf>,
    /// No progress bar, no warnings, no summary line.
    #[arg(short, long)]
    pub quiet: bool,
}

/// `bundletrace info`.
#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Scene file (.toml, .xml, .obj); the built-in scene if omitted.
    pub scene: Option<PathBuf>,
}

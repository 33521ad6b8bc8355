//! `bundletrace info`: what a scene holds.

use crate::args::InfoArgs;
use crate::render::load;

/// Prints counts of triangles, lights and materials, the bounds and the camera.
pub fn run(a: &InfoArgs) -> anyhow::Result<()> {
    let desc = load(a.scene.as_deref())?;
    println!("scene:     {}", desc.file.display());
    println!("meshes:    {}", desc.meshes.len());
    println!("triangles: {}", desc.triangle_count());
    println!("materials: {}", desc.materials.len());
    for m in &desc.materials {
        println!(
            "  {:<24} {:?}{}",
            m.name,
            m.bsdf,
            if m.two_sided { " (two-sided)" } else { "" }
        );
    }
    println!("lights:    {}", desc.light_count());
    for l in &desc.lights {
        println!(
            "  sphere at {:?} radius {} radiance {:?}",
            l.center.to_array(),
            l.radius,
            l.radiance.to_array()
        );
    }
    for m in desc.meshes.iter().filter(|m| m.emission.is_some()) {
        println!(
            "  emitting mesh {} ({} triangles) radiance {:?}",
            m.name,
            m.triangles.len(),
            m.emission.unwrap_or_default().to_array()
        );
    }
    if let Some((lo, hi)) = desc.bounds() {
        println!("bounds:    {:?} .. {:?}", lo.to_array(), hi.to_array());
    }
    let c = &desc.camera;
    println!(
        "camera:    at {:?} looking {:?}, fov {:.4}° (horizontal), {}×{}",
        c.position.to_array(),
        c.forward.to_array(),
        c.fov_x_deg,
        c.width,
        c.height
    );
    if let Some(s) = desc.hints.spp {
        println!("spp:       {s}");
    }
    if let Some(b) = desc.hints.max_bounces {
        println!("bounces:   {b}");
    }
    for w in &desc.warnings {
        eprintln!("warning: {w}");
    }
    Ok(())
}

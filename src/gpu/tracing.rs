//! How a kernel traces rays (chosen by `plan::scene_memory`, forced by
//! `Tuning::tracing`).

use anyhow::Result;

/// How a kernel traces rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Tracing {
    /// The triangles compiled into the kernel (`gpu::baked`).
    Kernel,
    /// omis's own BVH (`shaders/bvh.wgsl`).
    Bvh,
    /// Ray queries against the driver's acceleration structures (`gpu::ray_query`).
    RayQuery,
}

impl Tracing {
    /// `kernel`, `bvh` or `ray-query`.
    pub fn parse(s: &str) -> Result<Tracing> {
        match s {
            "kernel" => Ok(Tracing::Kernel),
            "bvh" => Ok(Tracing::Bvh),
            "ray-query" => Ok(Tracing::RayQuery),
            _ => anyhow::bail!("unknown tracing '{s}' (known: ray-query, bvh, kernel)"),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Tracing::Kernel => "kernel",
            Tracing::Bvh => "bvh",
            Tracing::RayQuery => "ray-query",
        }
    }
}

//! Light-selection distributions over emitters: power, uniform, and a
//! spatially varying *trained* distribution on a voxel grid, plus its NoMax
//! variant (Kondapaneni et al. 2019, Applications I and II). WGSL twins:
//! shaders/light_select.wgsl, and shaders/light_select_single.wgsl for a
//! scene of one emitter.
//!
//! `from_points` builds the grid's distributions from training points
//! (each a cell and every emitter's estimated contribution there); renders
//! train from the camera (`mis::light_select_training`). `train` is the older
//! training on area-uniform surface points, kept for comparison: points are
//! drawn uniformly by area on the scene's surfaces; at every point each
//! emitter's contribution Le |cos θ_s| cos θ_l / d² · V / p_area is
//! estimated from a few light samples with shadow rays, mixed with `FLOOR`
//! of the uniform distribution; cells without training points use the power
//! distribution. NoMax is the cell's trained distribution with its strongest
//! emitter removed (empty when the scene has one emitter: its samples then
//! fail).

pub use super::grid::{Grid, GRID_LONGEST};
use super::light_bvh::LightBvh;
use super::light_bvh_trained::TrainedCut;
use crate::scene::Scene;
use crate::util::color::luminance_f64;
use crate::util::geometry::ray_epsilon;
use crate::util::rng::rand;
use crate::util::sampling::{uniform_triangle, AliasTable};
use glam::{DVec3, Vec3};
use std::sync::Arc;

/// Fraction of the uniform distribution mixed into every cell by `train`.
pub const FLOOR: f64 = 0.05;
/// Shadow-ray budget of training (points × emitters × samples).
pub const TRAINING_RAYS: usize = 600_000;
const SAMPLES_PER_EMITTER: usize = 2;

/// All selection distributions: `POWER`, `UNIFORM`, then the trained
/// distribution of each cell, then the NoMax distribution of each cell.
#[derive(Clone, Debug)]
pub struct LightSelection {
    pub grid: Grid,
    pub dists: Vec<AliasTable>,
    /// The light BVH over the emitter triangles (`light-bvh`), shared by clones.
    pub bvh: Arc<LightBvh>,
    /// The distributions over a cut of `bvh` (`light-bvh-trained`).
    pub cut: Arc<TrainedCut>,
}

impl LightSelection {
    pub const POWER: usize = 0;
    pub const UNIFORM: usize = 1;

    /// The emitter triangle distribution `dist` (an index into `dists`)
    /// picks from `u`: an emitter by the distribution, a triangle in it by
    /// the emitter's table; None when the distribution is empty (NoMax of
    /// one emitter).
    pub fn sample_triangle(&self, scene: &Scene, dist: usize, u: [f32; 2]) -> Option<usize> {
        let d = &self.dists[dist];
        let e = d.sample(u[0]);
        if d.pmf[e] <= 0.0 {
            return None;
        }
        let em = &scene.emitters.list[e];
        Some(em.triangles[em.table.sample(u[1])] as usize)
    }

    /// P(t) of emitter triangle `tri` under distribution `dist`.
    pub fn triangle_pmf(&self, scene: &Scene, dist: usize, tri: usize) -> f64 {
        let Some(e) = scene.emitters.of_triangle[tri] else {
            return 0.0;
        };
        self.dists[dist].pmf[e as usize] as f64 * scene.emitters.pmf_in_emitter[tri] as f64
    }

    /// The trained distribution of the grid cell of `x`.
    pub fn trained_at(&self, x: DVec3) -> usize {
        self.trained(self.grid.cell(x.as_vec3()))
    }
    /// The NoMax distribution of the grid cell of `x`.
    pub fn nomax_at(&self, x: DVec3) -> usize {
        self.nomax(self.grid.cell(x.as_vec3()))
    }

    pub fn trained(&self, cell: usize) -> usize {
        2 + cell
    }
    pub fn nomax(&self, cell: usize) -> usize {
        2 + self.grid.cells() + cell
    }

    /// Power and uniform only, one cell whose trained distribution is power.
    pub fn untrained(scene: &Scene) -> LightSelection {
        let power: Vec<f64> = scene.emitters.list.iter().map(|e| e.power).collect();
        let p = AliasTable::new(&power);
        let u = AliasTable::new(&vec![1.0; power.len()]);
        let grid = Grid { min: Vec3::ZERO, inv_cell: Vec3::ZERO, dims: [1, 1, 1] };
        let bvh = Arc::new(LightBvh::build(scene));
        let cut = Arc::new(TrainedCut::untrained(&bvh));
        LightSelection { grid, dists: vec![p.clone(), u, p.clone(), nomax(&p)], bvh, cut }
    }

    /// Train the per-cell distributions (see the module documentation).
    pub fn train(scene: &Scene) -> LightSelection {
        let ne = scene.emitters.len();
        if ne <= 1 {
            return LightSelection::untrained(scene);
        }
        let grid = Grid::over(&scene.bounds());
        let points = (TRAINING_RAYS / (ne * SAMPLES_PER_EMITTER)).clamp(256, 16384);
        // Surface points uniformly by area.
        let areas: Vec<f64> = scene.triangles.iter().map(|t| t.area() as f64).collect();
        let by_area = AliasTable::new(&areas);
        let eps = ray_epsilon(&scene.bounds());
        let work: Vec<(usize, Vec<f64>)> = {
            let chunk = points.div_ceil(2);
            std::thread::scope(|s| {
                let handles: Vec<_> = (0..2)
                    .map(|t| {
                        let by_area = &by_area;
                        s.spawn(move || {
                            (t * chunk..((t + 1) * chunk).min(points)).map(|i| train_point(scene, &grid, by_area, eps, i as u32, ne)).collect::<Vec<_>>()
                        })
                    })
                    .collect();
                handles.into_iter().flat_map(|h| h.join().expect("training thread")).collect()
            })
        };
        LightSelection::from_points(scene, grid, work.into_iter(), FLOOR, Fallback::Power, Arc::new(LightBvh::build(scene)))
    }

    /// The selection of per-cell sums of training contributions: each
    /// point gives its cell and every emitter's contribution there. A
    /// cell's distribution is its mean contribution per emitter mixed with
    /// `floor` of the uniform distribution; a cell without points (or
    /// without light) uses `empty`. `bvh` is the scene's light BVH.
    pub fn from_points(
        scene: &Scene,
        grid: Grid,
        points: impl Iterator<Item = (usize, Vec<f64>)>,
        floor: f64,
        empty: Fallback,
        bvh: Arc<LightBvh>,
    ) -> LightSelection {
        let ne = scene.emitters.len();
        let cells = grid.cells();
        let mut sums = vec![0.0f64; cells * ne];
        let mut hits = vec![0u32; cells];
        for (cell, c) in points {
            hits[cell] += 1;
            for e in 0..ne {
                sums[cell * ne + e] += c[e];
            }
        }
        let power: Vec<f64> = scene.emitters.list.iter().map(|e| e.power).collect();
        let p_power = AliasTable::new(&power);
        let p_uniform = AliasTable::new(&vec![1.0; ne]);
        let mut trained = Vec::with_capacity(cells);
        for c in 0..cells {
            let w = &sums[c * ne..(c + 1) * ne];
            let total: f64 = w.iter().sum();
            if hits[c] == 0 || total <= 0.0 {
                trained.push(match empty {
                    Fallback::Power => p_power.clone(),
                    Fallback::Uniform => p_uniform.clone(),
                });
                continue;
            }
            let mixed: Vec<f64> = w.iter().map(|x| (1.0 - floor) * x / total + floor / ne as f64).collect();
            trained.push(AliasTable::new(&mixed));
        }
        let mut dists = vec![p_power, p_uniform];
        let nomaxes: Vec<AliasTable> = trained.iter().map(nomax).collect();
        dists.extend(trained);
        dists.extend(nomaxes);
        let cut = Arc::new(TrainedCut::untrained(&bvh));
        LightSelection { grid, dists, bvh, cut }
    }
}

/// The distribution of a trained cell that no training point reached.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fallback {
    Power,
    Uniform,
}

/// The distribution without its most probable outcome.
fn nomax(t: &AliasTable) -> AliasTable {
    let mut w: Vec<f64> = t.pmf.iter().map(|&p| p as f64).collect();
    if let Some((i, _)) = w.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)) {
        w[i] = 0.0;
    }
    AliasTable::new(&w)
}

/// One training point: its cell and every emitter's estimated contribution.
fn train_point(scene: &Scene, grid: &Grid, by_area: &AliasTable, eps: f64, i: u32, ne: usize) -> (usize, Vec<f64>) {
    let r = |d: u32| rand(0x7a11, i, 0, d);
    let t = by_area.sample(r(0));
    let tri = &scene.triangles[t];
    let b = uniform_triangle(r(1) as f64, r(2) as f64);
    let p0 = tri.p[0].as_dvec3();
    let x = p0 + (tri.p[1].as_dvec3() - p0) * b.x + (tri.p[2].as_dvec3() - p0) * b.y;
    let n = tri.cross().as_dvec3().normalize();
    let cell = grid.cell(x.as_vec3());
    let mut c = vec![0.0; ne];
    for e in 0..ne {
        for s in 0..SAMPLES_PER_EMITTER as u32 {
            let d = 3 + 4 * (e as u32 * SAMPLES_PER_EMITTER as u32 + s);
            let lp = scene.emitters.point_on(&scene.triangles, e, r(d), [r(d + 1), r(d + 2)]);
            let y = lp.y;
            let dv = y - x;
            let d2 = dv.length_squared();
            if d2 <= 0.0 {
                continue;
            }
            let wi = dv / d2.sqrt();
            let cos_l = -lp.normal.dot(wi);
            let le = scene.emission(lp.tri, lp.bary.as_vec2(), cos_l > 0.0).as_dvec3();
            let cos_s = n.dot(wi);
            if le == DVec3::ZERO || cos_s == 0.0 {
                continue;
            }
            // Offset towards the side the light is on (both sides shade).
            let o = x + n * eps * cos_s.signum();
            if scene.occluded(o, y - o, 1.0 - 1e-3) {
                continue;
            }
            let lum = luminance_f64(le);
            c[e] += lum * cos_s.abs() * cos_l.abs() / d2 / lp.pdf_area / SAMPLES_PER_EMITTER as f64;
        }
    }
    (cell, c)
}

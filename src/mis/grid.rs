//! The voxel grid over the scene's bounds whose cells hold the trained
//! light-selection distributions (`selection`, `light_bvh_trained`).

use crate::util::geometry::Aabb;
use glam::Vec3;

/// Cells along the scene's longest axis.
pub const GRID_LONGEST: u32 = 8;

/// The voxel grid over the scene bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub min: Vec3,
    /// Cells per unit length along each axis.
    pub inv_cell: Vec3,
    pub dims: [u32; 3],
}

impl Grid {
    pub fn over(b: &Aabb) -> Grid {
        Grid::over_with(b, GRID_LONGEST)
    }
    /// The grid over `b` with `longest` cells along its longest axis.
    pub fn over_with(b: &Aabb, longest_cells: u32) -> Grid {
        let longest_cells = longest_cells.max(1);
        let e = b.extent().max(Vec3::splat(1e-6));
        let pad = e * 1e-3;
        let (min, e) = (b.min - pad, e + 2.0 * pad);
        let longest = e.max_element();
        let dims = [0, 1, 2].map(|k| ((e[k] / longest * longest_cells as f32).ceil() as u32).clamp(1, longest_cells));
        let inv_cell = Vec3::new(dims[0] as f32 / e.x, dims[1] as f32 / e.y, dims[2] as f32 / e.z);
        Grid { min, inv_cell, dims }
    }
    pub fn cells(&self) -> usize {
        (self.dims[0] * self.dims[1] * self.dims[2]) as usize
    }
    /// Cell of a point (clamped into the grid), same arithmetic as WGSL.
    pub fn cell(&self, x: Vec3) -> usize {
        let c = ((x - self.min) * self.inv_cell).floor();
        let i = [0, 1, 2].map(|k| (c[k].max(0.0) as u32).min(self.dims[k] - 1));
        (i[0] + self.dims[0] * (i[1] + self.dims[1] * i[2])) as usize
    }
}

//! `omis view`: the egui progressive viewer. eframe opens the window and one
//! wgpu device (with the features the renderer needs); the renderer runs on
//! that same device, in row bands so a frame stays short.

mod app;
pub mod display;
mod options;
mod orbit;
mod window;

pub use options::ViewArgs;
pub use window::run;

//! `omis view`: the egui progressive viewer. eframe opens the window and one
//! wgpu device (with the features the renderer needs); the renderer runs on
//! that same device, in row bands so a frame stays short.

mod app;
pub mod display;

use crate::gpu::{choose_adapter, device_descriptor, AdapterChoice};
use anyhow::{anyhow, Result};
use std::path::PathBuf;
use std::sync::Arc;

#[derive(clap::Args, Debug, Clone)]
pub struct ViewArgs {
    /// glTF/GLB file; without it the embedded Cornell box.
    pub scene: Option<PathBuf>,
    #[arg(long)]
    pub width: Option<u32>,
    #[arg(long)]
    pub height: Option<u32>,
    /// Initial method (switch in the side panel).
    #[arg(long, default_value = "optimal")]
    pub method: String,
    #[arg(long, default_value_t = 10, value_name = "K")]
    pub update_step: u32,
    #[command(flatten)]
    pub set: crate::cli::TechniqueArgs,
    /// Full camera samples per pixel per frame at most (sampling also stops
    /// when the frame would exceed ~50 ms with painting included).
    #[arg(long, default_value_t = 4)]
    pub spp_per_frame: u32,
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// Reference EXR for the live relMSE-against-time plot.
    #[arg(long, value_name = "REF.exr")]
    pub reference: Option<PathBuf>,
    /// Render this many frames, save --screenshot and exit.
    #[arg(long)]
    pub frames: Option<u32>,
    /// PNG of the window's contents after --frames frames.
    #[arg(long, value_name = "FILE.png")]
    pub screenshot: Option<PathBuf>,
    /// Initial display: image, alpha:I, weight:I, cond, variance (I = technique index).
    #[arg(long, default_value = "image")]
    pub mode: String,
    /// Window size in logical pixels.
    #[arg(long, default_value_t = 900)]
    pub window_width: u32,
    #[arg(long, default_value_t = 560)]
    pub window_height: u32,
}

pub fn run(adapter: AdapterChoice, verbose: bool, a: ViewArgs) -> Result<()> {
    if a.screenshot.is_some() != a.frames.is_some() {
        anyhow::bail!("--screenshot and --frames go together");
    }
    if let Some(dir) = a.screenshot.as_ref().and_then(|p| p.parent()).filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            anyhow::bail!("output directory {} does not exist", dir.display());
        }
    }
    // Load and check everything before a window opens.
    let setup = app::Setup::new(&a)?;
    let mut wgpu_setup = eframe::egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    wgpu_setup.instance_descriptor.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
    let choice = adapter.clone();
    wgpu_setup.native_adapter_selector = Some(Arc::new(move |adapters: &[wgpu::Adapter], _surface| choose_adapter(adapters.to_vec(), &choice).map_err(|e| e.to_string())));
    wgpu_setup.device_descriptor = Arc::new(|adapter: &wgpu::Adapter| {
        let mut d = device_descriptor(adapter);
        // egui's surface textures.
        d.required_limits.max_texture_dimension_2d = d.required_limits.max_texture_dimension_2d.max(2048);
        d
    });
    let options = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default().with_inner_size([a.window_width as f32, a.window_height as f32]).with_title("omis view"),
        renderer: eframe::Renderer::Wgpu,
        wgpu_options: eframe::egui_wgpu::WgpuConfiguration { wgpu_setup: wgpu_setup.into(), ..Default::default() },
        ..Default::default()
    };
    let result = std::sync::Arc::new(std::sync::Mutex::new(None::<anyhow::Error>));
    let r2 = result.clone();
    eframe::run_native(
        "omis view",
        options,
        Box::new(move |cc| match app::App::new(cc, setup, a, verbose, r2.clone()) {
            Ok(app) => Ok(Box::new(app)),
            Err(e) => {
                let msg = format!("{e:#}");
                *r2.lock().unwrap() = Some(e);
                Err(msg.into())
            }
        }),
    )
    .map_err(|e| {
        if let Some(inner) = result.lock().unwrap().take() {
            return inner;
        }
        anyhow!("viewer: {e}")
    })?;
    if let Some(e) = result.lock().unwrap().take() {
        return Err(e);
    }
    Ok(())
}

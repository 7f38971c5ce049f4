//! Opening the viewer's window and device (eframe) and running the app.

use super::app;
use super::options::ViewArgs;
use crate::cmd::common::GpuOptions;
use crate::gpu::{choose_adapter, device_descriptor};
use anyhow::{anyhow, Result};
use std::sync::Arc;

pub fn run(g: &GpuOptions, a: ViewArgs) -> Result<()> {
    let adapter = g.choice().or_env()?;
    let g = g.clone();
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
    wgpu_setup.instance_descriptor.backends = crate::gpu::tuning::Tuning::from_env()?.backends();
    let choice = adapter.clone();
    wgpu_setup.native_adapter_selector =
        Some(Arc::new(move |adapters: &[wgpu::Adapter], _surface| choose_adapter(adapters.to_vec(), &choice).map_err(|e| e.to_string())));
    let limits = adapter.device_limits();
    wgpu_setup.device_descriptor = Arc::new(move |adapter: &wgpu::Adapter| {
        let mut d = device_descriptor(adapter, limits);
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
        Box::new(move |cc| match app::App::new(cc, setup, a, &g, r2.clone()) {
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

//! The viewer's state and its egui frame.

mod panels;

use super::display::{log_rgba, signed_rgba, tone_map, BatchVariance};
use super::options::ViewArgs;
use super::orbit::Orbit;
use crate::cmd::common::{load_scene, GpuOptions};
use crate::gpu::{GpuContext, Pipelines};
use crate::mis::Technique;
use crate::output::{write_exr, write_png};
use crate::pixel_layout::{b_index, solved_alpha_index, SOLVED_COND, SUM_COUNT};
use crate::render::{RenderJob, Renderer};
use crate::scene::Scene;
use crate::settings::{parse_samples, Method, PathDepth, Settings};
use crate::util::color::luminance_f64;
use crate::util::image::Image;
use anyhow::{bail, Context, Result};
use eframe::egui;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// The frame time we aim for while the user interacts: sampling gets what
/// painting the window and refreshing the display leave of it (measured),
/// within SAMPLE_BUDGET_S.
const FRAME_TARGET_S: f64 = 0.050;
const SAMPLE_BUDGET_S: (f64, f64) = (0.008, 0.040);
/// While nobody touches the window (no input for STILL_AFTER_S), sampling
/// takes STILL_SHARE of the wall time: a frame samples for
/// STILL_SHARE / (1 − STILL_SHARE) times what painting costs, at most
/// STILL_BUDGET_MAX_S (painting the window takes ~35 ms on lavapipe, so
/// frames stretch to ~5 per second while the image converges).
const STILL_AFTER_S: f64 = 0.5;
const STILL_SHARE: f64 = 0.9;
const STILL_BUDGET_MAX_S: f64 = 0.25;
/// Display refreshes (readback, solve, colour mapping) at most this often.
const REFRESH_INTERVAL_S: f64 = 0.25;

/// What can be checked before a window opens.
pub struct Setup {
    scene: Scene,
    width: u32,
    height: u32,
    method: Method,
    samples: Vec<(Technique, u32)>,
    path: PathDepth,
    reference: Option<Image>,
    mode: Mode,
}

impl Setup {
    pub fn new(a: &ViewArgs) -> Result<Setup> {
        let scene = load_scene(a.scene.as_deref(), &a.env)?;
        let (width, height) = scene.camera.image_size(a.width, a.height);
        let method = Method::parse(&a.method)?;
        let samples = a.set.resolve(&scene)?;
        crate::cmd::common::needs_no_missing_environment(&scene, &samples)?;
        let s = Settings {
            width,
            height,
            spp: 1,
            seed: a.seed,
            method,
            samples: samples.clone(),
            update_step: a.update_step,
            aov: false,
            path: a.path.depth()?,
            allocation: a.allocation.allocation()?,
        };
        s.validate()?;
        let reference = match &a.reference {
            None => None,
            Some(p) => Some(crate::metrics::read_reference(p, width, height, "the view")?),
        };
        if a.spp_per_frame == 0 {
            bail!("--spp-per-frame must be at least 1");
        }
        let mode = Mode::parse(&a.mode, samples.len())?;
        Ok(Setup { scene, width, height, method, samples, path: s.path, reference, mode })
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Image,
    Alpha(usize),
    Weight(usize),
    Condition,
    Variance,
    /// Mean n_i per pixel of an adaptive render.
    Allocation(usize),
}

impl Mode {
    fn parse(s: &str, n: usize) -> Result<Mode> {
        let index = |v: &str| -> Result<usize> {
            let i: usize = v.parse().with_context(|| format!("--mode: '{v}' is not a technique index"))?;
            if i >= n {
                bail!("--mode: technique index {i} out of range (0..{n})");
            }
            Ok(i)
        };
        Ok(match s.split_once(':') {
            None if s == "image" => Mode::Image,
            None if s == "cond" => Mode::Condition,
            None if s == "variance" => Mode::Variance,
            Some(("alpha", i)) => Mode::Alpha(index(i)?),
            Some(("weight", i)) => Mode::Weight(index(i)?),
            Some(("alloc", i)) => Mode::Allocation(index(i)?),
            _ => bail!("--mode '{s}' is not one of image, alpha:I, weight:I, alloc:I, cond, variance"),
        })
    }
}

struct Curve {
    label: String,
    points: Vec<[f64; 2]>,
}

pub struct App {
    gpu: &'static GpuContext,
    renderer: &'static Renderer<'static>,
    scene: &'static Scene,
    args: ViewArgs,
    /// The render's size: `requested`, or the largest of its aspect whose
    /// per-pixel buffers fit the device in one piece (shown scaled up).
    width: u32,
    height: u32,
    requested: (u32, u32),
    method: Method,
    update_step: u32,
    /// The path depth (`--max-depth`; the side panel's depth control).
    path: PathDepth,
    /// The vertex (1-based) whose α the α display shows.
    alpha_vertex: usize,
    /// Adaptive allocation asked for (`--allocation`, the side panel); a
    /// render it cannot serve runs fixed (`settings`).
    adaptive: bool,
    samples: Vec<(Technique, u32)>,
    samples_text: String,
    spp_per_frame: u32,
    exposure: f32,
    mode: Mode,
    paused: bool,
    orbit: Orbit,
    run: Option<RenderJob<'static, 'static>>,
    rows_per_band: u32,
    texture: Option<egui::TextureHandle>,
    dirty: bool,
    last_refresh: Instant,
    refreshed_spp: u32,
    variance: BatchVariance,
    legend: String,
    reference: Option<Image>,
    curves: Vec<Curve>,
    restarts: u32,
    frames: u32,
    screenshot_requested: bool,
    screenshot_done: Arc<AtomicBool>,
    message: Option<String>,
    /// (time, spp) at the start of the samples/s window.
    rate_window: (Instant, u64),
    samples_per_s: f64,
    total_samples: u64,
    started: Instant,
    result: Arc<Mutex<Option<anyhow::Error>>>,
    verbose: bool,
    /// Frame intervals after the first full sample (kernels compiled): (count, sum, max) seconds.
    frame_stats: (u32, f64, f64),
    last_frame: Option<Instant>,
    /// Seconds of the last frame's sampling, and the running mean of the rest of a frame.
    last_sample_s: f64,
    overhead_s: f64,
    /// The last frame with pointer, keyboard or scroll input.
    last_input: Instant,
    /// Seconds per row of one camera sample, as last measured.
    row_s: f64,
}

impl App {
    pub fn new(cc: &eframe::CreationContext, s: Setup, args: ViewArgs, g: &GpuOptions, result: Arc<Mutex<Option<anyhow::Error>>>) -> Result<App> {
        let verbose = g.verbose;
        let rs = cc.wgpu_render_state.as_ref().context("the viewer needs eframe's wgpu renderer")?;
        let mut ctx = GpuContext::from_parts(rs.adapter.clone(), rs.device.clone(), rs.queue.clone(), g.choice().or_env()?.device_limits())?;
        g.apply(&mut ctx)?;
        g.self_test(&ctx)?;
        let gpu: &'static GpuContext = Box::leak(Box::new(ctx));
        if verbose {
            eprintln!("{}", gpu.describe());
        }
        let pipelines: &'static Pipelines = Box::leak(Box::new(Pipelines::new(gpu)?));
        let scene: &'static Scene = Box::leak(Box::new(s.scene));
        let renderer: &'static Renderer<'static> = Box::leak(Box::new(Renderer::new(gpu, pipelines, scene)?));
        let samples_text = s.samples.iter().map(|(t, n)| format!("{t}={n}")).collect::<Vec<_>>().join(",");
        let mut app = App {
            gpu,
            renderer,
            scene,
            width: s.width,
            height: s.height,
            requested: (s.width, s.height),
            method: s.method,
            update_step: args.update_step,
            path: s.path,
            alpha_vertex: 1,
            adaptive: args.allocation.allocation.as_str() == "adaptive",
            samples: s.samples,
            samples_text,
            spp_per_frame: args.spp_per_frame,
            exposure: 0.0,
            mode: s.mode,
            paused: false,
            orbit: Orbit::new(scene.camera, scene),
            run: None,
            rows_per_band: 8,
            texture: None,
            dirty: true,
            last_refresh: Instant::now(),
            refreshed_spp: 0,
            variance: BatchVariance::default(),
            legend: String::new(),
            reference: s.reference,
            curves: Vec::new(),
            restarts: 0,
            frames: 0,
            screenshot_requested: false,
            screenshot_done: Arc::new(AtomicBool::new(false)),
            message: None,
            rate_window: (Instant::now(), 0),
            samples_per_s: 0.0,
            total_samples: 0,
            started: Instant::now(),
            result,
            verbose,
            args,
            frame_stats: (0, 0.0, 0.0),
            last_frame: None,
            last_sample_s: 0.0,
            overhead_s: 0.02,
            last_input: Instant::now(),
            row_s: 1e-3,
        };
        app.restart();
        Ok(app)
    }

    /// The render's settings; adaptive when asked for and the method,
    /// techniques and depth allow it, else fixed.
    fn settings(&self) -> Settings {
        let aov = matches!(self.mode, Mode::Weight(_)) && self.method.estimator().keeps_systems();
        let fixed = Settings {
            width: self.width,
            height: self.height,
            spp: u32::MAX,
            seed: self.args.seed,
            method: self.method,
            samples: self.samples.clone(),
            update_step: self.update_step.max(1),
            aov,
            path: self.path,
            allocation: Default::default(),
        };
        let adaptive = Settings { allocation: self.args.allocation.allocation().ok().filter(|_| self.adaptive).unwrap_or_default(), ..fixed.clone() };
        if adaptive.allocation.is_adaptive() && adaptive.validate().is_ok() {
            adaptive
        } else {
            fixed
        }
    }

    /// Start accumulating anew (method, techniques, camera or AOV changed).
    fn restart(&mut self) {
        self.run = None;
        self.variance = BatchVariance::default();
        self.refreshed_spp = 0;
        self.dirty = true;
        // The method and techniques set the bytes per pixel: a size that does
        // not fit renders smaller (the viewer shows one job's buffers).
        (self.width, self.height) = self.requested;
        if let Ok(fit) = crate::render::largest_untiled(&self.settings(), self.renderer.buffer_limit()) {
            (self.width, self.height) = fit;
        }
        let s = self.settings();
        let started = s.validate().and_then(|_| {
            let mut p = self.renderer.start(&s)?;
            p.set_camera(&self.orbit.camera())?;
            Ok(p)
        });
        match started {
            Ok(p) => {
                self.run = Some(p);
                self.message = None;
                self.restarts += 1;
                if self.reference.is_some() && !self.orbit.moved() {
                    self.curves.retain(|c| !c.points.is_empty());
                    let label = format!("{} #{}", self.method_label(), self.restarts);
                    self.curves.push(Curve { label, points: Vec::new() });
                }
            }
            Err(e) => self.message = Some(format!("{e:#}")),
        }
    }

    fn method_label(&self) -> String {
        let m = match self.method {
            Method::OptimalProgressive => format!("optimal-progressive K={}", self.update_step),
            m => m.name(),
        };
        if self.path.is_direct() {
            m
        } else {
            format!("{m} max-depth={}", self.path.label())
        }
    }

    /// Sample for what the frame target leaves (SAMPLE_BUDGET_S) or `spp_per_frame` full samples, in
    /// row bands sized from the measured time per row.
    fn sample(&mut self) -> Result<()> {
        let budget = if self.last_input.elapsed().as_secs_f64() > STILL_AFTER_S {
            (self.overhead_s * STILL_SHARE / (1.0 - STILL_SHARE)).clamp(SAMPLE_BUDGET_S.0, STILL_BUDGET_MAX_S)
        } else {
            (FRAME_TARGET_S - self.overhead_s).clamp(SAMPLE_BUDGET_S.0, SAMPLE_BUDGET_S.1)
        };
        let Some(run) = self.run.as_mut() else { return Ok(()) };
        let t0 = Instant::now();
        let mut full = 0;
        loop {
            let rows = self.rows_per_band.clamp(1, self.height);
            let t = Instant::now();
            // Whole images when a band would cover the image: as many camera
            // samples per dispatch as the budget allows (the render's path,
            // which takes several per invocation), else one row band.
            let k = if rows >= self.height && run.at_sample_boundary() {
                let left = (budget - t0.elapsed().as_secs_f64()).max(0.0);
                ((0.5 * left / (self.row_s * self.height as f64).max(1e-6)) as u32).clamp(1, self.spp_per_frame.saturating_sub(full).max(1))
            } else {
                0
            };
            if k > 0 {
                run.step(k)?;
                full += k;
            } else if run.step_band(rows)? {
                full += 1;
            }
            let dt = t.elapsed().as_secs_f64().max(1e-6);
            let done_rows = if k > 0 { k * self.height } else { rows };
            self.total_samples += done_rows as u64 * self.width as u64;
            // Half the budget per band: aim for at least two bands per frame.
            let per_row = dt / done_rows as f64;
            self.row_s = per_row;
            self.rows_per_band = ((0.5 * budget / per_row) as u32).clamp(1, self.height);
            if t0.elapsed().as_secs_f64() + dt > budget || full >= self.spp_per_frame {
                break;
            }
        }
        self.last_sample_s = t0.elapsed().as_secs_f64();
        let el = self.rate_window.0.elapsed().as_secs_f64();
        if el > 0.5 {
            self.samples_per_s = (self.total_samples - self.rate_window.1) as f64 / el;
            self.rate_window = (Instant::now(), self.total_samples);
        }
        Ok(())
    }

    fn technique_index(&self, i: usize) -> usize {
        i.min(self.samples.len().saturating_sub(1))
    }

    /// Read back and map what the display mode shows into the texture.
    fn refresh(&mut self, ctx: &egui::Context) -> Result<()> {
        let Some(run) = self.run.as_ref() else { return Ok(()) };
        let (w, h) = (self.width as usize, self.height as usize);
        let px = w * h;
        let optimal = run.estimator.keeps_systems();
        let img = run.image()?;
        if let (Some(r), Some(c)) = (&self.reference, self.curves.last_mut()) {
            if !self.orbit.moved() && run.spp_done > 0 && (img.width, img.height) == (r.width, r.height) {
                let e = crate::metrics::errors(&img, r);
                c.points.push([run.wall_seconds, e.relmse]);
            }
        }
        let rgba: Vec<u8> = match self.mode {
            Mode::Image => {
                self.legend = format!("exposure {:+.1} EV", self.exposure);
                tone_map(&img.pixels, self.exposure)
            }
            Mode::Alpha(_) | Mode::Condition if !optimal => {
                self.legend = "α and cond need an optimal method with ≥ 2 techniques".into();
                tone_map(&img.pixels, self.exposure)
            }
            Mode::Alpha(i) => {
                let s = run.last_solved()?; // image() above solved
                let (systems, st) = (run.layout.systems(), run.layout.solved_stride());
                let i = self.technique_index(i);
                // Paths: α of the chosen vertex's system (the last is shared by deeper vertices).
                let k = self.alpha_vertex.clamp(1, systems) - 1;
                let v: Vec<f64> = (0..px)
                    .map(|p| {
                        let a = &s[p * st + solved_alpha_index(i + k * self.samples.len())..];
                        luminance_f64(glam::DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64))
                    })
                    .collect();
                let (rgba, range) = signed_rgba(&v);
                let at = if systems > 1 {
                    format!(" at vertex {}{}", k + 1, if k + 1 == systems && run.settings.path.last_vertex() > systems as u32 { " and deeper" } else { "" })
                } else {
                    String::new()
                };
                self.legend = format!("α {}{at} (luminance): blue −{range:.3e} … white 0 … red +{range:.3e}", self.samples[i].0);
                rgba
            }
            Mode::Condition => {
                let s = run.last_solved()?; // image() above solved
                let st = run.layout.solved_stride();
                let v: Vec<f64> = (0..px).map(|p| s[p * st + SOLVED_COND] as f64).collect();
                let (rgba, (lo, hi)) = log_rgba(&v);
                self.legend = format!("condition number of A: 10^{lo:.1} (dark) … 10^{hi:.1} (bright)");
                rgba
            }
            Mode::Weight(i) => {
                let i = self.technique_index(i);
                let name = format!("weight.{}.Y", self.samples[i].0.name());
                let layers = if optimal && run.settings.aov { run.aov_layers()? } else { Vec::new() };
                match layers.into_iter().find(|(n, _)| *n == name) {
                    Some((_, v)) => {
                        let v: Vec<f64> = v.iter().map(|&x| x as f64).collect();
                        let (rgba, range) = signed_rgba(&v);
                        self.legend = format!("mean optimal weight of {}: blue −{range:.2} … white 0 … red +{range:.2}", self.samples[i].0);
                        rgba
                    }
                    None => {
                        self.legend = "weights need an optimal method with ≥ 2 techniques".into();
                        tone_map(&img.pixels, self.exposure)
                    }
                }
            }
            Mode::Allocation(i) => {
                let i = self.technique_index(i);
                let v: Vec<f64> =
                    run.allocation_layers().get(i).map_or(vec![0.0; px], |(_, v)| v.iter().map(|&x| x as f64 - self.samples[i].1 as f64).collect());
                let (rgba, range) = signed_rgba(&v);
                self.legend =
                    format!("mean n of {} against the set's {}: blue −{range:.2} … white same … red +{range:.2}", self.samples[i].0, self.samples[i].1);
                rgba
            }
            Mode::Variance => {
                let e = run.estimator;
                let st = run.layout.sums_stride();
                let s = run.sums()?;
                let counts = run.set.counts();
                let n = counts.len();
                // Direct optimal: the per-sample estimate is not summed; use the
                // balance estimate Le + Σ f S (= Σ_j n_j b_j) of the same samples.
                let sum: Vec<f64> = (0..px)
                    .map(|p| {
                        let q = &s[p * st..];
                        let mut l = luminance_f64(glam::DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64));
                        if e.image_from_solve() {
                            for (j, nj) in counts.iter().enumerate() {
                                let b = b_index(n, j);
                                l += nj * luminance_f64(glam::DVec3::new(q[b] as f64, q[b + 1] as f64, q[b + 2] as f64));
                            }
                        }
                        l
                    })
                    .collect();
                let count: Vec<f64> = (0..px).map(|p| s[p * st + SUM_COUNT] as f64).collect();
                self.variance.update(&sum, &count);
                let (rgba, (lo, hi)) = log_rgba(&self.variance.variance());
                let what = if e.image_from_solve() { " (of the balance estimate: the direct estimator's α is fitted to all samples)" } else { "" };
                self.legend = format!("variance of the pixel mean from {} batches{what}: 10^{lo:.1} … 10^{hi:.1}", self.variance.batches());
                rgba
            }
        };
        let image = egui::ColorImage::from_rgba_unmultiplied([w, h], &rgba);
        match &mut self.texture {
            Some(t) => t.set(image, egui::TextureOptions::NEAREST),
            None => self.texture = Some(ctx.load_texture("render", image, egui::TextureOptions::NEAREST)),
        }
        self.refreshed_spp = run.spp_done;
        self.last_refresh = Instant::now();
        self.dirty = false;
        Ok(())
    }

    fn save(&mut self) {
        let Some(run) = self.run.as_ref() else { return };
        let r = run.image().and_then(|img| {
            write_exr(&img, std::path::Path::new("omis-view.exr"))?;
            write_png(&img, std::path::Path::new("omis-view.png"))
        });
        self.message = Some(match r {
            Ok(()) => format!("saved omis-view.exr and omis-view.png ({} spp)", run.spp_done),
            Err(e) => format!("{e:#}"),
        });
    }
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        let now = Instant::now();
        if let Some(t) = self.last_frame {
            let dt = (now - t).as_secs_f64();
            self.frame_stats = (self.frame_stats.0 + 1, self.frame_stats.1 + dt, self.frame_stats.2.max(dt));
            self.overhead_s = 0.8 * self.overhead_s + 0.2 * (dt - self.last_sample_s).max(0.0);
        }
        self.last_sample_s = 0.0;
        self.last_frame = self.run.as_ref().filter(|r| r.spp_done > 0).map(|_| now);
        if self.screenshot_done.load(Ordering::SeqCst) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        let fail = |app: &mut App, e: anyhow::Error| {
            app.message = Some(format!("{e:#}"));
            app.run = None;
        };
        if ctx.input(|i| i.pointer.any_down() || i.pointer.delta() != egui::Vec2::ZERO || !i.events.is_empty()) {
            self.last_input = now;
        }
        // A frame either refreshes the display or samples: each alone fits the frame target.
        let spp = self.run.as_ref().map(|r| r.spp_done).unwrap_or(0);
        let due = spp > self.refreshed_spp && self.last_refresh.elapsed().as_secs_f64() > REFRESH_INTERVAL_S;
        let shooting = self.args.frames.is_some_and(|n| self.frames + 1 >= n) && !self.screenshot_requested;
        if self.dirty || due || shooting {
            if let Err(e) = self.refresh(&ctx) {
                fail(self, e);
            }
        } else if !self.paused {
            if let Err(e) = self.sample() {
                fail(self, e);
            }
        }
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.label(self.status());
        });
        if self.reference.is_some() {
            egui::Panel::bottom("plot").resizable(true).default_size(180.0).show(ui, |ui| self.plot(ui));
        }
        egui::Panel::left("controls").default_size(260.0).show(ui, |ui| self.side_panel(ui));
        egui::CentralPanel::default().show(ui, |ui| self.image_panel(ui));
        self.frames += 1;
        if shooting {
            if let Some(path) = self.args.screenshot.clone() {
                self.screenshot_requested = true;
                let done = self.screenshot_done.clone();
                let result = self.result.clone();
                let (n, sum, max) = self.frame_stats;
                let line = format!(
                    "screenshot {}: frames={} spp={} frame_ms_mean={:.1} frame_ms_max={:.1} {}",
                    path.display(),
                    self.frames,
                    spp,
                    1e3 * sum / n.max(1) as f64,
                    1e3 * max,
                    self.status()
                );
                let verbose = self.verbose;
                let c2 = ctx.clone();
                ctx.request_screenshot(move |img| {
                    let rgba: Vec<u8> = img.pixels.iter().flat_map(|p| p.to_array()).collect();
                    match image::save_buffer(&path, &rgba, img.size[0] as u32, img.size[1] as u32, image::ExtendedColorType::Rgba8) {
                        Ok(()) => println!("{line}"),
                        Err(e) => *result.lock().unwrap() = Some(anyhow::anyhow!("cannot write {}: {e}", path.display())),
                    }
                    if verbose {
                        eprintln!("screenshot taken");
                    }
                    done.store(true, Ordering::SeqCst);
                    c2.request_repaint();
                });
            }
        }
        if !self.paused || self.screenshot_requested {
            ctx.request_repaint();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_modes_parse() {
        assert_eq!(Mode::parse("image", 2).unwrap(), Mode::Image);
        assert_eq!(Mode::parse("alpha:1", 2).unwrap(), Mode::Alpha(1));
        assert_eq!(Mode::parse("weight:0", 2).unwrap(), Mode::Weight(0));
        assert_eq!(Mode::parse("cond", 2).unwrap(), Mode::Condition);
        assert_eq!(Mode::parse("variance", 2).unwrap(), Mode::Variance);
        assert_eq!(Mode::parse("alloc:1", 2).unwrap(), Mode::Allocation(1));
        assert!(Mode::parse("alpha:2", 2).is_err());
        assert!(Mode::parse("alpha:x", 2).is_err());
        assert!(Mode::parse("sepia", 2).is_err());
    }
}

//! The viewer's panels: the side panel's controls, the convergence plot,
//! the image and the status line.

use super::*;

impl App {
    pub(super) fn side_panel(&mut self, ui: &mut egui::Ui) {
        let mut restart = false;
        ui.heading("omis");
        ui.label("method");
        let mut choices: Vec<Method> = self.samples.iter().map(|(t, _)| Method::Single(*t)).collect();
        choices.extend([Method::Balance, Method::Power, Method::Optimal, Method::OptimalProgressive]);
        egui::ComboBox::from_id_salt("method").selected_text(self.method.name()).show_ui(ui, |ui| {
            for m in choices {
                if ui.selectable_value(&mut self.method, m, m.name()).changed() {
                    restart = true;
                }
            }
        });
        if self.method == Method::OptimalProgressive {
            restart |= ui.add(egui::DragValue::new(&mut self.update_step).range(1..=1000).prefix("K = ")).changed();
        }
        // The path depth: 1 … 16 segments, or unbounded (Russian roulette).
        let depth_name = |d: i32| if d < 0 { "∞ (Russian roulette)".to_string() } else { format!("{d}") };
        egui::ComboBox::from_label("max depth").selected_text(depth_name(self.path.max_depth)).show_ui(ui, |ui| {
            for d in (1..=16).chain([-1]) {
                if ui.selectable_value(&mut self.path.max_depth, d, depth_name(d)).changed() {
                    restart = true;
                }
            }
        });
        ui.label("techniques and allocation");
        let edit = ui.text_edit_singleline(&mut self.samples_text);
        let apply = ui.button("apply techniques").clicked() || (edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)));
        ui.horizontal(|ui| {
            for (label, text) in [("default", None), ("defensive", Some("light-trained=1,light-uniform=1")), ("nomax", Some("light-trained=1,light-nomax=1"))] {
                if ui.small_button(label).clicked() {
                    self.samples_text = match text {
                        Some(t) => t.to_string(),
                        None => {
                            crate::settings::default_samples(self.scene.emitters.len()).iter().map(|(t, n)| format!("{t}={n}")).collect::<Vec<_>>().join(",")
                        }
                    };
                    self.apply_samples(&mut restart);
                }
            }
        });
        if apply {
            self.apply_samples(&mut restart);
        }
        let hint = "a pilot, then per tile the counts of highest predicted efficiency (direct light; heuristics or optimal; 2–4 techniques)";
        restart |= ui.checkbox(&mut self.adaptive, "adaptive allocation").on_hover_text(hint).changed();
        ui.add(egui::DragValue::new(&mut self.spp_per_frame).range(1..=256).prefix("spp per frame ≤ "));
        if ui.add(egui::Slider::new(&mut self.exposure, -10.0..=10.0).text("exposure EV")).changed() {
            self.dirty = true;
        }
        ui.separator();
        ui.label("display");
        let before = self.mode;
        let n = self.samples.len();
        let mode_name = |m: Mode, s: &[(Technique, u32)]| match m {
            Mode::Image => "image".to_string(),
            Mode::Alpha(i) => format!("α {}", s[i.min(s.len() - 1)].0),
            Mode::Weight(i) => format!("weight {}", s[i.min(s.len() - 1)].0),
            Mode::Condition => "condition number".into(),
            Mode::Variance => "per-pixel variance".into(),
            Mode::Allocation(i) => format!("allocation {}", s[i.min(s.len() - 1)].0),
        };
        egui::ComboBox::from_id_salt("mode").selected_text(mode_name(self.mode, &self.samples)).show_ui(ui, |ui| {
            let mut modes = vec![Mode::Image];
            modes.extend((0..n).map(Mode::Alpha));
            modes.extend((0..n).map(Mode::Weight));
            modes.extend([Mode::Condition, Mode::Variance]);
            modes.extend((0..n).map(Mode::Allocation));
            for m in modes {
                ui.selectable_value(&mut self.mode, m, mode_name(m, &self.samples));
            }
        });
        if self.mode != before {
            self.dirty = true;
            // Weights need the AOV sums: a render with them.
            if matches!(self.mode, Mode::Weight(_)) != matches!(before, Mode::Weight(_)) {
                restart = true;
            }
            if self.mode == Mode::Variance {
                self.variance = BatchVariance::default();
            }
        }
        let systems = self.path.systems() as usize;
        if matches!(self.mode, Mode::Alpha(_)) && systems > 1 {
            // Paths: the α of one vertex's system (the K-th also holds deeper vertices).
            if ui.add(egui::DragValue::new(&mut self.alpha_vertex).range(1..=systems).prefix("α at vertex ")).changed() {
                self.dirty = true;
            }
        }
        ui.label(egui::RichText::new(&self.legend).small());
        ui.separator();
        ui.horizontal(|ui| {
            ui.checkbox(&mut self.paused, "pause");
            if ui.button("reset").clicked() {
                restart = true;
            }
            if ui.button("save EXR/PNG").clicked() {
                self.save();
            }
        });
        ui.label(egui::RichText::new("drag: orbit · right/middle or shift-drag: pan · wheel: zoom").small());
        if let Some(m) = &self.message {
            ui.colored_label(egui::Color32::from_rgb(255, 140, 90), m);
        }
        if restart {
            self.restart();
        }
    }

    pub(super) fn apply_samples(&mut self, restart: &mut bool) {
        match parse_samples(&self.samples_text) {
            Ok(s) => {
                let old = std::mem::replace(&mut self.samples, s);
                if let Method::Single(t) = self.method {
                    if !self.samples.iter().any(|x| x.0 == t) {
                        self.method = Method::Optimal;
                    }
                }
                if self.settings().validate().is_err() {
                    self.samples = old;
                    self.message = Some("this technique set cannot run".into());
                } else {
                    self.mode = Mode::Image;
                    *restart = true;
                }
            }
            Err(e) => self.message = Some(format!("{e:#}")),
        }
    }

    pub(super) fn plot(&self, ui: &mut egui::Ui) {
        use egui_plot::{Legend, Line, Plot, PlotPoints};
        let note = if self.orbit.moved() { " (camera moved: the reference no longer matches; reset the view to compare)" } else { "" };
        ui.label(format!("relMSE against render time (log10 both){note}"));
        Plot::new("relmse").legend(Legend::default()).x_axis_label("log10 seconds").y_axis_label("log10 relMSE").show(ui, |p| {
            for c in &self.curves {
                let pts: Vec<[f64; 2]> = c.points.iter().filter(|q| q[0] > 0.0 && q[1] > 0.0).map(|q| [q[0].log10(), q[1].log10()]).collect();
                p.line(Line::new(c.label.clone(), PlotPoints::from(pts)));
            }
        });
    }

    pub(super) fn image_panel(&mut self, ui: &mut egui::Ui) {
        let Some(tex) = &self.texture else {
            ui.label("compiling kernels…");
            return;
        };
        let avail = ui.available_size();
        let aspect = self.width as f32 / self.height as f32;
        let size = if avail.x / avail.y > aspect { egui::vec2(avail.y * aspect, avail.y) } else { egui::vec2(avail.x, avail.x / aspect) };
        let resp = ui.centered_and_justified(|ui| ui.add(egui::Image::new((tex.id(), size)).sense(egui::Sense::click_and_drag()))).inner;
        let mut moved = false;
        let d = resp.drag_delta();
        let shift = ui.input(|i| i.modifiers.shift);
        if d != egui::Vec2::ZERO {
            if resp.dragged_by(egui::PointerButton::Primary) && !shift {
                self.orbit.yaw -= d.x * 0.005;
                self.orbit.pitch = (self.orbit.pitch - d.y * 0.005).clamp(-1.5, 1.5);
                moved = true;
            } else if resp.dragged() {
                let c = self.orbit.camera();
                let k = self.orbit.distance * 2.0 / size.y.max(1.0);
                self.orbit.target += (-c.right() * d.x + c.up * d.y) * k;
                moved = true;
            }
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.orbit.distance = (self.orbit.distance * (-scroll * 0.002).exp()).max(1e-4);
                moved = true;
            }
        }
        if resp.double_clicked() {
            self.orbit = Orbit::new(self.scene.camera, self.scene);
            moved = true;
        }
        if moved {
            self.restart();
        }
    }

    /// The render's size, and the requested one when the device made it smaller.
    pub(super) fn size_label(&self) -> String {
        let (w, h) = self.requested;
        if (self.width, self.height) == (w, h) {
            format!("{w}x{h}")
        } else {
            let note = if self.reference.is_some() { "; no error curve" } else { "" };
            format!("{}x{} (of {w}x{h}: the device binds at most {} MiB{note})", self.width, self.height, self.renderer.buffer_limit() >> 20)
        }
    }

    /// " · adaptive allocation", with the last choice's predicted gain and
    /// whether it kept the set's counts (`RenderJob::allocation_gain`).
    fn allocation_label(&self) -> String {
        match self.run.as_ref().filter(|r| r.settings.allocation.is_adaptive()).map(|r| r.allocation_gain()) {
            None => String::new(),
            Some(Some((Some(g), true))) => format!(" · adaptive allocation (predicted gain {g:.2}: the set's counts kept)"),
            Some(Some((Some(g), false))) => format!(" · adaptive allocation (predicted gain {g:.2})"),
            Some(_) => " · adaptive allocation".to_string(),
        }
    }

    pub(super) fn status(&self) -> String {
        let spp = self.run.as_ref().map(|r| r.spp_done).unwrap_or(0);
        let band = self.run.as_ref().map(|r| r.wall_seconds).unwrap_or(0.0);
        format!(
            "{} spp · {:.2} Msamples/s · {:.1} s rendering ({:.1} s since start) · {} · {}{} · adapter {} ({:?})",
            spp,
            self.samples_per_s / 1e6,
            band,
            self.started.elapsed().as_secs_f64(),
            self.size_label(),
            self.method_label(),
            self.allocation_label(),
            self.gpu.info.name,
            self.gpu.info.backend
        )
    }
}

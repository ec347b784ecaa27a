//! The menu bar: File, Edit, View, Solve, Help, and the progress of background work.

use crate::app::*;

impl AnnotatorApp {
    pub(in crate::app) fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open…  (Ctrl+O)").clicked() {
                    ui.close();
                    match rfd::FileDialog::new()
                        .add_filter(
                            "project or video",
                            &[
                                "json", "mp4", "mkv", "webm", "avi", "mov", "mpg", "mpeg", "ts",
                            ],
                        )
                        .pick_file()
                    {
                        Some(path) => self.open_path(&path),
                        None => self.prompt(PromptKind::Open),
                    }
                }
                ui.menu_button("Open recent", |ui| {
                    if self.recent.is_empty() {
                        ui.label("(none)");
                    }
                    for path in self.recent.clone() {
                        if ui.button(path.to_string_lossy()).clicked() {
                            ui.close();
                            self.open_path(&path);
                        }
                    }
                });
                if ui
                    .add_enabled(self.doc.is_some(), egui::Button::new("Add view…"))
                    .on_hover_text("Another camera's video of the same motion")
                    .clicked()
                {
                    ui.close();
                    self.pick_view_video();
                }
                ui.menu_button("Import detections", |ui| {
                    let can = self.doc.is_some() && !self.importing_detections();
                    if ui
                        .add_enabled(can, egui::Button::new("OpenPose JSON folder…"))
                        .on_hover_text("BODY_25 or BODY_25B, one file per frame (as Pose2Sim writes them), for the current actor in the view in front")
                        .clicked()
                    {
                        ui.close();
                        match rfd::FileDialog::new().pick_folder() {
                            Some(path) => self.import_detections(&path),
                            None => self.prompt(PromptKind::ImportDetections),
                        }
                    }
                    if ui
                        .add_enabled(can, egui::Button::new("COCO keypoints (JSON)…"))
                        .on_hover_text("COCO-style keypoint results (MediaPipe's, exported as COCO), for the current actor in the view in front")
                        .clicked()
                    {
                        ui.close();
                        match rfd::FileDialog::new()
                            .add_filter("COCO keypoint results", &["json"])
                            .pick_file()
                        {
                            Some(path) => self.import_detections(&path),
                            None => self.prompt(PromptKind::ImportDetections),
                        }
                    }
                });
                ui.separator();
                if ui
                    .add_enabled(self.doc.is_some(), egui::Button::new("Save  (Ctrl+S)"))
                    .clicked()
                {
                    ui.close();
                    self.save();
                }
                if ui
                    .add_enabled(
                        self.doc.is_some(),
                        egui::Button::new("Save as…  (Ctrl+Shift+S)"),
                    )
                    .clicked()
                {
                    ui.close();
                    self.prompt(PromptKind::SaveAs);
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    ui.close();
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("Edit", |ui| {
                let (can_undo, can_redo) = self
                    .doc
                    .as_ref()
                    .map_or((false, false), |d| (d.can_undo(), d.can_redo()));
                if ui
                    .add_enabled(can_undo, egui::Button::new("Undo  (Ctrl+Z)"))
                    .clicked()
                {
                    ui.close();
                    self.undo();
                }
                if ui
                    .add_enabled(can_redo, egui::Button::new("Redo  (Ctrl+Shift+Z)"))
                    .clicked()
                {
                    ui.close();
                    self.redo();
                }
            });
            ui.menu_button("Video", |ui| {
                let has_video = self.video.is_some() && self.doc.is_some();
                if ui
                    .add_enabled(
                        has_video && self.cut_detection.is_none(),
                        egui::Button::new("Detect shot cuts"),
                    )
                    .on_hover_text("Find the hard cuts of an edited clip; they replace the project's (undo takes them back).")
                    .clicked()
                {
                    ui.close();
                    self.detect_shot_cuts();
                }
                if ui
                    .add_enabled(self.doc.is_some(), egui::Button::new("Shot cut here  (X)"))
                    .clicked()
                {
                    ui.close();
                    self.toggle_shot_cut();
                }
                ui.separator();
                let mut network = self.use_network;
                if ui
                    .checkbox(&mut network, "Pose network")
                    .on_hover_text("After each solve, run the pose network on the video: its 2D joints on the frames between key-frames and its bone directions in the fit (as `solve` does; `solve --no-network` leaves it out)")
                    .changed()
                {
                    self.set_use_network(network);
                }
            });
            ui.menu_button("Export", |ui| {
                let ready = self.solution.is_some();
                for (label, kind) in [
                    ("BVH…", ExportKind::Bvh),
                    ("Joint positions (CSV)…", ExportKind::Joints),
                    ("Angles (CSV)…", ExportKind::Angles),
                    ("Cameras (JSON)…", ExportKind::Cameras),
                    ("Ergonomics summary (JSON)…", ExportKind::ErgonomicsSummary),
                    ("Overlay video (MP4)…", ExportKind::OverlayVideo),
                ] {
                    if ui.add_enabled(ready, egui::Button::new(label)).clicked() {
                        ui.close();
                        self.prompt(PromptKind::Export(kind));
                    }
                }
            });
            ui.menu_button("Help", |ui| {
                if ui.button("Shortcuts  (F1)").clicked() {
                    ui.close();
                    self.show_help = true;
                }
            });
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                if let Some(done) = self.overlay_export_progress() {
                    progress_bar(ui, done, "writing the overlay video");
                }
                if self.importing_detections() {
                    ui.spinner();
                    ui.label("importing detections…");
                }
                if let Some(done) = self.cut_detection_progress() {
                    if ui.small_button("Cancel").clicked()
                        && let Some(job) = &self.cut_detection
                    {
                        job.cancel();
                    }
                    progress_bar(ui, done, "detecting shot cuts");
                }
                if self.solver.is_busy() {
                    if ui.small_button("Cancel").clicked() {
                        self.solver.cancel();
                    }
                    match (self.solver.tracking_progress(), self.solver.network_progress()) {
                        (Some(done), _) => progress_bar(ui, done, "tracking the in-betweens"),
                        (None, Some(done)) => progress_bar(ui, done, "running the pose network"),
                        (None, None) => {
                            ui.spinner();
                            ui.label("solving…");
                        }
                    }
                } else if let Some((elapsed, stage)) = self.last_solve {
                    ui.weak(format!(
                        "{} in {:.0} ms",
                        match stage {
                            SolveStage::Quick => "re-fitted",
                            SolveStage::Full => "solved",
                            SolveStage::Tracked => "solved and tracked",
                            SolveStage::Network => "solved with the pose network",
                        },
                        elapsed.as_secs_f64() * 1e3
                    ));
                }
            });
        });
    }
}

/// A progress bar with what it measures, for the menu bar (laid out right to left).
pub(in crate::app) fn progress_bar(ui: &mut egui::Ui, done: f32, what: &str) {
    ui.add(
        egui::ProgressBar::new(done)
            .desired_width(120.0)
            .show_percentage(),
    );
    ui.label(what);
}

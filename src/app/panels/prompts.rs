//! The modal parts of the window: path prompts, the recovery and quit dialogs, the help and the start screen.

use crate::app::*;

impl AnnotatorApp {
    pub(in crate::app) fn prompt(&mut self, kind: PromptKind) {
        let folder = self
            .doc
            .as_ref()
            .and_then(|d| d.path.as_ref())
            .and_then(|p| p.parent().map(Path::to_path_buf))
            .unwrap_or_else(|| std::env::current_dir().unwrap_or_default());
        let name = match &kind {
            PromptKind::Open
            | PromptKind::LocateVideo
            | PromptKind::AddView
            | PromptKind::ImportDetections => String::new(),
            PromptKind::SaveAs => "clip.mocap.json".into(),
            PromptKind::Export(ExportKind::Bvh) => "motion.bvh".into(),
            PromptKind::Export(ExportKind::Joints) => "joints.csv".into(),
            PromptKind::Export(ExportKind::Angles) => "angles.csv".into(),
            PromptKind::Export(ExportKind::Cameras) => "cameras.json".into(),
            PromptKind::Export(ExportKind::ErgonomicsSummary) => "ergonomics.json".into(),
            PromptKind::Export(ExportKind::OverlayVideo) => "overlay.mp4".into(),
        };
        self.path_prompt = Some(PathPrompt {
            kind,
            text: folder.join(name).to_string_lossy().into_owned(),
        });
    }

    pub(in crate::app) fn finish_prompt(&mut self, kind: PromptKind, path: PathBuf) {
        match kind {
            PromptKind::Open => self.open_path(&path),
            PromptKind::LocateVideo => self.relocate_video(&path),
            PromptKind::AddView => self.add_view(&path),
            PromptKind::ImportDetections => self.import_detections(&path),
            PromptKind::SaveAs => self.save_as(&path),
            PromptKind::Export(e) => self.export(e, &path),
        }
    }

    pub(in crate::app) fn help_window(&mut self, ctx: &egui::Context) {
        let mut open = self.show_help;
        egui::Window::new("Shortcuts")
            .open(&mut open)
            .resizable(false)
            .show(ctx, |ui| {
                egui::Grid::new("shortcuts")
                    .num_columns(2)
                    .striped(true)
                    .show(ui, |ui| {
                        for (keys, what) in SHORTCUTS {
                            ui.monospace(*keys);
                            ui.label(*what);
                            ui.end_row();
                        }
                    });
            });
        self.show_help = open;
    }

    pub(in crate::app) fn modals(&mut self, ctx: &egui::Context) {
        if let Some(recovered) = self.recovery.clone() {
            egui::Modal::new(egui::Id::unique("recovery")).show(ctx, |ui| {
                ui.heading("Recover unsaved work?");
                ui.label("The program stopped before the last edits of this project were saved. They are in its autosave file.");
                ui.horizontal(|ui| {
                    if ui.button("Recover").clicked() {
                        if let Some(doc) = self.doc.as_mut() {
                            doc.recover(recovered.clone());
                        }
                        self.recovery = None;
                        self.request_solve(EditScope::Everything);
                        self.status = "Recovered the autosaved edits (Ctrl+Z undoes the recovery).".into();
                    }
                    if ui.button("Discard").clicked() {
                        self.recovery = None;
                    }
                });
            });
        }
        if let Some(mut prompt) = self.path_prompt.clone() {
            let title = match &prompt.kind {
                PromptKind::Open => "Open a project or a video".to_owned(),
                PromptKind::LocateVideo if self.front_view == MAIN_VIEW => {
                    "Where is the project's video?".to_owned()
                }
                PromptKind::LocateVideo => {
                    format!("Where is the video of view {:?}?", self.front_view)
                }
                PromptKind::AddView => "Add a view: the video of another camera".to_owned(),
                PromptKind::ImportDetections => {
                    "Import detections: an OpenPose JSON folder or a COCO keypoints file".to_owned()
                }
                PromptKind::SaveAs => "Save the project as".to_owned(),
                PromptKind::Export(_) => "Export to".to_owned(),
            };
            let mut done: Option<Option<PathBuf>> = None;
            egui::Modal::new(egui::Id::unique("path prompt")).show(ctx, |ui| {
                ui.heading(title);
                let edit =
                    ui.add(egui::TextEdit::singleline(&mut prompt.text).desired_width(480.0));
                if edit.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter)) {
                    done = Some(Some(PathBuf::from(&prompt.text)));
                }
                ui.horizontal(|ui| {
                    if ui.button("OK").clicked() {
                        done = Some(Some(PathBuf::from(&prompt.text)));
                    }
                    if ui.button("Browse…").clicked() {
                        let picked = match prompt.kind {
                            PromptKind::Open | PromptKind::LocateVideo | PromptKind::AddView => {
                                rfd::FileDialog::new().pick_file()
                            }
                            _ => rfd::FileDialog::new().save_file(),
                        };
                        if let Some(p) = picked {
                            prompt.text = p.to_string_lossy().into_owned();
                        }
                    }
                    if ui.button("Cancel").clicked() {
                        done = Some(None);
                    }
                });
            });
            match done {
                Some(Some(path)) => {
                    self.path_prompt = None;
                    self.finish_prompt(prompt.kind, path);
                }
                Some(None) => self.path_prompt = None,
                None => self.path_prompt = Some(prompt),
            }
        }
        if self.quit_prompt {
            egui::Modal::new(egui::Id::unique("quit")).show(ctx, |ui| {
                ui.heading("Save the changes before quitting?");
                ui.horizontal(|ui| {
                    if ui.button("Save").clicked() {
                        self.save();
                        if !self.doc.as_ref().is_some_and(Document::is_dirty) {
                            self.allow_close = true;
                            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                        }
                        self.quit_prompt = false;
                    }
                    if ui.button("Quit without saving").clicked() {
                        self.allow_close = true;
                        self.quit_prompt = false;
                        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                    }
                    if ui.button("Cancel").clicked() {
                        self.quit_prompt = false;
                    }
                });
            });
        }
    }

    pub(in crate::app) fn start_screen(&mut self, ui: &mut egui::Ui) {
        ui.vertical_centered(|ui| {
            ui.add_space(80.0);
            ui.heading("mocap-annotator");
            ui.label("Turn monocular video into 3D human motion.");
            ui.add_space(20.0);
            if ui.button("Open a project or a video…").clicked() {
                match rfd::FileDialog::new().pick_file() {
                    Some(path) => self.open_path(&path),
                    None => self.prompt(PromptKind::Open),
                }
            }
            ui.add_space(12.0);
            ui.label("…or drop a file on this window.");
            if !self.recent.is_empty() {
                ui.add_space(20.0);
                ui.label("Recent:");
                for path in self.recent.clone() {
                    if ui.link(path.to_string_lossy()).clicked() {
                        self.open_path(&path);
                    }
                }
            }
        });
    }
}

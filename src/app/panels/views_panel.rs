//! The views' part of the tools panel (spec "several views"): which view is in front (1–9),
//! adding and removing views, the time offset of the view in front, and the check of the
//! offsets against the first view.

use crate::app::*;

impl AnnotatorApp {
    /// Asks for another view's video (the system's file dialog, else a path prompt).
    pub(in crate::app) fn pick_view_video(&mut self) {
        match rfd::FileDialog::new()
            .add_filter(
                "video",
                &["mp4", "mkv", "webm", "avi", "mov", "mpg", "mpeg", "ts"],
            )
            .pick_file()
        {
            Some(path) => self.add_view(&path),
            None => self.prompt(PromptKind::AddView),
        }
    }

    pub(in crate::app) fn views_section(&mut self, ui: &mut egui::Ui, project: &Project) {
        let ids = self.view_ids();
        ui.horizontal_wrapped(|ui| {
            ui.label("View:");
            for (i, id) in ids.iter().enumerate() {
                let name = if id == MAIN_VIEW { "main" } else { id.as_str() };
                let selected = *id == self.front_view;
                let label = ui
                    .selectable_label(selected, name)
                    .on_hover_text(format!("Bring this view to the front ({})", i + 1));
                if label.clicked() {
                    self.set_front_view(id);
                }
            }
            if ui
                .small_button("+")
                .on_hover_text("Add a view: another camera's video of the same motion")
                .clicked()
            {
                self.pick_view_video();
            }
        });
        let front = self.front_view.clone();
        let Some(view) = project.view(&front) else {
            return;
        };
        let written = view.time_offset_s.unwrap_or(0.0);
        let fps = ViewClock::of_view(project, &front).map_or(25.0, |c| c.fps);
        let mut offset = written;
        let response = ui
            .horizontal(|ui| {
                ui.label("starts at");
                ui.add(
                    egui::DragValue::new(&mut offset)
                        .speed(1.0 / fps)
                        .range(-3600.0..=3600.0)
                        .fixed_decimals(3)
                        .suffix(" s"),
                )
            })
            .inner
            .on_hover_text(
                "When this view's first frame was taken, on the first view's clock: find the same \
                 instant (a clap, a ball contact) in both views",
            );
        if offset != written {
            let merge = response.dragged() && !response.drag_started();
            self.set_view_offset(&front, offset, merge);
        }
        ui.horizontal(|ui| {
            let checking = self.is_checking_offsets();
            if ui
                .add_enabled(!checking, egui::Button::new("Check the offset"))
                .on_hover_text(
                    "Compare this view's clicks with the first view's at every offset within ±1 s",
                )
                .clicked()
            {
                self.check_view_offsets();
            }
            if checking {
                ui.spinner();
            }
            if ui
                .button("Remove view")
                .on_hover_text("Remove this view with its key-frames (Ctrl+Z brings it back)")
                .clicked()
            {
                self.remove_front_view();
            }
        });
        let finding = self
            .offset_findings
            .iter()
            .find(|c| c.view == front)
            .cloned();
        if let Some(check) = finding {
            let ((current, distance), (best, best_distance)) = (check.current, check.best);
            if (current - written).abs() > 1e-9 {
                ui.weak("(checked at another offset: check again)");
            } else if check.is_doubtful(fps) {
                ui.colored_label(
                    Color32::from_rgb(255, 170, 80),
                    format!(
                        "{best:.3} s fits better ({best_distance:.1} px against {distance:.1} px \
                         from the first view's epipolar lines)"
                    ),
                );
                if ui.button(format!("Use {best:.3} s")).clicked() {
                    self.set_view_offset(&front, best, false);
                }
            } else {
                ui.weak(format!(
                    "The offset fits: {distance:.1} px from the first view's epipolar lines."
                ));
            }
        }
    }
}

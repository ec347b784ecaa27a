//! The 3D view's panel: the orbit camera driven by the mouse, its scene drawn by the same pipelines as the video view.

use crate::app::*;

impl AnnotatorApp {
    pub(in crate::app) fn view_3d(&mut self, ui: &mut egui::Ui) {
        let size = ui.available_size();
        let (rect, response) = ui.allocate_exact_size(size, Sense::click_and_drag());
        let Some(doc) = &self.doc else { return };
        if response.dragged_by(PointerButton::Primary) && !ui.input(|i| i.modifiers.shift) {
            let d = response.drag_delta();
            self.orbit.rotate(f64::from(d.x), f64::from(d.y));
        } else if response.dragged() {
            let d = response.drag_delta();
            self.orbit.pan(f64::from(d.x), f64::from(d.y));
            self.orbit_follows = false;
        }
        if response.double_clicked() {
            self.orbit_follows = true;
        }
        // Follow the actors: orbit their mean pelvis in this frame.
        if self.orbit_follows
            && let Some(solution) = &self.solution
        {
            let pelvises: Vec<nalgebra::Point3<f64>> = solution
                .actors
                .iter()
                .filter_map(|a| a.joints(self.frame as usize))
                .map(|j| j[Joint::Pelvis.index()])
                .collect();
            if !pelvises.is_empty() {
                let mean = pelvises
                    .iter()
                    .fold(nalgebra::Vector3::zeros(), |s, p| s + p.coords)
                    / pelvises.len() as f64;
                self.orbit.target = nalgebra::Point3::from(mean);
            }
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta().y);
            if scroll.abs() > 0.0 {
                self.orbit.zoom(f64::from((-scroll / 300.0).exp()));
            }
        }
        let ppp = ui.ctx().pixels_per_point();
        let physical = [
            f64::from(rect.width() * ppp),
            f64::from(rect.height() * ppp),
        ];
        let image = self.clip.map_or([1920.0, 1080.0], |c| {
            [f64::from(c.width), f64::from(c.height)]
        });
        let primitives = view3d_primitives(
            &self.orbit,
            physical,
            &doc.project,
            self.solution.as_deref(),
            self.frame,
            image,
            self.clip.map_or(25.0, |c| c.fps),
        );
        let scene = ViewScene {
            viewport_px: [physical[0] as f32, physical[1] as f32],
            transform: ViewTransform::identity(),
            image_px: [physical[0] as f32, physical[1] as f32],
            frame: None,
            background: [0.1, 0.11, 0.13, 1.0],
            primitives,
        };
        ui.painter()
            .rect_filled(rect, 0.0, Color32::from_rgb(26, 28, 33));
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            ViewCallback {
                view_id: VIEW_3D,
                scene,
                late: None,
            },
        ));
        ui.painter_at(rect).text(
            rect.left_top() + Vec2::new(6.0, 4.0),
            egui::Align2::LEFT_TOP,
            "drag: orbit   Shift+drag: pan   wheel: zoom   double-click: follow",
            egui::FontId::proportional(12.0),
            Color32::GRAY,
        );
    }
}

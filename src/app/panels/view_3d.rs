//! The 3D view's panel: the orbit camera driven by the mouse, its scene drawn by the same
//! pipelines as the video view. On a key-frame a joint can be dragged in 3D (the paper's
//! last step, spec "joints placed in 3D"): it stays on its click's line of sight, so the drag
//! sets its depth, and with Alt it turns about its parent joint at its bone's length; the
//! edit is the joint's `position_m`, which the next solve keeps.

use crate::app::*;

impl AnnotatorApp {
    pub(in crate::app) fn view_3d(&mut self, ui: &mut egui::Ui) {
        let size = ui.available_size();
        let (rect, response) = ui.allocate_exact_size(size, Sense::click_and_drag());
        if self.doc.is_none() {
            return;
        }
        self.last_view_3d = Some(rect);
        let ppp = ui.ctx().pixels_per_point();
        let (shift, alt) = ui.input(|i| (i.modifiers.shift, i.modifiers.alt));
        if response.drag_started_by(PointerButton::Primary) && !shift {
            let origin = ui.input(|i| i.pointer.press_origin());
            self.joint_drag_3d = origin.and_then(|at| self.joint_at_3d(rect, ppp, at));
        }
        if !response.dragged() && !response.drag_stopped() {
            self.joint_drag_3d = None;
        }
        let dragging_joint =
            self.joint_drag_3d.is_some() && response.dragged_by(PointerButton::Primary);
        if dragging_joint {
            if let Some(at) = response.interact_pointer_pos() {
                self.drag_joint_3d(rect, ppp, at, alt, !response.drag_started());
            }
        } else if response.dragged_by(PointerButton::Primary) && !shift {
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
        let Some(doc) = &self.doc else { return };
        let physical = viewport_px(rect, ppp);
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
            "drag: orbit   Shift+drag: pan   wheel: zoom   double-click: follow\n\
             key-frame joint: drag = depth   Alt+drag = about its parent",
            egui::FontId::proportional(12.0),
            Color32::GRAY,
        );
    }

    /// Where a world point is drawn in the 3D view, in screen points (its last drawing).
    pub fn view_3d_point_on_screen(&self, point: &nalgebra::Point3<f64>, ppp: f32) -> Option<Pos2> {
        let rect = self.last_view_3d?;
        let p = self.orbit.camera(viewport_px(rect, ppp))?.project(point)?;
        Some(rect.min + Vec2::new(p.x as f32, p.y as f32) / ppp)
    }

    /// The clicked joint of the current key-frame drawn nearest to `at` in the 3D view (within
    /// the pick radius), with its depth in the view's camera.
    fn joint_at_3d(&self, rect: Rect, ppp: f32, at: Pos2) -> Option<JointDrag3d> {
        let (doc, solution) = (self.doc.as_ref()?, self.solution.as_ref()?);
        let keyframe = doc.project.keyframe(self.frame)?;
        let view = self.orbit.camera(viewport_px(rect, ppp))?;
        let mut best: Option<(f32, JointDrag3d)> = None;
        for actor in &solution.actors {
            let (Some(marks), Some(joints)) = (
                keyframe.actors.get(&actor.actor_id),
                actor.joints(self.frame as usize),
            ) else {
                continue;
            };
            for (joint, _) in marks.marked_joints() {
                let point = joints[joint.index()];
                let Some(p) = view.project(&point) else {
                    continue;
                };
                let on_screen = rect.min + Vec2::new(p.x as f32, p.y as f32) / ppp;
                let distance = on_screen.distance(at);
                if distance <= PICK_RADIUS_PT && best.as_ref().is_none_or(|(d, _)| distance < *d) {
                    let drag = JointDrag3d {
                        actor: actor.actor_id.clone(),
                        joint,
                        depth_m: view.point_in_camera(&point).z,
                    };
                    best = Some((distance, drag));
                }
            }
        }
        best.map(|(_, drag)| drag)
    }

    /// Moves the dragged joint to where the pointer `at` is, at its depth in the 3D view's
    /// camera, then onto its click's line of sight (with `alt`, onto the sphere of its
    /// bone's length about its parent), and records it as its `position_m`.
    fn drag_joint_3d(&mut self, rect: Rect, ppp: f32, at: Pos2, alt: bool, merge: bool) {
        let Some(drag) = self.joint_drag_3d.clone() else {
            return;
        };
        let (Some(doc), Some(solution)) = (self.doc.as_ref(), self.solution.as_ref()) else {
            return;
        };
        let Some(view) = self.orbit.camera(viewport_px(rect, ppp)) else {
            return;
        };
        let pixel = (at - rect.min) * ppp;
        let ray = view.ray_in_world(&nalgebra::Point2::new(
            f64::from(pixel.x),
            f64::from(pixel.y),
        ));
        let along = ray.dot(&view.optical_axis_in_world());
        if along <= 1e-6 {
            return;
        }
        let dragged = view.centre_in_world() + ray * (drag.depth_m / along);
        let Some(actor) = solution.actors.iter().find(|a| a.actor_id == drag.actor) else {
            return;
        };
        let frame = self.frame;
        let placed = if alt {
            let Some(joints) = actor.joints(frame as usize) else {
                return;
            };
            let Some(bone) = crate::body::Bone::ending_at(drag.joint) else {
                return;
            };
            let parent = joints[bone.joints().0.index()];
            let length = actor.fit.lengths.get(bone);
            let Some(direction) = (dragged - parent).try_normalize(1e-9) else {
                return;
            };
            parent + direction * length
        } else {
            let click = doc
                .project
                .keyframe(frame)
                .and_then(|k| k.actors.get(&drag.actor))
                .and_then(|m| m.joint(drag.joint))
                .and_then(|m| m.px);
            let camera = solution.cameras.get(frame as usize).map(|c| c.camera);
            match (click, camera) {
                // On its click's line of sight: the click stays its 2D target.
                (Some(px), Some(camera)) => {
                    let centre = camera.centre_in_world();
                    let Some(sight) = camera
                        .ray_in_world(&nalgebra::Point2::new(px[0], px[1]))
                        .try_normalize(1e-12)
                    else {
                        return;
                    };
                    centre + sight * (dragged - centre).dot(&sight).max(0.1)
                }
                // A joint placed without a click moves freely in the view's plane.
                _ => dragged,
            }
        };
        if !placed.coords.iter().all(|v| v.is_finite()) {
            return;
        }
        let position = [placed.x, placed.y, placed.z];
        let (actor_id, joint) = (drag.actor.clone(), drag.joint);
        self.apply_edit(
            EditScope::Joints {
                frame,
                actor: actor_id.clone(),
            },
            merge,
            |p| {
                tools::place_joint_in_3d(p, frame, &actor_id, joint, Some(position));
            },
        );
    }
}

/// The 3D view's size in physical pixels: its virtual camera's image.
fn viewport_px(rect: Rect, ppp: f32) -> [f64; 2] {
    [
        f64::from(rect.width() * ppp),
        f64::from(rect.height() * ppp),
    ]
}

//! The video view: the frame and the overlay drawn by the project's pipelines in a paint callback, the marks picked, dragged and placed, zoom and pan.

use crate::app::*;

impl AnnotatorApp {
    pub(in crate::app) fn video_view(&mut self, ui: &mut egui::Ui) {
        let size = ui.available_size();
        let (rect, response) = ui.allocate_exact_size(size, Sense::click_and_drag());
        self.last_viewport = Some(rect);
        let Some(doc) = &self.doc else {
            ui.painter().rect_filled(rect, 0.0, Color32::from_gray(24));
            return;
        };
        let mut transform = self.transform_for(rect);
        let to_view = |p: Pos2| [p.x - rect.min.x, p.y - rect.min.y];

        // Zoom about the cursor, pan with the middle or right button.
        if let Some(hover) = response.hover_pos() {
            let scroll = ui.input(|i| i.smooth_scroll_delta().y);
            let zoom = ui.input(|i| i.zoom_delta());
            let factor = zoom * (scroll / 400.0).exp();
            if (factor - 1.0).abs() > 1e-4 {
                transform = transform.zoomed_about(to_view(hover), factor);
                self.view = Some(transform);
            }
        }
        if response.dragged_by(PointerButton::Middle)
            || response.dragged_by(PointerButton::Secondary)
        {
            let d = response.drag_delta();
            transform.offset[0] += d.x;
            transform.offset[1] += d.y;
            self.view = Some(transform);
        }
        let image_of = |p: Pos2| {
            let q = transform.viewport_to_image(to_view(p));
            [f64::from(q[0]), f64::from(q[1])]
        };
        let pick_radius = f64::from(PICK_RADIUS_PT / transform.scale);
        let aspect = self.pixel_aspect();
        // The frame of the view in front shown now (none where it was not filming).
        let front_view = self.front_view.clone();
        let front_frame = self.front_frame();
        let shown = front_frame.map(|frame| ViewFrame::new(&front_view, frame));

        // Dragging a mark; a click places or selects.
        if response.drag_started_by(PointerButton::Primary)
            && let Some(p) = response.interact_pointer_pos()
        {
            self.dragging = shown.and_then(|at| {
                tools::nearest_mark(&doc.project, at, image_of(p), pick_radius, aspect)
            });
            if let Some(mark) = &self.dragging {
                self.selected = Some(mark.clone());
            }
        }
        if response.dragged_by(PointerButton::Primary)
            && let (Some(mark), Some(p)) = (self.dragging.clone(), response.interact_pointer_pos())
        {
            let merge = !response.drag_started();
            self.drag_mark_to(&mark, image_of(p), merge);
        }
        if response.drag_stopped() && self.dragging.take().is_some() {
            self.autosave_now();
        }
        if response.clicked_by(PointerButton::Primary)
            && let Some(p) = response.interact_pointer_pos()
        {
            self.click_at_image(image_of(p), pick_radius);
        }

        // The frame and overlay, drawn by the project's pipelines.
        let Some(doc) = &self.doc else { return };
        let ppp = ui.ctx().pixels_per_point();
        let image = self
            .front_clip()
            .map_or([1920.0, 1080.0], |c| [c.width as f32, c.height as f32]);
        let mut primitives = match shown {
            Some(at) => overlay_primitives(
                &doc.project,
                self.solution.as_deref(),
                at,
                self.frame,
                &OverlayStyle::default(),
            ),
            None => Vec::new(),
        };
        let solution_primitives = primitives.len();
        // The floor tool's live preview.
        if self.tool == Tool::Floor && !self.pending_corners.is_empty() {
            let color = crate::scene::colors::FLOOR_COLOR;
            let mut points: Vec<[f32; 2]> = self
                .pending_corners
                .iter()
                .map(|c| [c[0] as f32, c[1] as f32])
                .collect();
            if let Some(hover) = response.hover_pos() {
                let q = image_of(hover);
                points.push([q[0] as f32, q[1] as f32]);
            }
            for w in points.windows(2) {
                primitives.push(Primitive::line(w[0], w[1], 2.0, color));
            }
            for p in &points {
                primitives.push(Primitive::disc(*p, 8.0, color));
            }
        }
        if let Some(MarkRef::Joint { actor, joint }) = &self.selected
            && let Some(at) = shown
            && let Some(px) = tools::actor_marks(&doc.project, at, actor)
                .and_then(|m| m.joints.get(joint.name()))
                .and_then(|m| m.px)
        {
            primitives.push(Primitive::ring(
                [px[0] as f32, px[1] as f32],
                24.0,
                crate::scene::colors::HIGHLIGHT_COLOR,
            ));
        }
        let frame = self
            .video
            .as_ref()
            .filter(|_| front_frame.is_some())
            .and_then(|v| {
                let (f, reduction, image) = v.shown.as_ref()?;
                Some((
                    frame_texture_key(v.serial, *f, *reduction),
                    Arc::clone(image),
                ))
            });
        // The frames asked for from now on: no larger than the view shows them.
        let [scale_x, scale_y] = transform.scaled(ppp).scales();
        self.display_reduction = display_reduction(scale_x.max(scale_y));
        let scene = ViewScene {
            viewport_px: [rect.width() * ppp, rect.height() * ppp],
            transform: transform.scaled(ppp),
            image_px: image,
            frame,
            background: [0.08, 0.08, 0.09, 1.0],
            primitives,
        };
        // While the newest edit has no answer yet, the frame may draw the one that arrives
        // while it is being drawn.
        let wanted = self.solver.wanted();
        let late =
            (self.answered_generation != wanted && self.solver.is_busy() && front_frame.is_some())
                .then_some(())
                .and(self.requested_project.clone())
                .map(|project| LateOverlay {
                    answer: self.solver.latest_answer(),
                    generation: wanted,
                    project,
                    view: front_view.clone(),
                    frame: front_frame.unwrap_or(self.frame),
                    main_frame: self.frame,
                    extras: scene.primitives[solution_primitives..].to_vec(),
                    drawn: Arc::clone(&self.late_drawn),
                    frame_nr: ui.ctx().cumulative_frame_nr(),
                });
        ui.painter().rect_filled(rect, 0.0, Color32::from_gray(20));
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            ViewCallback {
                view_id: VIDEO_VIEW,
                scene,
                late,
            },
        ));
        // Corner numbers and the hovered joint's reprojection error, as text.
        let painter = ui.painter_at(rect);
        if let Some(keyframe) = shown.and_then(|at| doc.project.keyframe_at(at)) {
            for mark in &keyframe.floor {
                for (i, c) in mark.corners_px.iter().enumerate() {
                    let p = transform.image_to_viewport([c[0] as f32, c[1] as f32]);
                    painter.text(
                        rect.min + Vec2::new(p[0] + 8.0, p[1] - 8.0),
                        egui::Align2::LEFT_BOTTOM,
                        i.to_string(),
                        egui::FontId::proportional(15.0),
                        Color32::from_rgb(255, 220, 30),
                    );
                }
            }
        }
        if let (Some(hover), Some(solution)) = (response.hover_pos(), &self.solution) {
            let q = image_of(hover);
            // (The reprojection errors and traces are the first view's.)
            let on_main = front_view == MAIN_VIEW;
            let text = if on_main
                && let Some(MarkRef::Joint { actor, joint }) =
                    tools::nearest_mark(&doc.project, self.frame, q, pick_radius, aspect)
                && let Some(fit) = solution.actors.iter().find(|a| a.actor_id == actor)
                && let Some(k) = fit.fit.keyframes.iter().find(|k| k.frame == self.frame)
                && let Some(error) = k.reprojection_px[joint.index()]
            {
                Some(format!(
                    "{} ({actor}): clicked, {error:.1} px",
                    joint.name()
                ))
            } else if on_main {
                hovered_joint_text(solution, self.frame as usize, q, pick_radius, aspect)
            } else {
                None
            };
            if let Some(text) = text {
                painter.text(
                    hover + Vec2::new(14.0, 14.0),
                    egui::Align2::LEFT_TOP,
                    text,
                    egui::FontId::proportional(14.0),
                    Color32::WHITE,
                );
            }
        }
        let frame_text = match (&self.video, front_frame) {
            (Some(v), _) if v.error.is_some() => v.error.clone().unwrap_or_default(),
            (Some(v), _) if v.info.is_none() => "opening the video…".into(),
            (_, None) => format!("view {front_view:?} was not filming at this instant"),
            (None, _) => "no video: annotations only".into(),
            _ => String::new(),
        };
        if !frame_text.is_empty() {
            painter.text(
                rect.left_top() + Vec2::new(8.0, 8.0),
                egui::Align2::LEFT_TOP,
                frame_text,
                egui::FontId::proportional(14.0),
                Color32::LIGHT_GRAY,
            );
        }
        // With several views: which one is in front, and its own frame.
        if self
            .doc
            .as_ref()
            .is_some_and(|d| !d.project.views.is_empty())
        {
            let name = if front_view == MAIN_VIEW {
                "main"
            } else {
                front_view.as_str()
            };
            let text = match front_frame {
                Some(frame) => format!("view {name} · its frame {frame}"),
                None => format!("view {name}"),
            };
            painter.text(
                rect.right_top() + Vec2::new(-8.0, 8.0),
                egui::Align2::RIGHT_TOP,
                text,
                egui::FontId::proportional(15.0),
                Color32::WHITE,
            );
        }
    }
}

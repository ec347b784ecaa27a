//! The timeline: key-frames, shot cuts, the in-betweens' quality strip (an amber dot over a
//! key-frame whose fit left a bone's side in depth uncertain), scrubbing and playback controls.

use crate::app::*;

impl AnnotatorApp {
    pub(in crate::app) fn timeline(&mut self, ui: &mut egui::Ui) {
        let Some(clip) = self.clip else {
            ui.label("No clip.");
            return;
        };
        let last = clip.frame_count.saturating_sub(1).max(1);
        ui.horizontal(|ui| {
            if ui
                .button(if self.playback.is_some() {
                    "Pause"
                } else {
                    "Play"
                })
                .clicked()
            {
                self.toggle_playback();
            }
            let mut speed_index = self.speed_index;
            egui::ComboBox::from_id_salt("playback speed")
                .width(56.0)
                .selected_text(describe_speed(self.playback_speed()))
                .show_ui(ui, |ui| {
                    for (i, speed) in SPEEDS.iter().enumerate() {
                        ui.selectable_value(&mut speed_index, i, describe_speed(*speed));
                    }
                })
                .response
                .on_hover_text("Playback speed (- and =)");
            if speed_index != self.speed_index {
                self.set_speed_index(speed_index);
            }
            let mut looping = self.loop_playback;
            if ui
                .checkbox(&mut looping, "Loop")
                .on_hover_text("Play the current shot over and over (L)")
                .changed()
            {
                self.set_loop_playback(looping);
            }
            ui.label(format!(
                "frame {} / {}   {:.2} s",
                self.frame,
                last,
                self.frame as f64 / clip.fps.max(1e-9)
            ));
            if let Some(doc) = &self.doc {
                let keys = doc
                    .project
                    .keyframes
                    .iter()
                    .filter(|k| k.view_id() == self.front_view)
                    .count();
                let noun = if keys == 1 { "key-frame" } else { "key-frames" };
                if doc.project.views.is_empty() {
                    ui.weak(format!("{keys} {noun}"));
                } else {
                    ui.weak(format!("{keys} {noun} in view {:?}", self.front_view));
                }
                let shots = Shots::of_project(&doc.project, clip.frame_count);
                if shots.count() > 1 {
                    let shot = shots.shot_of(self.frame);
                    let range = shots.range(shot);
                    ui.weak(format!(
                        "shot {} of {} (frames {}–{})",
                        shot + 1,
                        shots.count(),
                        range.start,
                        range.end.saturating_sub(1)
                    ));
                }
            }
        });
        let Some(doc) = &self.doc else { return };
        let height = 46.0;
        let (rect, response) = ui.allocate_exact_size(
            Vec2::new(ui.available_width(), height),
            Sense::click_and_drag(),
        );
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 2.0, Color32::from_gray(32));
        let x_of = |f: f64| rect.left() + (f / last as f64) as f32 * rect.width();
        // The quality strip: each key-frame's mean reprojection error, green to red.
        let strip = Rect::from_min_max(
            Pos2::new(rect.left(), rect.bottom() - 10.0),
            rect.right_bottom(),
        );
        painter.rect_filled(strip, 0.0, Color32::from_gray(55));
        let quality_color = |t: f32| {
            let t = t.clamp(0.0, 1.0);
            Color32::from_rgb((60.0 + 195.0 * t) as u8, (200.0 - 150.0 * t) as u8, 60)
        };
        let solution = self.solution.clone();
        if let Some(solution) = &solution {
            // The in-betweens' quality, worked out once per solution (not every repaint).
            if !self
                .inbetween_quality
                .as_ref()
                .is_some_and(|(of, _)| Arc::ptr_eq(of, solution))
            {
                self.inbetween_quality =
                    Some((Arc::clone(solution), inbetween_quality_steps(solution)));
            }
            let steps = self
                .inbetween_quality
                .as_ref()
                .map(|(_, steps)| steps.as_slice())
                .unwrap_or_default();
            let frame_count = steps.len();
            let mut run: Option<(usize, u8)> = None;
            for frame in 0..=frame_count {
                let step = steps.get(frame).copied().flatten();
                let same = matches!((run, step), (Some((_, a)), Some(b)) if a == b);
                if same {
                    continue;
                }
                if let Some((start, level)) = run.take() {
                    painter.rect_filled(
                        Rect::from_min_max(
                            Pos2::new(x_of(start as f64 - 0.5), strip.top() + 3.0),
                            Pos2::new(x_of(frame as f64 - 0.5), strip.bottom()),
                        ),
                        0.0,
                        quality_color(f32::from(level) / 7.0),
                    );
                }
                run = step.map(|s| (frame, s));
            }
            for actor in &solution.actors {
                for k in &actor.fit.keyframes {
                    let errors: Vec<f64> = k.reprojection_px.iter().flatten().copied().collect();
                    if errors.is_empty() {
                        continue;
                    }
                    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
                    let color = quality_color(((mean - 2.0) / 10.0) as f32);
                    let x = x_of(k.frame as f64);
                    painter.rect_filled(
                        Rect::from_min_max(
                            Pos2::new(x - 3.0, strip.top()),
                            Pos2::new(x + 3.0, strip.bottom()),
                        ),
                        0.0,
                        color,
                    );
                    // Sides the fit could not settle: an amber dot above the tick.
                    if !k.guessed.is_empty() {
                        painter.circle_filled(
                            Pos2::new(x, strip.top() - 4.0),
                            3.0,
                            Color32::from_rgb(255, 140, 0),
                        );
                    }
                }
            }
        }
        // Shot cuts: a dashed line across the timeline just before the frame that begins a
        // new shot.
        for &cut in doc.project.shot_cuts() {
            let x = x_of(cut as f64 - 0.5);
            painter.add(egui::Shape::dashed_line(
                &[Pos2::new(x, rect.top()), Pos2::new(x, rect.bottom())],
                egui::Stroke::new(2.0, Color32::from_rgb(240, 120, 220)),
                4.0,
                3.0,
            ));
        }
        // Key-frame markers of the view in front per actor (a row each), floor marks in
        // yellow on top, all on the first view's clock; the other views' key-frames as grey
        // ticks at the bottom.
        let actor_count = doc.project.actors.len().max(1);
        let clocks: std::collections::BTreeMap<&str, ViewClock> = doc
            .project
            .views
            .iter()
            .filter_map(|v| Some((v.id.as_str(), ViewClock::of_view(&doc.project, &v.id)?)))
            .collect();
        for keyframe in &doc.project.keyframes {
            let main_frame = if keyframe.is_main_view() {
                keyframe.frame as f64
            } else {
                match clocks.get(keyframe.view_id()) {
                    Some(clock) => clock.main_frame(keyframe.frame) as f64,
                    None => continue,
                }
            };
            let x = x_of(main_frame);
            if keyframe.view_id() != self.front_view {
                painter.line_segment(
                    [
                        Pos2::new(x, rect.bottom() - 6.0),
                        Pos2::new(x, rect.bottom() - 1.0),
                    ],
                    egui::Stroke::new(2.0, Color32::from_gray(150)),
                );
                continue;
            }
            if !keyframe.floor.is_empty() {
                painter.line_segment(
                    [
                        Pos2::new(x, rect.top() + 2.0),
                        Pos2::new(x, rect.top() + 8.0),
                    ],
                    egui::Stroke::new(3.0, Color32::from_rgb(255, 217, 25)),
                );
            }
            for (i, actor) in doc.project.actors.iter().enumerate() {
                if keyframe.actors.contains_key(&actor.id) {
                    let row_h = (height - 22.0) / actor_count as f32;
                    let y0 = rect.top() + 10.0 + row_h * i as f32;
                    painter.line_segment(
                        [Pos2::new(x, y0), Pos2::new(x, y0 + row_h - 1.0)],
                        egui::Stroke::new(3.0, to_color32(actor_color(&doc.project, i))),
                    );
                }
            }
        }
        let x = x_of(self.frame as f64);
        painter.line_segment(
            [Pos2::new(x, rect.top()), Pos2::new(x, rect.bottom())],
            egui::Stroke::new(2.0, Color32::WHITE),
        );
        if (response.clicked() || response.dragged())
            && let Some(p) = response.interact_pointer_pos()
        {
            let f = (((p.x - rect.left()) / rect.width()).clamp(0.0, 1.0) as f64 * last as f64)
                .round() as u64;
            self.playback = None;
            self.set_frame(f);
        }
    }
}

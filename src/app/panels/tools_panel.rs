//! The tools panel on the left: tool, actor, reference, the selected joint, the clip's settings.

use crate::app::*;

impl AnnotatorApp {
    pub(in crate::app) fn tools_panel(&mut self, ui: &mut egui::Ui) {
        let Some(doc) = &self.doc else {
            ui.label("No project.");
            return;
        };
        let project = doc.project.clone();
        if let Some(error) = self.video.as_ref().and_then(|v| v.error.clone()) {
            egui::Frame::group(ui.style()).show(ui, |ui| {
                ui.colored_label(
                    Color32::from_rgb(255, 170, 80),
                    "The video cannot be opened",
                );
                ui.label(error);
                if ui.button("Locate the video…").clicked() {
                    self.prompt(PromptKind::LocateVideo);
                }
            });
        }
        ui.heading("Tools");
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.tool, Tool::Select, "Select (V)");
            ui.selectable_value(&mut self.tool, Tool::Floor, "Floor (F)");
            ui.selectable_value(&mut self.tool, Tool::Joints, "Joints (J)");
        });
        ui.separator();
        self.views_section(ui, &project);
        // The camera of the view in front.
        let front = self.front_view.clone();
        let motion = if front == MAIN_VIEW {
            project.camera.motion
        } else {
            project
                .view(&front)
                .map_or(project.camera.motion, |v| v.camera.motion)
        };
        let mut chosen = motion;
        ui.horizontal(|ui| {
            ui.label("Camera:");
            ui.selectable_value(&mut chosen, crate::project::CameraMotion::Static, "static");
            ui.selectable_value(&mut chosen, crate::project::CameraMotion::Moving, "moving");
        });
        if chosen != motion {
            self.apply_edit(EditScope::Cameras, false, |p| {
                if front == MAIN_VIEW {
                    p.camera.motion = chosen;
                } else if let Some(v) = p.views.iter_mut().find(|v| v.id == front) {
                    v.camera.motion = chosen;
                }
            });
        }
        let interlaced = self
            .video
            .as_ref()
            .and_then(|v| v.info.as_ref())
            .is_some_and(|info| info.interlaced);
        if interlaced {
            let mut field_rate = project.field_rate();
            ui.checkbox(&mut field_rate, "Field rate (each field a frame)")
                .on_hover_text(
                    "Interlaced video: work at twice the frame rate, every field an image of \
                     its own (finer timing for fast motion). Key-frames keep their images.",
                );
            if field_rate != project.field_rate() {
                self.set_field_rate(field_rate);
            }
        }
        egui::ComboBox::from_label("floor reference")
            .selected_text(
                project
                    .references
                    .get(self.reference)
                    .map_or("—".into(), |r| r.id.clone()),
            )
            .show_ui(ui, |ui| {
                for (i, r) in project.references.iter().enumerate() {
                    ui.selectable_value(&mut self.reference, i, &r.id);
                }
            });
        if let Some(reference) = project.references.get(self.reference) {
            let (mut width, mut length) = (reference.width_m, reference.length_m);
            ui.horizontal(|ui| {
                ui.label("0-1");
                ui.add(
                    egui::DragValue::new(&mut width)
                        .speed(0.01)
                        .range(0.01..=1000.0)
                        .suffix(" m"),
                );
                ui.label("1-2");
                ui.add(
                    egui::DragValue::new(&mut length)
                        .speed(0.01)
                        .range(0.01..=1000.0)
                        .suffix(" m"),
                );
            });
            if (width, length) != (reference.width_m, reference.length_m) {
                let index = self.reference;
                self.apply_edit(EditScope::Cameras, true, |p| {
                    if let Some(r) = p.references.get_mut(index) {
                        r.width_m = width;
                        r.length_m = length;
                    }
                });
            }
        }
        if self.tool == Tool::Floor {
            ui.weak(format!(
                "Click corner {} of 4 (counter-clockwise seen from above).",
                self.pending_corners.len()
            ));
        }
        ui.separator();
        ui.label("Actor (Tab)");
        ui.horizontal(|ui| {
            for (i, actor) in project.actors.iter().enumerate() {
                let color = to_color32(actor_color(&project, i));
                let text =
                    egui::RichText::new(actor.name.as_deref().unwrap_or(&actor.id)).color(color);
                ui.selectable_value(&mut self.actor, i, text);
            }
            if ui.small_button("+").on_hover_text("Add an actor").clicked() {
                let id = format!("actor{}", project.actors.len() + 1);
                self.apply_edit(EditScope::Everything, false, |p| {
                    p.actors.push(new_actor(&id))
                });
                self.actor = project.actors.len();
            }
        });
        self.actor_measurements(ui, &project);
        // The small skeleton template: the joints in click order, the next one highlighted.
        let front_frame = self.front_frame();
        let at = front_frame.map(|frame| ViewFrame::new(&front, frame));
        if let Some(actor) = project.actors.get(self.actor)
            && let Some(at) = at
        {
            let next = tools::next_joint_to_place(&project, at, &actor.id);
            let marks = tools::actor_marks(&project, at, &actor.id);
            // The joints whose bone's side in depth the fit left uncertain (first view only:
            // the fit's key-frames are on its clock).
            let uncertain: Vec<Joint> = if at.is_main_view() {
                self.solution
                    .as_ref()
                    .and_then(|s| s.actors.iter().find(|a| a.actor_id == actor.id))
                    .and_then(|a| a.fit.keyframes.iter().find(|k| k.frame == at.frame))
                    .map(|k| k.guessed.iter().map(|bone| bone.joints().1).collect())
                    .unwrap_or_default()
            } else {
                Vec::new()
            };
            ui.label("Joints on this frame:");
            egui::Grid::new("joints")
                .num_columns(2)
                .striped(true)
                .show(ui, |ui| {
                    for joint in tools::CLICK_ORDER {
                        let mark = marks.and_then(|m| m.joints.get(joint.name()));
                        let mut text = egui::RichText::new(joint.name());
                        if Some(joint) == next && self.tool == Tool::Joints {
                            text = text.strong().color(Color32::YELLOW);
                        } else if mark.is_none() {
                            text = text.weak();
                        }
                        ui.label(text);
                        let state = match mark {
                            None => String::new(),
                            Some(m) => {
                                let mut s = String::from("marked");
                                if m.occluded {
                                    s.push_str(" occluded");
                                }
                                if let Some(d) = m.depth {
                                    s.push_str(match d {
                                        crate::project::DepthHint::Nearer => " nearer",
                                        crate::project::DepthHint::Farther => " farther",
                                    });
                                }
                                s
                            }
                        };
                        if uncertain.contains(&joint) && mark.is_some_and(|m| m.depth.is_none()) {
                            ui.horizontal(|ui| {
                                ui.label(state);
                                ui.label(
                                    egui::RichText::new("side?").color(Color32::from_rgb(255, 140, 0)),
                                )
                                .on_hover_text(
                                    "The fit could not tell whether this joint is nearer or farther than its parent: select it and press D (nearer, farther) to settle it",
                                );
                            });
                        } else {
                            ui.label(state);
                        }
                        ui.end_row();
                    }
                });
        }
        ui.separator();
        ui.horizontal(|ui| {
            let is_key = at.is_some_and(|at| tools::is_keyframe(&project, at));
            if ui
                .button(if is_key {
                    "Remove key-frame (K)"
                } else {
                    "Add key-frame (K)"
                })
                .clicked()
            {
                self.toggle_keyframe();
            }
        });
        if ui.button("Copy previous key-frame's pose (C)").clicked() {
            self.copy_previous_pose();
        }
        if ui
            .button("Propose the joints not marked (P)")
            .on_hover_text("From the solution on this frame: the pose network's joints where it ran; drag any to correct")
            .clicked()
        {
            self.accept_proposal();
        }
        if let Some(error) = &self.solve_error {
            ui.separator();
            ui.colored_label(Color32::from_rgb(255, 120, 90), error);
        }
    }

    /// The selected actor's stature and the bone lengths the user measured (`height_m`,
    /// `bone_lengths_m`): typed or dragged, each change one undoable edit that the solve
    /// honours; a box unticked removes the value.
    fn actor_measurements(&mut self, ui: &mut egui::Ui, project: &Project) {
        let Some(actor) = project.actors.get(self.actor) else {
            return;
        };
        let id = actor.id.clone();
        let mut stature = actor.height_m;
        ui.horizontal(|ui| {
            let mut known = stature.is_some();
            ui.checkbox(&mut known, "stature")
                .on_hover_text("The actor's height, if known: the fit's bone lengths follow it");
            let mut value = stature.unwrap_or(1.70);
            let dragged = ui.add_enabled(
                known,
                egui::DragValue::new(&mut value)
                    .range(0.5..=2.6)
                    .speed(0.005)
                    .fixed_decimals(3)
                    .suffix(" m"),
            );
            stature = known.then_some(value);
            if stature != actor.height_m {
                let merge = dragged.dragged() && !dragged.drag_started();
                self.apply_edit(EditScope::Everything, merge, |p| {
                    if let Some(a) = p.actors.iter_mut().find(|a| a.id == id) {
                        a.height_m = stature;
                    }
                });
            }
        });
        egui::CollapsingHeader::new("Measured bone lengths")
            .id_salt(("bone lengths", &actor.id))
            .show(ui, |ui| {
                egui::Grid::new("bone lengths")
                    .num_columns(2)
                    .show(ui, |ui| {
                        for bone in crate::body::Bone::ALL {
                            let written = actor.bone_lengths_m.get(bone.name()).copied();
                            let mut known = written.is_some();
                            ui.checkbox(&mut known, bone.name());
                            let mut value = written.unwrap_or(0.30);
                            let dragged = ui.add_enabled(
                                known,
                                egui::DragValue::new(&mut value)
                                    .range(0.02..=1.0)
                                    .speed(0.002)
                                    .fixed_decimals(3)
                                    .suffix(" m"),
                            );
                            ui.end_row();
                            let wanted = known.then_some(value);
                            if wanted != written {
                                let merge = dragged.dragged() && !dragged.drag_started();
                                let name = bone.name().to_owned();
                                self.apply_edit(EditScope::Everything, merge, |p| {
                                    if let Some(a) = p.actors.iter_mut().find(|a| a.id == id) {
                                        match wanted {
                                            Some(length) => {
                                                a.bone_lengths_m.insert(name, length);
                                            }
                                            None => {
                                                a.bone_lengths_m.remove(&name);
                                            }
                                        }
                                    }
                                });
                            }
                        }
                    });
            });
    }
}

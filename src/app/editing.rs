//! Edits of the document from the window: every change goes through one undoable edit, then a solve; marks clicked, dragged, flagged or deleted; key-frames made or copied.

use super::*;

impl AnnotatorApp {
    /// Applies an edit to the project (undoable) and re-solves what it touched.
    pub fn apply_edit(&mut self, scope: EditScope, merge: bool, change: impl FnOnce(&mut Project)) {
        let Some(doc) = self.doc.as_mut() else {
            return;
        };
        if doc.edit_merged(merge, change) {
            self.stats.edit_started = Some(Instant::now());
            self.request_solve(scope);
            // Every edit is autosaved; the steps of a drag at most every second, and its
            // end when it stops.
            if !merge || self.last_autosave.elapsed() > Duration::from_secs(1) {
                self.autosave_now();
            }
        }
    }

    /// Works the interlaced video at field rate or at frame rate: the key-frames and shot
    /// cuts move with their images (frame n is field 2n); back to frame rate, a key-frame on
    /// a second field goes to its frame, refused when both fields of one frame are key-frames.
    pub fn set_field_rate(&mut self, field_rate: bool) {
        let Some(doc) = &self.doc else { return };
        if !field_rate {
            let mut frames = BTreeSet::new();
            if let Some(clash) = doc
                .project
                .keyframes
                .iter()
                .find(|k| !frames.insert(k.frame / 2))
            {
                self.status = format!(
                    "Both fields of frame {} are key-frames (fields {} and {}): remove one to \
                     go back to frame rate.",
                    clash.frame / 2,
                    clash.frame / 2 * 2,
                    clash.frame / 2 * 2 + 1
                );
                return;
            }
        }
        self.apply_edit(EditScope::Everything, false, |p| {
            if let Some(video) = p.video.as_mut() {
                video.field_rate = field_rate;
                // The clip's rate and length are read again from the video.
                video.fps = None;
                video.frame_count = None;
                // A cut stays with its picture as the key-frames do: frame n is fields 2n
                // and 2n + 1 (a cut on frame 0 is none).
                for cut in &mut video.shot_cuts {
                    *cut = if field_rate { *cut * 2 } else { *cut / 2 };
                }
                video.shot_cuts.retain(|&c| c > 0);
                video.shot_cuts.dedup();
            }
            for keyframe in &mut p.keyframes {
                keyframe.frame = if field_rate {
                    keyframe.frame * 2
                } else {
                    keyframe.frame / 2
                };
            }
        });
        self.status = if field_rate {
            "Field rate: every field is a frame.".into()
        } else {
            "Frame rate.".into()
        };
    }

    pub fn undo(&mut self) {
        if self.doc.as_mut().is_some_and(|d| d.undo()) {
            self.pending_corners.clear();
            self.request_solve(EditScope::Everything);
            self.autosave_now();
            self.status = "Undone.".into();
        }
    }

    pub fn redo(&mut self) {
        if self.doc.as_mut().is_some_and(|d| d.redo()) {
            self.request_solve(EditScope::Everything);
            self.autosave_now();
            self.status = "Redone.".into();
        }
    }

    pub(super) fn actor_id(&self) -> Option<String> {
        self.doc
            .as_ref()
            .and_then(|d| d.project.actors.get(self.actor))
            .map(|a| a.id.clone())
    }

    pub(super) fn reference_id(&self) -> Option<String> {
        self.doc
            .as_ref()
            .and_then(|d| d.project.references.get(self.reference))
            .map(|r| r.id.clone())
    }

    /// A click of the active tool at an image point.
    pub fn click_at_image(&mut self, px: [f64; 2], pick_radius_px: f64) {
        let frame = self.frame;
        let aspect = self.pixel_aspect();
        let Some(doc) = &self.doc else { return };
        match self.tool {
            // A click selects the nearest mark (dragging moves marks with every tool).
            Tool::Select => {
                self.selected =
                    tools::nearest_mark(&doc.project, frame, px, pick_radius_px, aspect);
            }
            Tool::Floor => {
                let Some(reference) = self.reference_id() else {
                    return;
                };
                self.pending_corners.push(px);
                if self.pending_corners.len() == 4 {
                    let c = &self.pending_corners;
                    let corners = [c[0], c[1], c[2], c[3]];
                    self.pending_corners.clear();
                    self.apply_edit(EditScope::Cameras, false, |p| {
                        tools::set_floor(p, frame, &reference, corners);
                    });
                    self.status = format!("Floor '{reference}' marked on frame {frame}.");
                }
            }
            Tool::Joints => {
                let Some(actor) = self.actor_id() else { return };
                let Some(joint) = tools::next_joint_to_place(&doc.project, frame, &actor) else {
                    self.status = "Every joint of this actor is marked on this frame.".into();
                    return;
                };
                self.apply_edit(
                    EditScope::Joints {
                        frame,
                        actor: actor.clone(),
                    },
                    false,
                    |p| tools::place_joint(p, frame, &actor, joint, px),
                );
                self.selected = Some(MarkRef::Joint { actor, joint });
            }
        }
    }

    /// Drags a mark to an image point (`merge`: continuing the same drag).
    pub fn drag_mark_to(&mut self, mark: &MarkRef, px: [f64; 2], merge: bool) {
        let frame = self.frame;
        match mark.clone() {
            MarkRef::Corner { reference, index } => {
                self.apply_edit(EditScope::Cameras, merge, |p| {
                    tools::move_corner(p, frame, &reference, index, px);
                });
            }
            MarkRef::Joint { actor, joint } => {
                self.apply_edit(
                    EditScope::Joints {
                        frame,
                        actor: actor.clone(),
                    },
                    merge,
                    |p| tools::place_joint(p, frame, &actor, joint, px),
                );
            }
        }
    }

    pub(super) fn selected_joint(&self) -> Option<(String, Joint)> {
        match &self.selected {
            Some(MarkRef::Joint { actor, joint }) => Some((actor.clone(), *joint)),
            _ => None,
        }
    }

    pub fn toggle_selected_occluded(&mut self) {
        let frame = self.frame;
        if let Some((actor, joint)) = self.selected_joint() {
            let scope = EditScope::Joints {
                frame,
                actor: actor.clone(),
            };
            self.apply_edit(scope, false, |p| {
                tools::toggle_occluded(p, frame, &actor, joint)
            });
        }
    }

    pub fn flip_selected_depth(&mut self) {
        let frame = self.frame;
        if let Some((actor, joint)) = self.selected_joint() {
            let scope = EditScope::Joints {
                frame,
                actor: actor.clone(),
            };
            self.apply_edit(scope, false, |p| {
                tools::cycle_depth(p, frame, &actor, joint)
            });
        }
    }

    pub fn delete_selected(&mut self) {
        let frame = self.frame;
        match self.selected.take() {
            Some(MarkRef::Joint { actor, joint }) => {
                let scope = EditScope::Joints {
                    frame,
                    actor: actor.clone(),
                };
                self.apply_edit(scope, false, |p| {
                    tools::delete_joint(p, frame, &actor, joint)
                });
            }
            Some(MarkRef::Corner { reference, .. }) => {
                self.apply_edit(EditScope::Cameras, false, |p| {
                    tools::remove_floor(p, frame, &reference);
                });
            }
            None => {}
        }
    }

    pub fn toggle_keyframe(&mut self) {
        let frame = self.frame;
        let Some(doc) = &self.doc else { return };
        if tools::is_keyframe(&doc.project, frame) {
            self.apply_edit(EditScope::Everything, false, |p| {
                tools::remove_keyframe(p, frame)
            });
            self.status = format!("Frame {frame} is no longer a key-frame.");
        } else {
            self.apply_edit(EditScope::Everything, false, |p| {
                tools::add_keyframe(p, frame)
            });
            self.status = format!("Frame {frame} is a key-frame.");
        }
    }

    pub fn copy_previous_pose(&mut self) {
        let frame = self.frame;
        let Some(actor) = self.actor_id() else { return };
        let mut copied = false;
        let scope = EditScope::Joints {
            frame,
            actor: actor.clone(),
        };
        self.apply_edit(scope, false, |p| {
            copied = tools::copy_previous_pose(p, frame, &actor)
        });
        self.status = if copied {
            format!("Copied {actor}'s marks from the previous key-frame.")
        } else {
            "No earlier key-frame has marks of this actor.".into()
        };
    }

    pub(super) fn jump_keyframe(&mut self, forward: bool) {
        let Some(doc) = &self.doc else { return };
        let (previous, next) = tools::neighbouring_keyframes(&doc.project, self.frame);
        if let Some(f) = if forward { next } else { previous } {
            self.set_frame(f);
        }
    }
}

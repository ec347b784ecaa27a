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
            self.stats.edit_during_network = self.solver.network_progress().is_some();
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

    /// What an edit of an actor's joints on a frame of a view touched: that key-frame alone
    /// on the first view (re-fitted quickly), everything on another.
    pub(super) fn joints_scope(at: ViewFrame<'_>, actor: &str) -> EditScope {
        if at.is_main_view() {
            EditScope::Joints {
                frame: at.frame,
                actor: actor.to_owned(),
            }
        } else {
            EditScope::Everything
        }
    }

    /// A click of the active tool at an image point of the view in front.
    pub fn click_at_image(&mut self, px: [f64; 2], pick_radius_px: f64) {
        let aspect = self.pixel_aspect();
        let Some((view, frame)) = self.edit_target() else {
            return;
        };
        let at = ViewFrame::new(&view, frame);
        let Some(doc) = &self.doc else { return };
        match self.tool {
            // A click selects the nearest mark (dragging moves marks with every tool).
            Tool::Select => {
                self.selected = tools::nearest_mark(&doc.project, at, px, pick_radius_px, aspect);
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
                        tools::set_floor(p, at, &reference, corners);
                    });
                    self.status = if at.is_main_view() {
                        format!("Floor '{reference}' marked on frame {frame}.")
                    } else {
                        format!("Floor '{reference}' marked on frame {frame} of view {view:?}.")
                    };
                }
            }
            Tool::Joints => {
                let Some(actor) = self.actor_id() else { return };
                let Some(joint) = tools::next_joint_to_place(&doc.project, at, &actor) else {
                    self.status = "Every joint of this actor is marked on this frame.".into();
                    return;
                };
                self.apply_edit(Self::joints_scope(at, &actor), false, |p| {
                    tools::place_joint(p, at, &actor, joint, px)
                });
                self.selected = Some(MarkRef::Joint { actor, joint });
            }
        }
    }

    /// Drags a mark to an image point (`merge`: continuing the same drag).
    pub fn drag_mark_to(&mut self, mark: &MarkRef, px: [f64; 2], merge: bool) {
        let Some((view, frame)) = self.edit_target() else {
            return;
        };
        let at = ViewFrame::new(&view, frame);
        match mark.clone() {
            MarkRef::Corner { reference, index } => {
                self.apply_edit(EditScope::Cameras, merge, |p| {
                    tools::move_corner(p, at, &reference, index, px);
                });
            }
            MarkRef::Joint { actor, joint } => {
                self.apply_edit(Self::joints_scope(at, &actor), merge, |p| {
                    tools::place_joint(p, at, &actor, joint, px)
                });
            }
        }
    }

    pub(super) fn selected_joint(&self) -> Option<(String, Joint)> {
        match &self.selected {
            Some(MarkRef::Joint { actor, joint }) => Some((actor.clone(), *joint)),
            _ => None,
        }
    }

    /// Edits the selected joint's mark on the frame of the view in front.
    fn edit_selected_joint(&mut self, change: fn(&mut Project, ViewFrame<'_>, &str, Joint)) {
        let Some((actor, joint)) = self.selected_joint() else {
            return;
        };
        let Some((view, frame)) = self.edit_target() else {
            return;
        };
        let at = ViewFrame::new(&view, frame);
        self.apply_edit(Self::joints_scope(at, &actor), false, |p| {
            change(p, at, &actor, joint)
        });
    }

    pub fn toggle_selected_occluded(&mut self) {
        self.edit_selected_joint(|p, at, actor, joint| tools::toggle_occluded(p, at, actor, joint));
    }

    pub fn flip_selected_depth(&mut self) {
        self.edit_selected_joint(|p, at, actor, joint| tools::cycle_depth(p, at, actor, joint));
    }

    pub fn delete_selected(&mut self) {
        match self.selected.clone() {
            Some(MarkRef::Joint { .. }) => {
                self.edit_selected_joint(|p, at, actor, joint| {
                    tools::delete_joint(p, at, actor, joint)
                });
                self.selected = None;
            }
            Some(MarkRef::Corner { reference, .. }) => {
                let Some((view, frame)) = self.edit_target() else {
                    return;
                };
                let at = ViewFrame::new(&view, frame);
                self.apply_edit(EditScope::Cameras, false, |p| {
                    tools::remove_floor(p, at, &reference);
                });
                self.selected = None;
            }
            None => {}
        }
    }

    pub fn toggle_keyframe(&mut self) {
        let Some((view, frame)) = self.edit_target() else {
            return;
        };
        let at = ViewFrame::new(&view, frame);
        let of_view = if at.is_main_view() {
            String::new()
        } else {
            format!(" of view {view:?}")
        };
        let Some(doc) = &self.doc else { return };
        if tools::is_keyframe(&doc.project, at) {
            self.apply_edit(EditScope::Everything, false, |p| {
                tools::remove_keyframe(p, at)
            });
            self.status = format!("Frame {frame}{of_view} is no longer a key-frame.");
        } else {
            self.apply_edit(EditScope::Everything, false, |p| tools::add_keyframe(p, at));
            self.status = format!("Frame {frame}{of_view} is a key-frame.");
        }
    }

    pub fn copy_previous_pose(&mut self) {
        let Some(actor) = self.actor_id() else { return };
        let Some((view, frame)) = self.edit_target() else {
            return;
        };
        let at = ViewFrame::new(&view, frame);
        let mut copied = false;
        self.apply_edit(Self::joints_scope(at, &actor), false, |p| {
            copied = tools::copy_previous_pose(p, at, &actor)
        });
        self.status = if copied {
            format!("Copied {actor}'s marks from the previous key-frame.")
        } else {
            "No earlier key-frame has marks of this actor.".into()
        };
    }

    /// Goes to the previous or next key-frame of the view in front (on the first view's
    /// clock).
    pub(super) fn jump_keyframe(&mut self, forward: bool) {
        let Some(doc) = &self.doc else { return };
        let view = self.front_view.clone();
        let (previous, next) = match (self.front_frame(), self.front_clock()) {
            (Some(frame), _) => {
                tools::neighbouring_keyframes(&doc.project, ViewFrame::new(&view, frame))
            }
            // Before the view's first frame or after its last: its first or last key-frame.
            (None, Some(clock)) => {
                let frames = doc.project.keyframes.iter().filter(|k| k.view_id() == view);
                if clock.main_frame(0) > self.frame as i64 {
                    (None, frames.map(|k| k.frame).min())
                } else {
                    (frames.map(|k| k.frame).max(), None)
                }
            }
            (None, None) => (None, None),
        };
        if let Some(f) = if forward { next } else { previous } {
            let main = self.main_frame_of_front(f);
            self.set_frame(main);
        }
    }
}

//! The keyboard shortcuts (also listed in the help window).

use super::*;

impl AnnotatorApp {
    pub(super) fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let shift_command = Modifiers::COMMAND | Modifiers::SHIFT;
        let pressed =
            |key: Key, modifiers: Modifiers| ctx.input_mut(|i| i.consume_key(modifiers, key));
        if pressed(Key::Z, shift_command) || pressed(Key::Y, Modifiers::COMMAND) {
            self.redo();
        }
        if pressed(Key::Z, Modifiers::COMMAND) {
            self.undo();
        }
        if pressed(Key::S, shift_command) {
            self.prompt(PromptKind::SaveAs);
        }
        if pressed(Key::S, Modifiers::COMMAND) {
            self.save();
        }
        if pressed(Key::O, Modifiers::COMMAND) {
            self.prompt(PromptKind::Open);
        }
        if pressed(Key::Q, Modifiers::COMMAND) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        if self.doc.is_none() {
            return;
        }
        if pressed(Key::Space, Modifiers::NONE) {
            self.toggle_playback();
        }
        if pressed(Key::L, Modifiers::NONE) {
            self.set_loop_playback(!self.loop_playback);
        }
        if pressed(Key::Minus, Modifiers::NONE) {
            self.set_speed_index(self.speed_index.saturating_sub(1));
        }
        if pressed(Key::Equals, Modifiers::NONE) || pressed(Key::Plus, Modifiers::NONE) {
            self.set_speed_index(self.speed_index + 1);
        }
        let step = |app: &mut AnnotatorApp, delta: i64| {
            app.playback = None;
            let f = (app.frame as i64 + delta).max(0) as u64;
            app.set_frame(f);
        };
        if pressed(Key::ArrowRight, Modifiers::SHIFT) {
            step(self, 10);
        }
        if pressed(Key::ArrowLeft, Modifiers::SHIFT) {
            step(self, -10);
        }
        if pressed(Key::ArrowRight, Modifiers::NONE) {
            step(self, 1);
        }
        if pressed(Key::ArrowLeft, Modifiers::NONE) {
            step(self, -1);
        }
        if pressed(Key::PageDown, Modifiers::NONE) || pressed(Key::CloseBracket, Modifiers::NONE) {
            self.jump_keyframe(true);
        }
        if pressed(Key::PageUp, Modifiers::NONE) || pressed(Key::OpenBracket, Modifiers::NONE) {
            self.jump_keyframe(false);
        }
        if pressed(Key::Home, Modifiers::NONE) {
            self.set_frame(0);
        }
        if pressed(Key::End, Modifiers::NONE) {
            self.set_frame(u64::MAX);
        }
        if pressed(Key::F, Modifiers::NONE) {
            self.set_tool(Tool::Floor);
        }
        if pressed(Key::J, Modifiers::NONE) {
            self.set_tool(Tool::Joints);
        }
        if pressed(Key::V, Modifiers::NONE) {
            self.set_tool(Tool::Select);
        }
        if pressed(Key::K, Modifiers::NONE) {
            self.toggle_keyframe();
        }
        if pressed(Key::O, Modifiers::NONE) {
            self.toggle_selected_occluded();
        }
        if pressed(Key::D, Modifiers::NONE) {
            self.flip_selected_depth();
        }
        if pressed(Key::C, Modifiers::NONE) {
            self.copy_previous_pose();
        }
        if pressed(Key::P, Modifiers::NONE) {
            self.accept_proposal();
        }
        if pressed(Key::X, Modifiers::NONE) {
            self.toggle_shot_cut();
        }
        if pressed(Key::Delete, Modifiers::NONE) || pressed(Key::Backspace, Modifiers::NONE) {
            self.delete_selected();
        }
        if pressed(Key::Escape, Modifiers::NONE) {
            self.pending_corners.clear();
            self.selected = None;
        }
        if pressed(Key::Tab, Modifiers::NONE) {
            let count = self
                .doc
                .as_ref()
                .map_or(0, |d| d.project.actors.len())
                .max(1);
            self.actor = (self.actor + 1) % count;
        }
        if pressed(Key::F1, Modifiers::NONE) || pressed(Key::Questionmark, Modifiers::NONE) {
            self.show_help = !self.show_help;
        }
        if pressed(Key::Num0, Modifiers::NONE) {
            self.view = None;
        }
        // 1–9: the view in front.
        let digits = [
            Key::Num1,
            Key::Num2,
            Key::Num3,
            Key::Num4,
            Key::Num5,
            Key::Num6,
            Key::Num7,
            Key::Num8,
            Key::Num9,
        ];
        for (i, key) in digits.into_iter().enumerate() {
            if pressed(key, Modifiers::NONE)
                && let Some(id) = self.view_ids().get(i).cloned()
            {
                self.set_front_view(&id);
            }
        }
    }
}

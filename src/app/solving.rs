//! The window's side of the solver thread: requests after edits, the answers taken as they arrive (never waited for), and what the timeline and the hover text read from a solution.

use super::*;

impl AnnotatorApp {
    pub(super) fn request_solve(&mut self, scope: EditScope) {
        let (Some(doc), Some(clip)) = (&self.doc, self.clip) else {
            return;
        };
        if clip.frame_count == 0 || clip.width == 0 {
            return;
        }
        // Track the in-betweens in the first view's video once it has opened and matches the
        // project (whichever view is in front).
        let video = self
            .main_video
            .as_ref()
            .filter(|(_, size)| *size == (clip.width, clip.height, clip.frame_count))
            .map(|(path, _)| path.clone());
        // The other views' videos, tracked in once the first view's is.
        let view_videos = match video {
            Some(_) => doc
                .project
                .views
                .iter()
                .filter_map(|v| Some((v.id.clone(), self.view_video_file(&v.id)?)))
                .collect(),
            None => Vec::new(),
        };
        // One copy of the project per request, shared by the solver thread and the frames
        // that wait for its answer (the late overlay), rather than one per frame.
        let project = Arc::new(doc.project.clone());
        self.requested_project = Some(Arc::clone(&project));
        let project_file = self.doc.as_ref().and_then(|d| d.path.clone());
        self.solver.request(
            project,
            clip,
            scope,
            self.solution.clone(),
            video,
            view_videos,
            self.use_network,
            project_file,
        );
    }

    /// Turns the pose network on or off, and solves again.
    pub fn set_use_network(&mut self, on: bool) {
        if self.use_network != on {
            self.use_network = on;
            self.request_solve(EditScope::Everything);
        }
    }

    /// Takes the solver's answers that have arrived.
    pub fn poll_solver(&mut self) {
        for reply in self.solver.replies() {
            self.last_solve = Some((reply.elapsed, reply.stage));
            match reply.result {
                Ok(solution) => {
                    self.solution = Some(solution);
                    self.answered_generation = reply.generation;
                    self.solve_error = self
                        .solution
                        .as_ref()
                        .and_then(|s| s.actor_failures.first())
                        .map(describe_solve_error);
                    if let Some(started) = self.stats.edit_started.take() {
                        self.stats
                            .edit_solves
                            .push((reply.elapsed.as_secs_f64() * 1e3, reply.stage));
                        let now_nr = self.egui_ctx.cumulative_frame_nr();
                        let drawn_early = self.late_drawn.lock().ok().and_then(|d| *d).filter(
                            |(generation, nr)| *generation == reply.generation && *nr < now_nr,
                        );
                        if drawn_early.is_some() {
                            // An earlier frame drew this answer and has been shown: this
                            // frame's start stops the clock.
                            self.record_edit_latency(started.elapsed().as_secs_f64() * 1e3);
                        } else {
                            self.stats.edit_drawn = Some((started, now_nr));
                            // The next frame, which stops the clock, comes at once.
                            self.egui_ctx.request_repaint();
                        }
                    }
                }
                Err(error) => {
                    self.answered_generation = reply.generation;
                    // Keep the last good solution on screen; say what is wrong and where.
                    self.solve_error = Some(describe_solve_error(&error));
                    // Without any floor marks there is no camera to draw the old one with.
                    let no_floor = matches!(
                        error,
                        SolveError::Calibration {
                            source: CalibrationError::NoViews
                        }
                    );
                    if no_floor || self.solution.is_none() {
                        self.solution = None;
                    }
                }
            }
        }
    }

    /// Waits (tests only) until the solver has answered the newest request in full.
    pub fn wait_for_solver(&mut self, timeout: Duration) -> bool {
        if self.solver.answered() {
            // poll_solver took it already.
            return true;
        }
        let Some(reply) = self.solver.wait_last(timeout) else {
            return false;
        };
        self.last_solve = Some((reply.elapsed, reply.stage));
        match reply.result {
            Ok(solution) => {
                self.solve_error = solution.actor_failures.first().map(describe_solve_error);
                self.solution = Some(solution);
            }
            Err(error) => self.solve_error = Some(describe_solve_error(&error)),
        }
        true
    }
}

/// The quality of every in-between, for the timeline's strip, in 8 steps (0 good … 7 bad):
/// the share of joints that nothing saw well there (a lost track, only interpolated; a joint
/// the pose network or a detector gave with a visibility under one half, or not at all), or
/// the seen joints' reprojection error, the worse over the actors; None on key-frames and
/// where no actor's in-betweens saw the video (without a video every in-between is
/// interpolated, which is no fault of the frame's).
pub(super) fn inbetween_quality_steps(solution: &Solution) -> Vec<Option<u8>> {
    use crate::motion::PoseSource;
    let saw_video = |t: &crate::motion::JointTrace| {
        matches!(
            t.origin,
            JointOrigin::Tracked | JointOrigin::Proposed | JointOrigin::Detected
        )
    };
    let seen_actors: Vec<_> = solution
        .actors
        .iter()
        .filter(|a| a.traces.iter().flatten().any(saw_video))
        .collect();
    let frame_count = seen_actors
        .iter()
        .map(|a| a.traces.len())
        .max()
        .unwrap_or(0);
    let step_of = |frame: usize| -> Option<u8> {
        let mut worst: Option<f32> = None;
        for actor in &seen_actors {
            let Some(trace) = actor.traces.get(frame) else {
                continue;
            };
            if actor
                .poses
                .get(frame)
                .is_some_and(|(_, source)| *source == PoseSource::Keyframe)
            {
                return None;
            }
            let unseen = trace
                .iter()
                .filter(|t| match t.origin {
                    JointOrigin::Interpolated | JointOrigin::Estimated => true,
                    JointOrigin::Proposed | JointOrigin::Detected => t.confidence < 0.5,
                    _ => false,
                })
                .count() as f32
                / trace.len().max(1) as f32;
            let errors: Vec<f64> = trace.iter().filter_map(|t| t.reprojection_px).collect();
            let error = if errors.is_empty() {
                0.0
            } else {
                ((errors.iter().sum::<f64>() / errors.len() as f64 - 2.0) / 10.0) as f32
            };
            let t = unseen.max(error);
            worst = Some(worst.map_or(t, |w: f32| w.max(t)));
        }
        worst.map(|t| (t.clamp(0.0, 1.0) * 7.0).round() as u8)
    };
    (0..frame_count).map(step_of).collect()
}

/// What the solution says of the skeleton joint drawn nearest to `point_in_image` on
/// `frame` (within `radius_px`): where its value came from, the track's confidence and the
/// reprojection error against its 2D target.
pub(super) fn hovered_joint_text(
    solution: &Solution,
    frame: usize,
    point_in_image: [f64; 2],
    radius_px: f64,
    pixel_aspect: f64,
) -> Option<String> {
    let camera = &solution.cameras.get(frame)?.camera;
    let target = nalgebra::Point2::new(point_in_image[0], point_in_image[1]);
    let mut best: Option<(f64, &crate::motion::ActorSolution, Joint)> = None;
    for actor in &solution.actors {
        let Some(joints) = actor.joints(frame) else {
            continue;
        };
        for joint in Joint::ALL {
            let Some(p) = camera.project(&joints[joint.index()]) else {
                continue;
            };
            let distance = ((p.x - target.x) * pixel_aspect).hypot(p.y - target.y);
            if distance <= radius_px && best.is_none_or(|(d, ..)| distance < d) {
                best = Some((distance, actor, joint));
            }
        }
    }
    let (_, actor, joint) = best?;
    let trace = actor.traces.get(frame).map(|t| t[joint.index()]);
    let mut text = format!("{} ({})", joint.name(), actor.actor_id);
    match trace {
        Some(trace) => {
            text.push_str(&format!(": {}", trace.origin.name()));
            if trace.origin == JointOrigin::Tracked {
                text.push_str(&format!(", confidence {:.2}", trace.confidence));
            }
            if let Some(error) = trace.reprojection_px {
                text.push_str(&format!(", {error:.1} px"));
            }
        }
        None => text.push_str(": interpolated"),
    }
    Some(text)
}

pub(super) fn describe_solve_error(error: &SolveError) -> String {
    let text = format!("{:#}", anyhow::Error::new(error.clone()));
    match error.frame() {
        Some(frame) => format!("Key-frame {frame}: {text}"),
        None => text,
    }
}

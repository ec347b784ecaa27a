//! Exports from the window, through the same builder as `solve` ([`crate::export::outputs`]); the overlay video on a background job.

use super::*;

impl AnnotatorApp {
    /// Starts writing the overlay video on a thread of its own (progress in the menu bar).
    pub(super) fn start_overlay_export(&mut self, path: &Path) {
        let (Some(doc), Some(clip), Some(solution)) = (&self.doc, self.clip, &self.solution) else {
            return;
        };
        if self.overlay_export.is_some() {
            self.status = "An overlay video is being written already.".into();
            return;
        }
        let project = doc.project.clone();
        // A relative video path is relative to the project's folder (or, before the first
        // save, to the folder the program runs in).
        let project_path = doc
            .path
            .clone()
            .unwrap_or_else(|| PathBuf::from("untitled.mocap.json"));
        let solution = Arc::clone(solution);
        let (target, ctx) = (path.to_path_buf(), self.egui_ctx.clone());
        let job = BackgroundJob::spawn(
            "overlay video",
            move || ctx.request_repaint(),
            move |context| {
                let request = OutputRequest {
                    overlay: Some(target),
                    ..OutputRequest::default()
                };
                let source = OutputSource {
                    project: &project,
                    project_path: &project_path,
                    solution: &solution,
                    clip: &clip,
                };
                write_outputs(&request, &source, &mut |done, total| {
                    context.report(done, total);
                })
                .map(|_| ())
                .map_err(|e| e.to_string())
            },
        );
        match job {
            Ok(job) => {
                self.overlay_export = Some(OverlayExport {
                    path: path.to_path_buf(),
                    job,
                });
                self.status = format!("Writing the overlay video {}…", path.display());
            }
            Err(e) => self.status = format!("Export failed: {e}"),
        }
    }

    /// Takes the overlay video's result when it is written.
    pub(super) fn poll_overlay_export(&mut self) {
        let Some(export) = &self.overlay_export else {
            return;
        };
        match export.job.poll() {
            JobPoll::Running => {}
            JobPoll::Done(result) => {
                self.status = match result {
                    Ok(()) => format!("Exported the overlay video to {}", export.path.display()),
                    Err(e) => format!("Export failed: {}: {e}", export.path.display()),
                };
                self.overlay_export = None;
            }
            JobPoll::Lost => {
                self.status = "Export failed: the overlay video's thread stopped.".into();
                self.overlay_export = None;
            }
        }
    }

    /// The overlay video's progress (0 to 1) while it is being written.
    pub fn overlay_export_progress(&self) -> Option<f32> {
        self.overlay_export.as_ref().map(|e| e.job.progress())
    }

    /// Writes one export of the current solution, through the builder `solve` uses. A BVH of
    /// several actors goes to the chosen file's folder as `<actor id>.bvh`, as `solve --bvh
    /// DIR` writes them.
    pub fn export(&mut self, kind: ExportKind, path: &Path) {
        let (Some(doc), Some(clip)) = (&self.doc, self.clip) else {
            return;
        };
        let Some(solution) = &self.solution else {
            self.status = "Nothing to export yet: the solve has not succeeded.".into();
            return;
        };
        if kind == ExportKind::OverlayVideo {
            self.start_overlay_export(path);
            return;
        }
        let target = Some(path.to_path_buf());
        let request = match kind {
            ExportKind::OverlayVideo => return,
            ExportKind::ErgonomicsSummary => OutputRequest {
                ergonomics_summary: target,
                ..OutputRequest::default()
            },
            ExportKind::Joints => OutputRequest {
                joints: target,
                ..OutputRequest::default()
            },
            ExportKind::Angles => OutputRequest {
                angles: target,
                ..OutputRequest::default()
            },
            ExportKind::Cameras => OutputRequest {
                cameras: target,
                ..OutputRequest::default()
            },
            ExportKind::Bvh => {
                let several = solution.actors.len() > 1;
                let folder = path.parent().filter(|f| !f.as_os_str().is_empty());
                let bvh = match (several, folder) {
                    (true, Some(folder)) => folder.to_path_buf(),
                    (true, None) => PathBuf::from("."),
                    (false, _) => path.to_path_buf(),
                };
                OutputRequest {
                    bvh: Some(bvh),
                    ..OutputRequest::default()
                }
            }
        };
        let project_path = doc
            .path
            .clone()
            .unwrap_or_else(|| PathBuf::from("untitled.mocap.json"));
        let source = OutputSource {
            project: &doc.project,
            project_path: &project_path,
            solution,
            clip: &clip,
        };
        self.status = match write_outputs(&request, &source, &mut |_, _| {}) {
            Ok(written) => match written.as_slice() {
                [one] => format!("Exported {}", one.display()),
                many => format!(
                    "Exported {} files to {}",
                    many.len(),
                    many.first()
                        .and_then(|p| p.parent())
                        .unwrap_or(Path::new("."))
                        .display()
                ),
            },
            Err(e) => format!("Export failed: {e}"),
        };
    }
}

//! File > Import detections: another program's 2D joints, an OpenPose JSON folder (BODY_25
//! or BODY_25B, as Pose2Sim writes them) or a COCO-style keypoint results file (MediaPipe's
//! exported as COCO), read on a thread of their own by [`crate::pose::import`] as the
//! `import-detections` command reads them, then given to the current actor in the view in
//! front as one undoable edit, which is re-solved. A file that does not parse, a folder
//! without keypoints, frames past the clip: a message in the status line, the project as it
//! was.

use std::path::{Path, PathBuf};

use super::job::{BackgroundJob, JobPoll};
use super::*;
use crate::pose::import::{
    DetectedFrames, add_detections, detections_for_actor, read_coco_results, read_openpose_folder,
};

/// An import under way.
#[derive(Debug)]
pub struct DetectionsImportJob {
    source: PathBuf,
    job: BackgroundJob<Result<DetectedFrames, String>>,
}

impl DetectionsImportJob {
    /// Reads `source` (a folder: OpenPose; a file: COCO results) on a new thread.
    pub fn spawn(
        source: &Path,
        notify: impl Fn() + Send + Clone + 'static,
    ) -> Result<DetectionsImportJob, String> {
        let path = source.to_path_buf();
        let job = BackgroundJob::spawn("detections", notify, move |_| {
            let read = if path.is_dir() {
                read_openpose_folder(&path, None, 0)
            } else {
                read_coco_results(&path, 0)
            };
            read.map_err(|e| e.to_string())
        })?;
        Ok(DetectionsImportJob {
            source: source.to_path_buf(),
            job,
        })
    }
}

impl AnnotatorApp {
    /// Starts importing the detections in `source` for the current actor and view.
    pub fn import_detections(&mut self, source: &Path) {
        let Some(doc) = &self.doc else { return };
        if doc.project.actors.is_empty() {
            self.status =
                "Add an actor first: the detections are given to the current actor.".into();
            return;
        }
        if !source.exists() {
            self.status = format!("{}: no such file or folder", source.display());
            return;
        }
        if self.detections_import.is_some() {
            self.status = "Detections are being imported already.".into();
            return;
        }
        let ctx = self.egui_ctx.clone();
        match DetectionsImportJob::spawn(source, move || ctx.request_repaint()) {
            Ok(job) => {
                self.status = format!("Importing the detections in {}…", source.display());
                self.detections_import = Some(job);
            }
            Err(e) => self.status = format!("Cannot import detections: {e}"),
        }
    }

    /// Whether an import is under way.
    pub fn importing_detections(&self) -> bool {
        self.detections_import.is_some()
    }

    /// Takes the import's detections when they are read: checked against the project (a
    /// frame past the clip, a point far outside the image are refused), then added as one
    /// edit.
    pub(super) fn poll_detections_import(&mut self) {
        let Some(job) = &self.detections_import else {
            return;
        };
        let source = job.source.display().to_string();
        let detected = match job.job.poll() {
            JobPoll::Running => return,
            JobPoll::Done(Ok(detected)) => detected,
            JobPoll::Done(Err(message)) => {
                self.status = format!("Detections not imported: {message}");
                self.detections_import = None;
                return;
            }
            JobPoll::Lost => {
                self.status = format!("Detections not imported from {source}: the thread stopped");
                self.detections_import = None;
                return;
            }
        };
        self.detections_import = None;
        let Some(doc) = &self.doc else { return };
        let Some(actor) = doc.project.actors.get(self.actor).map(|a| a.id.clone()) else {
            return;
        };
        let view = (self.front_view != MAIN_VIEW).then_some(self.front_view.as_str());
        let detections = match detections_for_actor(&doc.project, &actor, view, &detected) {
            Ok(d) => d,
            Err(e) => {
                self.status = format!("Detections not imported from {source}: {e}");
                return;
            }
        };
        let frames = detections.frames.len();
        let mut checked = doc.project.clone();
        add_detections(&mut checked, detections.clone());
        let file = doc
            .path
            .clone()
            .unwrap_or_else(|| PathBuf::from("the project"));
        if let Err(e) = crate::project::validate_project(&checked, &file) {
            self.status = format!("Detections not imported from {source}: {e}");
            return;
        }
        self.apply_edit(EditScope::Everything, false, |p| {
            add_detections(p, detections)
        });
        let of = detected.layout.map_or("keypoints", |l| l.source_name());
        self.status =
            format!("{frames} frames of {of} detections of {actor:?} imported from {source}.");
    }
}

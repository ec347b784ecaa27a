//! The one builder of every output, for `solve` and the window's Export menu alike: which
//! files a request asks for, under which names (one BVH per actor: `<dir>/<actor id>.bvh`
//! for a directory, the file itself for one actor), their bytes made in memory before any is
//! written, the overlay video streamed next, and then every file written atomically. A
//! failure anywhere leaves none of the requested files behind.

use std::path::{Path, PathBuf};

use thiserror::Error;

use super::angles_csv::{angles_csv, ergonomics_summary_json};
use super::bvh::{BvhSettings, actor_bvh, bvh_file_stem};
use super::cameras_json::cameras_json;
use super::joints_csv::joints_csv;
use super::overlay_video::{OverlayVideoError, write_overlay_video};
use super::write_file_atomic;
use crate::motion::{Solution, SolveError};
use crate::project::{ClipInfo, Project};

/// Which outputs to write, and where.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OutputRequest {
    /// The camera of every frame (JSON).
    pub cameras: Option<PathBuf>,
    /// The joints of every frame (CSV).
    pub joints: Option<PathBuf>,
    /// Add the `origin` and `confidence` columns to the joints CSV.
    pub joint_origins: bool,
    /// One BVH per actor: a directory (`<actor id>.bvh` in it), or a file for one actor.
    pub bvh: Option<PathBuf>,
    pub bvh_settings: BvhSettings,
    /// The angles, RULA and REBA of every frame (CSV).
    pub angles: Option<PathBuf>,
    /// The share of the clip in each RULA and REBA level, per actor (JSON).
    pub ergonomics_summary: Option<PathBuf>,
    /// The video with the overlay drawn over it (H.264 mp4).
    pub overlay: Option<PathBuf>,
}

impl OutputRequest {
    /// Whether any output needs the actors' poses (and so every actor fitted).
    pub fn needs_actors(&self) -> bool {
        self.joints.is_some()
            || self.bvh.is_some()
            || self.angles.is_some()
            || self.ergonomics_summary.is_some()
    }

    /// Whether nothing is asked for.
    pub fn is_empty(&self) -> bool {
        !self.needs_actors() && self.cameras.is_none() && self.overlay.is_none()
    }
}

/// What the outputs are made from.
#[derive(Debug, Clone, Copy)]
pub struct OutputSource<'a> {
    pub project: &'a Project,
    /// The project file's path (its video is found relative to it).
    pub project_path: &'a Path,
    pub solution: &'a Solution,
    pub clip: &'a ClipInfo,
}

/// Why the outputs could not be written. Nothing of the request was written then.
#[derive(Debug, Error)]
pub enum ExportError {
    #[error(transparent)]
    Actors(#[from] SolveError),
    #[error(
        "{path}: the project has {count} actors ({ids}) and a BVH holds one; give a directory for the BVH files"
    )]
    BvhNeedsDirectory {
        path: PathBuf,
        count: usize,
        ids: String,
    },
    #[error("{path}: cannot serialize the cameras: {source}")]
    Cameras {
        path: PathBuf,
        source: serde_json::Error,
    },
    #[error("{path}: cannot create the folder: {source}")]
    Folder {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: cannot write: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: overlay video: {source}")]
    Overlay {
        path: PathBuf,
        source: OverlayVideoError,
    },
}

/// The files of a request made in memory (all but the overlay video), in the order asked.
#[derive(Debug, Clone, PartialEq)]
pub struct BuiltOutputs {
    pub files: Vec<(PathBuf, Vec<u8>)>,
}

/// Makes every file of `request` but the overlay video, in memory.
pub fn build_outputs(
    request: &OutputRequest,
    source: &OutputSource<'_>,
) -> Result<BuiltOutputs, ExportError> {
    let (solution, clip) = (source.solution, source.clip);
    let mut files = Vec::new();
    if let Some(path) = &request.cameras {
        let text =
            cameras_json(&solution.cameras, &solution.views).map_err(|e| ExportError::Cameras {
                path: path.clone(),
                source: e,
            })?;
        files.push((path.clone(), text.into_bytes()));
    }
    if request.needs_actors() {
        let actors = solution.all_actors()?;
        if let Some(path) = &request.joints {
            files.push((
                path.clone(),
                joints_csv(actors, clip.frame_count, request.joint_origins),
            ));
        }
        if let Some(target) = &request.bvh {
            let ids: Vec<&str> = actors.iter().map(|a| a.actor_id.as_str()).collect();
            for (actor, path) in actors.iter().zip(bvh_paths(target, &ids)?) {
                let text = actor_bvh(actor, clip.fps, &request.bvh_settings);
                files.push((path, text.into_bytes()));
            }
        }
        if let Some(path) = &request.angles {
            files.push((path.clone(), angles_csv(actors, clip.frame_count)));
        }
        if let Some(path) = &request.ergonomics_summary {
            let text = ergonomics_summary_json(actors, clip.frame_count);
            files.push((path.clone(), text.into_bytes()));
        }
    }
    Ok(BuiltOutputs { files })
}

/// Makes and writes every output of `request`: the files in memory first, then the overlay
/// video (`progress(done, total)` after each of its frames), then the files, each atomically.
/// Returns the paths written.
pub fn write_outputs(
    request: &OutputRequest,
    source: &OutputSource<'_>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Vec<PathBuf>, ExportError> {
    let built = build_outputs(request, source)?;
    let mut written = Vec::new();
    // The overlay video streams frame by frame: made before the files, so that if it fails
    // nothing else is written either.
    if let Some(path) = &request.overlay {
        create_folder_of(path)?;
        write_overlay_video(
            source.project,
            source.project_path,
            source.solution,
            source.clip,
            path,
            progress,
        )
        .map_err(|e| ExportError::Overlay {
            path: path.clone(),
            source: e,
        })?;
        written.push(path.clone());
    }
    for (path, bytes) in &built.files {
        create_folder_of(path)?;
        write_file_atomic(path, bytes).map_err(|e| ExportError::Write {
            path: path.clone(),
            source: e,
        })?;
        written.push(path.clone());
    }
    Ok(written)
}

fn create_folder_of(path: &Path) -> Result<(), ExportError> {
    match path.parent().filter(|f| !f.as_os_str().is_empty()) {
        Some(folder) => std::fs::create_dir_all(folder).map_err(|e| ExportError::Folder {
            path: folder.to_path_buf(),
            source: e,
        }),
        None => Ok(()),
    }
}

/// Whether a BVH target names a directory: an existing one, or a path ending with a
/// separator.
pub fn is_directory_target(target: &Path) -> bool {
    target.is_dir()
        || target
            .as_os_str()
            .to_string_lossy()
            .ends_with(std::path::MAIN_SEPARATOR)
}

/// Where each actor's BVH goes: `<dir>/<actor id>.bvh` when `target` is a directory, else
/// `target` itself, which then allows one actor only. Ids that come out as the same file
/// name (`a b` and `a,b` are both `a_b`) get `_2`, `_3`… in the project's order.
pub fn bvh_paths(target: &Path, actor_ids: &[&str]) -> Result<Vec<PathBuf>, ExportError> {
    if !is_directory_target(target) {
        if actor_ids.len() > 1 {
            return Err(ExportError::BvhNeedsDirectory {
                path: target.to_path_buf(),
                count: actor_ids.len(),
                ids: actor_ids.join(", "),
            });
        }
        return Ok(vec![target.to_path_buf()]);
    }
    let mut used = std::collections::HashSet::new();
    Ok(actor_ids
        .iter()
        .map(|id| {
            let stem = bvh_file_stem(id);
            let mut name = stem.clone();
            let mut n = 1;
            while !used.insert(name.to_lowercase()) {
                n += 1;
                name = format!("{stem}_{n}");
            }
            target.join(format!("{name}.bvh"))
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_directory_gets_one_file_per_actor_and_colliding_names_are_numbered() {
        let dir = Path::new("out/");
        let paths = bvh_paths(dir, &["p1", "a b", "a,b", "A B"]).unwrap_or_default();
        let names: Vec<String> = paths
            .iter()
            .map(|p| {
                p.file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        assert_eq!(names, ["p1.bvh", "a_b.bvh", "a_b_2.bvh", "A_B_3.bvh"]);
    }

    #[test]
    fn a_file_takes_one_actor_only() {
        let file = Path::new("no-such-folder/motion.bvh");
        assert_eq!(
            bvh_paths(file, &["p1"]).ok(),
            Some(vec![file.to_path_buf()])
        );
        let error = bvh_paths(file, &["p1", "p2"]).err().map(|e| e.to_string());
        assert!(
            error
                .as_deref()
                .is_some_and(|e| e.contains("2 actors (p1, p2)")),
            "{error:?}"
        );
    }
}

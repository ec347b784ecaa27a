//! Writing a project file, atomically: the file on disk is at every moment either the old
//! project or the new one, never a half-written mix, even if the program or the machine
//! stops mid-save.
//!
//! The project is checked first ([`validate_project`]), so a save never writes a file that
//! a load would refuse. The JSON goes to a temporary file in the target's folder, which is
//! flushed to disk, then renamed over the target, and the folder itself is flushed so the
//! rename survives a power cut. An existing file is only replaced if it is a mocap-annotator
//! project of this format version or an older one: a newer project (which this program would
//! lose fields of) or a file that is not a project at all is left alone.

use serde_json::Value;

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use crate::atomic_write::write_atomically;

use super::error::ProjectError;
use super::load::{Header, read_header};
use super::types::{FORMAT_VERSION, Project};
use super::validate::validate_project;

/// Saves `project` to `path` atomically (see the module documentation).
///
/// If `path` is a symbolic link, the file it points to is replaced and the link kept.
pub fn save_project(project: &Project, path: &Path) -> Result<(), ProjectError> {
    validate_project(project, path)?;
    let target = resolve_link(path)?;
    let existing_permissions = check_overwritable(&target)?;
    let mut text =
        serde_json::to_string_pretty(project).map_err(|source| ProjectError::Serialize {
            file: path.to_path_buf(),
            source,
        })?;
    text.push('\n');
    write_atomically(&target, text.as_bytes(), existing_permissions).map_err(|(action, source)| {
        ProjectError::Write {
            file: path.to_path_buf(),
            action,
            source,
        }
    })
}

/// The file a save writes: `path` itself, or the file it links to.
fn resolve_link(path: &Path) -> Result<PathBuf, ProjectError> {
    let is_link =
        fs::symlink_metadata(path).is_ok_and(|metadata| metadata.file_type().is_symlink());
    if !is_link {
        return Ok(path.to_path_buf());
    }
    fs::canonicalize(path).map_err(|source| ProjectError::Write {
        file: path.to_path_buf(),
        action: "cannot follow the symbolic link",
        source,
    })
}

/// Refuses to replace a file that must be kept; returns the permissions of an existing file
/// so the new one gets the same.
fn check_overwritable(target: &Path) -> Result<Option<fs::Permissions>, ProjectError> {
    let refuse = |reason: String| ProjectError::RefuseOverwrite {
        file: target.to_path_buf(),
        reason,
    };
    let metadata = match fs::metadata(target) {
        Ok(metadata) => metadata,
        Err(error) if error.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(source) => {
            return Err(ProjectError::Write {
                file: target.to_path_buf(),
                action: "cannot look at the existing file",
                source,
            });
        }
    };
    if !metadata.is_file() {
        return Err(refuse("it is not a regular file".to_owned()));
    }
    let bytes = fs::read(target).map_err(|source| ProjectError::Write {
        file: target.to_path_buf(),
        action: "cannot read the existing file to check what it is",
        source,
    })?;
    let not_a_project = |why: &str| {
        refuse(format!(
            "it is not a mocap-annotator project ({why}); move it away or save under another name"
        ))
    };
    let document: Value = match serde_json::from_slice(&bytes) {
        Ok(document) => document,
        Err(error) => {
            return Err(not_a_project(&format!(
                "not valid JSON: line {}, column {}",
                error.line(),
                error.column()
            )));
        }
    };
    match read_header(&document) {
        Header::Project { version } if version <= u64::from(FORMAT_VERSION) => {
            Ok(Some(metadata.permissions()))
        }
        Header::Project { version } => Err(refuse(format!(
            "it is a project of format version {version}, newer than this program's version \
             {FORMAT_VERSION}, and saving would lose what that version added; save under \
             another name"
        ))),
        Header::NotAProject(reason) => Err(not_a_project(&reason)),
        Header::BadVersion(reason) => Err(not_a_project(&format!("version: {reason}"))),
    }
}

#[cfg(test)]
mod tests {
    use std::fs;

    use serde_json::json;

    use super::super::load::load_project;
    use super::super::test_files::{SPEC_EXAMPLE, parse, rich_project};
    use super::*;

    fn folder_entries(folder: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(folder)
            .unwrap()
            .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn load_save_load_keeps_everything_including_unknown_fields() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("rich.mocap.json");
        fs::write(&path, rich_project().to_string()).unwrap();
        let loaded = load_project(&path).unwrap();
        save_project(&loaded, &path).unwrap();
        let reloaded = load_project(&path).unwrap();
        assert_eq!(loaded, reloaded);
        let saved: Value = serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(saved, rich_project());
        let keyframe = &saved["keyframes"][0];
        let marks = &keyframe["actors"]["worker"];
        for (object, unknown) in [
            (&saved, "x_top"),
            (&saved["video"], "x_video"),
            (&saved["camera"], "x_camera"),
            (&saved["references"][0], "x_reference"),
            (&saved["actors"][0], "x_actor"),
            (keyframe, "x_keyframe"),
            (&keyframe["floor"][0], "x_floor"),
            (marks, "x_marks"),
            (&marks["joints"]["pelvis"], "x_joint"),
        ] {
            assert!(object.get(unknown).is_some(), "{unknown} lost");
        }
        assert_eq!(saved["x_top"], json!({"tool": "other", "list": [1, 2, 3]}));
        assert_eq!(folder_entries(folder.path()), ["rich.mocap.json"]);
    }

    #[test]
    fn saving_the_spec_example_round_trips() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("clip.mocap.json");
        let project = parse(SPEC_EXAMPLE).unwrap();
        save_project(&project, &path).unwrap();
        let text = fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with("{\n  \"format\": \"mocap-annotator-project\",\n  \"version\": 1,")
        );
        assert!(text.ends_with("}\n"));
        assert_eq!(load_project(&path).unwrap(), project);
    }

    #[test]
    fn overwrites_an_older_or_equal_version_project() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("clip.mocap.json");
        fs::write(&path, SPEC_EXAMPLE).unwrap();
        let mut project = parse(SPEC_EXAMPLE).unwrap();
        project.actors[0].height_m = Some(1.8);
        save_project(&project, &path).unwrap();
        assert_eq!(load_project(&path).unwrap().actors[0].height_m, Some(1.8));
        // An existing project that does not validate is still this user's project.
        fs::write(
            &path,
            r#"{"format": "mocap-annotator-project", "version": 1, "video": 3}"#,
        )
        .unwrap();
        save_project(&project, &path).unwrap();
        assert_eq!(load_project(&path).unwrap(), project);
    }

    #[test]
    fn refuses_to_overwrite_a_newer_project() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("clip.mocap.json");
        let newer = SPEC_EXAMPLE.replace("\"version\": 1", "\"version\": 2");
        fs::write(&path, &newer).unwrap();
        let error = save_project(&parse(SPEC_EXAMPLE).unwrap(), &path).unwrap_err();
        let message = error.to_string();
        assert!(matches!(error, ProjectError::RefuseOverwrite { .. }));
        assert!(!message.contains('\n'));
        assert!(message.contains("refusing to overwrite"), "{message}");
        assert!(message.contains("format version 2"), "{message}");
        assert_eq!(fs::read_to_string(&path).unwrap(), newer);
        assert_eq!(folder_entries(folder.path()), ["clip.mocap.json"]);
    }

    #[test]
    fn refuses_to_overwrite_a_file_that_is_not_a_project() {
        let folder = tempfile::tempdir().unwrap();
        let project = parse(SPEC_EXAMPLE).unwrap();
        for (name, contents, words) in [
            ("notes.txt", "my notes\n", "not valid JSON"),
            ("package.json", r#"{"name": "web"}"#, "format: missing"),
            ("scene.json", r#"{"format": "blender"}"#, "\"blender\""),
            (
                "half.mocap.json",
                r#"{"format": "mocap-annotator-project", "ver"#,
                "not valid JSON",
            ),
            (
                "no-version.mocap.json",
                r#"{"format": "mocap-annotator-project"}"#,
                "version",
            ),
        ] {
            let path = folder.path().join(name);
            fs::write(&path, contents).unwrap();
            let error = save_project(&project, &path).unwrap_err();
            let message = error.to_string();
            assert!(
                message.contains("not a mocap-annotator project"),
                "{message}"
            );
            assert!(message.contains(words), "{message}");
            assert_eq!(fs::read_to_string(&path).unwrap(), contents);
        }
        let error = save_project(&project, folder.path()).unwrap_err();
        assert!(error.to_string().contains("not a regular file"), "{error}");
    }

    #[test]
    fn refuses_to_save_an_invalid_project_and_leaves_the_file_alone() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("clip.mocap.json");
        fs::write(&path, SPEC_EXAMPLE).unwrap();
        let mut project = parse(SPEC_EXAMPLE).unwrap();
        project.keyframes[0].floor[0].corners_px[0] = [f64::NAN, 1.0];
        let error = save_project(&project, &path).unwrap_err();
        assert_eq!(error.keyframe(), Some(0));
        assert_eq!(fs::read_to_string(&path).unwrap(), SPEC_EXAMPLE);
    }

    #[test]
    fn a_missing_folder_is_a_write_error() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("no such folder").join("clip.mocap.json");
        let error = save_project(&parse(SPEC_EXAMPLE).unwrap(), &path).unwrap_err();
        let message = error.to_string();
        assert!(matches!(error, ProjectError::Write { .. }));
        assert!(
            message.contains("cannot create a temporary file"),
            "{message}"
        );
    }

    #[cfg(unix)]
    #[test]
    fn keeps_the_permissions_and_a_symbolic_link() {
        use std::os::unix::fs::PermissionsExt as _;
        let folder = tempfile::tempdir().unwrap();
        let real = folder.path().join("real.mocap.json");
        let link = folder.path().join("link.mocap.json");
        fs::write(&real, SPEC_EXAMPLE).unwrap();
        fs::set_permissions(&real, fs::Permissions::from_mode(0o640)).unwrap();
        std::os::unix::fs::symlink(&real, &link).unwrap();
        let mut project = parse(SPEC_EXAMPLE).unwrap();
        project.actors[0].name = Some("Renamed".to_owned());
        save_project(&project, &link).unwrap();
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(load_project(&real).unwrap(), project);
        let mode = fs::metadata(&real).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
        assert_eq!(
            folder_entries(folder.path()),
            ["link.mocap.json", "real.mocap.json"]
        );
    }
}

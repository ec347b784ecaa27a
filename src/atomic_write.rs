//! Atomic file writes: the bytes go to a new temporary file beside the target, which is
//! flushed to disk, given the old file's permissions if asked, renamed over the target, and
//! the folder is flushed so that the rename survives a power cut. A crash leaves the old
//! file or the new one, never a mix; on failure the temporary file is removed. Used by the
//! project save and by every output of `solve`.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Writes `bytes` to a new temporary file beside `target`, flushes it, renames it over
/// `target` and flushes the folder. On failure the temporary file is removed and the step
/// that failed is returned with its error.
pub fn write_atomically(
    target: &Path,
    bytes: &[u8],
    permissions: Option<fs::Permissions>,
) -> Result<(), (&'static str, io::Error)> {
    let folder = match target.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let (temporary_path, mut temporary) = create_temporary_beside(target, &folder)
        .map_err(|error| ("cannot create a temporary file in its folder", error))?;
    let written = (|| {
        temporary
            .write_all(bytes)
            .map_err(|error| ("cannot write the temporary file", error))?;
        if let Some(permissions) = permissions {
            temporary.set_permissions(permissions).map_err(|error| {
                (
                    "cannot give the temporary file the old file's permissions",
                    error,
                )
            })?;
        }
        temporary
            .sync_all()
            .map_err(|error| ("cannot flush the temporary file to disk", error))?;
        drop(temporary);
        fs::rename(&temporary_path, target)
            .map_err(|error| ("cannot rename the temporary file over the target", error))
    })();
    if written.is_err() {
        let _ = fs::remove_file(&temporary_path);
        return written;
    }
    sync_folder(&folder).map_err(|error| ("cannot flush the folder to disk", error))
}

/// Creates a new file named `.<target name>.<process>-<n>.tmp` in `folder`.
fn create_temporary_beside(target: &Path, folder: &Path) -> io::Result<(PathBuf, File)> {
    static SAVES: AtomicU64 = AtomicU64::new(0);
    let name = target
        .file_name()
        .map(|name| name.to_string_lossy().into_owned())
        .unwrap_or_else(|| "file".to_owned());
    loop {
        let attempt = SAVES.fetch_add(1, Ordering::Relaxed);
        let path = folder.join(format!(".{name}.{}-{attempt}.tmp", std::process::id()));
        match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(file) => return Ok((path, file)),
            Err(error) if error.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(error) => return Err(error),
        }
    }
}

/// Flushes a folder's entries (the rename) to disk. Only Unix can open a folder for that;
/// elsewhere the rename is left to the file system.
fn sync_folder(folder: &Path) -> io::Result<()> {
    if cfg!(unix) {
        File::open(folder)?.sync_all()
    } else {
        Ok(())
    }
}

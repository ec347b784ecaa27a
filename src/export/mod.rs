//! The outputs of `solve`: cameras JSON, joints CSV, BVH and the angles CSV, all written
//! atomically.

pub mod angles_csv;
pub mod bvh;
pub mod cameras_json;
pub mod joints_csv;
pub mod outputs;
pub mod overlay_video;

use std::path::Path;

/// A CSV writer into memory: RFC 4180 quoting where a field needs it (commas, quotes, line
/// breaks), `\n` between records, as every CSV of the program is written.
pub(crate) fn csv_writer(capacity: usize) -> csv::Writer<Vec<u8>> {
    csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::with_capacity(capacity))
}

/// The bytes a [`csv_writer`] wrote (flushing into memory cannot fail).
pub(crate) fn csv_bytes(writer: csv::Writer<Vec<u8>>) -> Vec<u8> {
    writer
        .into_inner()
        .unwrap_or_else(|e| e.into_inner().into_inner().unwrap_or_default())
}

/// Writes `bytes` to `path` atomically ([`crate::atomic_write`]); the error says which step
/// failed.
pub fn write_file_atomic(path: &Path, bytes: &[u8]) -> Result<(), std::io::Error> {
    crate::atomic_write::write_atomically(path, bytes, None)
        .map_err(|(step, error)| std::io::Error::new(error.kind(), format!("{step}: {error}")))
}

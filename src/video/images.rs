//! A folder of images (PNG or JPEG) as a clip: the files sorted by name, in natural order
//! (`frame2.png` before `frame10.png`), one frame each, at the frame rate the user gives.

use std::path::{Path, PathBuf};

use super::{RgbaFrame, VideoError, VideoInfo};

/// A folder of numbered images.
#[derive(Debug)]
pub struct ImageFolder {
    path: PathBuf,
    files: Vec<PathBuf>,
    info: VideoInfo,
}

/// Sort key that compares runs of digits by their value.
fn natural_key(name: &str) -> Vec<(String, u128)> {
    let mut key = Vec::new();
    let mut text = String::new();
    let mut digits = String::new();
    for c in name.chars() {
        if c.is_ascii_digit() {
            digits.push(c);
        } else {
            if !digits.is_empty() {
                key.push((
                    std::mem::take(&mut text),
                    digits.parse().unwrap_or(u128::MAX),
                ));
                digits.clear();
            }
            text.push(c.to_ascii_lowercase());
        }
    }
    key.push((text, digits.parse().unwrap_or(0)));
    key
}

fn is_image(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .map(|e| matches!(e.to_ascii_lowercase().as_str(), "png" | "jpg" | "jpeg"))
        .unwrap_or(false)
}

fn decode(path: &Path, frame: u64) -> Result<RgbaFrame, VideoError> {
    let image = image::open(path).map_err(|e| VideoError::Decode {
        path: path.to_path_buf(),
        frame,
        message: e.to_string(),
    })?;
    let rgba = image.into_rgba8();
    Ok(RgbaFrame {
        width: rgba.width(),
        height: rgba.height(),
        pixels: rgba.into_raw(),
    })
}

impl ImageFolder {
    /// Lists the folder's images; the first one gives the size.
    pub fn open(path: &Path, fps: f64) -> Result<ImageFolder, VideoError> {
        let entries = std::fs::read_dir(path).map_err(|e| VideoError::Open {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let mut files: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && is_image(p))
            .collect();
        files.sort_by_cached_key(|p| {
            natural_key(
                &p.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
            )
        });
        let Some(first) = files.first() else {
            return Err(VideoError::EmptyFolder {
                path: path.to_path_buf(),
            });
        };
        let first = decode(first, 0)?;
        let fps = if fps.is_finite() && fps > 0.0 {
            fps
        } else {
            25.0
        };
        Ok(ImageFolder {
            path: path.to_path_buf(),
            info: VideoInfo {
                width: first.width,
                height: first.height,
                fps,
                frame_count: files.len() as u64,
                rotation_ccw_deg: 0,
                sample_aspect_ratio: 1.0,
                interlaced: false,
                field_rate: false,
                codec: "images".into(),
            },
            files,
        })
    }

    pub fn info(&self) -> &VideoInfo {
        &self.info
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Decodes image `index`.
    pub fn frame(&self, index: u64) -> Result<RgbaFrame, VideoError> {
        let file = self
            .files
            .get(index as usize)
            .ok_or_else(|| VideoError::FrameOutOfRange {
                path: self.path.clone(),
                frame: index,
                count: self.info.frame_count,
            })?;
        decode(file, index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order_puts_frame_2_before_frame_10() {
        let mut names = vec!["f10.png", "f2.png", "F1.png", "f010b.png"];
        names.sort_by_cached_key(|n| natural_key(n));
        assert_eq!(names, ["F1.png", "f2.png", "f10.png", "f010b.png"]);
    }

    #[test]
    fn a_folder_of_pngs_is_a_clip_and_a_bad_file_names_itself() {
        let dir = tempfile::tempdir().unwrap();
        for i in 0..3u8 {
            let img = image::RgbaImage::from_pixel(4, 3, image::Rgba([i * 50, 0, 0, 255]));
            img.save(dir.path().join(format!("img{i}.png"))).unwrap();
        }
        std::fs::write(dir.path().join("img3.png"), b"not a png").unwrap();
        std::fs::write(dir.path().join("notes.txt"), b"ignored").unwrap();
        let folder = ImageFolder::open(dir.path(), 30.0).unwrap();
        assert_eq!(folder.info().frame_count, 4);
        assert_eq!((folder.info().width, folder.info().height), (4, 3));
        assert_eq!(folder.frame(2).unwrap().pixels[0], 100);
        let error = folder.frame(3).unwrap_err().to_string();
        assert!(
            error.contains("img3.png") && error.contains("frame 3"),
            "{error}"
        );
        assert!(matches!(
            folder.frame(9),
            Err(VideoError::FrameOutOfRange { .. })
        ));
        let empty = tempfile::tempdir().unwrap();
        assert!(matches!(
            ImageFolder::open(empty.path(), 30.0),
            Err(VideoError::EmptyFolder { .. })
        ));
    }
}

//! The network's results kept per frame, so that a re-solve or a re-opened project never runs
//! it twice on the same crop: in memory, and in a file beside the project
//! (`<project>.pose-cache.json`, written atomically). A result is reused for a request whose
//! region is close to the one it was found in (the centre within 5 % of the side, the side
//! within 5 %, the rotation within 5°: the network's answer moves by far less than its own
//! error between such crops), and the file is used only for the same video file (size and
//! modification time) and the same model.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Point2, Vector3};
use serde::{Deserialize, Serialize};

use super::landmarks::{LANDMARKS, PoseLandmarks};
use super::roi::Roi;

const FORMAT: &str = "mocap-annotator-pose-cache";
const VERSION: u32 = 1;

/// What the cached results were made from: another video or another model makes them
/// stale.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CacheKey {
    /// The model's name and size in bytes.
    pub model: String,
    /// The video file's name, size and modification time (seconds since the epoch).
    pub video: String,
    /// Whether frames are fields (an interlaced video at field rate).
    pub field_rate: bool,
}

impl CacheKey {
    /// The key of `video` (a file; a folder of images has its folder's time) and the model.
    pub fn new(model: &str, video: &Path, field_rate: bool) -> CacheKey {
        let video_id = std::fs::metadata(video)
            .map(|m| {
                let modified = m
                    .modified()
                    .ok()
                    .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                    .map_or(0, |d| d.as_secs());
                format!(
                    "{} {} {modified}",
                    video.file_name().unwrap_or_default().to_string_lossy(),
                    m.len()
                )
            })
            .unwrap_or_else(|_| video.display().to_string());
        CacheKey {
            model: model.to_owned(),
            video: video_id,
            field_rate,
        }
    }
}

/// The results of one frame, in the file (values rounded: 0.01 px, 0.1 mm, 0.001).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct StoredLandmarks {
    /// Centre x, centre y, side (px), rotation (rad).
    roi: [f64; 4],
    presence: f32,
    /// Per landmark: x, y, depth (px), visibility, presence.
    image: Vec<[f64; 5]>,
    /// Per landmark: x, y, z (m, camera axes).
    world: Vec<[f64; 3]>,
    alignment: [[f64; 2]; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct StoredCache {
    format: String,
    version: u32,
    key: CacheKey,
    frames: BTreeMap<u64, Vec<StoredLandmarks>>,
}

fn round(value: f64, step: f64) -> f64 {
    (value / step).round() * step
}

impl StoredLandmarks {
    fn from_landmarks(l: &PoseLandmarks) -> StoredLandmarks {
        StoredLandmarks {
            roi: [
                round(l.roi.centre.x, 0.01),
                round(l.roi.centre.y, 0.01),
                round(l.roi.side_px, 0.01),
                round(l.roi.rotation_rad, 1e-5),
            ],
            presence: l.presence,
            image: (0..LANDMARKS)
                .map(|i| {
                    [
                        round(l.points_in_image[i].x, 0.01),
                        round(l.points_in_image[i].y, 0.01),
                        round(l.depth_px[i], 0.01),
                        round(f64::from(l.visibility[i]), 1e-4),
                        round(f64::from(l.landmark_presence[i]), 1e-4),
                    ]
                })
                .collect(),
            world: l
                .world_in_camera
                .iter()
                .map(|w| [round(w.x, 1e-4), round(w.y, 1e-4), round(w.z, 1e-4)])
                .collect(),
            alignment: l.alignment.map(|p| [round(p.x, 0.01), round(p.y, 0.01)]),
        }
    }

    fn to_landmarks(&self) -> Option<PoseLandmarks> {
        if self.image.len() != LANDMARKS || self.world.len() != LANDMARKS {
            return None;
        }
        let finite = self.roi.iter().all(|v| v.is_finite())
            && self.image.iter().flatten().all(|v| v.is_finite())
            && self.world.iter().flatten().all(|v| v.is_finite());
        if !finite {
            return None;
        }
        Some(PoseLandmarks {
            roi: Roi {
                centre: Point2::new(self.roi[0], self.roi[1]),
                side_px: self.roi[2],
                rotation_rad: self.roi[3],
            },
            presence: self.presence,
            points_in_image: std::array::from_fn(|i| {
                Point2::new(self.image[i][0], self.image[i][1])
            }),
            depth_px: std::array::from_fn(|i| self.image[i][2]),
            visibility: std::array::from_fn(|i| self.image[i][3] as f32),
            landmark_presence: std::array::from_fn(|i| self.image[i][4] as f32),
            world_in_camera: std::array::from_fn(|i| {
                Vector3::new(self.world[i][0], self.world[i][1], self.world[i][2])
            }),
            alignment: self.alignment.map(|p| Point2::new(p[0], p[1])),
        })
    }
}

/// Whether two regions are close enough for one's result to stand for the other's.
pub fn rois_match(a: &Roi, b: &Roi) -> bool {
    let side = a.side_px.max(b.side_px);
    (a.centre - b.centre).norm() <= 0.05 * side
        && (a.side_px - b.side_px).abs() <= 0.05 * side
        && super::roi::normalize_radians(a.rotation_rad - b.rotation_rad).abs() <= 5f64.to_radians()
}

/// The network's results by frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseCache {
    key: CacheKey,
    frames: BTreeMap<u64, Vec<PoseLandmarks>>,
    /// Results added since it was loaded or saved.
    changed: bool,
}

/// Results kept per frame: a frame looked at from far-apart regions keeps the latest few
/// (the region it was first run on and the ones it was refined on).
pub const PER_FRAME: usize = 3;

impl PoseCache {
    /// An empty cache for `key`.
    pub fn new(key: CacheKey) -> PoseCache {
        PoseCache {
            key,
            frames: BTreeMap::new(),
            changed: false,
        }
    }

    /// The file beside `project_path` that holds its cache.
    pub fn file_beside(project_path: &Path) -> PathBuf {
        let name = project_path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "project".into());
        let stem = name
            .strip_suffix(".json")
            .unwrap_or(&name)
            .trim_end_matches(".mocap");
        project_path.with_file_name(format!("{stem}.pose-cache.json"))
    }

    /// The cache in `file` when it was made for `key`; else an empty one (a missing, stale
    /// or damaged file is only a cache: it is made again).
    pub fn load_or_new(file: &Path, key: CacheKey) -> PoseCache {
        let stored: Option<StoredCache> = std::fs::read(file)
            .ok()
            .and_then(|bytes| serde_json::from_slice(&bytes).ok());
        let Some(stored) =
            stored.filter(|s| s.format == FORMAT && s.version == VERSION && s.key == key)
        else {
            return PoseCache::new(key);
        };
        let frames = stored
            .frames
            .into_iter()
            .map(|(frame, list)| {
                let list: Vec<PoseLandmarks> = list
                    .iter()
                    .filter_map(StoredLandmarks::to_landmarks)
                    .collect();
                (frame, list)
            })
            .filter(|(_, list)| !list.is_empty())
            .collect();
        PoseCache {
            key,
            frames,
            changed: false,
        }
    }

    pub fn key(&self) -> &CacheKey {
        &self.key
    }

    /// A result for `frame` found in a region close to `roi`.
    pub fn get(&self, frame: u64, roi: &Roi) -> Option<&PoseLandmarks> {
        self.frames
            .get(&frame)?
            .iter()
            .rev()
            .find(|l| rois_match(&l.roi, roi))
    }

    /// How many results `frame` has (one per region it was looked at in, the latest kept).
    pub fn result_count(&self, frame: u64) -> usize {
        self.frames.get(&frame).map_or(0, Vec::len)
    }

    /// Any result for `frame`, the latest first.
    pub fn latest(&self, frame: u64) -> Option<&PoseLandmarks> {
        self.frames.get(&frame)?.last()
    }

    /// Keeps a result, as the file keeps it (rounded), and gives it back so: a solve that ran
    /// the network and one that found its results here see the same numbers.
    pub fn insert(&mut self, frame: u64, landmarks: PoseLandmarks) -> PoseLandmarks {
        let kept = StoredLandmarks::from_landmarks(&landmarks)
            .to_landmarks()
            .unwrap_or(landmarks);
        let list = self.frames.entry(frame).or_default();
        list.retain(|l| !rois_match(&l.roi, &kept.roi));
        list.push(kept.clone());
        if list.len() > PER_FRAME {
            list.remove(0);
        }
        self.changed = true;
        kept
    }

    /// How many frames have a result.
    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    /// Whether results were added since it was loaded or last saved.
    pub fn is_changed(&self) -> bool {
        self.changed
    }

    /// Writes the cache to `file` atomically when it has new results.
    pub fn save(&mut self, file: &Path) -> std::io::Result<()> {
        if !self.changed {
            return Ok(());
        }
        let stored = StoredCache {
            format: FORMAT.to_owned(),
            version: VERSION,
            key: self.key.clone(),
            frames: self
                .frames
                .iter()
                .map(|(frame, list)| {
                    (
                        *frame,
                        list.iter().map(StoredLandmarks::from_landmarks).collect(),
                    )
                })
                .collect(),
        };
        let bytes = serde_json::to_vec(&stored).map_err(std::io::Error::other)?;
        crate::atomic_write::write_atomically(file, &bytes, None)
            .map_err(|(step, e)| std::io::Error::new(e.kind(), format!("{step}: {e}")))?;
        self.changed = false;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn landmarks(roi: Roi, shift: f64) -> PoseLandmarks {
        PoseLandmarks {
            roi,
            presence: 0.9,
            points_in_image: std::array::from_fn(|i| Point2::new(i as f64 + shift, 2.0 * i as f64)),
            depth_px: [1.5; LANDMARKS],
            visibility: [0.75; LANDMARKS],
            landmark_presence: [0.5; LANDMARKS],
            world_in_camera: std::array::from_fn(|i| Vector3::new(0.01 * i as f64, -0.2, 0.3)),
            alignment: [Point2::new(1.0, 2.0), Point2::new(3.0, 4.0)],
        }
    }

    fn roi(x: f64) -> Roi {
        Roi {
            centre: Point2::new(x, 500.0),
            side_px: 400.0,
            rotation_rad: 0.1,
        }
    }

    #[test]
    fn a_close_region_finds_the_result_and_a_far_one_does_not() {
        let mut cache = PoseCache::new(CacheKey::new("m", Path::new("none.mp4"), false));
        cache.insert(7, landmarks(roi(300.0), 0.0));
        assert!(cache.get(7, &roi(315.0)).is_some());
        assert!(cache.get(7, &roi(330.0)).is_none());
        assert!(cache.get(8, &roi(300.0)).is_none());
        // A far region adds a second result; a close one replaces the first.
        cache.insert(7, landmarks(roi(400.0), 1.0));
        cache.insert(7, landmarks(roi(305.0), 2.0));
        assert_eq!(cache.frames[&7].len(), 2);
        assert_eq!(
            cache.get(7, &roi(300.0)).map(|l| l.points_in_image[0].x),
            Some(2.0)
        );
    }

    #[test]
    fn the_file_round_trips_and_a_stale_or_damaged_one_is_ignored() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let project = dir.path().join("clip.mocap.json");
        let file = PoseCache::file_beside(&project);
        assert_eq!(file.file_name().unwrap_or_default(), "clip.pose-cache.json");
        let key = CacheKey::new("model 1", &dir.path().join("clip.mp4"), false);
        let mut cache = PoseCache::new(key.clone());
        cache.insert(3, landmarks(roi(300.0), 0.25));
        cache.save(&file).unwrap_or_else(|e| panic!("{e}"));
        assert!(!cache.is_changed());
        let loaded = PoseCache::load_or_new(&file, key.clone());
        assert_eq!(loaded.frame_count(), 1);
        let back = loaded.get(3, &roi(300.0)).cloned();
        let expected = landmarks(roi(300.0), 0.25);
        let back = back.unwrap_or_else(|| panic!("no result after the round trip"));
        for i in 0..LANDMARKS {
            assert!((back.points_in_image[i] - expected.points_in_image[i]).norm() < 0.006);
            assert!((back.world_in_camera[i] - expected.world_in_camera[i]).norm() < 1e-4);
            assert!((back.visibility[i] - expected.visibility[i]).abs() < 1e-4);
        }
        assert!(rois_match(&back.roi, &expected.roi));
        let other_model = CacheKey {
            model: "model 2".into(),
            ..key.clone()
        };
        assert_eq!(PoseCache::load_or_new(&file, other_model).frame_count(), 0);
        std::fs::write(&file, b"{ not json").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(PoseCache::load_or_new(&file, key).frame_count(), 0);
    }
}

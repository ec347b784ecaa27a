//! The landmark model's outputs decoded as MediaPipe decodes them (`assets/pose/MODEL.md`,
//! "Landmarks" and "World landmarks"): the 33 BlazePose landmarks in image pixels (refined on
//! the heatmap over a 7 × 7 window, as the graph's `RefineLandmarksFromHeatmapCalculator`
//! does), their visibility and presence (sigmoids of the logits), the two alignment points
//! that frame the next crop, and the metric world points in the camera's axes (x right, y
//! down, z away from the camera; origin between the hips). Then the same in the joints of
//! the default skeleton ([`Joint`]).

use nalgebra::{Point2, Vector2, Vector3};

use crate::body::Joint;

use super::model::{HEATMAP_SIZE, MODEL_LANDMARKS, RawOutputs};
use super::roi::{CROP_SIZE, Roi};

/// The 33 BlazePose landmarks.
pub const LANDMARKS: usize = 33;

/// BlazePose landmark indices used here.
mod index {
    pub const NOSE: usize = 0;
    pub const LEFT_EAR: usize = 7;
    pub const RIGHT_EAR: usize = 8;
    pub const LEFT_SHOULDER: usize = 11;
    pub const RIGHT_SHOULDER: usize = 12;
    pub const LEFT_ELBOW: usize = 13;
    pub const RIGHT_ELBOW: usize = 14;
    pub const LEFT_WRIST: usize = 15;
    pub const RIGHT_WRIST: usize = 16;
    pub const LEFT_PINKY: usize = 17;
    pub const RIGHT_PINKY: usize = 18;
    pub const LEFT_INDEX: usize = 19;
    pub const RIGHT_INDEX: usize = 20;
    pub const LEFT_HIP: usize = 23;
    pub const RIGHT_HIP: usize = 24;
    pub const LEFT_KNEE: usize = 25;
    pub const RIGHT_KNEE: usize = 26;
    pub const LEFT_ANKLE: usize = 27;
    pub const RIGHT_ANKLE: usize = 28;
    pub const LEFT_FOOT_INDEX: usize = 31;
    pub const RIGHT_FOOT_INDEX: usize = 32;
    /// The hips' centre, the next ROI's centre.
    pub const ALIGNMENT_CENTRE: usize = 33;
    /// The body's size-and-rotation point.
    pub const ALIGNMENT_SCALE: usize = 34;
}

/// The landmarks a joint of the skeleton is the mean of: the pelvis is the hips' centre, the
/// neck the shoulders' (the base of the neck, as a click places it), the head the ears'
/// (the head's centre), a hand the knuckles' (index and little finger).
pub fn landmarks_of(joint: Joint) -> &'static [usize] {
    use index::*;
    match joint {
        Joint::Pelvis => &[LEFT_HIP, RIGHT_HIP],
        Joint::LeftHip => &[LEFT_HIP],
        Joint::RightHip => &[RIGHT_HIP],
        Joint::LeftKnee => &[LEFT_KNEE],
        Joint::RightKnee => &[RIGHT_KNEE],
        Joint::LeftAnkle => &[LEFT_ANKLE],
        Joint::RightAnkle => &[RIGHT_ANKLE],
        Joint::LeftShoulder => &[LEFT_SHOULDER],
        Joint::RightShoulder => &[RIGHT_SHOULDER],
        Joint::LeftElbow => &[LEFT_ELBOW],
        Joint::RightElbow => &[RIGHT_ELBOW],
        Joint::LeftWrist => &[LEFT_WRIST],
        Joint::RightWrist => &[RIGHT_WRIST],
        Joint::Head => &[LEFT_EAR, RIGHT_EAR],
        Joint::Neck => &[LEFT_SHOULDER, RIGHT_SHOULDER],
        Joint::LeftToe => &[LEFT_FOOT_INDEX],
        Joint::RightToe => &[RIGHT_FOOT_INDEX],
        Joint::LeftHand => &[LEFT_INDEX, LEFT_PINKY],
        Joint::RightHand => &[RIGHT_INDEX, RIGHT_PINKY],
    }
}

/// One frame's landmarks.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseLandmarks {
    /// The crop they were found in.
    pub roi: Roi,
    /// The model's confidence that a person fills the crop (0..1).
    pub presence: f32,
    /// Image pixels (the project's frame).
    pub points_in_image: [Point2<f64>; LANDMARKS],
    /// The depth of each landmark relative to the hips' centre, in image pixels (smaller is
    /// nearer).
    pub depth_px: [f64; LANDMARKS],
    /// How likely each landmark is visible (not occluded), 0..1.
    pub visibility: [f32; LANDMARKS],
    /// How likely each landmark is in the crop, 0..1.
    pub landmark_presence: [f32; LANDMARKS],
    /// Metres in the camera's axes (x right, y down, z away from the camera), origin at the
    /// hips' centre.
    pub world_in_camera: [Vector3<f64>; LANDMARKS],
    /// The hips' centre and the body's size-and-rotation point in the image: the next
    /// frame's ROI ([`Roi::from_alignment_points`]).
    pub alignment: [Point2<f64>; 2],
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// MediaPipe's refinement window on the heatmap (`kernel_size: 7`).
const REFINE_KERNEL: usize = 7;
/// ... and the least peak confidence that refines (`min_confidence_to_refine` 0.5).
const REFINE_MIN_CONFIDENCE: f32 = 0.5;

/// Decodes the outputs of the crop cut at `roi`.
pub fn decode(raw: &RawOutputs, roi: &Roi) -> PoseLandmarks {
    let crop = CROP_SIZE as f64;
    let mut normalized: Vec<(f64, f64)> = (0..MODEL_LANDMARKS)
        .map(|i| {
            (
                f64::from(raw.landmarks[5 * i]) / crop,
                f64::from(raw.landmarks[5 * i + 1]) / crop,
            )
        })
        .collect();
    refine_on_heatmap(&raw.heatmap, &mut normalized);
    let (sin, cos) = roi.rotation_rad.sin_cos();
    let point = |i: usize| {
        let (nx, ny) = normalized[i];
        roi.point_in_image(Vector2::new(nx * crop, ny * crop))
    };
    let points_in_image = std::array::from_fn(point);
    let alignment = [
        point(index::ALIGNMENT_CENTRE),
        point(index::ALIGNMENT_SCALE),
    ];
    let depth_px =
        std::array::from_fn(|i| f64::from(raw.landmarks[5 * i + 2]) / crop * roi.side_px);
    let visibility = std::array::from_fn(|i| sigmoid(raw.landmarks[5 * i + 3]));
    let landmark_presence = std::array::from_fn(|i| sigmoid(raw.landmarks[5 * i + 4]));
    // The world points come in the crop's axes; the crop's rotation turns them to the
    // camera's (MediaPipe's WorldLandmarkProjectionCalculator).
    let world_in_camera = std::array::from_fn(|i| {
        let (x, y, z) = (
            f64::from(raw.world[3 * i]),
            f64::from(raw.world[3 * i + 1]),
            f64::from(raw.world[3 * i + 2]),
        );
        Vector3::new(cos * x - sin * y, sin * x + cos * y, z)
    });
    PoseLandmarks {
        roi: *roi,
        presence: raw.presence,
        points_in_image,
        depth_px,
        visibility,
        landmark_presence,
        world_in_camera,
        alignment,
    }
}

/// Moves each landmark to the confidence-weighted mean of the heatmap's cells in a window
/// about it, where the window's peak is confident (crop-normalised coordinates; MediaPipe
/// takes the cells' indices, without half a cell, as it does).
fn refine_on_heatmap(heatmap: &[f32], normalized: &mut [(f64, f64)]) {
    let size = HEATMAP_SIZE as i64;
    let half = (REFINE_KERNEL / 2) as i64;
    for (i, (nx, ny)) in normalized.iter_mut().enumerate() {
        let (col, row) = ((*nx * size as f64) as i64, (*ny * size as f64) as i64);
        if col < 0 || col >= size || row < 0 || row >= size {
            continue;
        }
        let (mut sum, mut max, mut sum_x, mut sum_y) = (0.0f64, 0.0f32, 0.0f64, 0.0f64);
        for r in (row - half).max(0)..(row + half + 1).min(size) {
            for c in (col - half).max(0)..(col + half + 1).min(size) {
                let logit = heatmap[((r * size + c) as usize) * MODEL_LANDMARKS + i];
                let confidence = sigmoid(logit);
                sum += f64::from(confidence);
                max = max.max(confidence);
                sum_x += c as f64 * f64::from(confidence);
                sum_y += r as f64 * f64::from(confidence);
            }
        }
        if max >= REFINE_MIN_CONFIDENCE && sum > 0.0 {
            *nx = sum_x / size as f64 / sum;
            *ny = sum_y / size as f64 / sum;
        }
    }
}

/// One joint of the skeleton as the network sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NetworkJoint {
    pub point_in_image: Point2<f64>,
    /// Visibility × presence of its landmarks (the least of them), 0..1.
    pub confidence: f64,
    /// Metres, camera axes, origin at the hips' centre.
    pub world_in_camera: Vector3<f64>,
}

impl PoseLandmarks {
    /// Every joint of the skeleton, from the landmarks it is the mean of.
    pub fn joints(&self) -> [NetworkJoint; Joint::COUNT] {
        std::array::from_fn(|j| {
            let of = landmarks_of(Joint::ALL[j]);
            let n = of.len() as f64;
            let point = of
                .iter()
                .fold(Vector2::zeros(), |s, &i| s + self.points_in_image[i].coords)
                / n;
            let world = of
                .iter()
                .fold(Vector3::zeros(), |s, &i| s + self.world_in_camera[i])
                / n;
            let confidence = of
                .iter()
                .map(|&i| f64::from(self.visibility[i] * self.landmark_presence[i]))
                .fold(1.0, f64::min);
            NetworkJoint {
                point_in_image: Point2::from(point),
                confidence,
                world_in_camera: world,
            }
        })
    }

    /// The nose, for checks of which way the head faces.
    pub fn nose(&self) -> Point2<f64> {
        self.points_in_image[index::NOSE]
    }
}

//! The serde types of the project file, format version 1 (`shared/spec/project-format.md`).
//!
//! The types mirror the file one to one. Every struct keeps the fields it does not know in
//! `extra`, so a file written by a newer minor revision (one that only added optional fields)
//! or by another tool survives a load and save unchanged. Optional fields that a file left
//! out stay out when it is saved.
//!
//! Maps keyed by id or joint name are [`BTreeMap`]s: a saved file lists them sorted, and a
//! key that appears twice in one object is an error rather than a silently lost click.
//!
//! These types hold whatever the file says; [`crate::project::validate_project`] checks that
//! it makes sense (and [`crate::project::load_project`] always runs it).

use std::collections::BTreeMap;
use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::body::Joint;

use super::error::ProjectError;

/// The value of the `format` field of every project file.
pub const PROJECT_FORMAT: &str = "mocap-annotator-project";

/// The format version this program reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// The only skeleton of format version 1, and the default of [`Actor::skeleton`].
pub const DEFAULT_SKELETON: &str = "default";

/// Unknown fields of a struct, kept for the round trip.
pub type ExtraFields = Map<String, Value>;

/// A whole project file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Project {
    /// Always [`PROJECT_FORMAT`].
    pub format: String,
    /// The format version; [`FORMAT_VERSION`] for every project this program loads.
    pub version: u32,
    /// The clip: a video file, or only its size, rate and length (annotations without video).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub video: Option<VideoInfo>,
    /// What is known about the camera.
    #[serde(default)]
    pub camera: CameraSettings,
    /// Rectangles of known size lying on the floor; the first one defines the world frame.
    #[serde(default)]
    pub references: Vec<Reference>,
    /// The people being reconstructed.
    #[serde(default)]
    pub actors: Vec<Actor>,
    /// The annotated frames, in file order (any order, at most one entry per frame of a
    /// view).
    #[serde(default)]
    pub keyframes: Vec<Keyframe>,
    /// Optional (spec "several views"): the other cameras of the same motion; the
    /// top-level `video` and `camera` are the first view, `"main"`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub views: Vec<View>,
    /// Optional (spec "2D detections"): joints found by a program rather than clicked.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub detections: Vec<Detections>,
    /// Fields this version does not know.
    #[serde(flatten)]
    pub extra: ExtraFields,
}

/// The id of the first view (the top-level `video` and `camera`).
pub const MAIN_VIEW: &str = "main";

/// Another camera of the same motion (`views[]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct View {
    /// Unique, not [`MAIN_VIEW`].
    pub id: String,
    /// As the top-level `video`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub video: Option<VideoInfo>,
    /// As the top-level `camera`.
    #[serde(default)]
    pub camera: CameraSettings,
    /// When this view's frame `f` was taken on the first view's clock:
    /// `t = f / fps_view + time_offset_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_offset_s: Option<f64>,
    /// Fields this version does not know.
    #[serde(flatten)]
    pub extra: ExtraFields,
}

/// 2D joints of one actor found by a program (`detections[]`): they weigh less than clicks
/// and never override a click on the same frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detections {
    /// An id of `actors`.
    pub actor: String,
    /// The view (absent: the first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view: Option<String>,
    /// Which program made them (free text).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// By frame number (a JSON key, so text), by joint name: `[x, y, confidence]`.
    #[serde(default, deserialize_with = "deserialize_unique_keys")]
    pub frames: BTreeMap<String, BTreeMap<String, [f64; 3]>>,
    /// Fields this version does not know.
    #[serde(flatten)]
    pub extra: ExtraFields,
}

impl Detections {
    /// The view's id ([`MAIN_VIEW`] when absent).
    pub fn view_id(&self) -> &str {
        self.view.as_deref().unwrap_or(MAIN_VIEW)
    }

    /// The detected joints of each frame, frame numbers parsed (validation has refused
    /// keys that are not frame numbers and names that are not joints).
    pub fn frames(&self) -> impl Iterator<Item = (u64, Vec<(Joint, [f64; 3])>)> + '_ {
        self.frames.iter().filter_map(|(key, joints)| {
            let frame = key.parse().ok()?;
            let joints = joints
                .iter()
                .filter_map(|(name, v)| Some((Joint::from_name(name)?, *v)))
                .collect();
            Some((frame, joints))
        })
    }
}

/// The `video` section: the video file and/or the clip's dimensions.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct VideoInfo {
    /// The video file, relative to the project file's folder, or absolute. `None`: no video.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<String>,
    /// Image width in pixels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<u32>,
    /// Image height in pixels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<u32>,
    /// Frames per second.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fps: Option<f64>,
    /// Number of frames of the clip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_count: Option<u64>,
    /// Optional (an addition to version 1): an interlaced video is worked at field rate,
    /// every field an image of its own (twice the temporal resolution for fast motion);
    /// frame indices, `fps` and `frame_count` then count fields. No effect on progressive
    /// video.
    #[serde(default, skip_serializing_if = "is_false")]
    pub field_rate: bool,
    /// Optional (an addition to version 1): the shot cuts of an edited clip, as the first
    /// frame of every shot after the first, increasing. Nothing is interpolated or tracked
    /// across a cut, and a static camera is calibrated per shot.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub shot_cuts: Vec<u64>,
    /// Optional (an addition to version 1): width / height of one stored pixel. Absent: the
    /// video's sample aspect ratio (1 without a video). SD broadcast stores 720 × 576 for a
    /// 4:3 picture (16:15) or a 16:9 one (64:45); a wrong flag in the file is overridden
    /// here. Pixel coordinates stay those of the stored image.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pixel_aspect: Option<f64>,
    /// Fields this version does not know.
    #[serde(flatten)]
    pub extra: ExtraFields,
}

/// The `camera` section.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CameraSettings {
    /// Whether one camera serves the whole clip or it pans, tilts and zooms.
    #[serde(default)]
    pub motion: CameraMotion,
    /// `[cx, cy]` in pixels; `None` for the image centre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub principal_point: Option<[f64; 2]>,
    /// A known focal length in pixels; `None` to estimate it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub focal_px: Option<f64>,
    /// Fields this version does not know.
    #[serde(flatten)]
    pub extra: ExtraFields,
}

/// `camera.motion`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CameraMotion {
    /// One camera for the whole clip: every key-frame's floor marks calibrate the same camera.
    Static,
    /// A camera that may pan, tilt and zoom: calibrated per key-frame, in-betweens follow.
    #[default]
    Moving,
}

/// A rectangle of known size on the floor (`references[]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// The id that key-frames' floor marks refer to.
    pub id: String,
    /// Length of the side from corner 0 to corner 1, in metres.
    pub width_m: f64,
    /// Length of the side from corner 1 to corner 2, in metres.
    pub length_m: f64,
    /// Where corner 0 lies on the floor, relative to the first reference, in metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin_m: Option<[f64; 2]>,
    /// Rotation about the vertical relative to the first reference, in degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_deg: Option<f64>,
    /// Fields this version does not know.
    #[serde(flatten)]
    pub extra: ExtraFields,
}

/// A person being reconstructed (`actors[]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Actor {
    /// The id that key-frames' marks refer to.
    pub id: String,
    /// A display name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A display colour such as `"#e6194b"` (not interpreted by the format).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<String>,
    /// Known stature in metres, used as a prior.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
    /// The skeleton; `None` means [`DEFAULT_SKELETON`], the only one of version 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skeleton: Option<String>,
    /// Optional (an addition to version 1): bone lengths the user measured, in metres, by
    /// bone name (`left_thigh`, `trunk`…; see [`crate::body::Bone::name`]).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub bone_lengths_m: BTreeMap<String, f64>,
    /// Fields this version does not know.
    #[serde(flatten)]
    pub extra: ExtraFields,
}

/// One annotated frame (`keyframes[]`).
///
/// A key-frame of a moving camera needs a floor mark to be calibrated; one without is still
/// a valid file (the user may be half-way through annotating) and the calibration reports it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Keyframe {
    /// The 0-based frame index. A negative number is reported as such, not as a type error.
    #[serde(deserialize_with = "deserialize_frame_index")]
    pub frame: u64,
    /// The reference rectangles as seen in this frame.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub floor: Vec<FloorMark>,
    /// The marks of each actor, by actor id.
    #[serde(
        default,
        skip_serializing_if = "BTreeMap::is_empty",
        deserialize_with = "deserialize_unique_keys"
    )]
    pub actors: BTreeMap<String, ActorMarks>,
    /// Optional (spec "several views"): the view the frame, floor and joints belong to;
    /// absent or [`MAIN_VIEW`]: the first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view: Option<String>,
    /// Fields this version does not know.
    #[serde(flatten)]
    pub extra: ExtraFields,
}

/// The four corners of a reference rectangle as seen in one frame (`keyframes[].floor[]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FloorMark {
    /// The id of the [`Reference`].
    pub reference: String,
    /// Corners 0, 1, 2, 3 in image pixels, in order around the rectangle.
    pub corners_px: Vec<[f64; 2]>,
    /// Fields this version does not know.
    #[serde(flatten)]
    pub extra: ExtraFields,
}

/// The joints one actor has marked in one frame (`keyframes[].actors{id}`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ActorMarks {
    /// The marked joints by name ([`Joint::name`]); a joint that is absent was not marked.
    #[serde(default, deserialize_with = "deserialize_unique_keys")]
    pub joints: BTreeMap<String, JointMark>,
    /// Fields this version does not know.
    #[serde(flatten)]
    pub extra: ExtraFields,
}

/// One clicked joint (`keyframes[].actors{id}.joints{name}`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointMark {
    /// Position in image pixels. Optional only where the joint is placed in 3D
    /// (`position_m`): a joint the user placed without clicking it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub px: Option<[f64; 2]>,
    /// The user placed it by guessing, so it weighs less.
    #[serde(default, skip_serializing_if = "is_false")]
    pub occluded: bool,
    /// Whether this joint is nearer to or farther from the camera than its parent joint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<DepthHint>,
    /// Optional (spec "joints placed in 3D"): where the user placed the joint in the world,
    /// metres; the fit keeps it there and `px` stays its 2D target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_m: Option<[f64; 3]>,
    /// Fields this version does not know.
    #[serde(flatten)]
    pub extra: ExtraFields,
}

/// `depth` of a joint mark: which mirror solution of the segment to its parent is meant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DepthHint {
    /// The joint is nearer to the camera than its parent joint.
    Nearer,
    /// The joint is farther from the camera than its parent joint.
    Farther,
}

/// The clip as the solver needs it: every dimension known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipInfo {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Frames per second.
    pub fps: f64,
    /// Number of frames.
    pub frame_count: u64,
    /// Width / height of one pixel (1: square).
    pub pixel_aspect: f64,
}

impl Project {
    /// An empty project (no references, actors or key-frames) for a clip without a video
    /// file, of the given size, rate and length.
    pub fn new_for_clip(width: u32, height: u32, fps: f64, frame_count: u64) -> Project {
        Project {
            format: PROJECT_FORMAT.to_owned(),
            version: FORMAT_VERSION,
            video: Some(VideoInfo {
                path: None,
                width: Some(width),
                height: Some(height),
                fps: Some(fps),
                frame_count: Some(frame_count),
                field_rate: false,
                shot_cuts: Vec::new(),
                pixel_aspect: None,
                extra: ExtraFields::new(),
            }),
            camera: CameraSettings::default(),
            references: Vec::new(),
            actors: Vec::new(),
            keyframes: Vec::new(),
            views: Vec::new(),
            detections: Vec::new(),
            extra: ExtraFields::new(),
        }
    }

    /// The first view's key-frame of that frame, if the user annotated it.
    pub fn keyframe(&self, frame: u64) -> Option<&Keyframe> {
        self.keyframes
            .iter()
            .find(|keyframe| keyframe.frame == frame && keyframe.is_main_view())
    }

    /// The key-frame of a frame of one view, if the user annotated it.
    pub fn keyframe_at(&self, at: super::ViewFrame<'_>) -> Option<&Keyframe> {
        self.keyframes.iter().find(|keyframe| keyframe.is_at(at))
    }

    /// The view with that id (`None` for the first view and unknown ids).
    pub fn view(&self, id: &str) -> Option<&View> {
        self.views.iter().find(|view| view.id == id)
    }

    /// Another view of the project as a project of its own: that view's video, camera,
    /// key-frames and detections (marked as the first view's), the same references and
    /// actors, and no other view. `None` for an id that is not one of `views`.
    pub fn view_project(&self, id: &str) -> Option<Project> {
        let view = self.view(id)?;
        let mut keyframes: Vec<Keyframe> = self
            .keyframes
            .iter()
            .filter(|k| k.view_id() == id)
            .cloned()
            .collect();
        for keyframe in &mut keyframes {
            keyframe.view = None;
        }
        let mut detections: Vec<Detections> = self
            .detections
            .iter()
            .filter(|d| d.view_id() == id)
            .cloned()
            .collect();
        for detection in &mut detections {
            detection.view = None;
        }
        Some(Project {
            video: view.video.clone(),
            camera: view.camera.clone(),
            keyframes,
            views: Vec::new(),
            detections,
            ..self.clone()
        })
    }

    /// The project as a reader of one view sees it: the first view's key-frames and
    /// detections only (the other views are kept for the round trip, and left out here).
    pub fn main_view_only(&self) -> std::borrow::Cow<'_, Project> {
        let other_views = self.keyframes.iter().any(|k| !k.is_main_view())
            || self.detections.iter().any(|d| d.view_id() != MAIN_VIEW);
        if !other_views {
            return std::borrow::Cow::Borrowed(self);
        }
        let mut main = self.clone();
        main.keyframes.retain(Keyframe::is_main_view);
        main.detections.retain(|d| d.view_id() == MAIN_VIEW);
        std::borrow::Cow::Owned(main)
    }

    /// The reference rectangle with that id.
    pub fn reference(&self, id: &str) -> Option<&Reference> {
        self.references.iter().find(|reference| reference.id == id)
    }

    /// The actor with that id.
    pub fn actor(&self, id: &str) -> Option<&Actor> {
        self.actors.iter().find(|actor| actor.id == id)
    }

    /// The video file named by the project, if any.
    pub fn video_path(&self) -> Option<&str> {
        self.video.as_ref().and_then(|video| video.path.as_deref())
    }

    /// The video file, resolved against the folder of the project file at `project_path`.
    pub fn video_file(&self, project_path: &std::path::Path) -> Option<std::path::PathBuf> {
        let video = std::path::Path::new(self.video_path()?);
        Some(if video.is_absolute() {
            video.to_path_buf()
        } else {
            project_path
                .parent()
                .unwrap_or(std::path::Path::new("."))
                .join(video)
        })
    }

    /// The frame rate the project writes, where it is a rate (a folder of images has none of
    /// its own); 25 otherwise.
    pub fn written_fps(&self) -> f64 {
        self.video
            .as_ref()
            .and_then(|v| v.fps)
            .filter(|fps| fps.is_finite() && *fps > 0.0)
            .unwrap_or(25.0)
    }

    /// The shot cuts (`video.shot_cuts`): the first frames of the shots after the first.
    pub fn shot_cuts(&self) -> &[u64] {
        self.video.as_ref().map_or(&[], |video| &video.shot_cuts)
    }

    /// The pixel aspect the project writes (`video.pixel_aspect`), if it does.
    pub fn pixel_aspect(&self) -> Option<f64> {
        self.video.as_ref().and_then(|video| video.pixel_aspect)
    }

    /// Whether an interlaced video is worked at field rate (`video.field_rate`).
    pub fn field_rate(&self) -> bool {
        self.video.as_ref().is_some_and(|video| video.field_rate)
    }

    /// The clip's size, rate and length as the project writes them.
    ///
    /// Without a video file they come from the project (loading checks they are there). With
    /// a video file this reads no video: [`crate::video::probe::clip_of_project`] reads them
    /// from the video and reports the written ones that disagree; here a missing one is an
    /// error that names it.
    pub fn clip(&self) -> Result<ClipInfo, ProjectError> {
        let no_video = VideoInfo::default();
        let video = self.video.as_ref().unwrap_or(&no_video);
        if let (Some(width), Some(height), Some(fps), Some(frame_count)) =
            (video.width, video.height, video.fps, video.frame_count)
        {
            return Ok(ClipInfo {
                width,
                height,
                fps,
                frame_count,
                pixel_aspect: self.pixel_aspect().unwrap_or(1.0),
            });
        }
        let missing = video_fields_missing(video);
        Err(ProjectError::ClipUnknown {
            field: missing.first().copied().unwrap_or("video"),
            video_path: video.path.clone(),
        })
    }

    /// The principal point in pixels: the one the project gives, else the image centre.
    pub fn principal_point(&self, clip: &ClipInfo) -> [f64; 2] {
        self.camera
            .principal_point
            .unwrap_or([f64::from(clip.width) / 2.0, f64::from(clip.height) / 2.0])
    }
}

/// The `video.*` fields that the project leaves out, in the order of the spec.
pub(super) fn video_fields_missing(video: &VideoInfo) -> Vec<&'static str> {
    let mut missing = Vec::new();
    if video.width.is_none() {
        missing.push("video.width");
    }
    if video.height.is_none() {
        missing.push("video.height");
    }
    if video.fps.is_none() {
        missing.push("video.fps");
    }
    if video.frame_count.is_none() {
        missing.push("video.frame_count");
    }
    missing
}

impl Actor {
    /// The skeleton's name, [`DEFAULT_SKELETON`] when the file does not say.
    pub fn skeleton_name(&self) -> &str {
        self.skeleton.as_deref().unwrap_or(DEFAULT_SKELETON)
    }
}

impl Keyframe {
    /// The view's id ([`MAIN_VIEW`] when absent).
    pub fn view_id(&self) -> &str {
        self.view.as_deref().unwrap_or(MAIN_VIEW)
    }

    /// Whether the key-frame belongs to the first view.
    pub fn is_main_view(&self) -> bool {
        self.view_id() == MAIN_VIEW
    }

    /// Whether this is the key-frame of that frame of that view.
    pub fn is_at(&self, at: super::ViewFrame<'_>) -> bool {
        self.frame == at.frame && self.view_id() == at.view
    }

    /// An empty key-frame of that frame of that view.
    pub fn new_at(at: super::ViewFrame<'_>) -> Keyframe {
        Keyframe {
            view: (!at.is_main_view()).then(|| at.view.to_owned()),
            ..Keyframe::new(at.frame)
        }
    }

    /// An empty key-frame of that frame.
    pub fn new(frame: u64) -> Keyframe {
        Keyframe {
            frame,
            floor: Vec::new(),
            actors: BTreeMap::new(),
            view: None,
            extra: ExtraFields::new(),
        }
    }
}

impl FloorMark {
    /// A floor mark of the reference `reference` with its four corners.
    pub fn new(reference: &str, corners_px: [[f64; 2]; 4]) -> FloorMark {
        FloorMark {
            reference: reference.to_owned(),
            corners_px: corners_px.to_vec(),
            extra: ExtraFields::new(),
        }
    }
}

impl ActorMarks {
    /// The mark of that joint, if it was marked.
    pub fn joint(&self, joint: Joint) -> Option<&JointMark> {
        self.joints.get(joint.name())
    }

    /// The marked joints of the default skeleton, in [`Joint::ALL`] order. Names that are not
    /// joints are skipped (a loaded project has none: loading rejects them).
    pub fn marked_joints(&self) -> impl Iterator<Item = (Joint, &JointMark)> + '_ {
        Joint::ALL
            .iter()
            .filter_map(|&joint| self.joint(joint).map(|mark| (joint, mark)))
    }

    /// The clicked joints (those with a `px`) and where, in the skeleton's order.
    pub fn clicked_joints(&self) -> impl Iterator<Item = (Joint, &JointMark, [f64; 2])> + '_ {
        self.marked_joints()
            .filter_map(|(joint, mark)| Some((joint, mark, mark.px?)))
    }
}

impl JointMark {
    /// A plain mark at `px`: not occluded, no depth hint.
    pub fn at(px: [f64; 2]) -> JointMark {
        JointMark {
            px: Some(px),
            occluded: false,
            depth: None,
            position_m: None,
            extra: ExtraFields::new(),
        }
    }
}

fn is_false(value: &bool) -> bool {
    !*value
}

/// Reads a frame index: any JSON integer, so that a negative one gets its own message.
fn deserialize_frame_index<'de, D: Deserializer<'de>>(deserializer: D) -> Result<u64, D::Error> {
    struct FrameIndex;

    impl Visitor<'_> for FrameIndex {
        type Value = u64;

        fn expecting(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
            formatter.write_str("a frame index (an integer, 0 for the first frame)")
        }

        fn visit_u64<E: de::Error>(self, value: u64) -> Result<u64, E> {
            Ok(value)
        }

        fn visit_i64<E: de::Error>(self, value: i64) -> Result<u64, E> {
            u64::try_from(value).map_err(|_| {
                E::custom(format_args!(
                    "frame {value} is negative: frames are 0-based indices (0 is the first frame)"
                ))
            })
        }
    }

    deserializer.deserialize_u64(FrameIndex)
}

/// Reads a JSON object into a map, refusing a key that appears twice (JSON readers usually
/// keep the last one, which would drop the user's earlier entry without a word).
fn deserialize_unique_keys<'de, D, V>(deserializer: D) -> Result<BTreeMap<String, V>, D::Error>
where
    D: Deserializer<'de>,
    V: Deserialize<'de>,
{
    struct UniqueKeys<V>(PhantomData<V>);

    impl<'de, V: Deserialize<'de>> Visitor<'de> for UniqueKeys<V> {
        type Value = BTreeMap<String, V>;

        fn expecting(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
            formatter.write_str("an object")
        }

        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
            let mut entries = BTreeMap::new();
            while let Some((key, value)) = map.next_entry::<String, V>()? {
                if entries.contains_key(&key) {
                    return Err(de::Error::custom(format_args!(
                        "{key:?} appears twice in this object"
                    )));
                }
                entries.insert(key, value);
            }
            Ok(entries)
        }
    }

    deserializer.deserialize_map(UniqueKeys(PhantomData))
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::super::test_files::{SPEC_EXAMPLE, parse, rich_project};
    use super::super::validate::validate_project;
    use super::*;

    #[test]
    fn clip_and_principal_point_of_the_spec_example() {
        let project = parse(SPEC_EXAMPLE).unwrap();
        let clip = project.clip().unwrap();
        assert_eq!(
            clip,
            ClipInfo {
                width: 1920,
                height: 1080,
                fps: 25.0,
                frame_count: 250,
                pixel_aspect: 1.0,
            }
        );
        assert_eq!(project.principal_point(&clip), [960.0, 540.0]);
    }

    #[test]
    fn a_given_principal_point_is_used() {
        let project = parse(&rich_project().to_string()).unwrap();
        let clip = project.clip().unwrap();
        assert_eq!(clip.frame_count, 90);
        assert_eq!(project.principal_point(&clip), [640.0, 360.0]);
    }

    #[test]
    fn clip_of_a_video_without_dimensions_asks_for_them() {
        let text = SPEC_EXAMPLE.replace(", \"fps\": 25.0", "");
        let project = parse(&text).unwrap();
        let error = project.clip().unwrap_err();
        assert_eq!(error.field(), Some("video.fps"));
        let message = error.to_string();
        assert!(!message.contains('\n'));
        assert!(
            message.starts_with("video.fps: not given in the project"),
            "{message}"
        );
        assert!(message.contains("\"clip.mp4\""), "{message}");
        assert!(message.contains("was not read"), "{message}");
        assert!(
            message.contains("width, height, fps and frame_count"),
            "{message}"
        );
    }

    #[test]
    fn clip_without_video_names_the_missing_field() {
        let mut project = Project::new_for_clip(640, 480, 25.0, 10);
        if let Some(video) = project.video.as_mut() {
            video.height = None;
        }
        let error = project.clip().unwrap_err();
        assert_eq!(error.field(), Some("video.height"));
        project.video = None;
        assert_eq!(project.clip().unwrap_err().field(), Some("video.width"));
    }

    #[test]
    fn a_new_project_is_valid_and_finds_its_keyframes() {
        let mut project = Project::new_for_clip(1280, 720, 50.0, 100);
        assert!(validate_project(&project, Path::new("new.mocap.json")).is_ok());
        project.references.push(Reference {
            id: "mat".to_owned(),
            width_m: 2.0,
            length_m: 1.0,
            origin_m: None,
            yaw_deg: None,
            extra: ExtraFields::new(),
        });
        project.actors.push(Actor {
            id: "a".to_owned(),
            name: None,
            color: None,
            height_m: Some(1.7),
            skeleton: None,
            bone_lengths_m: BTreeMap::new(),
            extra: ExtraFields::new(),
        });
        let mut keyframe = Keyframe::new(12);
        keyframe.floor.push(FloorMark::new(
            "mat",
            [
                [100.0, 500.0],
                [900.0, 500.0],
                [1000.0, 700.0],
                [50.0, 700.0],
            ],
        ));
        let mut marks = ActorMarks::default();
        marks
            .joints
            .insert("right_knee".to_owned(), JointMark::at([500.0, 450.0]));
        marks
            .joints
            .insert("head".to_owned(), JointMark::at([500.0, 100.0]));
        keyframe.actors.insert("a".to_owned(), marks);
        project.keyframes.push(keyframe);
        assert!(validate_project(&project, Path::new("new.mocap.json")).is_ok());
        let keyframe = project.keyframe(12).unwrap();
        let marked: Vec<Joint> = keyframe.actors["a"]
            .marked_joints()
            .map(|(j, _)| j)
            .collect();
        assert_eq!(marked, [Joint::RightKnee, Joint::Head]);
        assert_eq!(
            keyframe.actors["a"]
                .joint(Joint::Head)
                .and_then(|mark| mark.px),
            Some([500.0, 100.0])
        );
        assert!(project.keyframe(13).is_none());
        assert_eq!(project.reference("mat").map(|r| r.width_m), Some(2.0));
        assert_eq!(project.actor("a").and_then(|a| a.height_m), Some(1.7));
    }

    #[test]
    fn absent_optional_fields_stay_absent_when_written() {
        let project = parse(SPEC_EXAMPLE).unwrap();
        let written = serde_json::to_value(&project).unwrap();
        let head = &written["keyframes"][0]["actors"]["p1"]["joints"]["head"];
        assert_eq!(head, &serde_json::json!({"px": [1012.0, 310.5]}));
        assert_eq!(written["camera"], serde_json::json!({"motion": "moving"}));
        assert_eq!(
            written["actors"][0],
            serde_json::json!({"id": "p1", "name": "Player 1", "color": "#e6194b"})
        );
        assert_eq!(
            written["references"][0],
            serde_json::json!({"id": "court", "width_m": 4.0, "length_m": 3.0})
        );
    }
}

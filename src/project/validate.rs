//! Checking that a [`Project`] makes sense: ids that resolve, joint names of the skeleton,
//! floor marks that outline a rectangle, numbers that are finite and plausible.
//!
//! The checks run in file order (video, camera, references, actors, key-frames) and the
//! first failure is returned, as one [`ProjectError::Invalid`] that names the key-frame and
//! the field. The limits are deliberately generous: they catch typos and corrupted files,
//! not unusual footage.
//!
//! Not checked here, because a half-annotated project is still a valid file: a key-frame of
//! a moving camera without a floor mark (the calibration reports it), an actor without marks,
//! a key-frame with too few joints to fit.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::body::{Bone, Joint};

use super::error::ProjectError;
use super::json_path::with_key;
use super::types::{
    ActorMarks, CameraSettings, DEFAULT_SKELETON, FORMAT_VERSION, FloorMark, Keyframe, MAIN_VIEW,
    PROJECT_FORMAT, Project, VideoInfo, video_fields_missing,
};

/// Largest image width or height accepted, in pixels.
pub const MAX_IMAGE_SIDE_PX: u32 = 65_536;
/// Largest frame rate accepted, in frames per second.
pub const MAX_FPS: f64 = 10_000.0;
/// Largest focal length accepted, in pixels (a 1e6 px focal length is a ~0.1° field of view
/// on a 2000 px image).
pub const MAX_FOCAL_PX: f64 = 1.0e6;
/// Largest reference rectangle side, and farthest reference origin, in metres.
pub const MAX_FLOOR_EXTENT_M: f64 = 10_000.0;
/// Plausible measured bone lengths, in metres.
pub const BONE_LENGTH_RANGE_M: (f64, f64) = (0.01, 1.5);
/// Largest time offset of a view, in seconds (a day).
pub const MAX_TIME_OFFSET_S: f64 = 86_400.0;
/// Plausible human statures, in metres.
pub const HUMAN_HEIGHT_RANGE_M: (f64, f64) = (0.3, 3.0);
/// How far outside the image a clicked point may lie, in image sizes (floor corners are often
/// off-screen, but not by this much).
pub const MAX_IMAGE_SIZES_OUTSIDE: f64 = 10.0;
/// Two corners closer than this, in pixels, are the same point.
pub const MIN_CORNER_SEPARATION_PX: f64 = 1.0;
/// A corner must lie at least this far from the line through two others, in pixels...
pub const MIN_CORNER_OFF_LINE_PX: f64 = 1.0;
/// ...and at least this fraction of the quadrilateral's longer diagonal. A thinner sliver
/// gives a homography that one pixel of click error changes completely.
pub const MIN_CORNER_OFF_LINE_FRACTION: f64 = 0.01;

/// Checks everything the spec asks of a project, beyond its field types; `file` names the
/// project file in messages. [`crate::project::load_project`] and
/// [`crate::project::save_project`] both run it.
/// Every key-frame of `project` (loaded from `file`) lies in a clip of `frame_count` frames:
/// loading checks the length the project writes; this checks the one read from its video.
pub fn check_keyframes_in_clip(
    project: &Project,
    file: &Path,
    frame_count: u64,
) -> Result<(), ProjectError> {
    project
        .keyframes
        .iter()
        .filter(|keyframe| keyframe.is_main_view())
        .try_for_each(|keyframe| check_frame_in_clip(file, keyframe.frame, frame_count))
}

fn check_frame_in_clip(file: &Path, frame: u64, frame_count: u64) -> Result<(), ProjectError> {
    if frame < frame_count {
        return Ok(());
    }
    Err(ProjectError::invalid(
        file,
        Some(frame),
        "frame",
        format!(
            "frame {frame} is past the end of the clip ({frame_count} frames: 0 to {})",
            frame_count.saturating_sub(1)
        ),
    ))
}

pub fn validate_project(project: &Project, file: &Path) -> Result<(), ProjectError> {
    let checker = Checker {
        file,
        image: ImageBounds::of(project.video.as_ref()),
    };
    checker.header(project)?;
    checker.video("", project.video.as_ref())?;
    checker.camera("", &project.camera)?;
    let views = checker.views(project)?;
    let reference_ids = checker.references(project)?;
    let actor_ids = checker.actors(project)?;
    let mut first_index_of_frame: BTreeMap<(&str, u64), usize> = BTreeMap::new();
    for (index, keyframe) in project.keyframes.iter().enumerate() {
        let view = keyframe.view_id();
        let Some(clip) = views.get(view) else {
            return Err(checker.in_keyframe(
                keyframe.frame,
                "view",
                format!(
                    "{view:?} is not a view of the project ({})",
                    list(&views.keys().copied().collect())
                ),
            ));
        };
        if let Some(first) = first_index_of_frame.insert((view, keyframe.frame), index) {
            let of_view = if view == MAIN_VIEW {
                String::new()
            } else {
                format!(" of view {view:?}")
            };
            return Err(checker.in_keyframe(
                keyframe.frame,
                "frame",
                format!(
                    "keyframes[{first}] and keyframes[{index}] are both frame {}{of_view}: a \
                     frame has at most one key-frame",
                    keyframe.frame
                ),
            ));
        }
        let view_checker = Checker {
            file,
            image: clip.image,
        };
        view_checker
            .keyframe(keyframe, clip.frame_count, &reference_ids, &actor_ids)
            .map_err(|e| {
                if view == MAIN_VIEW {
                    e
                } else {
                    e.in_view(view)
                }
            })?;
    }
    checker.detections(project, &views, &actor_ids)?;
    Ok(())
}

/// What the checks of a view's key-frames and detections need.
#[derive(Debug, Clone, Copy)]
struct ViewClip {
    image: ImageBounds,
    frame_count: Option<u64>,
}

/// The image size the pixel checks use.
#[derive(Debug, Clone, Copy)]
struct ImageBounds {
    width: f64,
    height: f64,
    /// Whether the size comes from the project; if not, the checks use the largest image.
    known: bool,
}

impl ImageBounds {
    fn of(video: Option<&VideoInfo>) -> ImageBounds {
        let size = video.and_then(|video| Some((video.width?, video.height?)));
        match size {
            Some((width, height)) if width > 0 && height > 0 => ImageBounds {
                width: f64::from(width),
                height: f64::from(height),
                known: true,
            },
            _ => ImageBounds {
                width: f64::from(MAX_IMAGE_SIDE_PX),
                height: f64::from(MAX_IMAGE_SIDE_PX),
                known: false,
            },
        }
    }

    /// Why `point` is not a plausible pixel position, if it is not.
    fn implausible(&self, point: [f64; 2]) -> Option<String> {
        if !point.iter().all(|coordinate| coordinate.is_finite()) {
            return Some(format!("{} is not a finite position", show_point(point)));
        }
        let [x, y] = point;
        let margin_x = MAX_IMAGE_SIZES_OUTSIDE * self.width;
        let margin_y = MAX_IMAGE_SIZES_OUTSIDE * self.height;
        let inside = (-margin_x..=self.width + margin_x).contains(&x)
            && (-margin_y..=self.height + margin_y).contains(&y);
        (!inside).then(|| {
            format!(
                "{} lies more than {MAX_IMAGE_SIZES_OUTSIDE} image sizes outside the {} x {} \
                 image",
                show_point(point),
                self.width,
                self.height
            )
        })
    }
}

/// Runs the checks; holds what every message needs.
struct Checker<'a> {
    file: &'a Path,
    image: ImageBounds,
}

impl Checker<'_> {
    fn at(&self, field: impl Into<String>, message: impl Into<String>) -> ProjectError {
        ProjectError::invalid(self.file, None, field, message)
    }

    fn in_keyframe(
        &self,
        frame: u64,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> ProjectError {
        ProjectError::invalid(self.file, Some(frame), field, message)
    }

    fn header(&self, project: &Project) -> Result<(), ProjectError> {
        if project.format != PROJECT_FORMAT {
            return Err(self.at(
                "format",
                format!("{:?} is not {PROJECT_FORMAT:?}", project.format),
            ));
        }
        if project.version != FORMAT_VERSION {
            return Err(self.at(
                "version",
                format!(
                    "version {} is not the version this program reads and writes \
                     ({FORMAT_VERSION})",
                    project.version
                ),
            ));
        }
        Ok(())
    }

    fn video(&self, prefix: &str, video: Option<&VideoInfo>) -> Result<(), ProjectError> {
        let Some(video) = video else {
            return Err(self.at(
                format!("{prefix}video"),
                "missing: a project without a video file must give video.width, video.height, \
                 video.fps and video.frame_count",
            ));
        };
        match &video.path {
            Some(path) if path.trim().is_empty() => {
                return Err(self.at(
                    format!("{prefix}video.path"),
                    "empty: name the video file, or leave the field out (or null) for a \
                     project without video",
                ));
            }
            Some(_) => {}
            None => {
                if let Some(missing) = video_fields_missing(video).first() {
                    return Err(self.at(
                        format!("{prefix}{missing}"),
                        "missing: a project without a video file (no video.path) must give \
                         video.width, video.height, video.fps and video.frame_count",
                    ));
                }
            }
        }
        for (field, side) in [("video.width", video.width), ("video.height", video.height)] {
            let field = format!("{prefix}{field}");
            if let Some(side) = side
                && (side == 0 || side > MAX_IMAGE_SIDE_PX)
            {
                return Err(self.at(
                    field,
                    format!("{side} pixels is not an image size (1 to {MAX_IMAGE_SIDE_PX})"),
                ));
            }
        }
        if let Some(fps) = video.fps
            && !(fps.is_finite() && fps > 0.0 && fps <= MAX_FPS)
        {
            return Err(self.at(
                format!("{prefix}video.fps"),
                format!(
                    "{fps:?} is not a frame rate (more than 0 and at most {MAX_FPS:?} \
                         frames per second)"
                ),
            ));
        }
        if video.frame_count == Some(0) {
            return Err(self.at(
                format!("{prefix}video.frame_count"),
                "0: a clip has at least one frame",
            ));
        }
        if let Some(aspect) = video.pixel_aspect
            && !(aspect.is_finite() && (0.25..=4.0).contains(&aspect))
        {
            return Err(self.at(
                format!("{prefix}video.pixel_aspect"),
                format!(
                    "{aspect:?} is not a pixel aspect (width / height of a pixel, 0.25 to 4: \
                     16/15 ≈ 1.067 for 4:3 PAL, 64/45 ≈ 1.422 for 16:9 PAL, 1 for square)"
                ),
            ));
        }
        let mut previous = 0;
        for (index, &cut) in video.shot_cuts.iter().enumerate() {
            let field = format!("{prefix}video.shot_cuts[{index}]");
            if cut == 0 {
                return Err(self.at(
                    field,
                    "0: a cut is the first frame of a new shot, and frame 0 begins the first",
                ));
            }
            if cut <= previous {
                return Err(self.at(
                    field,
                    format!("{cut} after {previous}: the cuts must be increasing"),
                ));
            }
            if let Some(frame_count) = video.frame_count
                && cut >= frame_count
            {
                return Err(self.at(
                    field,
                    format!(
                        "{cut} is past the end of the clip ({frame_count} frames: 0 to {})",
                        frame_count - 1
                    ),
                ));
            }
            previous = cut;
        }
        Ok(())
    }

    fn camera(&self, prefix: &str, camera: &CameraSettings) -> Result<(), ProjectError> {
        if let Some(focal) = camera.focal_px
            && !(focal.is_finite() && focal > 0.0 && focal <= MAX_FOCAL_PX)
        {
            return Err(self.at(
                format!("{prefix}camera.focal_px"),
                format!(
                    "{focal:?} is not a focal length (more than 0 and at most {MAX_FOCAL_PX:e} \
                         pixels); write null to estimate it"
                ),
            ));
        }
        if let Some(point) = camera.principal_point {
            let [x, y] = point;
            let finite = x.is_finite() && y.is_finite();
            let inside =
                (0.0..=self.image.width).contains(&x) && (0.0..=self.image.height).contains(&y);
            if !finite || !inside {
                let image = if self.image.known {
                    format!("the {} x {} image", self.image.width, self.image.height)
                } else {
                    "any image".to_owned()
                };
                return Err(self.at(
                    format!("{prefix}camera.principal_point"),
                    format!(
                        "{} lies outside {image}; write null for the image centre",
                        show_point(point)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks `references[]`; returns their ids.
    fn references<'p>(&self, project: &'p Project) -> Result<BTreeSet<&'p str>, ProjectError> {
        let mut ids = BTreeSet::new();
        for (index, reference) in project.references.iter().enumerate() {
            let field = format!("references[{index}]");
            self.id(&field, &reference.id, &mut ids, "reference")?;
            for (name, size) in [
                ("width_m", reference.width_m),
                ("length_m", reference.length_m),
            ] {
                if !(size.is_finite() && size > 0.0 && size <= MAX_FLOOR_EXTENT_M) {
                    return Err(self.at(
                        format!("{field}.{name}"),
                        format!(
                            "{size:?} is not a rectangle side (more than 0 and at most \
                             {MAX_FLOOR_EXTENT_M:?} metres)"
                        ),
                    ));
                }
            }
            if let Some(origin) = reference.origin_m {
                if !origin.iter().all(|coordinate| {
                    coordinate.is_finite() && coordinate.abs() <= MAX_FLOOR_EXTENT_M
                }) {
                    return Err(self.at(
                        format!("{field}.origin_m"),
                        format!(
                            "{} is not a floor position (finite, within {MAX_FLOOR_EXTENT_M:?} \
                             metres of the origin)",
                            show_point(origin)
                        ),
                    ));
                }
                if index == 0 && origin != [0.0, 0.0] {
                    return Err(self.at(
                        format!("{field}.origin_m"),
                        format!(
                            "{}: the first reference defines the world (its corner 0 is the \
                             origin), so its origin_m must be [0, 0] or absent",
                            show_point(origin)
                        ),
                    ));
                }
            }
            if let Some(yaw) = reference.yaw_deg {
                if !yaw.is_finite() {
                    return Err(self.at(
                        format!("{field}.yaw_deg"),
                        format!("{yaw:?} is not an angle"),
                    ));
                }
                if index == 0 && yaw != 0.0 {
                    return Err(self.at(
                        format!("{field}.yaw_deg"),
                        format!(
                            "{yaw:?}: the first reference defines the world (its side 0 to 1 is \
                             +X), so its yaw_deg must be 0 or absent"
                        ),
                    ));
                }
            }
        }
        Ok(ids)
    }

    /// Checks `actors[]`; returns their ids.
    fn actors<'p>(&self, project: &'p Project) -> Result<BTreeSet<&'p str>, ProjectError> {
        let mut ids = BTreeSet::new();
        for (index, actor) in project.actors.iter().enumerate() {
            let field = format!("actors[{index}]");
            self.id(&field, &actor.id, &mut ids, "actor")?;
            if let Some(height) = actor.height_m {
                let (shortest, tallest) = HUMAN_HEIGHT_RANGE_M;
                if !(height.is_finite() && (shortest..=tallest).contains(&height)) {
                    return Err(self.at(
                        format!("{field}.height_m"),
                        format!(
                            "{height:?} m is not a human stature ({shortest:?} to {tallest:?} m; \
                             leave it out if unknown)"
                        ),
                    ));
                }
            }
            for (name, length) in &actor.bone_lengths_m {
                let bone_field = with_key(&format!("{field}.bone_lengths_m"), name);
                if Bone::from_name(name).is_none() {
                    let known: Vec<&str> = Bone::ALL.iter().map(|b| b.name()).collect();
                    return Err(self.at(
                        bone_field,
                        format!(
                            "{name:?} is not a bone of the default skeleton, whose bones are {}",
                            known.join(", ")
                        ),
                    ));
                }
                let (shortest, longest) = BONE_LENGTH_RANGE_M;
                if !(length.is_finite() && (shortest..=longest).contains(length)) {
                    return Err(self.at(
                        bone_field,
                        format!("{length:?} m is not a bone length ({shortest} to {longest} m)"),
                    ));
                }
            }
            if let Some(skeleton) = &actor.skeleton
                && skeleton != DEFAULT_SKELETON
            {
                return Err(self.at(
                    format!("{field}.skeleton"),
                    format!(
                        "{skeleton:?} is not a skeleton this program knows (only \
                             {DEFAULT_SKELETON:?})"
                    ),
                ));
            }
        }
        Ok(ids)
    }

    /// Checks `views[]`; returns every view's clip by id, the first view's (`"main"`) too.
    fn views<'p>(&self, project: &'p Project) -> Result<BTreeMap<&'p str, ViewClip>, ProjectError> {
        let mut clips = BTreeMap::new();
        clips.insert(
            MAIN_VIEW,
            ViewClip {
                image: self.image,
                frame_count: project.video.as_ref().and_then(|v| v.frame_count),
            },
        );
        let mut ids = BTreeSet::new();
        for (index, view) in project.views.iter().enumerate() {
            let field = format!("views[{index}]");
            if view.id == MAIN_VIEW {
                return Err(self.at(
                    format!("{field}.id"),
                    format!("{MAIN_VIEW:?} is the name of the first view (the top-level video)"),
                ));
            }
            self.id(&field, &view.id, &mut ids, "view")?;
            let image = ImageBounds::of(view.video.as_ref());
            let view_checker = Checker {
                file: self.file,
                image,
            };
            view_checker.video(&format!("{field}."), view.video.as_ref())?;
            view_checker.camera(&format!("{field}."), &view.camera)?;
            if let Some(offset) = view.time_offset_s
                && !(offset.is_finite() && offset.abs() <= MAX_TIME_OFFSET_S)
            {
                return Err(self.at(
                    format!("{field}.time_offset_s"),
                    format!(
                        "{offset:?} is not a time offset (finite, within {MAX_TIME_OFFSET_S} s)"
                    ),
                ));
            }
            clips.insert(
                view.id.as_str(),
                ViewClip {
                    image,
                    frame_count: view.video.as_ref().and_then(|v| v.frame_count),
                },
            );
        }
        Ok(clips)
    }

    /// Checks `detections[]`: an actor and a view the project lists, frame numbers in the
    /// clip, joints of the skeleton, plausible pixels and confidences in 0…1.
    fn detections(
        &self,
        project: &Project,
        views: &BTreeMap<&str, ViewClip>,
        actor_ids: &BTreeSet<&str>,
    ) -> Result<(), ProjectError> {
        for (index, detections) in project.detections.iter().enumerate() {
            let field = format!("detections[{index}]");
            if !actor_ids.contains(detections.actor.as_str()) {
                return Err(self.at(
                    format!("{field}.actor"),
                    format!(
                        "{:?} is not listed in the project's actors ({})",
                        detections.actor,
                        list(actor_ids)
                    ),
                ));
            }
            let view = detections.view_id();
            let Some(clip) = views.get(view) else {
                return Err(self.at(
                    format!("{field}.view"),
                    format!(
                        "{view:?} is not a view of the project ({})",
                        list(&views.keys().copied().collect())
                    ),
                ));
            };
            for (key, joints) in &detections.frames {
                let frame_field = with_key(&format!("{field}.frames"), key);
                let Ok(frame) = key.parse::<u64>() else {
                    return Err(self.at(
                        frame_field,
                        format!("{key:?} is not a frame number (0, 1, 2…)"),
                    ));
                };
                if let Some(count) = clip.frame_count
                    && frame >= count
                {
                    return Err(self.at(
                        frame_field,
                        format!(
                            "frame {frame} is past the end of the clip ({count} frames: 0 to {})",
                            count.saturating_sub(1)
                        ),
                    ));
                }
                for (name, [x, y, confidence]) in joints {
                    let joint_field = with_key(&frame_field, name);
                    if Joint::from_name(name).is_none() {
                        return Err(self.at(
                            joint_field,
                            format!("{name:?} is not a joint of the default skeleton"),
                        ));
                    }
                    if let Some(problem) = clip.image.implausible([*x, *y]) {
                        return Err(self.at(joint_field, problem));
                    }
                    if !(confidence.is_finite() && (0.0..=1.0).contains(confidence)) {
                        return Err(self.at(
                            joint_field,
                            format!("confidence {confidence:?} is not in 0…1"),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// Checks that an id is not empty and not taken, and records it.
    fn id<'p>(
        &self,
        field: &str,
        id: &'p str,
        ids: &mut BTreeSet<&'p str>,
        what: &str,
    ) -> Result<(), ProjectError> {
        if id.trim().is_empty() {
            return Err(self.at(
                format!("{field}.id"),
                format!("empty: every {what} needs an id"),
            ));
        }
        if !ids.insert(id) {
            return Err(self.at(
                format!("{field}.id"),
                format!("{id:?} is already the id of an earlier {what}: ids must be unique"),
            ));
        }
        Ok(())
    }

    fn keyframe(
        &self,
        keyframe: &Keyframe,
        frame_count: Option<u64>,
        reference_ids: &BTreeSet<&str>,
        actor_ids: &BTreeSet<&str>,
    ) -> Result<(), ProjectError> {
        let frame = keyframe.frame;
        if let Some(frame_count) = frame_count {
            check_frame_in_clip(self.file, frame, frame_count)?;
        }
        let mut marked_references: BTreeMap<&str, usize> = BTreeMap::new();
        for (index, mark) in keyframe.floor.iter().enumerate() {
            let field = format!("floor[{index}]");
            if !reference_ids.contains(mark.reference.as_str()) {
                return Err(self.in_keyframe(
                    frame,
                    format!("{field}.reference"),
                    format!(
                        "{:?} is not the id of a reference in the project's references ({})",
                        mark.reference,
                        list(reference_ids)
                    ),
                ));
            }
            if let Some(first) = marked_references.insert(&mark.reference, index) {
                return Err(self.in_keyframe(
                    frame,
                    format!("{field}.reference"),
                    format!(
                        "reference {:?} is already marked in this key-frame (floor[{first}])",
                        mark.reference
                    ),
                ));
            }
            self.floor_corners(frame, &field, mark)?;
        }
        for (actor_id, marks) in &keyframe.actors {
            let field = with_key("actors", actor_id);
            if !actor_ids.contains(actor_id.as_str()) {
                return Err(self.in_keyframe(
                    frame,
                    field,
                    format!(
                        "actor {actor_id:?} is not listed in the project's actors ({})",
                        list(actor_ids)
                    ),
                ));
            }
            self.actor_marks(frame, &field, actor_id, marks)?;
        }
        Ok(())
    }

    fn actor_marks(
        &self,
        frame: u64,
        field: &str,
        actor_id: &str,
        marks: &ActorMarks,
    ) -> Result<(), ProjectError> {
        let joints_field = format!("{field}.joints");
        for (name, mark) in &marks.joints {
            let joint_field = with_key(&joints_field, name);
            let Some(joint) = Joint::from_name(name) else {
                let known: Vec<&str> = Joint::ALL.iter().map(|joint| joint.name()).collect();
                return Err(self.in_keyframe(
                    frame,
                    joint_field,
                    format!(
                        "{name:?} (actor {actor_id:?}) is not a joint of the default skeleton, \
                         whose joints are {}",
                        known.join(", ")
                    ),
                ));
            };
            match mark.px {
                Some(px) => {
                    if let Some(problem) = self.image.implausible(px) {
                        return Err(self.in_keyframe(frame, format!("{joint_field}.px"), problem));
                    }
                }
                None if mark.position_m.is_none() => {
                    return Err(self.in_keyframe(
                        frame,
                        format!("{joint_field}.px"),
                        "missing: a joint is clicked (px) or placed in 3D (position_m)".to_owned(),
                    ));
                }
                None => {}
            }
            if let Some(position) = mark.position_m
                && let Some(problem) = implausible_position(position)
            {
                return Err(self.in_keyframe(frame, format!("{joint_field}.position_m"), problem));
            }
            if mark.depth.is_some() && joint.depth_parent(false).is_none() {
                return Err(self.in_keyframe(
                    frame,
                    format!("{joint_field}.depth"),
                    format!(
                        "{name} is the root and has no parent joint, so a depth hint means \
                         nothing for it"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks that a floor mark's corners can be the image of a rectangle on the floor: four
    /// distinct points, no three in a line, going around a convex quadrilateral (a rectangle
    /// in front of a pinhole camera always images as one, corners in order around it).
    fn floor_corners(&self, frame: u64, field: &str, mark: &FloorMark) -> Result<(), ProjectError> {
        let corners_field = format!("{field}.corners_px");
        let fail = |message: String| Err(self.in_keyframe(frame, corners_field.clone(), message));
        let corners: [[f64; 2]; 4] = match mark.corners_px.as_slice() {
            &[a, b, c, d] => [a, b, c, d],
            other => {
                return fail(format!(
                    "{} corners given; a floor mark has exactly 4 (corner 0, 1, 2, 3 around the \
                     rectangle)",
                    other.len()
                ));
            }
        };
        for (index, corner) in corners.iter().enumerate() {
            if let Some(problem) = self.image.implausible(*corner) {
                return fail(format!("corner {index}: {problem}"));
            }
        }
        for first in 0..4 {
            for second in first + 1..4 {
                if distance(corners[first], corners[second]) < MIN_CORNER_SEPARATION_PX {
                    return fail(format!(
                        "corners {first} and {second} are the same point {}",
                        show_point(corners[first])
                    ));
                }
            }
        }
        let diagonal = distance(corners[0], corners[2]).max(distance(corners[1], corners[3]));
        let min_off_line = MIN_CORNER_OFF_LINE_PX.max(MIN_CORNER_OFF_LINE_FRACTION * diagonal);
        for left_out in (0..4).rev() {
            let triangle: Vec<usize> = (0..4).filter(|&index| index != left_out).collect();
            if let Some((apex, base_a, base_b, off_line)) = flattest_corner(&corners, &triangle)
                && off_line < min_off_line
            {
                return fail(format!(
                    "corners {}, {} and {} are (nearly) in a line: corner {apex} is {off_line:.2} \
                         px from the line through corners {base_a} and {base_b}, and needs at least \
                         {min_off_line:.2} px (1 px or 1% of the diagonal) for the mark to outline \
                         a rectangle",
                    triangle[0], triangle[1], triangle[2]
                ));
            }
        }
        let turns: Vec<f64> = (0..4)
            .map(|index| {
                let [a, b, c] = [index, (index + 1) % 4, (index + 2) % 4].map(|i| corners[i]);
                cross(sub(b, a), sub(c, b))
            })
            .collect();
        let left_turns = turns.iter().filter(|&&turn| turn > 0.0).count();
        match left_turns {
            0 | 4 => Ok(()),
            2 => {
                let sides = if segments_cross(corners[0], corners[1], corners[2], corners[3]) {
                    "sides 0-1 and 2-3"
                } else {
                    "sides 1-2 and 3-0"
                };
                fail(format!(
                    "the quadrilateral crosses itself ({sides} cross): the corners must be given \
                     in order around the rectangle"
                ))
            }
            _ => {
                let odd_turn_is_left = left_turns == 1;
                let odd = turns
                    .iter()
                    .position(|&turn| (turn > 0.0) == odd_turn_is_left)
                    .unwrap_or(0);
                fail(format!(
                    "the quadrilateral is not convex (it caves in at corner {}): a rectangle on \
                     the floor always looks convex, so a corner is misplaced",
                    (odd + 1) % 4
                ))
            }
        }
    }
}

/// Of a triangle of corners, the corner nearest to the line through the other two (it is the
/// one opposite the longest side): (that corner, the other two, its distance in px).
fn flattest_corner(
    corners: &[[f64; 2]; 4],
    triangle: &[usize],
) -> Option<(usize, usize, usize, f64)> {
    let &[a, b, c] = triangle else {
        return None;
    };
    let doubled_area = cross(sub(corners[b], corners[a]), sub(corners[c], corners[a])).abs();
    [(a, b, c), (b, c, a), (c, a, b)]
        .into_iter()
        .map(|(apex, base_a, base_b)| {
            let base = distance(corners[base_a], corners[base_b]);
            (apex, base_a, base_b, doubled_area / base)
        })
        .min_by(|left, right| left.3.total_cmp(&right.3))
}

/// Whether the segments p-q and r-s cross.
fn segments_cross(p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]) -> bool {
    let side = |a: [f64; 2], b: [f64; 2], point: [f64; 2]| cross(sub(b, a), sub(point, a));
    side(p, q, r) * side(p, q, s) < 0.0 && side(r, s, p) * side(r, s, q) < 0.0
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    let [dx, dy] = sub(a, b);
    dx.hypot(dy)
}

fn show_point([x, y]: [f64; 2]) -> String {
    format!("({x:?}, {y:?})")
}

/// The ids as messages list them: `"a", "b"`, or `none` for no ids.
fn list(ids: &BTreeSet<&str>) -> String {
    if ids.is_empty() {
        "there are none".to_owned()
    } else {
        let quoted: Vec<String> = ids.iter().map(|id| format!("{id:?}")).collect();
        format!("known: {}", quoted.join(", "))
    }
}

/// Farthest a joint placed in 3D may be from the world's origin, in metres.
const MAX_POSITION_M: f64 = 10_000.0;

/// What is wrong with a joint's `position_m`, if anything.
fn implausible_position(position: [f64; 3]) -> Option<String> {
    if position.iter().any(|v| !v.is_finite()) {
        return Some(format!(
            "{position:?} is not a point: every coordinate must be a finite number of metres"
        ));
    }
    if position.iter().any(|v| v.abs() > MAX_POSITION_M) {
        return Some(format!(
            "{position:?} is more than {MAX_POSITION_M} m from the floor's origin: positions are in metres"
        ));
    }
    None
}

#[cfg(test)]
mod tests;

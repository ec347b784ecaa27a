//! Every actor's skeleton on a frame of a solution, as both the overlay and the 3D view draw
//! it: its colour, its joints in the world and where each joint's value came from.

use nalgebra::Point3;

use crate::body::{Bone, Joint};
use crate::motion::{JointOrigin, PoseSource, Solution};
use crate::project::Project;

use super::colors::actor_color;

/// One actor's skeleton on one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawnSkeleton {
    /// Index in the project's actors.
    pub actor_index: usize,
    pub color: [f32; 4],
    /// Indexed by [`Joint::index`], world metres.
    pub joints: [Point3<f64>; Joint::COUNT],
    /// Each joint's origin, where the solution traced it (with tracking or the network).
    pub origins: Option<[JointOrigin; Joint::COUNT]>,
    /// The frame is an in-between (interpolated, unless its traces say otherwise).
    pub inbetween: bool,
    /// On a key-frame, the bones whose side in depth the fit could not settle.
    pub uncertain: Vec<Bone>,
}

impl DrawnSkeleton {
    /// Where the joint's value came from: its trace's origin, or without traces the pose's
    /// source (a key-frame's joints are clicked, an in-between's interpolated).
    pub fn origin(&self, joint: Joint) -> JointOrigin {
        match &self.origins {
            Some(origins) => origins[joint.index()],
            None if self.inbetween => JointOrigin::Interpolated,
            None => JointOrigin::Clicked,
        }
    }
}

/// The skeletons of every fitted actor on `frame`, in the solution's order.
pub fn skeletons_at(
    project: &Project,
    solution: Option<&Solution>,
    frame: u64,
) -> Vec<DrawnSkeleton> {
    let Some(solution) = solution else {
        return Vec::new();
    };
    solution
        .actors
        .iter()
        .filter_map(|actor| {
            let actor_index = project
                .actors
                .iter()
                .position(|a| a.id == actor.actor_id)
                .unwrap_or(0);
            let joints = actor.joints(frame as usize)?;
            Some(DrawnSkeleton {
                actor_index,
                color: actor_color(project, actor_index),
                joints,
                origins: actor
                    .traces
                    .get(frame as usize)
                    .map(|t| std::array::from_fn(|i| t[i].origin)),
                inbetween: actor
                    .poses
                    .get(frame as usize)
                    .is_some_and(|(_, source)| *source == PoseSource::Inbetween),
                uncertain: actor
                    .fit
                    .keyframes
                    .iter()
                    .find(|k| k.frame == frame)
                    .map(|k| k.guessed.clone())
                    .unwrap_or_default(),
            })
        })
        .collect()
}

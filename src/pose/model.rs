//! The landmark model run on the CPU through tract (pure Rust): MediaPipe's BlazePose GHUM 3D
//! "full" landmark model with its fp16 weights folded to fp32 (`assets/pose/SOURCE.md`; tract
//! has no `DEQUANTIZE`). The bundled model is compiled into the program; another file of the
//! same model can be given instead (`--pose-model`), and a file that is not such a model is
//! refused with a message that says what is wrong.
//!
//! One [`LandmarkModel`] holds the optimized plan; each thread that runs it keeps its own
//! [`LandmarkRunner`] (tract's state: its buffers are reused from one crop to the next).

use std::path::Path;
use std::sync::Arc;

use tract_tflite::prelude::*;

use super::PoseError;
use super::crop::Crop;
use super::roi::CROP_SIZE;

/// The bundled model (12.7 MB), from the `mediapipe==0.10.14` wheel.
static BUNDLED_MODEL: &[u8] = include_bytes!("../../assets/pose/pose_landmark_full_fp32.tflite");

/// The model's outputs for one crop, as the network gives them (`assets/pose/MODEL.md`).
#[derive(Clone, PartialEq)]
pub struct RawOutputs {
    /// 39 × (x, y, z, visibility logit, presence logit), crop pixels.
    pub landmarks: Vec<f32>,
    /// The pose's presence, a probability.
    pub presence: f32,
    /// 64 × 64 × 39 heatmap logits (rows, columns, landmark).
    pub heatmap: Vec<f32>,
    /// 39 × (x, y, z) metres, crop axes, origin between the hips.
    pub world: Vec<f32>,
}

impl std::fmt::Debug for RawOutputs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RawOutputs(presence {})", self.presence)
    }
}

/// The landmark counts of the model's outputs.
pub const MODEL_LANDMARKS: usize = 39;
pub const HEATMAP_SIZE: usize = 64;

type Plan = TypedRunnableModel;

/// The optimized model, shared by the threads that run it.
#[derive(Clone)]
pub struct LandmarkModel {
    plan: Arc<Plan>,
    /// Which model this is (the cache's key): its file's name and size.
    name: String,
}

impl std::fmt::Debug for LandmarkModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LandmarkModel")
    }
}

impl LandmarkModel {
    /// The model compiled into the program.
    pub fn bundled() -> Result<LandmarkModel, PoseError> {
        Self::from_bytes(
            BUNDLED_MODEL,
            "the bundled model",
            format!("pose_landmark_full_fp32.tflite {}", BUNDLED_MODEL.len()),
        )
    }

    /// Which model this is: its file's name and size in bytes.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// A model file (the same model converted again, or a newer conversion of it).
    pub fn from_file(path: &Path) -> Result<LandmarkModel, PoseError> {
        let bytes = std::fs::read(path).map_err(|e| PoseError::Model {
            what: path.display().to_string(),
            reason: e.to_string(),
        })?;
        let name = format!(
            "{} {}",
            path.file_name().unwrap_or_default().to_string_lossy(),
            bytes.len()
        );
        Self::from_bytes(&bytes, &path.display().to_string(), name)
    }

    fn from_bytes(bytes: &[u8], what: &str, name: String) -> Result<LandmarkModel, PoseError> {
        let refuse = |reason: String| PoseError::Model {
            what: what.to_owned(),
            reason,
        };
        let model = tract_tflite::tflite()
            .model_for_read(&mut std::io::Cursor::new(bytes))
            .map_err(|e| refuse(format!("not a TFLite model tract can read: {e}")))?;
        let inputs = model.input_outlets().map_err(|e| refuse(e.to_string()))?;
        let outputs = model.output_outlets().map_err(|e| refuse(e.to_string()))?;
        let expected_input: [usize; 4] = [1, CROP_SIZE, CROP_SIZE, 3];
        let input_shape = inputs
            .first()
            .and_then(|outlet| model.outlet_fact(*outlet).ok())
            .and_then(|fact| fact.shape.as_concrete().map(<[usize]>::to_vec));
        if inputs.len() != 1 || input_shape.as_deref() != Some(&expected_input[..]) {
            return Err(refuse(format!(
                "its input is {input_shape:?}, not one RGB crop of {CROP_SIZE} × {CROP_SIZE}: \
                 not the pose landmark model"
            )));
        }
        if outputs.len() != 5 {
            return Err(refuse(format!(
                "it has {} outputs, not the landmark model's 5",
                outputs.len()
            )));
        }
        let plan = model
            .into_optimized()
            .and_then(|m| m.into_runnable())
            .map_err(|e| refuse(format!("tract cannot run it: {e}")))?;
        Ok(LandmarkModel { plan, name })
    }

    /// A runner for one thread.
    pub fn runner(&self) -> Result<LandmarkRunner, PoseError> {
        let state = self.plan.spawn().map_err(|e| PoseError::Inference {
            reason: e.to_string(),
        })?;
        Ok(LandmarkRunner { state })
    }
}

/// Runs the model on crops, on one thread.
pub struct LandmarkRunner {
    state: TypedSimpleState,
}

impl std::fmt::Debug for LandmarkRunner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LandmarkRunner")
    }
}

impl LandmarkRunner {
    /// The model's outputs for one crop.
    pub fn run(&mut self, crop: &Crop) -> Result<RawOutputs, PoseError> {
        let fail = |reason: String| PoseError::Inference { reason };
        let input = Tensor::from_shape(&[1, CROP_SIZE, CROP_SIZE, 3], &crop.rgb)
            .map_err(|e| fail(e.to_string()))?;
        let outputs = self
            .state
            .run(tvec![input.into()])
            .map_err(|e| fail(e.to_string()))?;
        let floats = |index: usize, len: usize| -> Result<Vec<f32>, PoseError> {
            let tensor = outputs
                .get(index)
                .ok_or_else(|| fail(format!("output {index} is missing")))?;
            let view = tensor
                .try_as_plain_ram()
                .map_err(|e| fail(format!("output {index}: {e}")))?;
            let values = view
                .as_slice::<f32>()
                .map_err(|e| fail(format!("output {index}: {e}")))?;
            if values.len() != len {
                return Err(fail(format!(
                    "output {index} has {} values, not {len}",
                    values.len()
                )));
            }
            Ok(values.to_vec())
        };
        Ok(RawOutputs {
            landmarks: floats(0, MODEL_LANDMARKS * 5)?,
            presence: floats(1, 1)?[0],
            heatmap: floats(3, HEATMAP_SIZE * HEATMAP_SIZE * MODEL_LANDMARKS)?,
            world: floats(4, MODEL_LANDMARKS * 3)?,
        })
    }
}

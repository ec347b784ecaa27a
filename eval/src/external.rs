//! Any other solver on the same draws (`mocap-eval --bvh … --solver-command "…"`): the
//! scenario's project is written to a scratch folder, the command is run as the spec's
//! `solve` contract says (`COMMAND solve PROJECT --joints FILE.csv --cameras FILE.json`, see
//! `../shared/spec/project-format.md`, "Outputs of solve"), and its joints CSV is read back,
//! so that the plain OpenCV baseline (`../shared/baselines/opencv_baseline.py`) or any later
//! tool is scored by exactly the same draws and the same errors as the fit.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use nalgebra::Point3;

use mocap_annotator::body::Joint;
use mocap_annotator::project::{Project, save_project};

use crate::body::EvalError;

/// An external solver: a program and the arguments before `solve`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExternalSolver {
    pub program: String,
    pub arguments: Vec<String>,
}

impl ExternalSolver {
    /// Splits a command line on white space (`python3 path/to/solver.py`).
    pub fn parse(command: &str) -> Result<ExternalSolver, EvalError> {
        let mut words = command.split_whitespace().map(str::to_string);
        let program = words
            .next()
            .ok_or_else(|| EvalError::External("the solver command is empty".into()))?;
        Ok(ExternalSolver {
            program,
            arguments: words.collect(),
        })
    }

    /// The command as the user wrote it, for the tables.
    pub fn label(&self) -> String {
        let last = self
            .arguments
            .last()
            .map_or(self.program.as_str(), String::as_str);
        Path::new(last)
            .file_name()
            .map_or(last.to_string(), |name| name.to_string_lossy().into_owned())
    }
}

/// Each frame's joints of one actor (world metres; `None` where no row was written).
pub type JointsByFrame = BTreeMap<u64, [Option<Point3<f64>>; Joint::COUNT]>;

/// What an external solver wrote: each frame's joints of the first actor (world metres;
/// `None` where it wrote no row) and how long it took.
#[derive(Debug, Clone)]
pub struct ExternalSolution {
    pub frames: JointsByFrame,
    pub seconds: f64,
}

/// Runs `solver` on `project` (see the module documentation).
pub fn solve_external(
    solver: &ExternalSolver,
    project: &Project,
) -> Result<ExternalSolution, EvalError> {
    let scratch = tempfile::tempdir()
        .map_err(|e| EvalError::External(format!("cannot make a scratch folder: {e}")))?;
    let project_path = scratch.path().join("take.mocap.json");
    save_project(project, &project_path)
        .map_err(|e| EvalError::External(format!("cannot write the take's project: {e}")))?;
    let joints_path = scratch.path().join("joints.csv");
    let cameras_path = scratch.path().join("cameras.json");
    let started = Instant::now();
    let output = Command::new(&solver.program)
        .args(&solver.arguments)
        .arg("solve")
        .arg(&project_path)
        .arg("--joints")
        .arg(&joints_path)
        .arg("--cameras")
        .arg(&cameras_path)
        .output()
        .map_err(|e| EvalError::External(format!("cannot run {}: {e}", solver.program)))?;
    let seconds = started.elapsed().as_secs_f64();
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        let last = stderr.lines().last().unwrap_or("").trim().to_string();
        return Err(EvalError::External(format!(
            "{} exited with {}: {last}",
            solver.label(),
            output.status
        )));
    }
    let text = std::fs::read_to_string(&joints_path)
        .map_err(|e| EvalError::External(format!("{} wrote no joints CSV: {e}", solver.label())))?;
    let actor = project.actors.first().map(|a| a.id.as_str());
    let frames = parse_joints_csv(&text, actor)?;
    Ok(ExternalSolution { frames, seconds })
}

/// The joints CSV's rows of one actor, by frame (spec "joints CSV").
pub fn parse_joints_csv(text: &str, actor: Option<&str>) -> Result<JointsByFrame, EvalError> {
    let bad =
        |line: usize, what: String| EvalError::External(format!("joints CSV, line {line}: {what}"));
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| bad(1, e.to_string()))?.clone();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| bad(1, format!("no column {name}")))
    };
    let [frame, actor_column, joint, x, y, z] =
        ["frame", "actor", "joint", "x_m", "y_m", "z_m"].map(column);
    let (frame, actor_column, joint, x, y, z) = (frame?, actor_column?, joint?, x?, y?, z?);
    let mut frames = JointsByFrame::new();
    for (i, record) in reader.records().enumerate() {
        let line = i + 2;
        let record = record.map_err(|e| bad(line, e.to_string()))?;
        let field = |c: usize| record.get(c).unwrap_or("");
        if actor.is_some_and(|a| field(actor_column) != a) {
            continue;
        }
        let Some(j) = Joint::from_name(field(joint)) else {
            continue; // a joint the evaluation does not score
        };
        let n = field(frame).parse::<u64>().map_err(|_| {
            bad(
                line,
                format!("frame {:?} is not a frame number", field(frame)),
            )
        })?;
        let number = |c: usize| {
            field(c)
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(line, format!("{:?} is not a finite number", field(c))))
        };
        let point = Point3::new(number(x)?, number(y)?, number(z)?);
        frames.entry(n).or_insert([None; Joint::COUNT])[j.index()] = Some(point);
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_of_the_actor_are_read_by_frame_and_joint() {
        let text = "frame,actor,joint,x_m,y_m,z_m,source,reprojection_px\n\
                    0,a,pelvis,1,2,0.9,keyframe,\n\
                    0,b,pelvis,5,5,5,keyframe,\n\
                    3,a,left_knee,1.5,2,0.5,inbetween,0.7\n\
                    3,a,tail,0,0,0,inbetween,\n";
        let frames = parse_joints_csv(text, Some("a")).unwrap();
        assert_eq!(frames.len(), 2);
        assert_eq!(
            frames[&0][Joint::Pelvis.index()],
            Some(Point3::new(1.0, 2.0, 0.9))
        );
        assert!(frames[&0][Joint::LeftKnee.index()].is_none());
        assert_eq!(
            frames[&3][Joint::LeftKnee.index()],
            Some(Point3::new(1.5, 2.0, 0.5))
        );
    }

    #[test]
    fn a_malformed_row_names_its_line() {
        let text = "frame,actor,joint,x_m,y_m,z_m\n0,a,pelvis,1,NaN,0\n";
        let error = parse_joints_csv(text, Some("a")).unwrap_err().to_string();
        assert!(error.contains("line 2"), "{error}");
        let error = parse_joints_csv("frame,joint\n", None)
            .unwrap_err()
            .to_string();
        assert!(error.contains("no column actor"), "{error}");
    }

    #[test]
    fn a_failing_command_is_an_error_naming_it() {
        let solver = ExternalSolver::parse("false").unwrap();
        let project = Project::new_for_clip(640, 480, 30.0, 10);
        let error = solve_external(&solver, &project).unwrap_err().to_string();
        assert!(error.contains("false"), "{error}");
        assert!(ExternalSolver::parse("  ").is_err());
    }
}

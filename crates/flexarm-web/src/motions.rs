//! The motion builder's side of the server (issue 15 §3): a motion the page
//! built from primitives (joint steps, holds, lines and arcs — a circle is
//! two arcs) arrives as the motion file's own type ([`MotionSpec`], the keys
//! of docs/motion-file.md as JSON), is checked key by key, planned through
//! the inverse kinematics (Appendix C.3) and checked point by point against
//! the joint limits and the amplifiers (`flexarm_model::motion::check`).
//! The preview is the path sampled for the page to draw, and the check's
//! peaks and margins, or where and why the motion fails.

use crate::lab::Lab;
use crate::runs::{RequestError, refuse};
use flexarm_model::motion::{MotionError, MotionPlan, MotionReport, MotionSpec, check};
use serde::Serialize;
use std::sync::Arc;

/// Points the preview samples per segment (its ends included).
pub const PREVIEW_POINTS_PER_SEGMENT: usize = 60;

/// The name a motion from the page is planned and reported under.
const SOURCE_NAME: &str = "motion";

/// A motion the page sent, checked key by key and planned on `lab`'s arm:
/// a key's problem is refused naming `motion.<key>`; a segment that cannot
/// be planned (out of reach, a singular posture) names `motion` and says
/// which segment, when and where.
pub fn plan(lab: &Lab, spec: &MotionSpec) -> Result<Arc<MotionPlan>, RequestError> {
    let joints = lab.designs().arm().dims().joints;
    spec.validate(joints)
        .map_err(|(key, reason)| refuse(format!("motion.{key}"), reason))?;
    MotionPlan::new(SOURCE_NAME, spec, Some(lab.kinematics()))
        .map(Arc::new)
        .map_err(|e| refuse("motion", e.to_string()))
}

/// One segment's place in time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentSpan {
    pub kind: &'static str,
    pub start_s: f64,
    pub end_s: f64,
}

/// Where and why a planned motion fails its check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Failure {
    /// From 0, as the builder lists them; `None` for a problem of the whole motion.
    pub segment: Option<usize>,
    pub time_s: Option<f64>,
    /// The rigid tip there (m, base frame).
    pub tip_m: Option<[f64; 3]>,
    pub reason: String,
}

/// What the page draws before a motion runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionPreview {
    /// Whether every checked point is inside the limits (the motion may run).
    pub ok: bool,
    pub failure: Option<Failure>,
    /// The check's peaks and margins per joint, when it passed.
    pub report: Option<MotionReport>,
    pub segments: Vec<SegmentSpan>,
    /// When the last moving segment ends (s): the measures are taken after it.
    pub manoeuvre_end_s: f64,
    pub end_s: f64,
    /// The sampled path: times (s), joint angles (deg, model convention,
    /// docs/conventions.md §2) per joint, and the rigid tip (m, base frame).
    /// Sampling stops where the path first leaves the workspace.
    pub time_s: Vec<f64>,
    pub angles_deg: Vec<Vec<f64>>,
    pub tip_m: Vec<[f64; 3]>,
    /// The joints' ranges (deg, model convention): Table 3.5.
    pub lower_limit_deg: Vec<f64>,
    pub upper_limit_deg: Vec<f64>,
}

/// `spec` checked on `lab`'s arm and sampled for the page. A key that is
/// wrong is an error naming it; a motion that plans but fails its check is
/// a preview with `ok: false` saying where.
pub fn preview(lab: &Lab, spec: &MotionSpec) -> Result<MotionPreview, RequestError> {
    let plan = plan(lab, spec)?;
    let arm = lab.designs().arm();
    let (ok, failure, report) = match check(&plan, &**arm) {
        Ok(report) => (true, None, Some(report)),
        Err(MotionError::Segment(e)) => (
            false,
            Some(Failure {
                segment: Some(e.index),
                time_s: Some(e.time_s),
                tip_m: e.tip_m,
                reason: e.problem.to_string(),
            }),
            None,
        ),
        Err(e @ MotionError::File(_)) => (
            false,
            Some(Failure {
                segment: None,
                time_s: None,
                tip_m: None,
                reason: e.to_string(),
            }),
            None,
        ),
    };
    let joints = plan.joint_count();
    let mut preview = MotionPreview {
        ok,
        failure,
        report,
        segments: plan
            .segments()
            .iter()
            .map(|s| SegmentSpan {
                kind: s.kind.key(),
                start_s: s.start_s,
                end_s: s.end_s(),
            })
            .collect(),
        manoeuvre_end_s: plan.manoeuvre_end_s(),
        end_s: plan.end_time_s(),
        time_s: Vec::new(),
        angles_deg: vec![Vec::new(); joints],
        tip_m: Vec::new(),
        lower_limit_deg: arm
            .joints()
            .iter()
            .map(|p| p.lower_limit_rad.to_degrees())
            .collect(),
        upper_limit_deg: arm
            .joints()
            .iter()
            .map(|p| p.upper_limit_rad.to_degrees())
            .collect(),
    };
    let mut r = plan.new_reference();
    'segments: for segment in plan.segments() {
        let step_s = segment.duration_s / (PREVIEW_POINTS_PER_SEGMENT - 1) as f64;
        for k in 0..PREVIEW_POINTS_PER_SEGMENT {
            let time_s = segment.start_s + k as f64 * step_s;
            if plan.try_sample_into(time_s, &mut r).is_err() {
                break 'segments;
            }
            preview.time_s.push(time_s);
            for (column, angle) in preview.angles_deg.iter_mut().zip(&r.angles_rad) {
                column.push(angle.to_degrees());
            }
            if let Some(tip) = plan.tip_of(&r.angles_rad) {
                preview.tip_m.push(tip);
            }
        }
    }
    Ok(preview)
}

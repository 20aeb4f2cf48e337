//! The ROS 2 node (ros2-client + tokio): a thin adapter around the core.
//!
//! - [`run`]: start-up, the participant, spawning everything, shutdown;
//! - [`services`]: the service handlers and the one service loop;
//! - [`guidance_io`]: the master and fixed-pose subscribers next to the
//!   fixed-period loop that reads them, and what the loop publishes;
//! - [`knobs`]: `instance` and `project` on the active subspace;
//! - [`dependents`]: a multi-object task's later objects, re-solved live;
//! - [`sequence_io`]: the `follow_sequence` action and `next_step`;
//! - [`convert`]: every wire ↔ core conversion; [`wire`]: the message
//!   mirrors; [`markers`]: the RViz view of a subspace;
//! - [`tf_io`]: TF in (fixed objects placed from `/tf`, `/tf_static`) and
//!   the target as a TF frame;
//! - [`params`]: the typed parameter table; [`ros`]: names, QoS, logging.
//!
//! The task itself lives in [`pmf::session`]; the node locks, swaps and
//! publishes. Every request is answered: bad content gets a non-OK code
//! and a message naming the field, and the node keeps serving.

pub mod convert;
pub mod dependents;
pub mod guidance_io;
pub mod knobs;
pub mod markers;
pub mod params;
pub mod ros;
pub mod run;
pub mod sequence_io;
pub mod services;
pub mod status;
pub mod tf_io;
pub mod wire;

use nalgebra::Isometry3;
use std::sync::Mutex;
use std::time::Instant;

use params::NodeParams;
use pmf::frames::FrameTree;
use pmf::session::Session;
pub use run::{run, RunOptions};

/// Response codes of `solve` and `set_task` (as in the `.srv` files).
pub mod code {
    /// Solved.
    pub const OK: u8 = 0;
    /// The request is malformed; the message names the field.
    pub const INVALID_REQUEST: u8 = 1;
    /// No pose satisfies the constraints.
    pub const INCOMPATIBLE: u8 = 2;
    /// The solver could not decide.
    pub const NOT_DECOUPLED: u8 = 3;
    /// A bug: the message says what happened.
    pub const INTERNAL_ERROR: u8 = 4;
    /// `instance` / `project`: no active task, or one without a solution.
    pub const NO_SUBSPACE: u8 = 5;
}

/// Selection modes of `set_task`.
pub mod selection {
    /// Nearest to the current master pose (or the reference if none yet).
    pub const NEAREST_CURRENT: u8 = 0;
    /// Nearest to the task's reference pose.
    pub const NEAREST_REFERENCE: u8 = 1;
    /// By index.
    pub const INDEX: u8 = 2;
}

/// The latest master pose, as the subscriber stored it.
#[derive(Debug, Clone)]
pub struct MasterSample {
    /// Pose in the master base frame.
    pub pose: Isometry3<f64>,
    /// When it arrived.
    pub arrived: Instant,
    /// Its header stamp.
    pub stamp: wire::Time,
}

/// State shared between services, subscribers and the loop.
#[derive(Debug)]
pub struct Shared {
    /// The active task.
    pub session: Session,
    /// Latest valid master pose.
    pub master: Option<MasterSample>,
    /// Master and fixed-pose messages dropped as invalid.
    pub dropped_inputs: u64,
    /// Parameter values.
    pub params: NodeParams,
    /// The operator is present (clutch engaged): the `operator_present`
    /// topic and service; true at start-up.
    pub operator_present: bool,
    /// The TF frames received on `/tf` and `/tf_static`.
    pub frames: FrameTree,
    /// Mapped fixed objects of the active task whose frame cannot be
    /// found, one sentence each (empty: all placed).
    pub tf_problems: Vec<String>,
    /// The sequence being followed, if any.
    pub sequence: Option<SequenceRun>,
    /// What the guidance loop last reported (about 100 Hz).
    pub loop_report: Option<LoopReport>,
    /// A multi-object task guided on its first object: the later ones.
    pub dependents: Option<dependents::Dependents>,
}

/// A sequence goal in progress, as the services see it.
#[derive(Debug, Clone)]
pub struct SequenceRun {
    /// The step being guided through (0-based).
    pub step: usize,
    /// How it completes.
    pub advance: pmf::sequence::Advance,
    /// `next_step` was called for this step.
    pub next_requested: bool,
    /// Someone else changed the task (`set_task`, `clear_task`): why.
    pub interrupted: Option<String>,
}

/// The guidance loop's latest tick, for the sequence follower.
#[derive(Debug, Clone, Copy)]
pub struct LoopReport {
    /// The session generation the tick guided on.
    pub generation: u64,
    /// The guidance state.
    pub state: pmf::guidance::State,
    /// The commanded pose's distance (m) and angle (rad) to the subspace.
    pub distance: f64,
    /// See `distance`.
    pub angle: f64,
    /// The mobile object's pose at the published target, if any.
    pub mobile: Option<Isometry3<f64>>,
}

impl Shared {
    /// Nothing active yet, with these parameters.
    pub fn new(params: NodeParams) -> Self {
        Shared {
            session: Session::default(),
            master: None,
            dropped_inputs: 0,
            params,
            operator_present: true,
            frames: FrameTree::new(),
            tf_problems: Vec::new(),
            sequence: None,
            loop_report: None,
            dependents: None,
        }
    }
}

/// Locks, recovering from a poisoned lock (a panic elsewhere must not stop
/// the node from serving).
pub fn lock(s: &Mutex<Shared>) -> std::sync::MutexGuard<'_, Shared> {
    s.lock().unwrap_or_else(|p| p.into_inner())
}

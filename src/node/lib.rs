//! The ROS 2 node (ros2-client + tokio): a thin adapter around the core.
//!
//! - [`run`]: start-up, the participant, spawning everything, shutdown;
//! - [`services`]: the service handlers and the one service loop;
//! - [`guidance_io`]: the master, clutch and fixed-pose subscribers, and
//!   the loop thread's set-up;
//! - [`guidance_loop`]: the fixed-period loop (intake and step in
//!   `LoopCore`, then publishing) and its report;
//! - [`feed`]: what the loop reads without a lock (the master sample's
//!   single slot, the snapshot of what it guides on);
//! - [`knobs`]: `instance` and `project` on the active subspace;
//! - [`dependents`]: a multi-object task's later objects, re-solved live;
//! - [`sequence_io`]: the `follow_sequence` action and `next_step`;
//! - [`convert`]: every wire ↔ core conversion; [`wire`]: the message
//!   mirrors; [`markers`]: the RViz view of a subspace;
//! - [`tf_io`]: TF in (fixed objects placed from `/tf`, `/tf_static`) and
//!   the target as a TF frame;
//! - [`params`]: the typed parameter table; [`param_files`]: parameters
//!   files and `-p` at start-up; [`ros`]: QoS, logging;
//!   [`qos_overrides`]: rclcpp's `qos_overrides.*` parameters;
//! - [`rosargs`]: the ROS 2 command line and the names it makes;
//! - [`owner`]: the thread that owns the shared state and runs the
//!   commands everyone else sends it.
//!
//! The task itself lives in [`pmf::session`]; services, subscribers and the
//! sequence change the node's state by commands to its owner
//! ([`NodeState::with`]), which swaps in the loop's snapshot after each
//! change. Every request is answered: bad content gets a non-OK code and a
//! message naming the field, and the node keeps serving.

pub mod bus;
pub mod convert;
pub mod dependents;
pub mod feed;
pub mod guidance_io;
pub mod guidance_loop;
pub mod knobs;
pub mod loop_out;
pub mod markers;
pub mod owner;
pub mod param_files;
pub mod params;
pub mod qos_overrides;
pub mod ros;
pub mod rosargs;
pub mod run;
pub mod sequence_io;
pub mod sequence_zenoh;
pub mod services;
pub mod status;
pub mod tf_io;
pub mod wire;
pub mod zenoh_session;
pub mod zenoh_types;

use nalgebra::Isometry3;
use std::sync::Arc;
use tokio::sync::watch;

use feed::LoopFeed;
pub use owner::Owned;
use owner::StateOwner;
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

/// The state services, subscribers and the sequence change through its
/// owner ([`owner`]; the guidance loop reads its snapshot, never this).
#[derive(Debug)]
pub struct Shared {
    /// The active task.
    pub session: Session,
    /// Parameter values.
    pub params: NodeParams,
    /// The TF frames received on `/tf` and `/tf_static`.
    pub frames: FrameTree,
    /// Mapped fixed objects of the active task whose frame cannot be
    /// found, one sentence each (empty: all placed).
    pub tf_problems: Vec<String>,
    /// The sequence being followed, if any.
    pub sequence: Option<SequenceRun>,
    /// A multi-object task guided on its first object: the later ones.
    pub dependents: Option<pmf::multi::Following>,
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

/// The guidance loop's latest report (about 100 Hz), for the sequence
/// follower and a multi-object task's later objects.
#[derive(Debug, Clone, Copy, PartialEq)]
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
            params,
            frames: FrameTree::new(),
            tf_problems: Vec::new(),
            sequence: None,
            dependents: None,
        }
    }
}

/// The node's state: [`Shared`] in its owner's thread ([`owner`]), beside
/// what the guidance loop reads without waiting for anyone.
#[derive(Debug)]
pub struct NodeState {
    owner: StateOwner,
    /// The loop's inputs ([`feed`]): written by the master subscriber, the
    /// clutch, and the owner after every change of the shared state.
    pub feed: Arc<LoopFeed>,
    /// The loop's latest report; the sequence follower and the later
    /// objects of a multi-object task await its changes.
    pub reports: watch::Sender<Option<LoopReport>>,
}

impl NodeState {
    /// Nothing active yet, with these parameters: starts the state's owner.
    pub fn new(params: NodeParams) -> Self {
        let shared = Shared::new(params);
        let feed = Arc::new(LoopFeed::new(&shared));
        NodeState {
            owner: StateOwner::spawn(shared, feed.clone()),
            feed,
            reports: watch::Sender::new(None),
        }
    }

    /// Runs `f` on the shared state in its owner's thread: what it returned
    /// ([`StateOwner::with`]). One command is one atomic change.
    pub fn with<R: Send + 'static>(
        &self,
        f: impl FnOnce(&mut Owned<'_>) -> R + Send + 'static,
    ) -> R {
        self.owner.with(f)
    }

    /// The state's owner is running a command now.
    pub fn owner_busy(&self) -> bool {
        self.owner.busy()
    }
}

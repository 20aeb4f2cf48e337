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
//! - [`params`]: the typed parameter table; [`ros`]: names, QoS, logging.
//!
//! The task itself lives in [`pmf::session`]; services, subscribers and the
//! sequence change the node's state under one lock ([`lock`]), and the
//! guard swaps in the loop's snapshot as it is released ([`NodeState`]). Every request is answered: bad content gets a non-OK code
//! and a message naming the field, and the node keeps serving.

pub mod convert;
pub mod dependents;
pub mod feed;
pub mod guidance_io;
pub mod guidance_loop;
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
use std::sync::{Mutex, MutexGuard};
use tokio::sync::watch;

use feed::LoopFeed;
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

/// The state services, subscribers and the sequence change under one lock
/// (the guidance loop reads its snapshot, never this).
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

/// The node's state: what services, subscribers and the sequence change
/// under one lock, beside what the guidance loop reads without one.
#[derive(Debug)]
pub struct NodeState {
    shared: Mutex<Shared>,
    /// The loop's inputs ([`feed`]): written by the master subscriber, the
    /// clutch, and every change of the shared state.
    pub feed: LoopFeed,
    /// The loop's latest report; the sequence follower and the later
    /// objects of a multi-object task await its changes.
    pub reports: watch::Sender<Option<LoopReport>>,
}

impl NodeState {
    /// Nothing active yet, with these parameters.
    pub fn new(params: NodeParams) -> Self {
        let shared = Shared::new(params);
        NodeState {
            feed: LoopFeed::new(&shared),
            shared: Mutex::new(shared),
            reports: watch::Sender::new(None),
        }
    }
}

/// The shared state, locked; when it was changed through this guard, the
/// loop's snapshot ([`LoopFeed::guided`]) is swapped in as it is released.
pub struct StateGuard<'a> {
    guard: MutexGuard<'a, Shared>,
    feed: &'a LoopFeed,
    changed: bool,
}

impl std::ops::Deref for StateGuard<'_> {
    type Target = Shared;
    fn deref(&self) -> &Shared {
        &self.guard
    }
}

impl std::ops::DerefMut for StateGuard<'_> {
    fn deref_mut(&mut self) -> &mut Shared {
        self.changed = true;
        &mut self.guard
    }
}

impl Drop for StateGuard<'_> {
    fn drop(&mut self) {
        if self.changed {
            self.feed.republish(&self.guard);
        }
    }
}

/// Locks, recovering from a poisoned lock (a panic elsewhere must not stop
/// the node from serving).
pub fn lock(s: &NodeState) -> StateGuard<'_> {
    StateGuard {
        guard: s.shared.lock().unwrap_or_else(|p| p.into_inner()),
        feed: &s.feed,
        changed: false,
    }
}

//! What the guidance loop reads, each in a cell of its own that it reads
//! without a lock (the idea of realtime_tools' `RealtimeBuffer`):
//!
//! - [`LoopFeed::master`]: the latest master sample, a single slot the
//!   master subscriber overwrites; the sample is in the slot before the
//!   loop is woken, so a wake always finds its own sample, and nothing
//!   another task holds can keep it from the loop;
//! - [`LoopFeed::guided`]: an immutable snapshot of what the loop guides on
//!   (the selected subspace, the parameters, the reasons), swapped in by
//!   the state's owner after each command that changed the node's state
//!   ([`super::owner`]);
//! - the clutch and the dropped-input count, as atomics.
//!
//! The loop never waits on another task: a tick always answers the newest
//! sample with the newest snapshot.

use arc_swap::{ArcSwap, ArcSwapOption};
use nalgebra::Isometry3;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use super::Shared;
use pmf::guidance::GuidanceParams;
use pmf::solution::Solution;
use pmf::stamp::Stamp;

/// A valid master pose, as the subscriber stored it.
#[derive(Debug, Clone)]
pub struct MasterSample {
    /// Pose in the master base frame.
    pub pose: Isometry3<f64>,
    /// When it arrived.
    pub arrived: Instant,
    /// Its header stamp.
    pub stamp: Stamp,
    /// Its number among the valid samples received (from 1).
    pub seq: u64,
}

/// What the loop keeps of the active task (replaced when the task changes).
#[derive(Debug, Default)]
pub struct ActiveCopy {
    /// The session generation it was copied from.
    pub generation: u64,
    /// A task is active (with or without a solution).
    pub has_task: bool,
    /// The selected solution, if any.
    pub subspace: Option<Arc<Solution>>,
    /// The active task has no solution.
    pub incompatible: bool,
    /// The task's name.
    pub task_name: String,
    /// The selected solution's index.
    pub solution: u32,
    /// The task's fixed elements (for the markers).
    pub fixed: Vec<pmf::geometry::Element>,
    /// The selected solution's parameter names.
    pub parameter_names: Vec<String>,
}

impl ActiveCopy {
    /// The loop's copy of the session's active task.
    fn of(st: &Shared) -> Self {
        let generation = st.session.generation;
        match &st.session.active {
            Some(a) => ActiveCopy {
                generation,
                has_task: true,
                subspace: a.selected().cloned().map(Arc::new),
                incompatible: a.report.solutions.is_empty(),
                task_name: a.task.name.clone(),
                solution: a.solution as u32,
                fixed: a.compiled.problem.fixed.clone(),
                parameter_names: a.selected().map_or_else(Vec::new, |s| {
                    s.params().iter().map(|p| p.name.to_string()).collect()
                }),
            },
            None => ActiveCopy {
                generation,
                ..Default::default()
            },
        }
    }
}

/// What the loop guides on: one consistent snapshot of the node's state.
#[derive(Debug)]
pub struct Guided {
    /// The active task (shared between snapshots of one generation).
    pub active: Arc<ActiveCopy>,
    /// The task was made joinable (`set_task` within the join distance).
    pub joinable: bool,
    /// Why guidance is inactive, if it is.
    pub reason: String,
    /// The guidance parameters.
    pub gp: GuidanceParams,
    /// `guidance_enabled`.
    pub enabled: bool,
    /// `use_sim_time`: stamps from `/clock`.
    pub use_sim_time: bool,
    /// `master_frame_id` (empty: any).
    pub master_frame_id: String,
    /// Frame of the published wrench: `master_frame_id`, or "master".
    pub wrench_frame: String,
    /// Mapped fixed objects whose TF frame cannot be found.
    pub tf_problems: Vec<String>,
    /// How many fixed objects are mapped to TF frames.
    pub tf_mapped: usize,
}

impl Guided {
    /// The snapshot of `st`, sharing `previous`'s active task when the
    /// session generation is the same.
    fn of(st: &Shared, previous: Option<&Guided>) -> Self {
        let active = match previous {
            Some(g) if g.active.generation == st.session.generation => g.active.clone(),
            _ => Arc::new(ActiveCopy::of(st)),
        };
        Guided {
            active,
            joinable: st.session.joinable,
            reason: st.session.inactive_reason.clone(),
            gp: GuidanceParams::from(&st.params),
            enabled: st.params.guidance_enabled,
            use_sim_time: st.params.use_sim_time,
            master_frame_id: st.params.master_frame_id.clone(),
            wrench_frame: match st.params.master_frame_id.as_str() {
                "" => "master".to_string(),
                f => f.to_string(),
            },
            tf_problems: st.tf_problems.clone(),
            tf_mapped: st.params.fixed_object_frames.0.len(),
        }
    }
}

/// The loop's inputs (module doc).
#[derive(Debug)]
pub struct LoopFeed {
    /// The latest valid master sample.
    pub master: ArcSwapOption<MasterSample>,
    /// What the loop guides on.
    pub guided: ArcSwap<Guided>,
    /// The operator is present (clutch engaged): the `operator_present`
    /// topic and service; true at start-up.
    pub present: AtomicBool,
    /// Master, fixed-pose and TF messages dropped as invalid.
    pub dropped: AtomicU64,
    /// Valid master samples received.
    received: AtomicU64,
    /// The latest `/clock` time (ns since the epoch; 0: none yet).
    pub sim_time_ns: AtomicU64,
}

impl LoopFeed {
    /// The feed of `st`, before any master sample.
    pub fn new(st: &Shared) -> Self {
        LoopFeed {
            master: ArcSwapOption::empty(),
            guided: ArcSwap::from_pointee(Guided::of(st, None)),
            present: AtomicBool::new(true),
            dropped: AtomicU64::new(0),
            received: AtomicU64::new(0),
            sim_time_ns: AtomicU64::new(0),
        }
    }

    /// Stores a valid master sample (overwriting the previous one): its
    /// number.
    pub fn store_master(&self, pose: Isometry3<f64>, stamp: Stamp) -> u64 {
        let seq = self.received.fetch_add(1, Ordering::Relaxed) + 1;
        self.master.store(Some(Arc::new(MasterSample {
            pose,
            arrived: Instant::now(),
            stamp,
            seq,
        })));
        seq
    }

    /// Valid master samples received so far.
    pub fn received(&self) -> u64 {
        self.received.load(Ordering::Relaxed)
    }

    /// Counts an input dropped as invalid.
    pub fn drop_input(&self) {
        self.dropped.fetch_add(1, Ordering::Relaxed);
    }

    /// Swaps in the snapshot of `st` (called by the state's owner, so
    /// snapshots are swapped in the order the state changed).
    pub(super) fn republish(&self, st: &Shared) {
        let previous = self.guided.load();
        self.guided.store(Arc::new(Guided::of(st, Some(&previous))));
    }

    /// The time the node stamps what it writes: the wall clock, or with
    /// `use_sim_time` the latest `/clock` (`None` until one arrived: the
    /// status says so, the node does not guess).
    pub fn now(&self) -> Option<Stamp> {
        if !self.guided.load().use_sim_time {
            return Some(Stamp::wall_now());
        }
        match self.sim_time_ns.load(Ordering::Relaxed) {
            0 => None,
            ns => Some(Stamp::from_nanos(ns)),
        }
    }

    /// The latest valid master sample, if any.
    pub fn latest_master(&self) -> Option<Arc<MasterSample>> {
        self.master.load_full()
    }
}

/// The clutch's log line when `present` changes it.
pub fn clutch_line(feed: &LoopFeed, present: bool) -> Option<String> {
    let changed = feed.present.swap(present, Ordering::Relaxed) != present;
    changed.then(|| {
        format!(
            "clutch {}",
            if present {
                "engaged (operator present): re-indexed from the held target"
            } else {
                "released (operator not present): zero wrench, target held"
            }
        )
    })
}

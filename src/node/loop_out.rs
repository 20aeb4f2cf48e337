//! What the loop publishes at high rate: its publishers, the target pose
//! (and its TF frame) and the wrench, and the target's stamps: one
//! trajectory, one period apart while it moves ([`TargetStamps`]).

use super::bus::Publisher;
use nalgebra::Isometry3;

use super::convert::{pose_to_wire, vector_to_wire};
use super::feed::LoopFeed;
use super::tf_io::target_transform;
use super::wire;
use pmf::guidance::{Output, State};
use pmf::stamp::Stamp;

/// The loop's publishers.
pub(super) struct LoopPubs {
    pub(super) target: Publisher<wire::PoseStamped>,
    pub(super) wrench: Publisher<wire::WrenchStamped>,
    pub(super) status: Publisher<wire::GuidanceStatus>,
    pub(super) diagnostics: Publisher<wire::DiagnosticArray>,
    pub(super) markers: Publisher<wire::MarkerArray>,
    /// The target on `/tf`, when `target_frame_id` is set.
    pub(super) target_frame: Option<TargetFrame>,
}

/// The target broadcast as a TF frame, every `every`th published target.
pub(super) struct TargetFrame {
    pub(super) publisher: Publisher<wire::TFMessage>,
    pub(super) child: String,
    pub(super) every: u64,
    /// Targets published so far.
    pub(super) count: std::cell::Cell<u64>,
}

/// The published targets' stamps. While the stream moves, each target is
/// one period after the previous one on its trajectory, and is stamped so:
/// the previous stamp plus the period, whatever the loop's timing did (a
/// late tick does not stretch a step, so a consumer that checks its
/// commands by their stamps sees the limits the stream keeps). At rest the
/// target is stamped with the node's clock (never behind the last stamp),
/// which brings the stamps back to it before the next motion.
#[derive(Debug, Clone, Default)]
struct TargetStamps {
    /// The last target's stamp (ns), and whether it was moving.
    last: Option<(u64, bool)>,
}

impl TargetStamps {
    /// The stamp of the next target (`moving`: it moves on from there), at
    /// the node's clock `now`, a period of `period_ns`.
    fn next(&mut self, now: &Stamp, moving: bool, period_ns: u64) -> Stamp {
        let ns = match self.last {
            Some((last, true)) => last + period_ns,
            Some((last, false)) => now.nanos().max(last + 1),
            None => now.nanos(),
        };
        self.last = Some((ns, moving));
        Stamp::from_nanos(ns)
    }

    /// No target goes out (none, or the stream restarts from rest).
    fn rest(&mut self) {
        if let Some((_, moving)) = &mut self.last {
            *moving = false;
        }
    }
}

/// The loop's high-rate publishing: the target's stamps and period.
pub(super) struct Streams {
    stamps: TargetStamps,
    period_ns: u64,
}

impl Streams {
    pub(super) fn new(loop_hz: f64) -> Self {
        Streams {
            stamps: TargetStamps::default(),
            period_ns: (1e9 / loop_hz).round() as u64,
        }
    }

    /// Publishes a step's `target` (the stream's, stamped on its trajectory;
    /// `unlimited`: the projection of the master sample stamped `master`)
    /// and, when `wrench`, its wrench; `(task frame, wrench frame)`.
    pub(super) fn publish(
        &mut self,
        pubs: &LoopPubs,
        (out, master): (&Output, &Stamp),
        (frame_id, wrench_frame): (&str, &str),
        (target, wrench): (Option<Isometry3<f64>>, bool),
        unlimited: bool,
        feed: &LoopFeed,
    ) {
        if target.is_some() || wrench {
            // One read of the node's clock for both (zero while sim time
            // waits for its first /clock).
            let now = feed.now().unwrap_or_default();
            if let Some(t) = target {
                let stamp = if unlimited {
                    self.stamps.rest();
                    master_or(master, &now)
                } else {
                    self.stamps.next(&now, out.target_moving, self.period_ns)
                };
                publish_target(pubs, &t, frame_id, wire::Time::from(&stamp));
            }
            if wrench {
                publish_wrench(pubs, out, (master, &now), wrench_frame);
            }
        }
        if out.target.is_none() {
            self.stamps.rest();
        }
    }
}

/// The wrench of one step, stamped with the master sample's stamp (the
/// node's clock `now` when the master stamps nothing); `frame` the wrench
/// frame.
fn publish_wrench(pubs: &LoopPubs, out: &Output, (stamp, now): (&Stamp, &Stamp), frame: &str) {
    let _ = pubs.wrench.publish(wire::WrenchStamped {
        header: wire::Header {
            stamp: wire::Time::from(&master_or(stamp, now)),
            frame_id: frame.to_string(),
        },
        wrench: wire::Wrench {
            force: vector_to_wire(&out.force),
            torque: vector_to_wire(&out.torque),
        },
    });
}

/// The master sample's stamp, or the node's clock `now` when the master
/// stamps nothing.
fn master_or(stamp: &Stamp, now: &Stamp) -> Stamp {
    if stamp.is_zero() {
        *now
    } else {
        *stamp
    }
}

/// The target `t` (task frame `frame_id`) stamped `stamp`, and every
/// `every`th one as a TF frame.
fn publish_target(pubs: &LoopPubs, t: &Isometry3<f64>, frame_id: &str, stamp: wire::Time) {
    if let Some(f) = &pubs.target_frame {
        let n = f.count.get();
        f.count.set(n + 1);
        if n.is_multiple_of(f.every) {
            let _ = f
                .publisher
                .publish(target_transform(t, frame_id, &f.child, stamp.clone()));
        }
    }
    let _ = pubs.target.publish(wire::PoseStamped {
        header: wire::Header {
            stamp,
            frame_id: frame_id.to_string(),
        },
        pose: pose_to_wire(t),
    });
}

/// Whether a step publishes its wrench: every sample's wake-up, and every
/// tick unless a sample was answered recently while guiding (idle: at the
/// status rate only).
pub(super) fn wrench_due(out: &Output, ticked: bool, recent: bool, status_tick: bool) -> bool {
    let following = matches!(out.state, State::Guiding | State::Joining);
    if out.state == State::Idle {
        return status_tick;
    }
    !(ticked && recent && following)
}

//! Where the stream is with respect to the subspace (tracking, joining,
//! disconnected, about to rejoin) and the transitions between those.

use nalgebra::{Isometry3, Vector6};

use super::limits::{separation, JoinLimits};
use super::Stream;
use crate::solution::{Params, Solution};

/// A stream this close (m, rad) to the pose it joins has joined.
pub(super) const JOINED: f64 = 1e-9;

/// Where the stream is with respect to the subspace.
#[derive(Debug, Clone, Default)]
pub(super) enum Mode {
    /// The subspace changed (or the stream has none yet): join it at the
    /// next guiding step; `forced` after the operator re-engaged (joins
    /// whatever the distance).
    #[default]
    Rejoin,
    /// Forced rejoin, after a re-engagement.
    RejoinForced,
    /// On the subspace, at `Stream::params`.
    Tracking,
    /// Moving off the subspace to its pose `to` (parameters `params`).
    Joining { to: Isometry3<f64>, params: Params },
    /// Too far from the new subspace: stopped, waiting for the operator to
    /// re-engage; the distance and angle to its nearest pose.
    Disconnected { distance: f64, angle: f64 },
}

impl Stream {
    /// The subspace changed: join it at the next guiding step.
    pub fn rejoin(&mut self) {
        if !matches!(self.mode, Mode::RejoinForced) {
            self.mode = Mode::Rejoin;
        }
        self.goal_prev = None;
        self.feed_forward = Vector6::zeros();
    }

    /// No target is published (no task, no solution): the arm holds the
    /// last one, so the stream restarts from rest, and joins what comes.
    pub fn stop(&mut self) {
        self.velocity = Vector6::zeros();
        self.accel = Vector6::zeros();
        self.rejoin();
    }

    /// The operator re-engaged (clutch, enable): a disconnected stream may
    /// join again.
    pub fn consent(&mut self) {
        if matches!(self.mode, Mode::Disconnected { .. }) {
            self.mode = Mode::RejoinForced;
        }
    }

    /// The next subspace is joined however far it is (the operator asked
    /// for it): as [`Self::consent`] given in advance.
    pub fn rejoin_forced(&mut self) {
        self.rejoin();
        self.mode = Mode::RejoinForced;
    }

    /// Disconnected from the subspace (too far to join it unasked).
    pub fn disconnected(&self) -> bool {
        matches!(self.mode, Mode::Disconnected { .. })
    }

    /// The last published target.
    pub fn pose(&self) -> Option<&Isometry3<f64>> {
        self.pose.as_ref()
    }

    /// The parameters a projection onto the subspace should be warm-started
    /// from when it has no track of its own (after a new subspace): the
    /// stream's own, tracking or joining.
    pub fn hint(&self) -> Option<&[f64]> {
        match &self.mode {
            Mode::Tracking if self.pose.is_some() => Some(&self.params),
            Mode::Joining { params, .. } => Some(params),
            _ => None,
        }
    }

    /// After a new subspace `sub`: the stream's pose projected onto it, and
    /// the stream tracking it (on it already), joining it (near, or the
    /// operator re-engaged) or disconnected (too far). Tool frame = mobile
    /// frame · `from_mobile`.
    pub fn settle(&mut self, sub: &Solution, from_mobile: &Isometry3<f64>, join: &JoinLimits) {
        let (Some(x), Mode::Rejoin | Mode::RejoinForced) = (self.pose, &self.mode) else {
            return;
        };
        let forced = matches!(self.mode, Mode::RejoinForced);
        self.goal_prev = None;
        self.mode = match sub.project(&(x * from_mobile.inverse()), None) {
            Some((q, m)) => {
                let to = m * from_mobile;
                let (dl, da) = separation(&x, &to);
                if dl <= JOINED && da <= JOINED {
                    self.params = q;
                    Mode::Tracking
                } else if forced || (dl <= join.distance && da <= join.angle) {
                    Mode::Joining { to, params: q }
                } else {
                    Mode::Disconnected {
                        distance: dl,
                        angle: da,
                    }
                }
            }
            None => Mode::Disconnected {
                distance: f64::INFINITY,
                angle: f64::INFINITY,
            },
        };
    }
}

//! The clutch (dead-man): while released the master moves freely; when it
//! engages again the master is re-indexed onto the held target, so the
//! target does not jump to where the master went.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

/// The clutch's re-indexing, applied to the mapped master pose (task
/// frame), and whether the clutch was released since it was set.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Clutch {
    offset: Isometry3<f64>,
    released: bool,
}

impl Clutch {
    /// The re-indexing now (identity until the first release).
    pub(super) fn offset(&self) -> &Isometry3<f64> {
        &self.offset
    }

    /// The operator let go.
    pub(super) fn release(&mut self) {
        self.released = true;
    }

    /// The master pose `raw` (task frame) after a release: re-indexed onto
    /// the `held` target (when there is one) and engaged; false while the
    /// orientations are not yet within `gate` (aligning).
    pub(super) fn engage(
        &mut self,
        raw: &Isometry3<f64>,
        held: Option<&Isometry3<f64>>,
        gate: f64,
    ) -> bool {
        if !self.released {
            return true;
        }
        if let Some(held) = held {
            if !reindex(raw, held, gate, &mut self.offset) {
                return false;
            }
        }
        self.released = false;
        true
    }
}

/// Re-indexes the clutch so that the master pose `raw` (task frame) maps
/// onto the `held` target: the whole pose when `gate` is 0, else the
/// translation only, once the orientations are within `gate` (rad; false
/// while they are not).
fn reindex(
    raw: &Isometry3<f64>,
    held: &Isometry3<f64>,
    gate: f64,
    offset: &mut Isometry3<f64>,
) -> bool {
    if gate <= 0.0 {
        *offset = held * raw.inverse();
        return true;
    }
    if raw.rotation.angle_to(&held.rotation) > gate {
        return false;
    }
    *offset = Isometry3::from_parts(
        Translation3::from(held.translation.vector - raw.translation.vector),
        UnitQuaternion::identity(),
    );
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn pose(x: f64, angle: f64) -> Isometry3<f64> {
        Isometry3::new(Vector3::new(x, 0.2, 0.3), Vector3::z() * angle)
    }

    #[test]
    fn engaged_without_a_release_changes_nothing() {
        let mut c = Clutch::default();
        assert!(c.engage(&pose(1.0, 0.5), Some(&pose(0.0, 0.0)), 0.0));
        assert_eq!(c.offset(), &Isometry3::identity());
    }

    #[test]
    fn after_a_release_the_master_maps_onto_the_held_target() {
        let (raw, held) = (pose(0.7, 0.4), pose(0.1, -0.2));
        let mut c = Clutch::default();
        c.release();
        assert!(c.engage(&raw, Some(&held), 0.0));
        let mapped = c.offset() * raw;
        assert!((mapped.translation.vector - held.translation.vector).norm() < 1e-12);
        assert!(mapped.rotation.angle_to(&held.rotation) < 1e-12);
        // Engaged again: a second engage keeps the re-indexing.
        assert!(c.engage(&pose(5.0, 1.0), Some(&held), 0.0));
        assert!(((c.offset() * raw).translation.vector - held.translation.vector).norm() < 1e-12);
    }

    #[test]
    fn with_a_gate_it_waits_for_the_orientations_then_shifts_only() {
        let held = pose(0.1, 0.0);
        let mut c = Clutch::default();
        c.release();
        assert!(
            !c.engage(&pose(0.5, 0.3), Some(&held), 0.1),
            "0.3 rad apart: aligning"
        );
        assert!(c.engage(&pose(0.5, 0.05), Some(&held), 0.1));
        assert_eq!(c.offset().rotation.angle(), 0.0);
        assert!((c.offset().translation.vector.x + 0.4).abs() < 1e-12);
    }
}

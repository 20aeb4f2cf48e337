//! The input constraints (the paper's "thirty"): relation × mobile element ×
//! fixed element, their decomposition into fundamental constraints, and their
//! residual at a pose.
//!
//! The table, by mobile element (one file each):
//!
//! | mobile \ fixed | point | line | plane |
//! |---|---|---|---|
//! | point ([`point`]) | coincident, distance | coincident, distance | coincident, distance |
//! | line ([`line`](mod@line))  | coincident, distance | coincident, distance, ∥, ⊥, ∡ | coincident, distance, ∥, ⊥, ∡ |
//! | plane ([`plane`]) | coincident, distance | coincident, distance, ∥, ⊥, ∡ | coincident, distance, ∥, ⊥, ∡ |
//!
//! Functions are named `mobile_fixed_relation`, e.g. [`line::line_plane_angle`].
//! Which relations apply to which pair, and which choices they leave open,
//! is the one table [`TABLE`].
//!
//! Conventions:
//! - *Angle* is the angle in [0, π] between the elements' characteristic
//!   vectors: a line's direction, a plane's normal. So a line–plane angle of
//!   π/2 means the line is parallel to the plane.
//! - *Distance* between line–line, line–plane, plane–line and plane–plane
//!   means "parallel, at that distance".
//! - [`Sense`] pins or opens the sense of a parallel-type relation (parallel,
//!   coincident and distance between line/plane pairs, line–plane and
//!   plane–line perpendicular). [`Side`] pins or opens the side of a distance
//!   to a plane (point–plane, line–plane, plane–plane distance: the mobile
//!   element on the side the fixed normal points to is `positive`;
//!   plane–point and plane–line distance: the fixed element on the side the
//!   mobile normal points to).

pub mod line;
pub mod plane;
pub mod point;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::fundamental::{Rotational, Translational};
use crate::geometry::{angle_between, Dir, Element, ElementKind};
use arrayvec::ArrayVec;
use nalgebra::{Isometry3, Rotation3, Vector3};

/// A relation between a mobile and a fixed element.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Relation {
    /// Coincident / contained (∈, ∋).
    Coincident,
    /// Distance `value` (metres); between line/plane pairs: parallel at that distance.
    Distance,
    /// Parallel (∥).
    Parallel,
    /// Perpendicular (⊥).
    Perpendicular,
    /// Angle `value` (radians, [0, π]) between characteristic vectors (∡).
    Angle,
}

impl std::fmt::Display for Relation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Relation::Coincident => "coincident",
            Relation::Distance => "distance",
            Relation::Parallel => "parallel",
            Relation::Perpendicular => "perpendicular",
            Relation::Angle => "angle",
        })
    }
}

/// The sense of a parallel-type relation between two vectors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sense {
    /// Either sense: the solver branches over both.
    #[default]
    Either,
    /// The mobile vector points the same way as the fixed one.
    Aligned,
    /// The mobile vector points against the fixed one.
    Opposed,
}

/// The side of a distance to a plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// Either side: the solver branches over both.
    #[default]
    Either,
    /// On the side the plane's normal points to.
    Positive,
    /// On the other side.
    Negative,
}

/// One input constraint between mobile element `mobile` and fixed element
/// `fixed` (indices into the problem's element lists).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Constraint {
    /// The relation.
    pub relation: Relation,
    /// Index of the mobile element.
    pub mobile: usize,
    /// Index of the fixed element.
    pub fixed: usize,
    /// Distance (metres) or angle (radians); ignored by the other relations.
    pub value: f64,
    /// Sense, where the relation leaves it open.
    pub sense: Sense,
    /// Side, for distances to planes.
    pub side: Side,
}

impl Constraint {
    /// A constraint with default sense and side.
    pub fn new(relation: Relation, mobile: usize, fixed: usize, value: f64) -> Self {
        Constraint {
            relation,
            mobile,
            fixed,
            value,
            sense: Sense::Either,
            side: Side::Either,
        }
    }
}

/// Why an input constraint is not valid.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ConstraintError {
    /// The relation does not apply to this pair of element kinds (for example
    /// "parallel" between two points). Fix: use one of the relations the
    /// catalogue lists for the pair.
    #[error("constraint {index}: relation '{relation}' does not apply to mobile {mobile} and fixed {fixed}")]
    Unsupported {
        /// Index of the constraint.
        index: usize,
        /// The relation.
        relation: Relation,
        /// Mobile element kind.
        mobile: ElementKind,
        /// Fixed element kind.
        fixed: ElementKind,
    },
    /// The value is NaN, infinite, a negative distance or an angle outside
    /// [0, π]. Fix: give a value in range.
    #[error("constraint {index}: value {value} is out of range for '{relation}' ({range})")]
    BadValue {
        /// Index of the constraint.
        index: usize,
        /// The relation.
        relation: Relation,
        /// The value given.
        value: f64,
        /// The valid range.
        range: &'static str,
    },
    /// `sense` or `side` was pinned on a relation that has no such choice.
    /// Fix: leave it as `either`.
    #[error("constraint {index}: '{field}' does not apply to '{relation}' between mobile {mobile} and fixed {fixed}")]
    ChoiceNotApplicable {
        /// Index of the constraint.
        index: usize,
        /// `sense` or `side`.
        field: &'static str,
        /// The relation.
        relation: Relation,
        /// Mobile element kind.
        mobile: ElementKind,
        /// Fixed element kind.
        fixed: ElementKind,
    },
    /// An element index is out of range. Fix: refer to an existing element.
    #[error(
        "constraint {index}: {which} element index {element} does not exist ({count} elements)"
    )]
    UnknownElement {
        /// Index of the constraint.
        index: usize,
        /// `mobile` or `fixed`.
        which: &'static str,
        /// The index given.
        element: usize,
        /// How many elements there are.
        count: usize,
    },
}

/// What an input constraint decomposes into (paper §2.1): each alternative
/// (a branch) is one of the translational choices with one of the
/// rotational choices; an empty list of choices contributes nothing. At
/// most two of each (two sides, two senses).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Alternatives {
    /// Translational choices.
    pub trans: ArrayVec<Translational, 2>,
    /// Rotational choices.
    pub rot: ArrayVec<Rotational, 2>,
}

impl Alternatives {
    /// Number of alternatives (at least one).
    pub fn count(&self) -> usize {
        self.trans.len().max(1) * self.rot.len().max(1)
    }

    /// Alternative `k` (`k < count()`): its translational and rotational
    /// fundamental constraints.
    pub fn get(&self, k: usize) -> (Option<Translational>, Option<Rotational>) {
        let nr = self.rot.len().max(1);
        (
            self.trans.get(k / nr).copied(),
            self.rot.get(k % nr).copied(),
        )
    }
}

/// Translational choices only.
#[inline]
pub(crate) fn t_alts(ts: impl IntoIterator<Item = Translational>) -> Alternatives {
    Alternatives {
        trans: ts.into_iter().collect(),
        rot: ArrayVec::new(),
    }
}

/// Rotational choices only.
#[inline]
pub(crate) fn r_alts(rs: impl IntoIterator<Item = Rotational>) -> Alternatives {
    Alternatives {
        trans: ArrayVec::new(),
        rot: rs.into_iter().collect(),
    }
}

/// One of the thirty input constraints: a relation between a mobile and a
/// fixed element kind, and which open choices it has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Row {
    /// The relation.
    pub relation: Relation,
    /// Mobile element kind.
    pub mobile: ElementKind,
    /// Fixed element kind.
    pub fixed: ElementKind,
    /// Whether the relation leaves the [`Sense`] open (it may be pinned).
    pub sense: bool,
    /// Whether it is a distance to a plane with a [`Side`] (it may be
    /// pinned).
    pub side: bool,
}

const fn row(
    relation: Relation,
    mobile: ElementKind,
    fixed: ElementKind,
    sense: bool,
    side: bool,
) -> Row {
    Row {
        relation,
        mobile,
        fixed,
        sense,
        side,
    }
}

/// The thirty input constraints (DESIGN.md 3.2), one row each. Everything
/// the catalogue knows about applicability comes from here: a relation not
/// listed for a pair of kinds is rejected.
pub const TABLE: [Row; 30] = {
    use ElementKind::{Line as L, Plane as Pl, Point as P};
    use Relation::*;
    const NO: bool = false;
    const YES: bool = true;
    [
        // mobile point (6)
        row(Coincident, P, P, NO, NO),
        row(Distance, P, P, NO, NO),
        row(Coincident, P, L, NO, NO),
        row(Distance, P, L, NO, NO),
        row(Coincident, P, Pl, NO, NO),
        row(Distance, P, Pl, NO, YES),
        // mobile line (12)
        row(Coincident, L, P, NO, NO),
        row(Distance, L, P, NO, NO),
        row(Coincident, L, L, YES, NO),
        row(Distance, L, L, YES, NO),
        row(Parallel, L, L, YES, NO),
        row(Perpendicular, L, L, NO, NO),
        row(Angle, L, L, NO, NO),
        row(Coincident, L, Pl, NO, NO),
        row(Distance, L, Pl, NO, YES),
        row(Parallel, L, Pl, NO, NO),
        row(Perpendicular, L, Pl, YES, NO),
        row(Angle, L, Pl, NO, NO),
        // mobile plane (12)
        row(Coincident, Pl, P, NO, NO),
        row(Distance, Pl, P, NO, YES),
        row(Coincident, Pl, L, NO, NO),
        row(Distance, Pl, L, NO, YES),
        row(Parallel, Pl, L, NO, NO),
        row(Perpendicular, Pl, L, YES, NO),
        row(Angle, Pl, L, NO, NO),
        row(Coincident, Pl, Pl, YES, NO),
        row(Distance, Pl, Pl, YES, YES),
        row(Parallel, Pl, Pl, YES, NO),
        row(Perpendicular, Pl, Pl, NO, NO),
        row(Angle, Pl, Pl, NO, NO),
    ]
};

/// Relations, in wire-code order (`Constraint.msg`).
const RELATIONS: usize = 5;
/// Element kinds, in wire-code order (`Element.msg`).
const KINDS: usize = 3;

/// [`TABLE`] indexed by mobile kind, fixed kind and relation (built at
/// compile time; `u8::MAX` marks a pair the catalogue does not have).
const LOOKUP: [[[u8; RELATIONS]; KINDS]; KINDS] = {
    let mut t = [[[u8::MAX; RELATIONS]; KINDS]; KINDS];
    let mut i = 0;
    while i < TABLE.len() {
        let r = &TABLE[i];
        t[r.mobile as usize][r.fixed as usize][r.relation as usize] = i as u8;
        i += 1;
    }
    t
};

/// The catalogue's row for `relation` between these element kinds, if it is
/// one of the thirty.
pub fn lookup(relation: Relation, mobile: ElementKind, fixed: ElementKind) -> Option<&'static Row> {
    let i = LOOKUP[mobile as usize][fixed as usize][relation as usize];
    TABLE.get(i as usize)
}

/// Whether `relation` between these element kinds is one of the thirty.
pub fn is_supported(relation: Relation, mobile: ElementKind, fixed: ElementKind) -> bool {
    lookup(relation, mobile, fixed).is_some()
}

/// Checks `c` (the constraint at `index`) against its elements.
pub fn validate(
    index: usize,
    c: &Constraint,
    mobile: &Element,
    fixed: &Element,
) -> Result<(), ConstraintError> {
    let (mk, fk) = (mobile.kind(), fixed.kind());
    let Some(row) = lookup(c.relation, mk, fk) else {
        return Err(ConstraintError::Unsupported {
            index,
            relation: c.relation,
            mobile: mk,
            fixed: fk,
        });
    };
    let bad = |range| ConstraintError::BadValue {
        index,
        relation: c.relation,
        value: c.value,
        range,
    };
    match c.relation {
        Relation::Distance if !(c.value.is_finite() && c.value >= 0.0) => {
            return Err(bad("finite, ≥ 0 metres"))
        }
        Relation::Angle
            if !(c.value.is_finite() && (0.0..=std::f64::consts::PI).contains(&c.value)) =>
        {
            return Err(bad("[0, π] radians"))
        }
        _ => {}
    }
    let not_applicable = |field| ConstraintError::ChoiceNotApplicable {
        index,
        field,
        relation: c.relation,
        mobile: mk,
        fixed: fk,
    };
    if c.sense != Sense::Either && !row.sense {
        return Err(not_applicable("sense"));
    }
    if c.side != Side::Either && !row.side {
        return Err(not_applicable("side"));
    }
    Ok(())
}

/// Decomposes a validated constraint into its alternatives of fundamental
/// constraints (paper §2.1).
#[inline]
pub fn decompose(c: &Constraint, mobile: &Element, fixed: &Element) -> Alternatives {
    match (mobile, fixed) {
        (Element::Point(m), f) => point::decompose(c, m, f),
        (Element::Line(m), f) => line::decompose(c, m, f),
        (Element::Plane(m), f) => plane::decompose(c, m, f),
    }
}

/// The residual of a validated constraint at `pose` (metres for the
/// translational part, radians for the angular part; the larger of the two).
/// Zero when the constraint holds. Computed from the definition, not from
/// the decomposition, so it checks the solver independently.
pub fn residual(c: &Constraint, mobile: &Element, fixed: &Element, pose: &Isometry3<f64>) -> f64 {
    // The pose as returned, applied as an isometry (as a user applies it).
    placed_residual(c, &mobile.transformed(pose), fixed)
}

/// [`residual`] at the pose `(r, t)` (the solver's internal form).
pub fn residual_at(
    c: &Constraint,
    mobile: &Element,
    fixed: &Element,
    r: &Rotation3<f64>,
    t: &Vector3<f64>,
) -> f64 {
    placed_residual(c, &mobile.moved(r, t), fixed)
}

/// The residual of `c` with its mobile element `m` already placed.
fn placed_residual(c: &Constraint, m: &Element, fixed: &Element) -> f64 {
    match (m, fixed) {
        (Element::Point(p), f) => point::residual(c, p, f),
        (Element::Line(l), f) => line::residual(c, l, f),
        (Element::Plane(p), f) => plane::residual(c, p, f),
    }
}

/// The senses allowed: +1 aligned, −1 opposed.
pub(crate) fn senses(sense: Sense) -> &'static [f64] {
    match sense {
        Sense::Either => &[1.0, -1.0],
        Sense::Aligned => &[1.0],
        Sense::Opposed => &[-1.0],
    }
}

/// The signed offsets allowed for a distance `d` on a side.
#[inline]
pub(crate) fn sides(side: Side, d: f64) -> ArrayVec<f64, 2> {
    let mut out = ArrayVec::new();
    if d < crate::tol::LINEAR_EPS {
        out.push(0.0);
        return out;
    }
    match side {
        Side::Either => out.extend([d, -d]),
        Side::Positive => out.push(d),
        Side::Negative => out.push(-d),
    }
    out
}

/// `a(um, ±uf, 0)` for each allowed sense.
#[inline]
pub(crate) fn parallel_alternatives(
    um: Dir,
    uf: Dir,
    sense: Sense,
) -> impl Iterator<Item = Rotational> {
    senses(sense)
        .iter()
        .map(move |&s| Rotational::new(um, if s > 0.0 { uf } else { -uf }, 0.0))
}

/// Residual of "vectors parallel with this sense" (radians).
pub(crate) fn parallel_residual(a: &Vector3<f64>, b: &Vector3<f64>, sense: Sense) -> f64 {
    let th = angle_between(a, b);
    match sense {
        Sense::Aligned => th,
        Sense::Opposed => std::f64::consts::PI - th,
        Sense::Either => th.min(std::f64::consts::PI - th),
    }
}

/// Residual of a signed distance `s` that should be `d` on `side` (metres).
pub(crate) fn side_residual(s: f64, d: f64, side: Side) -> f64 {
    match side {
        Side::Positive => (s - d).abs(),
        Side::Negative => (s + d).abs(),
        Side::Either => (s.abs() - d).abs(),
    }
}

/// Residual of an angle constraint between two vectors (radians).
pub(crate) fn angle_residual(a: &Vector3<f64>, b: &Vector3<f64>, alpha: f64) -> f64 {
    (angle_between(a, b) - alpha).abs()
}

/// Every translational choice of `t` with every rotational choice of `r`.
#[inline]
pub(crate) fn with_rotations(t: Alternatives, r: Alternatives) -> Alternatives {
    Alternatives {
        trans: t.trans,
        rot: r.rot,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_has_thirty_distinct_rows_and_the_lookup_finds_each() {
        for (i, r) in TABLE.iter().enumerate() {
            assert_eq!(lookup(r.relation, r.mobile, r.fixed), Some(r));
            assert!(TABLE[..i]
                .iter()
                .all(|o| (o.relation, o.mobile, o.fixed) != (r.relation, r.mobile, r.fixed)));
        }
    }

    #[test]
    fn points_take_only_coincidence_and_distance() {
        use ElementKind::*;
        for (m, f) in [(Point, Line), (Line, Point), (Point, Plane), (Plane, Point)] {
            assert!(is_supported(Relation::Distance, m, f));
            assert!(!is_supported(Relation::Parallel, m, f));
            assert!(!is_supported(Relation::Angle, m, f));
        }
        assert!(is_supported(Relation::Angle, Line, Plane));
    }
}

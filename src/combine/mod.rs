//! Constraint combination (paper §2.2): pairwise rewriting rules on the
//! fundamental constraints of one branch.
//!
//! Translational pairs are tested first, to make implicit rotational
//! constraints explicit; then rotational pairs. Each rule yields one of: no
//! change, a redundancy (one constraint removed), an incompatibility (the
//! branch dies, naming the input constraints involved), a substitution by
//! more specific constraints (which go through combination again), or
//! several alternatives (the branch splits).
//!
//! The rules themselves, and their precedence, are in `rules.rs`; the
//! paper's worked cases are the tests in `tests.rs`.
//!
//! Every substitution removes at least one translational constraint and
//! adds at most one, a point on a line only where it removed two; the
//! one that removes just one (a point on the second of two lines, rails)
//! adds a point on a plane. So twice the translational constraints plus
//! those on a line fall at each step, and the translational round
//! terminates; it is also bounded by [`MAX_COMBINATION_ROUNDS`].

mod pinning;
mod rules;

use smallvec::SmallVec;
use std::f64::consts::PI;

use crate::fundamental::{Rotational, Sources, Tagged, Translational};
use crate::tol::{ANGULAR_EPS, LINEAR_EPS};
use nalgebra::Point3;
use pinning::{pin_points, Pinning};
use rules::{mobile_point, oriented, parallel, rule, Addition, Rule};

/// Upper bound on rewriting steps in one branch (a safety net: every step
/// removes a translational constraint, so a branch with n of them needs at
/// most n steps).
pub const MAX_COMBINATION_ROUNDS: usize = 10_000;

/// How a solution was found: the rewriting rules applied in its branch
/// (their names) and the stage notes, for the report.
pub type Notes = SmallVec<[&'static str; 4]>;

/// The fundamental constraints of one branch (stored inline while small:
/// a branch is built and rewritten without heap allocation).
#[derive(Debug, Clone, Default)]
pub struct Branch {
    /// Translational constraints.
    pub trans: SmallVec<[Tagged<Translational>; 4]>,
    /// Rotational constraints.
    pub rot: SmallVec<[Tagged<Rotational>; 4]>,
    /// Input constraints found redundant (removed) in this branch.
    pub redundant: SmallVec<[usize; 4]>,
    /// How the rewriting went, for the report.
    pub log: Notes,
    /// The task's characteristic length (metres; 0 stands for 1 m): the
    /// numeric stage measures its translational equations in it, so its
    /// searches do not depend on the task's scale.
    pub length: f64,
    /// The input is near a degenerate configuration (DESIGN.md 3.9): its
    /// parallelisms may be a tolerance's decision, so a rule that takes
    /// one for exact over a long lever ([`orient`]) does not apply.
    pub near_degenerate: bool,
}

impl Branch {
    /// The unit of the translational equations (metres): [`Self::length`],
    /// or 1 m where it is not set.
    pub fn unit(&self) -> f64 {
        if self.length.is_finite() && self.length > 0.0 {
            self.length
        } else {
            1.0
        }
    }

    /// Empties the branch, keeping its storage (and its length).
    pub fn clear(&mut self) {
        self.trans.clear();
        self.rot.clear();
        self.redundant.clear();
        self.log.clear();
    }
}

/// What combination concluded about a branch it rewrote in place.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// The branch survived, reduced.
    Alive,
    /// The rewriting did not finish within [`MAX_COMBINATION_ROUNDS`].
    Undecided {
        /// Input constraints of the branch.
        constraints: Sources,
    },
    /// The branch has no solution.
    Incompatible {
        /// Input constraints in conflict.
        conflict: Sources,
        /// Why.
        reason: String,
        /// How far apart (metres) the loci of the two rewritten constraints
        /// in conflict are, when the rule measured it (else 0).
        miss: f64,
    },
}

/// Combines the translational constraints of `b` in place (and then checks
/// rotational pairs). A substitution with several alternatives continues
/// with the first in `b` and pushes a copy for each other onto `split`,
/// for the caller to combine in turn.
pub fn combine_in_place(b: &mut Branch, split: &mut Vec<Branch>) -> Outcome {
    let mut steps = 0usize;
    loop {
        steps += 1;
        if steps > MAX_COMBINATION_ROUNDS {
            return Outcome::Undecided {
                constraints: all_sources(b),
            };
        }
        orient(b);
        match apply_first_rule(b, split) {
            Err(incompatible) => return incompatible,
            Ok(true) => continue,
            Ok(false) => {}
        }
        // The pairwise rules are done: pin a point whose loci meet in
        // finitely many points, then rewrite again.
        match pin_points(&b.trans) {
            Pinning::None => break,
            Pinning::Incompatible {
                conflict,
                reason,
                miss,
            } => {
                return Outcome::Incompatible {
                    conflict,
                    reason,
                    miss,
                }
            }
            Pinning::Pinned {
                point,
                at,
                remove,
                src,
            } => apply_pins(b, split, point, &at, &remove, src),
        }
    }
    match combine_rotational(b) {
        Ok(()) => Outcome::Alive,
        Err((conflict, reason)) => Outcome::Incompatible {
            conflict,
            reason,
            miss: 0.0,
        },
    }
}

/// Rewrites each fixed point on a mobile plane or line whose normal or
/// direction a parallelism of the branch orients ([`oriented`]) as a
/// mobile point on a locus of fixed direction, on the sources of both:
/// the point of another constraint where there is one (a pinned point
/// first, then one on a plane, then one on a line), so that the rules
/// compare the two on one point (one point on two parallel planes is the
/// same plane or none, with no angle to derive).
fn orient(b: &mut Branch) {
    if b.near_degenerate {
        return;
    }
    for i in 0..b.trans.len() {
        if !matches!(
            b.trans[i].c,
            Translational::PlanePoint { .. } | Translational::LinePoint { .. }
        ) {
            continue;
        }
        let on_line = |x: &Point3<f64>| match &b.trans[i].c {
            Translational::LinePoint { lm, .. } => lm.distance_to(x) < LINEAR_EPS,
            _ => true,
        };
        let x = b
            .trans
            .iter()
            .filter_map(|o| Some((held_by(&o.c), mobile_point(&o.c)?)))
            .filter(|(_, x)| on_line(x))
            .min_by_key(|(rank, _)| *rank)
            .map(|(_, x)| x);
        let Some((c, src)) = b
            .rot
            .iter()
            .find_map(|r| oriented(&b.trans[i].c, &r.c, x).map(|c| (c, r.src)))
        else {
            continue;
        };
        b.trans[i].c = c;
        b.trans[i].src = b.trans[i].src.union(&src);
        b.log
            .push("a parallelism orients a mobile plane or line: a fixed point on it is a locus that does not turn");
    }
}

/// How firmly a constraint holds its mobile point, for [`orient`]'s
/// choice: pinned (0), on a plane (1), on a line (2), else (3).
fn held_by(t: &Translational) -> u8 {
    match t {
        Translational::PointPoint { r, .. } if *r < LINEAR_EPS => 0,
        Translational::PointPlane { .. } => 1,
        Translational::PointLine { r, .. } if *r < LINEAR_EPS => 2,
        _ => 3,
    }
}

/// Applies the first pairwise rule that fires (in pair order): whether one
/// did, or the incompatibility it found.
fn apply_first_rule(b: &mut Branch, split: &mut Vec<Branch>) -> Result<bool, Outcome> {
    for i in 0..b.trans.len() {
        for j in i + 1..b.trans.len() {
            let r = rule(&b.trans[i].c, &b.trans[j].c);
            let src = b.trans[i].src.union(&b.trans[j].src);
            match r {
                Rule::None => continue,
                Rule::Redundant(k, why) => {
                    let idx = if k == 0 { i } else { j };
                    let removed = b.trans.remove(idx);
                    mark_redundant(b, removed.src);
                    b.log.push(why);
                }
                Rule::Incompatible { reason, miss } => {
                    return Err(Outcome::Incompatible {
                        conflict: src,
                        reason,
                        miss,
                    });
                }
                Rule::Substitute { remove, alts, why } => {
                    if remove[1] {
                        b.trans.remove(j);
                    }
                    if remove[0] {
                        b.trans.remove(i);
                    }
                    b.log.push(why);
                    // The first alternative continues in `b`; the others
                    // are copies of it before the addition.
                    for add in alts.iter().skip(1) {
                        let mut nb = b.clone();
                        push_addition(&mut nb, add, &src);
                        split.push(nb);
                    }
                    if let Some(add) = alts.first() {
                        push_addition(b, add, &src);
                    }
                }
            }
            return Ok(true);
        }
    }
    Ok(false)
}

/// Replaces the constraints `remove` of mobile `point` by a coincidence with
/// each of `at`: the first continues in `b`, the others are branches.
fn apply_pins(
    b: &mut Branch,
    split: &mut Vec<Branch>,
    point: Point3<f64>,
    at: &[Point3<f64>],
    remove: &[usize],
    src: Sources,
) {
    for &k in remove.iter().rev() {
        b.trans.remove(k);
    }
    b.log
        .push("sequential pinning: the point's loci meet in finitely many points");
    let pin = |w: &Point3<f64>| Translational::PointPoint {
        pm: point,
        pf: *w,
        r: 0.0,
    };
    for w in at.iter().skip(1) {
        let mut nb = b.clone();
        nb.trans.push(Tagged { c: pin(w), src });
        split.push(nb);
    }
    if let Some(w) = at.first() {
        b.trans.push(Tagged { c: pin(w), src });
    }
}

/// Combines `start` in place, then every branch split off from it, and
/// hands each to `conclude` with what combination concluded about it.
pub fn combine(
    start: &mut Branch,
    split: &mut Vec<Branch>,
    mut conclude: impl FnMut(Outcome, &Branch),
) {
    let outcome = combine_in_place(start, split);
    conclude(outcome, start);
    while let Some(mut b) = split.pop() {
        let outcome = combine_in_place(&mut b, split);
        conclude(outcome, &b);
    }
}

fn push_addition(b: &mut Branch, add: &Addition, src: &Sources) {
    match *add {
        Addition::Trans(c) => b.trans.push(Tagged { c, src: *src }),
        Addition::Rot(c) => b.rot.push(Tagged { c, src: *src }),
        Addition::Both(t, r) => {
            b.trans.push(Tagged { c: t, src: *src });
            b.rot.push(Tagged { c: r, src: *src });
        }
    }
}

/// Records as redundant the input constraints behind a fundamental
/// constraint just dropped (`src`) that no constraint left in the branch
/// still carries: one a rule derived from several inputs (an angle from
/// a pinned point and a plane, a fixed point's locus oriented by a
/// parallelism) names them all, though the others still hold the branch.
fn mark_redundant(b: &mut Branch, src: Sources) {
    let left = all_sources(b);
    b.redundant
        .extend(src.iter().filter(|&i| !left.contains(i)));
}

fn all_sources(b: &Branch) -> Sources {
    let mut s = Sources::default();
    for t in &b.trans {
        s = s.union(&t.src);
    }
    for r in &b.rot {
        s = s.union(&r.src);
    }
    s
}

/// Rotational pairs on the same (or opposite) pair of vectors: equal angles
/// are redundant, different ones incompatible.
fn combine_rotational(b: &mut Branch) -> Result<(), (Sources, String)> {
    let mut i = 0;
    while i < b.rot.len() {
        let mut j = i + 1;
        while j < b.rot.len() {
            let (x, y) = (b.rot[i].c, b.rot[j].c);
            let same_pair = parallel(&x.um, &y.um) && parallel(&x.uf, &y.uf);
            if same_pair {
                // y's angle expressed on x's vectors.
                let flips = (x.um.dot(&y.um) < 0.0) != (x.uf.dot(&y.uf) < 0.0);
                let ay = if flips { PI - y.alpha } else { y.alpha };
                // "The same pair" within ANGULAR_EPS: the angles may differ
                // by as much as the vectors do.
                let slack = x.um.cross(&y.um).norm() + x.uf.cross(&y.uf).norm();
                if (ay - x.alpha).abs() < ANGULAR_EPS + slack {
                    let r = b.rot.remove(j);
                    mark_redundant(b, r.src);
                    b.log
                        .push("redundant: the same angle between the same vectors");
                    continue;
                }
                return Err((
                    b.rot[i].src.union(&b.rot[j].src),
                    "two different angles between the same pair of vectors".into(),
                ));
            }
            j += 1;
        }
        i += 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests;

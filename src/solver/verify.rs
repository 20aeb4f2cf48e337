//! Verification (DESIGN.md 3.6): every solution is checked against every
//! input constraint where it is built, before it can be returned; what
//! fails is withheld and reported, never returned wrong.

use nalgebra::{Isometry3, Point3, Vector3};

use super::sink::Sink;
use super::{max_residual, max_residual_at, Problem};
use crate::catalogue;
use crate::fundamental::Sources;
use crate::geometry::Element;
use crate::numeric::Params;
use crate::solution::{Solution, Status};
use crate::tol::{ANGULAR_EPS, LINEAR_EPS, VERIFY_TOL};

/// How far (in each parameter, radians or metres) the extra instance of a
/// subspace is from its representative: far enough to leave the
/// representative's neighbourhood, where a wrong family could still agree
/// to first order, and near enough to stay inside most valid intervals.
const VERIFY_OFFSET: f64 = 0.1;

/// Alternate parameters move by this factor of [`VERIFY_OFFSET`] (and the
/// sign flips), so the instance is not on a diagonal of the parameter space
/// that a symmetric error could miss.
const VERIFY_ALTERNATE: f64 = -0.7;

impl Sink {
    /// Verifies the last solution: the representative and one sampled
    /// instance must satisfy every input constraint within [`VERIFY_TOL`].
    /// A solution that fails is removed again and reported.
    pub(super) fn accept_last(&mut self, problem: &Problem) {
        self.accept_last_polished(problem, None);
    }

    /// [`Self::accept_last`] for a single pose, which `polish` may bring
    /// closer to the constraints when rounding did not leave it clean (an
    /// ill-conditioned configuration): the polished pose replaces it when
    /// its residual is smaller.
    pub(super) fn accept_last_polished(&mut self, problem: &Problem, polish: Option<Polish>) {
        let Some(worst) = self.check_last(problem, polish) else {
            return;
        };
        if worst > VERIFY_TOL || !worst.is_finite() {
            self.solutions.pop();
            self.reject(
                Status::NotDecoupled,
                Sources::first(problem.constraints.len()),
                format!("a candidate solution failed verification (residual {worst:e}); withheld rather than returned wrong"),
            );
        }
    }

    /// Whether the last solution verifies (without removing it when not).
    pub(super) fn last_verifies(&mut self, problem: &Problem) -> bool {
        self.check_last(problem, None)
            .is_some_and(|w| w.is_finite() && w <= VERIFY_TOL)
    }

    /// The largest residual of the last solution's representative and one
    /// instance (infinite when the representative is not finite); records
    /// the representative's residual.
    fn check_last(&mut self, problem: &Problem, polish: Option<Polish>) -> Option<f64> {
        let sol = self.solutions.last_mut()?;
        let mut res = max_residual(problem, &sol.representative);
        if let Some(polish) = polish.filter(|_| res > POLISH_RESIDUAL) {
            res = polished(problem, sol, res, polish);
        }
        sol.residual = res;
        let mut worst = match instance_residual(problem, sol) {
            Some(r) => res.max(r),
            None => res,
        };
        let unclean = || worst > SUSPECT_RESIDUAL && suspect(problem, sol);
        if sol.dof() > 0 && (self.spread_always || unclean()) {
            // Not clean, or a near-degenerate solve: an ill-conditioned
            // subspace can drift off the constraints away from its
            // representative. Check it over its parameter range.
            let samples = if self.spread_always {
                DEGENERATE_SPREAD_SAMPLES
            } else {
                SPREAD_SAMPLES
            };
            worst = worst.max(spread_residual(problem, sol, samples));
        }
        let finite = sol
            .representative
            .translation
            .vector
            .iter()
            .chain(sol.representative.rotation.coords.iter())
            .all(|x| x.is_finite());
        Some(if finite { worst } else { f64::INFINITY })
    }
}

/// Whether subspace `sol` is not clean at its representative or its
/// first instance: a constraint its closed form holds by construction
/// misses by more than rounding ([`SUSPECT_RESIDUAL`]), or one that carries
/// the input's own residual misses by more than the input's rounding
/// ([`SUSPECT_REDUNDANT`]). Those are the constraints a rule found
/// redundant, and those on a mobile element the subspace does not move
/// ([`unmoved`] at both poses: a point pinned where its loci met within a
/// tolerance, four spheres through one point of fixed points off by CAD
/// rounding; a peg's axis on the axis it turns about). Evaluated only
/// where the plain check found more than rounding.
fn suspect(problem: &Problem, sol: &Solution) -> bool {
    let rep = &sol.representative;
    let x = (0..2).find_map(|k| sol.instance(&moved(sol, |i| offset(k, i))));
    let (mut own, mut carried) = (0.0f64, 0.0f64);
    for (i, c) in problem.constraints.iter().enumerate() {
        let (m, f) = (&problem.mobile[c.mobile], &problem.fixed[c.fixed]);
        let r = catalogue::residual(c, m, f, rep);
        let (r, still) = match &x {
            Some(x) => {
                let still = unmoved(m, rep, x);
                (r.max(catalogue::residual(c, m, f, x)), still)
            }
            None => (r, false),
        };
        if still || sol.redundant.binary_search(&i).is_ok() {
            carried = carried.max(r);
        } else {
            own = own.max(r);
        }
    }
    // Where the input holds redundant constraints, those it was built
    // from hold only as well as the input's own rounding lets them: the
    // rules merged them with the redundant ones within a tolerance.
    let rounding = if sol.redundant.is_empty() {
        SUSPECT_RESIDUAL
    } else {
        SUSPECT_REDUNDANT
    };
    own > rounding || carried > SUSPECT_REDUNDANT
}

/// Whether mobile element `m` is where it was at pose `a` at pose `b`
/// too: its point, and its direction or normal.
fn unmoved(m: &Element, a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
    let at = |p: &Point3<f64>| (a * p - b * p).norm() < LINEAR_EPS;
    let turned = |v: &Vector3<f64>| (a * v - b * v).norm() < ANGULAR_EPS;
    match m {
        Element::Point(p) => at(p),
        Element::Line(l) => at(&l.point) && turned(&l.dir),
        Element::Plane(p) => at(&p.point) && turned(&p.normal),
    }
}

/// `sol` (a single pose, residual `res`) replaced by its polish when that
/// is nearer the constraints: the residual kept.
#[cold]
fn polished(problem: &Problem, sol: &mut Solution, res: f64, polish: Polish) -> f64 {
    if sol.dof() > 0 {
        return res;
    }
    let y = polish(&sol.representative);
    let ry = max_residual(problem, &y);
    if ry >= res {
        return res;
    }
    let mut notes = std::mem::take(&mut sol.notes);
    notes.extend(Some(POLISHED_POSE));
    *sol = Solution::pinned(&y, std::mem::take(&mut sol.redundant), notes);
    ry
}

/// How a pose is polished on its branch's equations.
pub(super) type Polish<'a> = &'a dyn Fn(&Isometry3<f64>) -> Isometry3<f64>;

/// The note of a pose that [`Sink::accept_last_polished`] polished.
const POLISHED_POSE: &str = "pose polished by a damped Gauss–Newton descent on the branch's equations (ill-conditioned near a degenerate configuration)";

/// A residual above this at a subspace's representative or first instance,
/// of a constraint its closed form holds by construction, is not rounding
/// (which leaves about 1e-15 per metre of coordinate): the subspace is
/// then checked at [`SPREAD_SAMPLES`] instances as well. Beside a
/// constraint named redundant the bound is [`SUSPECT_REDUNDANT`]: the
/// rules merged the two within a tolerance, so the input's own rounding
/// reaches both.
const SUSPECT_RESIDUAL: f64 = 1e-12;

/// The same for a constraint a rule dropped as redundant within its
/// tolerance, or one on an element the subspace does not move: it
/// keeps the residual the input gave it (fixed elements off by CAD
/// rounding, 1e-11 m, do not meet exactly), the same along the subspace;
/// a fifth of [`VERIFY_TOL`] is not such rounding.
const SUSPECT_REDUNDANT: f64 = 1e-10;

/// A single pose whose residual is above this is polished: below it the
/// residual is the input's own (fixed elements off by CAD rounding do not
/// meet exactly), which a descent would only share out among the
/// constraints, far inside [`VERIFY_TOL`].
const POLISH_RESIDUAL: f64 = 1e-10;

/// Instances of a suspect subspace checked (spread over a turn and over a
/// few metres in each parameter by a golden-ratio sequence): an
/// ill-conditioned closed form drifts off the constraints only in some
/// regions of its parameters, which a few samples can miss.
const SPREAD_SAMPLES: usize = 128;

/// Instances checked of every subspace of a near-degenerate solve: a
/// closed form built from a tolerance's decision can be exact at its
/// representative and miss by 1e-6 in a patch of its parameters a tenth
/// of a radian wide (two lines 7e-9 rad apart taken as parallel; 128
/// samples saw 5e-8 of it).
const DEGENERATE_SPREAD_SAMPLES: usize = 1024;

/// The largest residual of a subspace at `samples` instances spread from
/// its representative (those that exist).
fn spread_residual(problem: &Problem, sol: &Solution, samples: usize) -> f64 {
    let mut worst: f64 = 0.0;
    for k in 1..=samples {
        let shift = |i: usize| std::f64::consts::PI * (2.0 * crate::numeric::golden(k, i) - 1.0);
        if let Some(r) = moved_residual(problem, sol, shift) {
            worst = worst.max(r);
        }
    }
    worst
}

/// A subspace is also checked away from its representative: at one
/// instance with every parameter moved (a second if the first falls
/// outside the valid region). `None` for a single pose, or when neither
/// instance exists.
fn instance_residual(problem: &Problem, sol: &Solution) -> Option<f64> {
    if sol.dof() == 0 {
        return None;
    }
    (0..2).find_map(|k| moved_residual(problem, sol, |i| offset(k, i)))
}

/// The shift of parameter `i` in the `k`-th try of [`instance_residual`].
fn offset(k: usize, i: usize) -> f64 {
    let sign = if (i + k).is_multiple_of(2) {
        1.0
    } else {
        VERIFY_ALTERNATE
    };
    VERIFY_OFFSET * (1.0 + k as f64) * sign
}

/// The largest residual of the subspace's instance at its representative's
/// parameters, parameter `i` moved by `shift(i)`: `None` where that
/// instance does not exist.
fn moved_residual(problem: &Problem, sol: &Solution, shift: impl Fn(usize) -> f64) -> Option<f64> {
    sol.instance_parts(&moved(sol, shift))
        .map(|(r, t)| max_residual_at(problem, &r, &t))
}

/// The representative's parameters, parameter `i` moved by `shift(i)`.
fn moved(sol: &Solution, shift: impl Fn(usize) -> f64) -> Params {
    let mut p = sol.representative_params.clone();
    for (i, x) in p.iter_mut().enumerate() {
        *x += shift(i);
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{solve, Constraint, Relation};

    /// A point at distances from four fixed points (the fourth off by CAD
    /// rounding): any rotation about the pinned point, which the subspace
    /// does not move.
    fn four_spheres(rounding: f64) -> (Problem, Solution) {
        let at = Point3::new(0.3, -0.2, 0.5);
        let centres = [
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.2, 0.1),
            Point3::new(-0.4, 0.1, 1.3),
            Point3::new(0.7, 0.9, -0.8),
        ];
        let mut problem = Problem {
            mobile: vec![Element::Point(Point3::new(0.1, 0.1, 0.0))],
            fixed: centres.iter().map(|c| Element::Point(*c)).collect(),
            constraints: Vec::new(),
        };
        for (j, c) in centres.iter().enumerate() {
            let d = (at - c).norm() + if j == 3 { rounding } else { 0.0 };
            problem
                .constraints
                .push(Constraint::new(Relation::Distance, 0, j, d));
        }
        let report = solve(&problem).unwrap();
        assert_eq!(report.solutions.len(), 1, "{report:?}");
        let sol = report.solutions[0].clone();
        assert_eq!(sol.dof(), 3);
        (problem, sol)
    }

    /// The input's own residual on a point the subspace does not move is
    /// carried, not a sign of an ill-conditioned closed form; beyond the
    /// input's rounding it is; on a point that moves, any is.
    #[test]
    fn a_residual_the_subspace_carries_is_not_suspect() {
        let (problem, sol) = four_spheres(1e-11);
        let res = max_residual(&problem, &sol.representative);
        assert!(res > SUSPECT_RESIDUAL && res < SUSPECT_REDUNDANT, "{res:e}");
        assert!(!suspect(&problem, &sol));
        let (problem, sol) = four_spheres(1e-9);
        assert!(suspect(&problem, &sol));
        // A second mobile point, which the rotations move, 1e-11 off a
        // distance at the representative.
        let (mut problem, sol) = four_spheres(0.0);
        let q = Point3::new(0.6, -0.3, 0.2);
        let e = Point3::new(-1.0, -1.0, 0.0);
        let d = (sol.representative * q - e).norm() + 1e-11;
        problem.mobile.push(Element::Point(q));
        problem.fixed.push(Element::Point(e));
        problem
            .constraints
            .push(Constraint::new(Relation::Distance, 1, 4, d));
        assert!(suspect(&problem, &sol));
    }

    /// A turn about an axis leaves the elements on it where they were:
    /// a line along it, a plane across it through a point of it, a point
    /// of it; not those off it.
    #[test]
    fn a_turn_leaves_what_is_on_its_axis_unmoved() {
        use crate::geometry::{Line, Plane};
        use nalgebra::{Translation3, UnitQuaternion};
        let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
        let on = Point3::new(0.2, 0.1, -0.4);
        let about = |angle: f64| {
            let r = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
            Translation3::from(on.coords) * r * Translation3::from(-on.coords)
        };
        let (a, b) = (about(0.4), about(-1.3));
        let line = |p: Point3<f64>, d: Vector3<f64>| Element::Line(Line::new(p, d).unwrap());
        let plane = |p: Point3<f64>, n: Vector3<f64>| Element::Plane(Plane::new(p, n).unwrap());
        let off = on + Vector3::new(0.5, 0.2, 0.1);
        for (m, still) in [
            (Element::Point(on + axis * 0.7), true),
            (Element::Point(off), false),
            (line(on - axis * 0.2, axis), true),
            (line(on, axis + Vector3::x() * 1e-3), false),
            (line(off, axis), false),
            (plane(on + axis, axis), true),
            (plane(off, axis), false),
        ] {
            assert_eq!(unmoved(&m, &a, &b), still, "{m:?}");
        }
    }
}

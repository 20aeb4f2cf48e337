//! Verification (DESIGN.md 3.6): every solution is checked against every
//! input constraint where it is built, before it can be returned; what
//! fails is withheld and reported, never returned wrong.

use nalgebra::{Isometry3, Point3, Rotation3, Vector3};

use super::sink::{Sink, Unit};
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
        let m = Measure::of(problem, self.unit.as_ref());
        let sol = self.solutions.last_mut()?;
        let mut res = m.residual(&sol.representative);
        if let Some(polish) = polish.filter(|_| res > POLISH_RESIDUAL) {
            res = polished(m, sol, res, polish);
        }
        // Reported in metres and radians, as the input states them.
        sol.residual = if m.inv == 1.0 {
            res
        } else {
            max_residual(problem, &sol.representative)
        };
        let mut worst = match instance_residual(m, sol) {
            Some(r) => res.max(r),
            None => res,
        };
        let unclean = || worst > SUSPECT_RESIDUAL && suspect(m, sol);
        if sol.dof() > 0 && (self.spread_always || unclean()) {
            // Not clean, or a near-degenerate solve: an ill-conditioned
            // subspace can drift off the constraints away from its
            // representative. Check it over its parameter range.
            let samples = if self.spread_always {
                DEGENERATE_SPREAD_SAMPLES
            } else {
                SPREAD_SAMPLES
            };
            worst = worst.max(spread_residual(m, sol, samples));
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
fn suspect(m: Measure, sol: &Solution) -> bool {
    let problem = m.problem;
    let rep = &m.pose(&sol.representative);
    let x = (0..2)
        .find_map(|k| sol.instance(&moved(sol, |i| offset(k, i))))
        .map(|x| m.pose(&x));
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
fn polished(m: Measure, sol: &mut Solution, res: f64, polish: Polish) -> f64 {
    if sol.dof() > 0 {
        return res;
    }
    let y = polish(&sol.representative);
    let ry = m.residual(&y);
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
fn spread_residual(m: Measure, sol: &Solution, samples: usize) -> f64 {
    let mut worst: f64 = 0.0;
    for k in 1..=samples {
        let shift = |i: usize| std::f64::consts::PI * (2.0 * crate::numeric::golden(k, i) - 1.0);
        if let Some(r) = moved_residual(m, sol, shift) {
            worst = worst.max(r);
        }
    }
    worst
}

/// A subspace is also checked away from its representative: at one
/// instance with every parameter moved (a second if the first falls
/// outside the valid region). `None` for a single pose, or when neither
/// instance exists.
fn instance_residual(m: Measure, sol: &Solution) -> Option<f64> {
    if sol.dof() == 0 {
        return None;
    }
    (0..2).find_map(|k| moved_residual(m, sol, |i| offset(k, i)))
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
fn moved_residual(m: Measure, sol: &Solution, shift: impl Fn(usize) -> f64) -> Option<f64> {
    sol.instance_parts(&moved(sol, shift))
        .map(|(r, t)| m.residual_at(&r, &t))
}

/// What verification measures residuals on: the problem, or its
/// [`Unit`] copy with a pose's translation divided as its lengths are
/// (`inv`: 1, or the inverse of a power of two).
#[derive(Clone, Copy)]
struct Measure<'a> {
    problem: &'a Problem,
    inv: f64,
}

impl<'a> Measure<'a> {
    fn of(problem: &'a Problem, unit: Option<&'a Unit>) -> Self {
        match unit {
            Some(u) => Measure {
                problem: &u.problem,
                inv: 1.0 / u.scale,
            },
            None => Measure { problem, inv: 1.0 },
        }
    }

    /// `x` as a pose of [`Self::problem`].
    fn pose(&self, x: &Isometry3<f64>) -> Isometry3<f64> {
        let mut y = *x;
        y.translation.vector *= self.inv;
        y
    }

    /// The largest residual of the problem at `x`.
    fn residual(&self, x: &Isometry3<f64>) -> f64 {
        max_residual(self.problem, &self.pose(x))
    }

    /// [`Self::residual`] at the pose `(r, t)`.
    fn residual_at(&self, r: &Rotation3<f64>, t: &Vector3<f64>) -> f64 {
        max_residual_at(self.problem, r, &(t * self.inv))
    }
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
        let problem = four_spheres_at(1.0, rounding);
        let report = solve(&problem).unwrap();
        assert_eq!(report.solutions.len(), 1, "{report:?}");
        let sol = report.solutions[0].clone();
        assert_eq!(sol.dof(), 3);
        (problem, sol)
    }

    /// [`four_spheres`]' problem with every length multiplied by `scale`
    /// (the fourth distance still off by `rounding`).
    fn four_spheres_at(scale: f64, rounding: f64) -> Problem {
        let at = Point3::new(0.3, -0.2, 0.5) * scale;
        let centres = [
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.2, 0.1),
            Point3::new(-0.4, 0.1, 1.3),
            Point3::new(0.7, 0.9, -0.8),
        ]
        .map(|c| c * scale);
        let mut problem = Problem {
            mobile: vec![Element::Point(Point3::new(0.1, 0.1, 0.0) * scale)],
            fixed: centres.iter().map(|c| Element::Point(*c)).collect(),
            constraints: Vec::new(),
        };
        for (j, c) in centres.iter().enumerate() {
            let d = (at - c).norm() + if j == 3 { rounding } else { 0.0 };
            problem
                .constraints
                .push(Constraint::new(Relation::Distance, 0, j, d));
        }
        problem
    }

    /// Beyond a task of 10 m, residuals in metres are shares of its
    /// extent: the four spheres at ×1e4 (extent 3.4e4 m), the fourth
    /// distance off by 1e4 times what is CAD rounding at unit scale, are
    /// answered (each pose puts the point where the spheres meet, the
    /// residual reported in metres, 1e4 times the unit scale's), and a
    /// misfit of 1e-8 of the extent is withheld at both scales. (The
    /// rules' own decisions are still absolute: at ×1e4 the rounded loci
    /// do not meet within 1e-9 m, so the numeric stage describes the pin
    /// in local charts.)
    #[test]
    fn a_large_task_is_verified_in_shares_of_its_extent() {
        let (p, at) = (Point3::new(0.1, 0.1, 0.0), Point3::new(0.3, -0.2, 0.5));
        for rounding in [0.0, 1e-11, 1e-10] {
            let one = solve(&four_spheres_at(1.0, rounding)).unwrap();
            let large = solve(&four_spheres_at(1e4, 1e4 * rounding)).unwrap();
            assert_eq!(one.solutions.len(), 1);
            assert!(
                !large.solutions.is_empty(),
                "{rounding:e}: {:?}",
                large.diagnoses
            );
            let r1 = one.solutions[0].residual;
            for s in &large.solutions {
                assert_eq!(s.dof(), 3);
                let miss = (s.representative * (p * 1e4) - at * 1e4).norm();
                assert!(miss < 1e-9 * 3.4e4, "{miss:e}");
                assert!(s.residual <= 2e4 * r1.max(1e-15), "{:e} {r1:e}", s.residual);
                assert!(s.residual >= 0.5e4 * r1, "{:e} {r1:e}", s.residual);
            }
        }
        for rounding in [1e-8, 1e-7] {
            for scale in [1.0, 1e4] {
                let r = solve(&four_spheres_at(scale, scale * rounding)).unwrap();
                assert!(r.solutions.is_empty(), "{rounding:e} ×{scale:e}");
            }
        }
        assert!(Unit::new(&four_spheres_at(1.0, 0.0), 3.4).is_none());
        let unit = Unit::new(&four_spheres_at(1e4, 0.0), 3.4e4).unwrap();
        assert_eq!(unit.scale, 4096.0);
        assert_eq!(
            unit.problem.fixed[1],
            Element::Point(Point3::new(0.0, 1.2, 0.1) * (1e4 / 4096.0))
        );
    }

    /// The input's own residual on a point the subspace does not move is
    /// carried, not a sign of an ill-conditioned closed form; beyond the
    /// input's rounding it is; on a point that moves, any is.
    #[test]
    fn a_residual_the_subspace_carries_is_not_suspect() {
        let (problem, sol) = four_spheres(1e-11);
        let res = max_residual(&problem, &sol.representative);
        assert!(res > SUSPECT_RESIDUAL && res < SUSPECT_REDUNDANT, "{res:e}");
        assert!(!suspect(Measure::of(&problem, None), &sol));
        let (problem, sol) = four_spheres(1e-9);
        assert!(suspect(Measure::of(&problem, None), &sol));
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
        assert!(suspect(Measure::of(&problem, None), &sol));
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

//! Solutions: a rotational family and, for each rotation, one piece of the
//! translational intersection. Built on demand from free parameters.

use arrayvec::ArrayVec;
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;
use std::f64::consts::TAU;
use std::sync::{Arc, OnceLock};

mod sampling;

pub use sampling::SAMPLE_TRIES;

use crate::combine::Notes;
use crate::fundamental::{LocusKind, Translational};
use crate::manifold::{Manifold, CHART_RADIUS};
pub use crate::numeric::Params;
use crate::numeric::{best_valid_on_intervals, edge, refine_max};
use crate::rotation::RotFamily;
use crate::translation::{
    distance_to, intersect_into, MovedLoops, Piece, Pieces, Projection, TransFail,
};

/// A parameter this far outside its valid range (radians) is still in it
/// (range ends are bisected to [`crate::tol::ROOT_WIDTH`]).
const PARAM_SLACK: f64 = 1e-9;

/// Where the nearest rotation of a solution has no translation, the
/// nearest that has one is at the edge where its translation ends, or
/// this far (radians) inside it, whichever the loci hold better
/// ([`Solution::project`]): at the edge itself the loci can only touch,
/// within the tolerance (a residual of 1e-10, for which verification
/// checks the subspace at 128 more instances), and 1e-9 rad inside they
/// cross; or the translation turns so fast there (a tangency, at a scale
/// of 1e4 m) that a step inside is less precise than the edge.
const EDGE_INSET: f64 = 1e-7;

/// That edge is bisected to this width (radians).
const EDGE_WIDTH: f64 = 1e-8;

/// Steps a knob's travel is scanned in over a finite range
/// ([`Solution::knob_range`]).
pub const KNOB_SCAN: f64 = 256.0;
/// How far an unbounded knob is probed (m).
pub const KNOB_REACH: f64 = 1e3;
/// The first step (m) of that probe, doubled while the travel goes on.
const KNOB_FIRST_STEP: f64 = 1e-3;
/// The width a knob's travel ends are bisected to.
pub const KNOB_WIDTH: f64 = 1e-9;

/// How the notes of a solution found by the numeric stage begin.
pub const NUMERIC_NOTE: &str = "found by the numeric stage";

/// Status of a solve or of one solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Finitely many poses, no redundancy.
    WellConstrained,
    /// A continuous family of poses (DOF > 0).
    UnderConstrained,
    /// Finitely many poses, and some input constraints were redundant.
    Redundant,
    /// No pose satisfies the constraints.
    Incompatible,
    /// The rewriting rules could not separate rotation from translation (or
    /// the translational intersection has no closed form): nothing is
    /// claimed about these constraints.
    NotDecoupled,
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Status::WellConstrained => "well-constrained",
            Status::UnderConstrained => "under-constrained",
            Status::Redundant => "redundant",
            Status::Incompatible => "incompatible",
            Status::NotDecoupled => "not-decoupled",
        })
    }
}

/// A free parameter of a solution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamInfo {
    /// Name.
    pub name: &'static str,
    /// Unit: `rad` or `m`.
    pub unit: &'static str,
    /// Valid ranges (several for angular intervals); unbounded is ±inf.
    pub ranges: Vec<(f64, f64)>,
}

/// The translational constraints of a solution's branch: inline when there
/// is at most one (the common case, no allocation), shared otherwise.
#[derive(Debug, Clone)]
pub(crate) enum TransSet {
    /// None or one.
    Inline(ArrayVec<Translational, 1>),
    /// Several, shared by the branch's solutions.
    Shared(Arc<SharedTrans>),
}

/// Several translational constraints, and their intersection moved with
/// the rotation where they are spheres and cylinders of one mobile point
/// ([`MovedLoops`]: built once, when first asked for; a branch found dead
/// before needs none).
#[derive(Debug)]
pub(crate) struct SharedTrans {
    trans: Box<[Translational]>,
    loops: OnceLock<Option<MovedLoops>>,
}

impl TransSet {
    /// The set of these constraints.
    pub(crate) fn new(ts: &[Translational]) -> Self {
        match ts {
            [] | [_] => TransSet::Inline(ts.iter().copied().collect()),
            _ => TransSet::Shared(Arc::new(SharedTrans {
                trans: ts.into(),
                loops: OnceLock::new(),
            })),
        }
    }

    /// The pieces of the intersection of these constraints' loci at
    /// rotation `r`, written into `out` (cleared first).
    pub(crate) fn intersect_at(
        &self,
        r: &Rotation3<f64>,
        out: &mut Pieces,
    ) -> Result<(), TransFail> {
        if let TransSet::Shared(shared) = self {
            if let Some(loops) = shared.loops.get_or_init(|| MovedLoops::of(&shared.trans)) {
                return loops.at(r, out);
            }
        }
        intersect_into(self.iter().map(|t| t.locus(r)), out)
    }
}

impl std::ops::Deref for TransSet {
    type Target = [Translational];

    fn deref(&self) -> &[Translational] {
        match self {
            TransSet::Inline(v) => v,
            TransSet::Shared(v) => &v.trans,
        }
    }
}

/// A piece of a solution's translational intersection at one rotation,
/// with a translation's projection onto it where choosing it took one.
type NearPiece = (Piece, Option<Projection>);

/// One solution: a pose (DOF 0) or a subspace of poses.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Rotational part.
    pub rotation: RotFamily,
    /// The branch's translational constraints after combination.
    pub(crate) trans: TransSet,
    /// Which piece of the translational intersection.
    pub component: usize,
    /// At a fixed rotation, that piece (the intersection computed once:
    /// every instance and projection is on it).
    pub(crate) fixed_piece: Option<Piece>,
    /// Translational DOF (generic).
    pub trans_dof: usize,
    /// Kind of the translational locus (generic).
    pub locus_kind: LocusKind,
    /// Input constraints found redundant in this solution's branch.
    pub redundant: Vec<usize>,
    /// The representative pose: the subspace's pose nearest to the reference
    /// (or to the identity when none was given).
    pub representative: Isometry3<f64>,
    /// Parameters of the representative.
    pub representative_params: Params,
    /// Largest residual of any input constraint at the representative
    /// (metres or radians).
    pub residual: f64,
    /// Notes on how the solution was found.
    pub notes: Notes,
    /// For a subspace the numeric stage found (no closed form): the
    /// branch's equations in a local chart, which then define the
    /// subspace's parameters, instances and projection.
    pub(crate) manifold: Option<Arc<Manifold>>,
}

impl Solution {
    /// A single pose found numerically (not as the intersection of the
    /// branch's loci): its rotation fixed, its translation a point.
    pub(crate) fn pinned(x: &Isometry3<f64>, redundant: Vec<usize>, notes: Notes) -> Self {
        let at = Translational::PointPoint {
            pm: nalgebra::Point3::origin(),
            pf: nalgebra::Point3::from(x.translation.vector),
            r: 0.0,
        };
        Solution {
            rotation: RotFamily::Fixed(x.rotation.to_rotation_matrix()),
            trans: TransSet::new(&[at]),
            component: 0,
            fixed_piece: None,
            trans_dof: 0,
            locus_kind: LocusKind::Point,
            redundant,
            representative: *x,
            representative_params: Params::new(),
            residual: f64::INFINITY,
            notes,
            manifold: None,
        }
    }

    /// A subspace found numerically: `manifold`'s chart, its representative
    /// the chart's origin.
    pub(crate) fn numeric(manifold: Manifold, notes: Notes) -> Self {
        let base = *manifold.base();
        let mut sol = Solution::pinned(&base, Vec::new(), notes);
        sol.locus_kind = LocusKind::Numeric;
        sol.representative_params = std::iter::repeat_n(0.0, manifold.dof()).collect();
        sol.manifold = Some(Arc::new(manifold));
        sol
    }

    /// How the solution was found: `"symbolic"` (the rewriting rules and
    /// closed forms) or `"numeric"` (the numeric stage's descent, or a
    /// subspace in its chart).
    pub fn method(&self) -> &'static str {
        if self.manifold.is_some() || self.notes.iter().any(|n| n.starts_with(NUMERIC_NOTE)) {
            "numeric"
        } else {
            "symbolic"
        }
    }

    /// Total degrees of freedom.
    pub fn dof(&self) -> usize {
        match &self.manifold {
            Some(m) => m.dof(),
            None => self.rotation.dof() + self.trans_dof,
        }
    }

    /// Well- or under-constrained (or redundant).
    pub fn status(&self) -> Status {
        match (self.dof(), self.redundant.is_empty()) {
            (0, true) => Status::WellConstrained,
            (0, false) => Status::Redundant,
            _ => Status::UnderConstrained,
        }
    }

    /// This solution's piece of the translational intersection at rotation
    /// `r` (`None` where it does not exist or changes kind).
    /// A numeric subspace has none (its translations are not one locus).
    pub fn piece_at(&self, r: &Rotation3<f64>) -> Option<Piece> {
        if self.manifold.is_some() {
            return None;
        }
        if let (Some(piece), RotFamily::Fixed(at)) = (&self.fixed_piece, &self.rotation) {
            if at == r {
                return Some(*piece);
            }
        }
        let mut pieces = Pieces::new();
        self.intersect_at(r, &mut pieces).ok()?;
        let piece = *pieces.get(self.component)?;
        (piece.dof() == self.trans_dof).then_some(piece)
    }

    /// The pieces of this solution's translational intersection at
    /// rotation `r`, written into `out`.
    fn intersect_at(&self, r: &Rotation3<f64>, out: &mut Pieces) -> Result<(), TransFail> {
        self.trans.intersect_at(r, out)
    }

    /// Whether [`Self::nearest_piece_at`] finds a piece at `r` (whatever
    /// the translation), without projecting onto the pieces.
    fn has_piece_at(&self, r: &Rotation3<f64>) -> bool {
        if self.rotation.dof() == 0 {
            return self.piece_at(r).is_some();
        }
        let mut pieces = Pieces::new();
        self.intersect_at(r, &mut pieces).is_ok()
            && pieces.iter().any(|p| p.dof() == self.trans_dof)
    }

    /// The piece at `r` nearest to translation `t`, with `t`'s projection
    /// onto it where choosing it took one (more than one piece). Where the
    /// rotation varies, the number and order of discrete pieces (points on
    /// a curve) can change with it, so a subspace is projected onto the
    /// nearest one; a fixed rotation keeps its own piece.
    fn nearest_piece_at(&self, r: &Rotation3<f64>, t: &Vector3<f64>) -> Option<NearPiece> {
        if self.rotation.dof() == 0 {
            return self.piece_at(r).map(|p| (p, None));
        }
        let mut pieces = Pieces::new();
        self.intersect_at(r, &mut pieces).ok()?;
        if let [only] = pieces.as_slice() {
            return (only.dof() == self.trans_dof).then_some((*only, None));
        }
        pieces
            .iter()
            .filter(|p| p.dof() == self.trans_dof)
            .map(|p| {
                let proj = p.project(t);
                ((proj.1 - t).norm_squared(), *p, proj)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, p, proj)| (p, Some(proj)))
    }

    /// The pose for free parameters `p` (rotational ones first, then
    /// translational; `p.len()` must equal [`Self::dof`]). `None` outside
    /// the valid region.
    pub fn instance(&self, p: &[f64]) -> Option<Isometry3<f64>> {
        self.instance_parts(p).map(|(r, t)| pose(&r, &t))
    }

    /// [`Self::instance`] on the piece of the translational intersection
    /// nearest `near` (the one [`Self::project`] picks) rather than on the
    /// piece of this solution's index: where the rotation varies, the
    /// pieces' number and order can change along a path, and a path
    /// through the parameters must stay on the piece it is on.
    pub fn instance_near(&self, p: &[f64], near: &Vector3<f64>) -> Option<Isometry3<f64>> {
        let rd = self.rotation.dof();
        if self.manifold.is_some() || rd == 0 {
            return self.instance(p);
        }
        if p.len() != self.dof() || p.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let r = self.rotation.instance(&p[..rd])?;
        let t = self.nearest_piece_at(&r, near)?.0.at(&p[rd..]);
        t.iter().all(|x| x.is_finite()).then(|| pose(&r, &t))
    }

    /// The valid range `(i, lo, hi)` of a parameter bounded where the
    /// subspace ends (not wraps) around parameters `q`: a two-angle family
    /// that covers only part of the turn ends at its interval's ends, where
    /// it meets its other branch (another solution). `None` for the others.
    pub fn bounded_param(&self, q: &[f64]) -> Option<(usize, f64, f64)> {
        if self.manifold.is_some() || self.rotation.wraps(0) {
            return None;
        }
        let phi = *q.first()?;
        let intervals = match &self.rotation {
            RotFamily::TwoAngle(t) => &t.intervals,
            _ => return None,
        };
        intervals
            .iter()
            .find(|(lo, hi)| *lo - PARAM_SLACK <= phi && phi <= *hi + PARAM_SLACK)
            .map(|&(lo, hi)| (0, lo, hi))
    }

    /// The shortest parameter step from `from` to `to` (both parameters of
    /// this subspace, [`Self::dof`] long): a step in an angle that covers a
    /// whole turn wraps into [−π, π]; a free rotation's rotation vector
    /// `to` is taken as its equivalent (same rotation, length changed by a
    /// multiple of 2π) nearest `from`.
    pub fn param_step(&self, from: &[f64], to: &[f64]) -> Params {
        let mut d: Params = to.iter().zip(from).map(|(b, a)| b - a).collect();
        if self.manifold.is_some() || d.len() != self.dof() {
            return d;
        }
        if let RotFamily::Free = self.rotation {
            let (v, f) = (
                Vector3::new(to[0], to[1], to[2]),
                Vector3::new(from[0], from[1], from[2]),
            );
            let theta = v.norm();
            if theta > 0.0 {
                let axis = v / theta;
                let k0 = ((f.dot(&axis) - theta) / TAU).round();
                let best = [k0 - 1.0, k0, k0 + 1.0]
                    .map(|k| axis * (theta + k * TAU) - f)
                    .into_iter()
                    .min_by(|a, b| a.norm_squared().total_cmp(&b.norm_squared()));
                if let Some(step) = best {
                    d[..3].copy_from_slice(step.as_slice());
                }
            }
        }
        for (i, x) in d.iter_mut().enumerate() {
            if self.rotation.wraps(i) {
                *x -= TAU * (*x / TAU).round();
            }
        }
        d
    }

    /// [`Self::instance`] as the pair `(R, t)`.
    pub fn instance_parts(&self, p: &[f64]) -> Option<(Rotation3<f64>, Vector3<f64>)> {
        if p.len() != self.dof() || p.iter().any(|x| !x.is_finite()) {
            return None;
        }
        if let Some(m) = &self.manifold {
            let x = m.instance(p)?;
            return Some((x.rotation.to_rotation_matrix(), x.translation.vector));
        }
        let rd = self.rotation.dof();
        let r = self.rotation.instance(&p[..rd])?;
        let piece = self.piece_at(&r)?;
        let t = piece.at(&p[rd..]);
        t.iter().all(|x| x.is_finite()).then_some((r, t))
    }

    /// The nearest pose of the subspace to `target`: rotation projected
    /// first, then the translation for that rotation. `hint` (previous
    /// parameters) warm-starts numerical searches. No heap allocation.
    ///
    /// A line of the mobile object kept parallel to a fixed line at 0.1 m
    /// (a cylinder of poses), and a pose projected onto it:
    /// ```
    /// use nalgebra::{Isometry3, Point3, Vector3};
    /// use pmf::{solve, Constraint, Element, Line, Problem, Relation, Sense};
    ///
    /// let axis = Line::new(Point3::origin(), Vector3::z()).unwrap();
    /// let mut c = Constraint::new(Relation::Distance, 0, 0, 0.1);
    /// c.sense = Sense::Aligned;
    /// let problem = Problem {
    ///     mobile: vec![Element::Line(axis)],
    ///     fixed: vec![Element::Line(axis)],
    ///     constraints: vec![c],
    /// };
    /// let s = &solve(&problem).unwrap().solutions[0];
    /// let (params, pose) = s.project(&Isometry3::translation(0.5, 0.0, 0.2), None).unwrap();
    /// assert_eq!(params.len(), s.dof());
    /// // The mobile line's origin lands 0.1 m from the axis, nearest to x = 0.5.
    /// let t = pose.translation.vector;
    /// assert!((t.x - 0.1).abs() < 1e-9 && t.y.abs() < 1e-9 && (t.z - 0.2).abs() < 1e-9);
    /// // And projecting that pose again gives it back.
    /// let (_, again) = s.project(&pose, None).unwrap();
    /// assert!((again.translation.vector - t).norm() < 1e-12);
    /// ```
    pub fn project(
        &self,
        target: &Isometry3<f64>,
        hint: Option<&[f64]>,
    ) -> Option<(Params, Isometry3<f64>)> {
        if let Some(m) = &self.manifold {
            return m.project(target);
        }
        let rt = target.rotation.to_rotation_matrix();
        let tt = target.translation.vector;
        let (mut p, r, (piece, projected)) = match self.rotation.project(&rt, hint) {
            Some((p, r)) => match self.nearest_piece_at(&r, &tt) {
                Some(near) => (p, r, near),
                None => self.project_valid_rotation(&rt, &tt)?,
            },
            None => self.project_valid_rotation(&rt, &tt)?,
        };
        let (pt, t) = projected.unwrap_or_else(|| piece.project(&tt));
        p.try_extend_from_slice(&pt).ok()?;
        // Far outside the numerical range (coordinates near 1e300) the
        // arithmetic can overflow: no answer rather than a non-finite one.
        let finite = p.iter().chain(t.iter()).all(|x| x.is_finite());
        finite.then(|| (p, pose(&r, &t)))
    }

    /// For 1-DOF rotational families whose nearest rotation has no
    /// translation: the nearest rotation among those that have one. The
    /// samples' translations are sought in order of their rotations'
    /// nearness until one has one (each is an intersection of the loci);
    /// the nearest rotation about that sample is then taken where it has a
    /// translation, else the edge toward it where the translation ends.
    fn project_valid_rotation(
        &self,
        rt: &Rotation3<f64>,
        tt: &nalgebra::Vector3<f64>,
    ) -> Option<(Params, Rotation3<f64>, NearPiece)> {
        const HELD: usize = (crate::tol::ROOT_SAMPLES + 1) * crate::rotation::INTERVALS;
        let ranges = self.rotation.intervals()?;
        let trace = |phi: f64| -> f64 {
            self.rotation
                .instance(&[phi])
                .map_or(f64::NEG_INFINITY, |r| (r.inverse() * rt).matrix().trace())
        };
        let valid = |phi: f64| {
            self.rotation
                .instance(&[phi])
                .is_some_and(|r| self.has_piece_at(&r))
        };
        let best =
            best_valid_on_intervals::<HELD>(&trace, &valid, ranges, crate::tol::ROOT_SAMPLES)?;
        // Every sample nearer than the best has no translation, so the
        // nearest rotation that has one is within a step of it: the peak
        // of the trace there, else the edge of the translations on the way
        // to it (the trace rises toward it).
        let (x, h) = (best.x, best.step);
        let peak = refine_max(&trace, x, h, x - h, x + h);
        let mut candidates: ArrayVec<f64, 2> = ArrayVec::new();
        if valid(peak) {
            candidates.push(peak);
        } else {
            // The edge, and a little inside it (where the loci may cross
            // rather than touch), whichever the loci hold better.
            let e = edge(&valid, x, peak, EDGE_WIDTH);
            // (One without a translation has no nearest piece below.)
            let inside = e + (x - e).signum() * EDGE_INSET.min((x - e).abs());
            if inside != e {
                candidates.push(inside);
            }
            candidates.push(e);
        }
        let (_, phi, r, piece) = candidates
            .into_iter()
            .filter_map(|phi| {
                let r = self.rotation.instance(&[phi])?;
                let (piece, projected) = self.nearest_piece_at(&r, tt)?;
                let projected = projected.unwrap_or_else(|| piece.project(tt));
                let miss = self
                    .trans
                    .iter()
                    .map(|c| distance_to(&c.locus(&r), &projected.1))
                    .fold(0.0, f64::max);
                Some((miss, phi, r, (piece, Some(projected))))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))?;
        let mut p = Params::new();
        p.push(phi);
        Some((p, r, piece))
    }

    /// This solution's piece of the translational intersection at the
    /// representative's rotation.
    pub fn piece_at_representative(&self) -> Option<Piece> {
        self.piece_at(&self.representative.rotation.to_rotation_matrix())
    }

    /// How far parameter `i` can move from `at` with the others held and
    /// the subspace defined all along (a knob's travel): the interval
    /// around `at[i]` inside its valid range where [`Self::instance`]
    /// answers, its ends bisected to [`KNOB_WIDTH`]. Where the translation
    /// exists for some rotations only (the translational locus depends on
    /// the rotation), or a numeric chart ends, this is narrower than
    /// [`Self::params`]' ranges. Scanned in 1/[`KNOB_SCAN`] of a finite
    /// range (a gap narrower than that is not seen); an unbounded end is
    /// probed out to [`KNOB_REACH`]. `None` when `at` itself has no pose.
    pub fn knob_range(&self, i: usize, at: &[f64]) -> Option<(f64, f64)> {
        let info = self.params();
        let x0 = *at.get(i)?;
        self.instance(at)?;
        let (lo, hi) = info[i]
            .ranges
            .iter()
            .copied()
            .find(|&(lo, hi)| x0 >= lo - PARAM_SLACK && x0 <= hi + PARAM_SLACK)?;
        let mut p = at.to_vec();
        let mut valid = |x: f64| {
            p[i] = x;
            self.instance(&p).is_some()
        };
        let mut end = |limit: f64| -> f64 {
            let dir = if limit > x0 { 1.0 } else { -1.0 };
            let (mut good, mut bad) = (x0, None);
            if limit.is_finite() {
                let step = (hi - lo).max(PARAM_SLACK) / KNOB_SCAN;
                let mut x = x0;
                while (limit - x) * dir > 0.0 {
                    x = if (limit - x) * dir > step {
                        x + dir * step
                    } else {
                        limit
                    };
                    if valid(x) {
                        good = x;
                    } else {
                        bad = Some(x);
                        break;
                    }
                }
            } else {
                let mut d = KNOB_FIRST_STEP;
                while d <= KNOB_REACH {
                    let x = x0 + dir * d;
                    if valid(x) {
                        good = x;
                        d *= 2.0;
                    } else {
                        bad = Some(x);
                        break;
                    }
                }
                if bad.is_none() {
                    return limit;
                }
            }
            let Some(b) = bad else {
                return good;
            };
            edge(&mut valid, good, b, KNOB_WIDTH)
        };
        Some((end(lo), end(hi)))
    }

    /// The free parameters with units and valid ranges.
    pub fn params(&self) -> Vec<ParamInfo> {
        use std::f64::consts::PI;
        let inf = f64::INFINITY;
        let ang = |name| ParamInfo {
            name,
            unit: "rad",
            ranges: vec![(-PI, PI)],
        };
        let len = |name| ParamInfo {
            name,
            unit: "m",
            ranges: vec![(-inf, inf)],
        };
        if let Some(m) = &self.manifold {
            const NAMES: [&str; 6] = ["n1", "n2", "n3", "n4", "n5", "n6"];
            return NAMES[..m.dof()]
                .iter()
                .map(|&name| ParamInfo {
                    name,
                    unit: "chart",
                    ranges: vec![(-CHART_RADIUS, CHART_RADIUS)],
                })
                .collect();
        }
        let mut v = match &self.rotation {
            RotFamily::Free => vec![ang("rx"), ang("ry"), ang("rz")],
            RotFamily::Fixed(_) => vec![],
            RotFamily::Axis { .. } => vec![ang("theta")],
            RotFamily::Cone { .. } => vec![ang("phi"), ang("psi")],
            RotFamily::TwoAngle(two) => vec![ParamInfo {
                name: "phi",
                unit: "rad",
                ranges: two.intervals.to_vec(),
            }],
        };
        v.extend(match self.locus_kind {
            LocusKind::Free => vec![len("x"), len("y"), len("z")],
            LocusKind::Plane => vec![len("u"), len("v")],
            LocusKind::Line => vec![len("s")],
            LocusKind::Point => vec![],
            LocusKind::Sphere => vec![
                ParamInfo {
                    name: "polar",
                    unit: "rad",
                    ranges: vec![(0.0, PI)],
                },
                ang("azimuth"),
            ],
            LocusKind::Cylinder => vec![len("s"), ang("phi_t")],
            LocusKind::Circle | LocusKind::Ellipse => vec![ang("phi_t")],
            LocusKind::Curve => vec![ang("psi_t")],
            LocusKind::Numeric => vec![],
        });
        v
    }

    /// A readable description of the rotational and translational parts.
    pub fn describe(&self) -> (String, String) {
        if let Some(m) = &self.manifold {
            let b = m.base();
            let q = b.rotation.coords;
            return (
                format!(
                    "numeric subspace ({} DOF): a local chart at q = [x {:.6}, y {:.6}, z {:.6}, w {:.6}]",
                    m.dof(),
                    q.x,
                    q.y,
                    q.z,
                    q.w
                ),
                format!(
                    "chart origin t = [{:.6}, {:.6}, {:.6}]; parameters along its tangent directions (translations in units of {:.6} m), valid within ±{CHART_RADIUS}",
                    b.translation.vector.x,
                    b.translation.vector.y,
                    b.translation.vector.z,
                    m.length()
                ),
            );
        }
        let t = match self.piece_at_representative() {
            Some(l) if self.rotation.dof() == 0 => l.describe(),
            Some(l) => format!(
                "{} (at the representative rotation: {})",
                self.locus_kind,
                l.describe()
            ),
            None => format!("{}", self.locus_kind),
        };
        (self.rotation.describe(), t)
    }
}

/// The pose `(R, t)` as an isometry.
pub fn pose(r: &Rotation3<f64>, t: &nalgebra::Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(*t),
        UnitQuaternion::from_rotation_matrix(r),
    )
}

#[cfg(test)]
mod tests {
    use crate::geometry::{Line, Plane};
    use crate::solver::{max_residual, solve};
    use crate::{Constraint, Element, Problem, Relation};
    use nalgebra::{Isometry3, Point3, Vector3};
    use std::f64::consts::{FRAC_PI_3, PI};

    /// Turning about z with a point `A` at the origin on the plane z = 0
    /// and 0.5 from the origin, and `B` = (1, 0, 0) on the plane x = 0:
    /// the translation is `(−cos θ, ±√(¼ − cos² θ), 0)`, which exists only
    /// where |cos θ| ≤ ½. The identity's nearest rotation of that family,
    /// θ = 0, has none; the nearest that has one is θ = ±π/3. Upside down
    /// (the line opposed) every rotation is π from the identity.
    #[test]
    fn the_nearest_rotation_with_a_translation_is_within_its_edge() {
        let (o, x, z) = (Point3::origin(), Vector3::x(), Vector3::z());
        let axis = Line::new(o, z).unwrap();
        let problem = Problem {
            mobile: vec![
                Element::Line(axis),
                Element::Point(o),
                Element::Point(Point3::new(1.0, 0.0, 0.0)),
            ],
            fixed: vec![
                Element::Line(axis),
                Element::Plane(Plane::new(o, z).unwrap()),
                Element::Point(o),
                Element::Plane(Plane::new(o, x).unwrap()),
            ],
            constraints: vec![
                Constraint::new(Relation::Parallel, 0, 0, 0.0),
                Constraint::new(Relation::Coincident, 1, 1, 0.0),
                Constraint::new(Relation::Distance, 1, 2, 0.5),
                Constraint::new(Relation::Coincident, 2, 3, 0.0),
            ],
        };
        let report = solve(&problem).unwrap();
        let mut upright = 0;
        for s in &report.solutions {
            assert_eq!(s.dof(), 1, "{:?}", s.describe());
            let (_, pose) = s.project(&Isometry3::identity(), None).unwrap();
            assert!(max_residual(&problem, &pose) < 1e-12, "{pose}");
            let angle = pose.rotation.angle();
            if (pose.rotation * z - z).norm() < 1e-12 {
                upright += 1;
                // At the edge, or at most 2e-7 rad inside it.
                let within = FRAC_PI_3 - 1e-12..=FRAC_PI_3 + 2e-7;
                assert!(within.contains(&angle), "angle {angle}");
            } else {
                assert!((angle - PI).abs() < 1e-9, "angle {angle}");
            }
        }
        assert_eq!(upright, 1, "{:?}", report.solutions.len());
    }
}

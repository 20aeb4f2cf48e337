//! The certified search along a family of rotations of one or two
//! parameters (DESIGN.md 3.10): which rotations of the family admit a
//! translation satisfying every translational constraint of a branch.
//! Branch and prune over the parameters: a cell is excluded when the
//! translational loci, each widened by how far it can move while the
//! rotation stays within the cell, cannot meet (the zero-order test,
//! [`Conditions`]). A cell they leave within a ball of translations goes
//! to the first-order test ([`super::unique`]): the Krawczyk operator
//! excludes it, or proves it holds at most one root (found from its
//! centre or already known), and each root found is proven alone in a
//! region about it, whose cells go at once. Small cells far from every
//! root found are polished from their centre (by the caller), every root
//! found lets the cells within [`NEIGHBOURHOOD`] of it go, and the rest
//! is halved down to [`RESOLUTION`]; a cell there with no root near
//! proves nothing. Over a two-angle family (a cone whose rotations also
//! meet a second angle) a cell is first narrowed to the band about the
//! second angle's curve that holds its rotations of the family
//! ([`Band`]), and its loci are widened by how far that band turns them.
//!
//! The guarantee, when the search finishes: every rotation of the family
//! where the loci meet is within [`NEIGHBOURHOOD`] of a returned root. The
//! widening is exact geometry (a rotation by at most `w` moves a vector `v`
//! by at most `w·|v|`), evaluated in floating point with a margin of
//! [`SLACK`] of the problem's scale (not with outward rounding). Every
//! condition dropped (a full buffer) only weakens a test.

use arrayvec::ArrayVec;
use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};

use super::least_squares::{
    eigen_middle, eigen_range, four_rows_miss, least_squares, within_on_line, Fit, Row,
    EIGEN_ROUNDING,
};
use super::unique::{keep, newton_root, settled_all, Unique};
use crate::fundamental::Translational;
use crate::geometry::{plane_basis, Line};

/// Cells are halved down to this width (radians) over one parameter, and
/// over two.
const RESOLUTION: [f64; 2] = [1e-8, 1e-7];

/// Most cell tests a search makes before it gives up (its budget), over
/// one parameter and over two. Over the random sets of 2–6, of 7–12, the
/// near-degenerate ones and the practical twins, no one-parameter search
/// that finished took more than 4 864 (one over 3 000). Over two, 12 000
/// left 8 of the 20 000 random sets of 2–6 incomplete with every root
/// found proven alone; given 30 000, those finished in 12 504–23 082
/// tests (about 60 ms at most) and one more ran out.
const BUDGET: [usize; 2] = [8_000, 24_000];

/// A search that has found this many roots and proven none alone gives
/// up: they lie on a curve, or where the first-order test cannot separate
/// them, and each would be cut out at [`NEIGHBOURHOOD`] (over the random
/// sets of 2–6 no search finished with more than 7 unproven roots; 7
/// ran out of budget with over 32, one of them 200, at 40 ms).
const UNPROVEN_ROOTS: usize = 16;

/// The first split of the whole turn.
const FIRST_SPLIT: usize = 64;

/// The first split of each side of a two-parameter box. Timing-suite
/// instructions by split (with [`FIRST_ORDER_RADIUS`] 0.06): 12 3.286e9,
/// 16 3.251e9, 20 3.198e9, 24 3.187e9 (one twin fewer complete), 32
/// 3.241e9; every other tally the same.
const FIRST_SPLIT_2D: usize = 20;

/// Relative margin added to every widening: rounding of the evaluation.
const SLACK: f64 = 1e-12;

/// Loci that miss by less than this (relative to the task's extent) meet
/// for the search: far inside the 1e-9 promise, far above the rounding
/// CAD data carries (a redundant constraint off by 1e-11 m is consistent,
/// and the branch holding it is not proven incompatible).
const MISS_ALLOWED: f64 = 1e-10;

/// The tightest row's widening is at least this fraction of the loosest's.
const WEIGHT_SPREAD: f64 = 1e-4;

/// Relative margin on the sum the widened rows allow (its rounding).
const ALLOWED_MARGIN: f64 = 1e-9;

/// Linear rows one test holds (every constraint gives at most three, each
/// pair of spheres one more).
const MAX_ROWS: usize = 40;

/// A long ball is tested as a tube only when the tube's radius is at most
/// its radius over √ of this (the middle eigenvalue this many times the
/// smallest).
const TUBE_GAIN: f64 = 4.0;

/// How far (radians, relative to the largest eigenvalue over the gap)
/// rounding can turn the weakest eigenvector found from cross products.
const EIGENVECTOR_ROUNDING: f64 = 1e-10;

/// Boxes of translations the subdivided test ([`Conditions::boxes_excluded`])
/// tests at most on one cell before it gives up, and over one search (about
/// a millisecond: past it, the cells are only halved).
const BOX_BUDGET: usize = 256;
const SEARCH_BOXES: usize = 16_384;

/// Cells wider than this (radians) are halved before the boxes are tried:
/// their loci are widened too far for boxes to part what the other tests
/// cannot (over the random sets the same answers, the slowest solve 20 %
/// faster).
const BOX_RADIUS: f64 = 1e-2;

/// Cells wider than this (radians) skip the first-order test. At 0.3,
/// over the random sets of 2–6, it excluded 53 of 9 498 two-parameter
/// cells of a 16 × 16 first split (radius 0.39) and proved none to hold
/// one root alone. At 0.06 the cells of the second and third splits
/// (radius 0.29 and 0.2) are halved instead: every oracle tally the same,
/// 4 % fewer instructions (at 0.03 one near-degenerate set was left
/// incomplete).
const FIRST_ORDER_RADIUS: f64 = 0.06;

/// Arcs a circle of translations starts as ([`Conditions::circle_region`]),
/// arcs it tests at most, and how close to the circle's own width ε the
/// arcs' balls are halved (radius `R h ≤ ARC_FINEST·ε`).
const FIRST_ARCS: usize = 16;
const ARC_BUDGET: usize = 1024;
const ARC_FINEST: f64 = 0.25;

/// Balls of translations a cell's region is described by at most.
pub(super) const MAX_BALLS: usize = 4;

/// A box of rotation parameters: its centre and half-widths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// The parameters at its centre (the second unused over one).
    pub centre: [f64; 2],
    /// Its half-widths.
    pub half: [f64; 2],
}

/// A family of rotations over a box of 1 or 2 parameters, and how far a
/// cell's rotations can be from its centre's.
pub struct Family<'a> {
    /// Number of parameters (1 or 2).
    pub dims: usize,
    /// The rotation at parameters `p`.
    pub rot: &'a dyn Fn(&[f64; 2]) -> Rotation3<f64>,
    /// A bound on the angle between the rotations of a cell and its
    /// centre's, from its half-widths.
    pub radius: &'a dyn Fn(&[f64; 2]) -> f64,
    /// Rotational conditions `angle(R u, v) = α` that also hold (a cell
    /// where one fails by more than its radius is excluded).
    pub also: &'a [crate::fundamental::Rotational],
    /// Whether every rotation within an angle `w` of `R` is off the
    /// family though it may meet `also` (on a two-angle family's sibling:
    /// the cone searched holds both).
    pub off: &'a dyn Fn(&Rotation3<f64>, f64) -> bool,
    /// The unit angular velocity of each parameter at a rotation `R` of
    /// the family (`∂R/∂pᵢ = [ωᵢ]×·R`); each turns by at most the radius
    /// over a cell, and the cell's rotations about its centre's `R` are
    /// `Rot(ω₀, δ₀)·Rot(ω₁, δ₁)·R` (an axis: `Rot(a, δ)·R`; a cone
    /// `Rot(v, φ)·A·Rot(u, ψ)`: `Rot(v, δφ)·Rot(R u, δψ)·R`).
    pub omega: &'a dyn Fn(&Rotation3<f64>) -> [Vector3<f64>; 2],
    /// The parameters of a rotation of the family.
    pub params: &'a dyn Fn(&Rotation3<f64>) -> Option<[f64; 2]>,
    /// The task's extent (metres): the unit of translations.
    pub length: f64,
}

/// Takes a rotation to a root near it (thoroughly when asked), or `None`.
pub type Polish<'a> = dyn FnMut(&Rotation3<f64>, bool) -> Option<Rotation3<f64>> + 'a;

/// What the search found.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// Polished roots: every rotation of the family where the loci meet is
    /// within [`NEIGHBOURHOOD`] of one.
    pub roots: Vec<Rotation3<f64>>,
    /// Cells tested.
    pub tests: usize,
}

/// Every rotation where the loci meet is within this angle (radians) of a
/// returned root: roots closer together than this are one to the search.
pub const NEIGHBOURHOOD: f64 = 1e-5;

/// Two polished roots this near (radians) are one.
pub(super) const SAME_ROOT: f64 = 1e-9;

/// A cell not excluded at this radius (radians) or less, and far from
/// every root known, is polished from its centre.
const POLISH_RADIUS: f64 = 1e-3;

/// A cell within this angle (radians) of a known root is polished only
/// at the resolution (the polish would find that root again).
const POLISH_AWAY: f64 = 1e-2;

/// The branch-and-prune search over the parameters `[−π, π)ᵈ` of `fam`
/// for translational constraints `trans`, with `polish` taking a rotation
/// to a root near it (thoroughly when asked: at the resolution): `None`
/// when the budget ran out or a cell at the resolution has no root within
/// [`NEIGHBOURHOOD`].
///
/// A cell is dropped when it is excluded or lies within the neighbourhood
/// of a root found; a small cell far from every root found is polished
/// from its centre, and a root within reach is kept.
pub fn search(fam: &Family, trans: &[Translational], polish: &mut Polish) -> Option<Found> {
    let d = fam.dims - 1;
    let f = pivot(trans);
    let centred: Vec<Translational> = trans
        .iter()
        .map(|c| c.shifted(&Vector3::zeros(), &f))
        .collect();
    let trans = &centred[..];
    // Each cell with whether a polish from it or from a cell holding it
    // came to nothing new (a root known already, or none): its parts are
    // not polished again before the resolution, where it is thorough.
    let mut stack: Vec<(Cell, bool)> = first_cells(fam.dims)
        .into_iter()
        .map(|c| (c, false))
        .collect();
    let mut found = Found {
        roots: Vec::new(),
        tests: 0,
    };
    let mut proven: Vec<Unique> = Vec::new();
    // One buffer for every cell's conditions (filled in place: a returned
    // one would be copied each time).
    let mut k = Conditions::default();
    // The constraints seen from the mobile object, for cells whose loci
    // turn ([`excluded_exchanged`]).
    let mut exchanged: Vec<Translational> = Vec::new();
    let mut kx = Conditions::default();
    let mut boxes = Boxes::new(SEARCH_BOXES);
    let mut near = Near::default();
    'cells: while let Some((c, mut tried)) = stack.pop() {
        found.tests += 1;
        if found.tests > BUDGET[d] || (found.roots.len() >= UNPROVEN_ROOTS && proven.is_empty()) {
            return None;
        }
        let r = (fam.rot)(&c.centre);
        let w = (fam.radius)(&c.half);
        let sweep = Sweep::of(fam, &c, r, w);
        let off = |a: &crate::fundamental::Rotational| {
            let rum = r * a.um.into_inner();
            (crate::geometry::angle_between(&rum, &a.uf) - a.alpha).abs()
                > sweep.moved(&rum) + SLACK
        };
        if fam.also.iter().any(off) || (fam.off)(&r, w) {
            continue;
        }
        // The cell narrowed to where its rotations meet the family's
        // rotational condition, again while that narrows it.
        let (mut c, mut r, mut w, mut cell) = (c, r, w, sweep);
        let mut band = None;
        for pass in 0..NARROWING_PASSES {
            let Band::On { sweep, within } = Band::of(fam, &c, &r, w) else {
                continue 'cells;
            };
            band = sweep;
            if pass + 1 == NARROWING_PASSES
                || (0..fam.dims).all(|i| within.half[i] > NARROWED * c.half[i])
            {
                break;
            }
            c = within;
            r = (fam.rot)(&c.centre);
            w = (fam.radius)(&c.half);
            cell = Sweep::of(fam, &c, r, w);
        }
        let sweep = band.unwrap_or(cell);
        conditions_into(&sweep, trans, fam.length * MISS_ALLOWED, &mut k);
        let region = k.region();
        if k.excluded(&region, w, &mut boxes) {
            continue;
        }
        if k.turning() {
            if exchanged.is_empty() {
                exchanged.extend(trans.iter().map(Translational::exchanged));
            }
            if excluded_exchanged(
                &sweep,
                (&exchanged, fam.length * MISS_ALLOWED),
                &mut kx,
                &mut boxes,
            ) {
                continue;
            }
        }
        if let (Region::Balls(balls), true) = (&region, w <= FIRST_ORDER_RADIUS) {
            let cell = (&c, &r, &balls[..]);
            // Polished (counted), unless this cell's polishes came to
            // nothing new before.
            let mut polished = false;
            let mut counted = |x: &Rotation3<f64>, thorough| {
                polished = true;
                polish(x, thorough)
            };
            let mut skip = |_: &Rotation3<f64>, _| None;
            let p: &mut Polish = if tried { &mut skip } else { &mut counted };
            let (all, new) = settled_all(fam, trans, cell, &found.roots, &proven, p);
            let known = found.roots.len();
            for x in new {
                keep(fam, trans, x, &mut found.roots, &mut proven);
            }
            tried |= polished && found.roots.len() == known;
            if all {
                continue;
            }
        }
        // The angle to the nearest root, taken again only once one is added.
        let mut memo = (0, f64::INFINITY);
        let mut nearest = |roots: &[Rotation3<f64>]| {
            if memo.0 != roots.len() {
                memo = (roots.len(), near.nearest(roots, &r));
            }
            memo.1
        };
        if nearest(&found.roots) + w <= NEIGHBOURHOOD {
            continue;
        }
        let last = 2.0 * c.half.iter().fold(0.0f64, |a, &b| a.max(b)) <= RESOLUTION[d];
        if (!tried && w <= POLISH_RADIUS && nearest(&found.roots) > POLISH_AWAY) || last {
            // Any root polished is kept: it lets the cells around it go.
            let known = found.roots.len();
            if let Some(x) = polish(&r, last) {
                keep(fam, trans, x, &mut found.roots, &mut proven);
                if nearest(&found.roots) + w <= NEIGHBOURHOOD {
                    continue;
                }
            }
            // The polish went elsewhere: Newton's method on the family
            // from the translations the cell admits.
            let balls = match &region {
                Region::Balls(balls) => &balls[..],
                _ => &[],
            };
            for (t, _) in balls {
                if let Some(x) = newton_root(fam, trans, c.centre, *t) {
                    keep(fam, trans, x, &mut found.roots, &mut proven);
                    if nearest(&found.roots) + w <= NEIGHBOURHOOD {
                        continue 'cells;
                    }
                }
            }
            tried = found.roots.len() == known;
        }
        if last {
            // Not excluded, and no root near: nothing is proven.
            if nearest(&found.roots) <= w + NEIGHBOURHOOD {
                continue;
            }
            return None;
        }
        // Halve the side that moves the loci most, but never a side at the
        // resolution already (a band can leave one far narrower).
        let done = |h: f64| 2.0 * h <= RESOLUTION[d];
        let k = match c.half {
            _ if fam.dims == 1 => 0,
            [h, _] if done(h) => 1,
            [_, h] if done(h) => 0,
            _ => usize::from(split_second(&cell, trans)),
        };
        for sign in [1.0, -1.0] {
            let mut half = c;
            half.half[k] *= 0.5;
            half.centre[k] += sign * half.half[k];
            stack.push((half, tried));
        }
    }
    Some(found)
}

/// Where the fixed frame is best moved for the search (the rotations
/// where the loci meet are the same wherever it is,
/// [`Translational::shifted`]): a mobile plane or line through a fixed
/// point turns about the fixed origin, so its rows are widened by the
/// point's distance from it. The fixed point a mobile point is pinned to
/// (a pinned translation is then the same at every rotation of a cell),
/// else the centre of the fixed points, else of the fixed lines' and
/// planes' points nearest the origin.
fn pivot(trans: &[Translational]) -> Vector3<f64> {
    let pin = trans.iter().find_map(|c| match c {
        Translational::PointPoint { pf, r, .. } if *r < crate::tol::LINEAR_EPS => Some(pf.coords),
        _ => None,
    });
    if let Some(pin) = pin {
        return pin;
    }
    let origin = Vector3::zeros();
    // Sums and counts of the points, and of the lines' and planes' feet.
    let (mut sum, mut n) = ([Vector3::zeros(); 2], [0.0f64; 2]);
    for c in trans {
        let (v, i) = match c {
            Translational::PointPoint { pf, .. }
            | Translational::LinePoint { pf, .. }
            | Translational::PlanePoint { pf, .. } => (pf.coords, 0),
            Translational::PointLine { lf, .. } => (lf.foot_from(&origin), 1),
            Translational::PointPlane { pf, .. } => (pf.foot_from(&origin), 1),
        };
        sum[i] += v;
        n[i] += 1.0;
    }
    match n {
        [k, _] if k > 0.0 => sum[0] / k,
        [_, k] if k > 0.0 => sum[1] / k,
        _ => Vector3::zeros(),
    }
}

/// Whether a two-parameter cell is better halved across its second
/// parameter: its turn moves the mobile elements of `trans` further over
/// the cell than the first's does (each `hᵢ|ωᵢ × Rv|`, summed).
fn split_second(sweep: &Sweep, trans: &[Translational]) -> bool {
    let Some([a0, a1]) = sweep.axes else {
        return false;
    };
    let (mut m0, mut m1) = (0.0, 0.0);
    let mut add = |v: &Vector3<f64>| {
        let rv = sweep.r * v;
        m0 += a0.cross(&rv).norm();
        m1 += a1.cross(&rv).norm();
    };
    for c in trans {
        match c {
            Translational::PointPlane { pm, .. }
            | Translational::PointPoint { pm, .. }
            | Translational::PointLine { pm, .. } => add(&pm.coords),
            Translational::PlanePoint { pm, pf } => {
                add(&(pm.normal.into_inner() * pf.coords.norm()))
            }
            Translational::LinePoint { lm, pf, .. } => {
                add(&lm.point.coords);
                add(&(lm.dir.into_inner() * pf.coords.norm()));
            }
        }
    }
    m1 > m0
}

/// Whether the cell of rotations `sweep` is excluded by
/// the constraints `exchanged` ([`Translational::exchanged`]) at the
/// inverse rotations: the same test in the mobile object's frame, where
/// the loci that turn in the fixed frame stand still. A locus that turns
/// is widened by how far it sweeps over every translation the others
/// allow, which is unbounded where they leave a direction free; in the
/// other frame it is widened by its own extent only.
fn excluded_exchanged(
    sweep: &Sweep,
    (exchanged, allowed): (&[Translational], f64),
    k: &mut Conditions,
    boxes: &mut Boxes,
) -> bool {
    conditions_into(&sweep.inverse(), exchanged, allowed, k);
    k.excluded(&k.region(), sweep.w, boxes)
}

/// The roots a search found, as quaternions (filled as they come): the
/// one nearest a rotation is the one whose quaternion is most nearly
/// parallel to its, one dot product each, and only its angle is taken.
#[derive(Default)]
struct Near {
    quats: Vec<UnitQuaternion<f64>>,
}

impl Near {
    /// The angle from `r` to the nearest of `roots` (infinite: none), the
    /// roots found since the last call taken in first.
    fn nearest(&mut self, roots: &[Rotation3<f64>], r: &Rotation3<f64>) -> f64 {
        let known = self.quats.len();
        self.quats.extend(
            roots[known..]
                .iter()
                .map(UnitQuaternion::from_rotation_matrix),
        );
        if self.quats.is_empty() {
            return f64::INFINITY;
        }
        let q = UnitQuaternion::from_rotation_matrix(r);
        let parallel = |a: &UnitQuaternion<f64>| a.coords.dot(&q.coords).abs();
        self.quats
            .iter()
            .max_by(|a, b| parallel(a).total_cmp(&parallel(b)))
            .map_or(f64::INFINITY, |b| crate::geometry::rotation_distance(b, &q))
    }
}

/// The boxes of translations the subdivided test has still to test, in
/// the order it splits them (each a centre and half-widths in the test's
/// frame), and how many it may still test in this search.
struct Boxes {
    queue: std::collections::VecDeque<(Vector3<f64>, Vector3<f64>)>,
    left: usize,
}

impl Boxes {
    fn new(left: usize) -> Self {
        Boxes {
            queue: std::collections::VecDeque::new(),
            left,
        }
    }
}

/// The first split of the parameters' box `[−π, π)ᵈ`.
fn first_cells(dims: usize) -> Vec<Cell> {
    use std::f64::consts::PI;
    let split = [FIRST_SPLIT, FIRST_SPLIT_2D][dims - 1];
    let h = PI / split as f64;
    let at = |i: usize| -PI + h * (2 * i + 1) as f64;
    let mut cells = Vec::with_capacity(split.pow(dims as u32));
    for i in 0..split {
        if dims == 1 {
            cells.push(Cell {
                centre: [at(i), 0.0],
                half: [h, 0.0],
            });
        } else {
            for j in 0..split {
                cells.push(Cell {
                    centre: [at(i), at(j)],
                    half: [h, h],
                });
            }
        }
    }
    cells
}

/// The angle (radians) between two rotations, accurate near zero.
pub fn angle(a: &Rotation3<f64>, b: &Rotation3<f64>) -> f64 {
    let q = |r: &Rotation3<f64>| nalgebra::UnitQuaternion::from_rotation_matrix(r);
    crate::geometry::rotation_distance(&q(a), &q(b))
}

/// A quadric condition `dist(t, centre or axis) = r` at the box's centre,
/// and how far the distance can move over the box.
#[derive(Debug, Clone, Copy)]
struct Shell {
    c: Vector3<f64>,
    /// The axis direction (`None`: a sphere about `c`).
    axis: Option<Vector3<f64>>,
    r: f64,
    delta: f64,
}

/// Rows and shells of one test, before the translation bound is known:
/// each row's widening is `delta + turn·T` for translations `|t| ≤ T`.
#[derive(Default)]
struct Conditions {
    rows: ArrayVec<Row, MAX_ROWS>,
    /// How far each row's `a` turns over the box.
    turns: ArrayVec<f64, MAX_ROWS>,
    shells: ArrayVec<(Shell, f64), 16>,
    /// `|a(R)·t| ≤ B` (a, B, how far a turns) from the shells, for the
    /// bound on `|t|` only.
    limits: ArrayVec<(Vector3<f64>, f64, f64), 32>,
    /// Bounds `|t| ≤ T` that hold whatever the other conditions.
    bound: f64,
}

impl Conditions {
    fn limit(&mut self, a: Vector3<f64>, b: f64, turn: f64) {
        if !self.limits.is_full() {
            self.limits.push((a, b, turn));
        }
    }

    /// Whether the cell (radius `w`) whose conditions leave `region` is
    /// excluded: nothing left, or an open region that the boxes part
    /// ([`Self::boxes_excluded`], on cells no wider than [`BOX_RADIUS`]).
    fn excluded(&self, region: &Region, w: f64, boxes: &mut Boxes) -> bool {
        match region {
            Region::Empty => true,
            Region::Open => w <= BOX_RADIUS && self.boxes_excluded(boxes),
            Region::Balls(_) => false,
        }
    }

    /// Whether a row or a shell turns over the cell.
    fn turning(&self) -> bool {
        self.turns
            .iter()
            .chain(self.shells.iter().map(|(_, t)| t))
            .any(|&t| t > 0.0)
    }

    fn row(&mut self, a: Vector3<f64>, b: f64, delta: f64, turn: f64) {
        if !self.rows.is_full() {
            self.rows.push(Row { a, b, delta });
            self.turns.push(turn);
        }
    }
}

/// What the widened conditions of a cell leave of the translations.
#[derive(Debug, Clone, PartialEq)]
enum Region {
    /// None: no rotation of the cell admits a translation (proven).
    Empty,
    /// Every translation admitted is within one of these balls (centre,
    /// radius).
    Balls(ArrayVec<(Vector3<f64>, f64), MAX_BALLS>),
    /// Not bounded by the test.
    Open,
}

/// The translation that best satisfies the linear conditions of `trans`
/// at rotation `r0` (a start for a polish; zero when they fix nothing).
pub fn translation_guess(r0: &Rotation3<f64>, trans: &[Translational]) -> Vector3<f64> {
    let mut k = Conditions::default();
    conditions_into(&Sweep::within(*r0, RESOLUTION[0]), trans, 0.0, &mut k);
    least_squares(&k.rows, &Matrix3::identity(), 0.0).map_or(Vector3::zeros(), |f| f.t)
}

/// The rotations of a cell, as its loci are widened over them: the
/// centre's rotation `r`, a bound `w` on the angle of the others from it,
/// and each parameter's angular velocity at the centre times the
/// parameter's half-width (`None`: only `w` is known).
#[derive(Debug, Clone, Copy)]
struct Sweep {
    r: Rotation3<f64>,
    w: f64,
    axes: Option<[Vector3<f64>; 2]>,
}

/// Where a two-parameter cell's rotations of the family lie when they
/// also meet a rotational condition `F(R) = uf·(R um) − cos α = 0`
/// ([`Family::also`]: a two-angle family searched over the cone of its
/// first constraint).
enum Band {
    /// No rotation of the cell meets it.
    Missed,
    /// Those that do lie in the cell `within` (a part of it), and turn
    /// within `sweep` when that is tighter than the cell's.
    On { sweep: Option<Sweep>, within: Cell },
}

/// A cell whose band leaves a side at most this share of it is searched
/// as the band's part of it, narrowed again up to [`NARROWING_PASSES`]
/// times in all (over the random sets of 2–6, 0.75 and two passes: p99
/// 3.3 ms; 0.9 and four: 2.9 ms).
const NARROWED: f64 = 0.9;
const NARROWING_PASSES: usize = 4;

impl Band {
    /// Over a cone cell (centre `c`, parameters `δ` from it, `|δ₀| + |δ₁|
    /// ≤ w`), `F` is its value `f₀` and gradient `g` at the centre plus at
    /// most `w²/2`: each of its second derivatives is a triple product of
    /// unit vectors (`∂R/∂φ = [v]×R`, `∂R/∂ψ = [Ru]×R`, and `∂(Ru)/∂φ = v ×
    /// Ru`), at most 1. So where `F = 0` the parameters are `δ* + a n + s τ`
    /// (`n = g/|g|`, `τ` across it, `δ* = −f₀ n/|g|`) with `|a| ≤ w²/(2|g|)`
    /// and `|s| ≤ h₀|τ₀| + h₁|τ₁|`: a band along the curve `F = 0`, whose
    /// rotations are swept from the one at `c + δ*` by turns about `n₀ω₀ +
    /// n₁ω₁` and `τ₀ω₀ + τ₁ω₁` (the first order of the cone's two turns).
    fn of(fam: &Family, c: &Cell, r: &Rotation3<f64>, w: f64) -> Band {
        let all = Band::On {
            sweep: None,
            within: *c,
        };
        let Some(a) = fam.also.first().filter(|_| fam.dims == 2) else {
            return all;
        };
        let [o0, o1] = (fam.omega)(r);
        let (um, uf) = (r * a.um.into_inner(), a.uf.into_inner());
        let f0 = uf.dot(&um) - a.alpha.cos();
        let g = [uf.dot(&o0.cross(&um)), uf.dot(&o1.cross(&um))];
        let norm = g[0].hypot(g[1]);
        let e = 0.5 * w * w + SLACK;
        if norm <= 0.0 || !norm.is_finite() {
            return all;
        }
        let (n, tau) = ([g[0] / norm, g[1] / norm], [-g[1] / norm, g[0] / norm]);
        // The band's distance from the centre against the cell's reach
        // across it.
        let across = c.half[0] * n[0].abs() + c.half[1] * n[1].abs();
        let (depth, half) = (e / norm, f0.abs() / norm);
        if half > across + depth {
            return Band::Missed;
        }
        let along = c.half[0] * tau[0].abs() + c.half[1] * tau[1].abs();
        let centre = [
            c.centre[0] - f0 / norm * n[0],
            c.centre[1] - f0 / norm * n[1],
        ];
        // The band's bounding box, within the cell.
        let mut within = *c;
        for i in 0..2 {
            let reach = depth * n[i].abs() + along * tau[i].abs();
            let lo = (centre[i] - reach).max(c.centre[i] - c.half[i]);
            let hi = (centre[i] + reach).min(c.centre[i] + c.half[i]);
            within.centre[i] = 0.5 * (lo + hi);
            within.half[i] = (0.5 * (hi - lo)).max(0.0);
        }
        let wb = depth * (n[0].abs() + n[1].abs()) + along * (tau[0].abs() + tau[1].abs());
        if wb >= w {
            return Band::On {
                sweep: None,
                within,
            };
        }
        let rb = (fam.rot)(&centre);
        let [p0, p1] = (fam.omega)(&rb);
        let sweep = Sweep {
            r: rb,
            w: wb,
            axes: Some([
                (p0 * n[0] + p1 * n[1]) * depth,
                (p0 * tau[0] + p1 * tau[1]) * along,
            ]),
        };
        Band::On {
            sweep: Some(sweep),
            within,
        }
    }
}

/// What a cell's rotations leave beyond the first order, per `w²|v|`: a
/// rotation of the cell is `Rot(ω₀, δ₀)·Rot(ω₁, δ₁)·R` with `|δ₀| + |δ₁| ≤
/// w` (the axes at the centre's rotation `R`: [`Family::omega`]), so
/// `R' v − R v` is `sin δ₀ ω₀ × Rv + sin δ₁ ω₁ × Rv` and terms of at most
/// `(δ₀²/2 + δ₁²/2 + |δ₀δ₁|)|v|` (`(1 − cos δ)` for each turn, and the
/// first turn of the second's move); the inverses likewise, the two turns
/// exchanged ([`Sweep::inverse`]).
const CURVATURE: f64 = 0.5;

impl Sweep {
    /// The rotations within angle `w` of `r`.
    fn within(r: Rotation3<f64>, w: f64) -> Self {
        Sweep { r, w, axes: None }
    }

    /// The rotations of cell `c` of `fam` (`r` its centre's, `w` its
    /// radius).
    fn of(fam: &Family, c: &Cell, r: Rotation3<f64>, w: f64) -> Self {
        let [o0, o1] = (fam.omega)(&r);
        let axes = Some([o0 * c.half[0], o1 * c.half[1]]);
        Sweep { r, w, axes }
    }

    /// The same rotations inverted (`R` ↦ `Rᵀ`, within the same angle):
    /// `∂Rᵀ/∂pᵢ = −[Rᵀωᵢ]×·Rᵀ`.
    fn inverse(&self) -> Self {
        let r = self.r.inverse();
        let axes = self.axes.map(|a| a.map(|x| r * x));
        Sweep { r, axes, ..*self }
    }

    /// A bound on how far `R v` moves over the cell, from `rv = r·v`: at
    /// most `w|v|`, and at most `Σ hᵢ|ωᵢ × rv|` plus what the turns leave
    /// beyond the first order, [`CURVATURE`]`·w²|v|`.
    fn moved(&self, rv: &Vector3<f64>) -> f64 {
        let plain = self.w * rv.norm();
        match self.axes {
            None => plain,
            Some([a0, a1]) => {
                let first = a0.cross(rv).norm() + a1.cross(rv).norm();
                plain.min(first + CURVATURE * self.w * plain)
            }
        }
    }

    /// A bound on how far `n·(R v)` moves over the cell (`n` fixed), as
    /// [`Self::moved`].
    fn moved_along(&self, rv: &Vector3<f64>, n: &Vector3<f64>) -> f64 {
        let plain = self.w * rv.norm() * n.norm();
        match self.axes {
            None => plain,
            Some([a0, a1]) => {
                let first = a0.cross(rv).dot(n).abs() + a1.cross(rv).dot(n).abs();
                plain.min(first + CURVATURE * self.w * plain)
            }
        }
    }
}

/// The rows and shells of `trans` for the rotations of `sweep`, widened,
/// and each by `allowed` more (metres: loci that miss by less meet).
fn conditions_into(sweep: &Sweep, trans: &[Translational], allowed: f64, k: &mut Conditions) {
    let r0 = &sweep.r;
    k.rows.clear();
    k.turns.clear();
    k.shells.clear();
    k.limits.clear();
    k.bound = f64::INFINITY;
    for c in trans {
        match *c {
            Translational::PointPlane { pm, pf } => {
                let n = pf.normal.into_inner();
                let p = r0 * pm.coords;
                k.row(
                    n,
                    n.dot(&(pf.point.coords - p)),
                    sweep.moved_along(&p, &n),
                    0.0,
                );
            }
            Translational::PlanePoint { pm, pf } => {
                // (R n)·t = (R n)·pf − n·p: the normal turns with R.
                let n = r0 * pm.normal.into_inner();
                let b = n.dot(&pf.coords) - pm.normal.dot(&pm.point.coords);
                k.row(n, b, sweep.moved_along(&n, &pf.coords), sweep.moved(&n));
            }
            Translational::PointPoint { pm, pf, r } => k.point_point(sweep, &pm, &pf, r),
            Translational::PointLine { pm, lf, r } => k.point_line(sweep, &pm, &lf, r),
            Translational::LinePoint { lm, pf, r } => k.line_point(sweep, &lm, &pf, r),
        }
    }
    // A point within `allowed` of a locus is on it moved by as much (a
    // shell's centre moved, as its rows from pairs assume).
    for r in k.rows.iter_mut() {
        r.delta += allowed * r.a.norm();
    }
    for (s, _) in k.shells.iter_mut() {
        s.delta += allowed;
    }
    for (a, b, _) in k.limits.iter_mut() {
        *b += allowed * a.norm();
    }
    k.bound += 2.0 * allowed;
    k.spheres_to_rows();
    k.cylinders_to_rows();
    k.bound_rows();
}

impl Conditions {
    /// A point at distance `r` from a fixed point: three rows (`r` ≈ 0) or
    /// a sphere, and a bound on `|t|`.
    fn point_point(&mut self, sweep: &Sweep, pm: &Point3<f64>, pf: &Point3<f64>, r: f64) {
        let p = sweep.r * pm.coords;
        let c = pf.coords - p;
        let delta = sweep.moved(&p);
        if r < crate::tol::LINEAR_EPS {
            for e in [Vector3::x(), Vector3::y(), Vector3::z()] {
                self.row(e, e.dot(&c), sweep.moved_along(&p, &e), 0.0);
            }
            self.bound = self.bound.min(c.norm() + r + 3f64.sqrt() * delta);
        } else {
            self.bound = self.bound.min(c.norm() + r + delta);
            if !self.shells.is_full() {
                self.shells.push((
                    Shell {
                        c,
                        axis: None,
                        r,
                        delta,
                    },
                    0.0,
                ));
            }
        }
    }

    /// A point at distance `r` from a fixed line: two rows (`r` ≈ 0) or a
    /// cylinder, with limits across the line.
    fn point_line(&mut self, sweep: &Sweep, pm: &Point3<f64>, lf: &Line, r: f64) {
        let p = sweep.r * pm.coords;
        let a = lf.point.coords - p;
        let delta = sweep.moved(&p);
        if r < crate::tol::LINEAR_EPS {
            let (e1, e2) = plane_basis(&lf.dir);
            self.row(e1, e1.dot(&a), sweep.moved_along(&p, &e1), 0.0);
            self.row(e2, e2.dot(&a), sweep.moved_along(&p, &e2), 0.0);
        } else if !self.shells.is_full() {
            let axis = Some(lf.dir.into_inner());
            self.shells.push((
                Shell {
                    c: a,
                    axis,
                    r,
                    delta,
                },
                0.0,
            ));
            let (e1, e2) = plane_basis(&lf.dir);
            for e in [e1, e2] {
                self.limit(e, e.dot(&a).abs() + sweep.moved_along(&p, &e) + r, 0.0);
            }
        }
    }

    /// A line at distance `r` from a fixed point: two turning rows (`r` ≈
    /// 0) or a turning cylinder, with limits across it.
    fn line_point(&mut self, sweep: &Sweep, lm: &Line, pf: &Point3<f64>, r: f64) {
        // The line through pf − R p along R d.
        let r0 = &sweep.r;
        let p = r0 * lm.point.coords;
        let a = pf.coords - p;
        let (e1, e2) = plane_basis(&lm.dir);
        if r < crate::tol::LINEAR_EPS {
            for e in [e1, e2] {
                let n = r0 * e;
                let b = n.dot(&pf.coords) - e.dot(&lm.point.coords);
                self.row(n, b, sweep.moved_along(&n, &pf.coords), sweep.moved(&n));
            }
        } else if !self.shells.is_full() {
            // |(t − a)×d| moves by |Δa| + |t − a|·|Δd|, |t − a| ≤ T + |a|.
            let d = r0 * lm.dir.into_inner();
            let turn = sweep.moved(&d);
            self.shells.push((
                Shell {
                    c: a,
                    axis: Some(d),
                    r,
                    delta: sweep.moved(&p) + turn * a.norm(),
                },
                turn,
            ));
            // |(R e)·t| ≤ |(R e)·pf| + |e·p| + r.
            for e in [e1, e2] {
                let n = r0 * e;
                let b = n.dot(&pf.coords).abs() + sweep.moved_along(&n, &pf.coords);
                self.limit(n, b + e.dot(&lm.point.coords).abs() + r, sweep.moved(&n));
            }
        }
    }
}

impl Conditions {
    /// The plane of each pair of spheres (the first with each other one):
    /// `2(c₁ − c₀)·t = |c₁|² − |c₀|² + r₀² − r₁²`.
    fn spheres_to_rows(&mut self) {
        let spheres: ArrayVec<Shell, 16> = self
            .shells
            .iter()
            .filter(|(s, _)| s.axis.is_none())
            .map(|(s, _)| *s)
            .collect();
        let Some((s0, rest)) = spheres.split_first() else {
            return;
        };
        for s1 in rest {
            let a = 2.0 * (s1.c - s0.c);
            let b = s1.c.norm_squared() - s0.c.norm_squared() + s0.r * s0.r - s1.r * s1.r;
            // |Δa| ≤ 2(δ₀ + δ₁); |Δ|c|²| ≤ δ(2|c| + δ).
            let db = s1.delta * (2.0 * s1.c.norm() + s1.delta)
                + s0.delta * (2.0 * s0.c.norm() + s0.delta);
            self.row(a, b, db, 2.0 * (s0.delta + s1.delta));
        }
    }

    /// Whether no translation within the bound meets every widened row and
    /// shell, by halving boxes of translations (breadth first, at most
    /// [`BOX_BUDGET`] tests): a box goes when one row or one shell misses
    /// it. The frame's third axis is the first row's normal, so a box
    /// starts as that row's slab. For loci the rows do not bound (the
    /// cylinders of points near lines, a plane beside them), whose
    /// intersection the other tests cannot judge.
    fn boxes_excluded(&self, boxes: &mut Boxes) -> bool {
        let top = self.bound;
        if !top.is_finite() {
            return false;
        }
        let mut start = (Vector3::zeros(), Vector3::repeat(top));
        let e3 = match self.rows.first() {
            Some(row) if row.a.norm() > 0.0 => {
                let n = row.a.norm();
                start.0.z = row.b / n;
                start.1.z = row.delta / n;
                row.a / n
            }
            _ => Vector3::z(),
        };
        let (e1, e2) = plane_basis(&nalgebra::Unit::new_unchecked(e3));
        let frame = Matrix3::from_columns(&[e1, e2, e3]);
        boxes.queue.clear();
        boxes.queue.push_back(start);
        let mut tests = 0;
        while let Some((m, h)) = boxes.queue.pop_front() {
            tests += 1;
            if tests > BOX_BUDGET || boxes.left == 0 {
                return false;
            }
            boxes.left -= 1;
            let c = frame * m;
            let rho = h.norm();
            let out = c.norm() - rho > top
                || self.rows.iter().any(|row| {
                    let spread = (frame.transpose() * row.a).abs().dot(&h);
                    (row.a.dot(&c) - row.b).abs() > row.delta + spread
                })
                || self.shells.iter().any(|(s, _)| s.misses(&c, rho));
            if out {
                continue;
            }
            let k = h.imax();
            let mut half = h;
            half[k] *= 0.5;
            for sign in [1.0, -1.0] {
                let mut centre = m;
                centre[k] += sign * half[k];
                boxes.queue.push_back((centre, half));
            }
        }
        true
    }

    /// The plane of each pair of cylinders about one direction `d` that
    /// does not turn over the box (the first about it with each other
    /// one): with `P` the projection across `d`,
    /// `2P(c₁ − c₀)·t = r₀² − r₁² − |Pc₀|² + |Pc₁|²`.
    fn cylinders_to_rows(&mut self) {
        // The axis of shell k when it is a cylinder whose axis stands still.
        let fixed_axis = |shells: &[(Shell, f64)], k: usize| match shells[k] {
            (s, 0.0) => s.axis,
            _ => None,
        };
        for j in 1..self.shells.len() {
            let Some(d1) = fixed_axis(&self.shells, j) else {
                continue;
            };
            let same = |d0: Vector3<f64>| d0 == d1 || d0 == -d1;
            let Some(i) = (0..j).find(|&i| fixed_axis(&self.shells, i).is_some_and(same)) else {
                continue;
            };
            let (s0, s1) = (self.shells[i].0, self.shells[j].0);
            let across = |v: Vector3<f64>| v - d1 * d1.dot(&v);
            let (p0, p1) = (across(s0.c), across(s1.c));
            let a = 2.0 * (p1 - p0);
            let b = s0.r * s0.r - s1.r * s1.r - p0.norm_squared() + p1.norm_squared();
            // |ΔPc| ≤ |Δc| ≤ δ: b moves as for two spheres; a moves by
            // |Δa| ≤ 2(δ₀ + δ₁) across d, where |Pt| ≤ |Pc₀| + r₀ + δ₀.
            let db = s1.delta * (2.0 * p1.norm() + s1.delta)
                + s0.delta * (2.0 * p0.norm() + s0.delta)
                + 2.0 * (s0.delta + s1.delta) * (p0.norm() + s0.r + s0.delta);
            self.row(a, b, db, 0.0);
        }
    }

    /// A bound on `|t|` from the rows (when they fix every direction of
    /// the translation), then every row's and shell's widening at it.
    fn bound_rows(&mut self) {
        // |a(R)·t| ≤ |b| + δ for every row; a(R) = a₀ + e with
        // |e| ≤ turn, so |A₀t| ≤ |B| + |t|·√(Σ turn²).
        let (mut ata, mut bb, mut turn2) = (Matrix3::zeros(), 0.0, 0.0);
        let rows = self
            .rows
            .iter()
            .zip(&self.turns)
            .map(|(r, turn)| (r.a, r.b.abs() + r.delta, *turn));
        for (a, b, turn) in rows.chain(self.limits.iter().copied()) {
            ata += a * a.transpose();
            bb += b * b;
            turn2 += turn * turn;
        }
        let (low, top) = eigen_range(&ata);
        let smallest = (low - EIGEN_ROUNDING * top).max(0.0).sqrt();
        let margin = smallest - turn2.sqrt();
        if margin > 0.0 {
            self.bound = self.bound.min(bb.sqrt() / margin);
        }
        let t = self.bound;
        let scale = 1.0 + if t.is_finite() { t } else { 0.0 };
        for (r, turn) in self.rows.iter_mut().zip(&self.turns) {
            r.delta += if *turn > 0.0 { *turn * t } else { 0.0 };
            r.delta += SLACK * (scale + r.b.abs());
        }
        for (s, turn) in self.shells.iter_mut() {
            s.delta += if *turn > 0.0 { *turn * t } else { 0.0 };
            s.delta += SLACK * (scale + s.c.norm() + s.r);
        }
        // Widening a row is always sound: none is kept more than
        // 1/WEIGHT_SPREAD times tighter than the loosest, so that the
        // weighted normal matrix stays well-conditioned.
        let loosest = self.rows.iter().map(|r| r.delta).fold(0.0, f64::max);
        for r in self.rows.iter_mut() {
            r.delta = r.delta.max(loosest * WEIGHT_SPREAD);
        }
    }

    /// What the widened rows and shells leave of the translations: none
    /// when the weighted least squares of the rows exceeds what widened rows
    /// allow or a shell misses the region the rows leave; else the ball the
    /// rows leave, or the pieces of their tube the shells leave, or the
    /// arcs of the ellipse a shell cuts from their slab
    /// ([`Self::circle_region`]), each within a ball; else nothing bounded.
    fn region(&self) -> Region {
        let rows = &self.rows;
        if rows.is_empty() {
            return Region::Open;
        }
        if four_rows_miss(rows, self.bound) {
            return Region::Empty;
        }
        let allowed = self.allowed();
        let Some(fit) = self.fit() else {
            return Region::Open;
        };
        if fit.value > allowed {
            return Region::Empty;
        }
        let rho = self.reach(&fit);
        let bounded = |parts: &Intervals| {
            parts.len() <= MAX_BALLS && parts.iter().all(|(lo, hi)| (hi - lo).is_finite())
        };
        // Each piece of a tube about t̂ + s v, of radius ρ', within a ball.
        let balls = |parts: &Intervals, v: &Vector3<f64>, radius: f64| {
            let ball = |(lo, hi): &(f64, f64)| {
                (fit.t + v * (0.5 * (lo + hi)), radius.hypot(0.5 * (hi - lo)))
            };
            Region::Balls(parts.iter().map(ball).collect())
        };
        let empty = match fit.fixed.len() {
            3 if self.ball_excluded(&fit, rho) => true,
            // Rows nearly dependent leave a long ball: the tube along
            // their weakest direction is tested instead.
            3 => match self
                .weak_tube(allowed - fit.value, rho, fit.off)
                .and_then(|(v, radius)| {
                    Some((v, radius, self.tube_intervals(&fit, &v, radius, rho)?))
                }) {
                Some((_, _, parts)) if parts.is_empty() => true,
                Some((v, radius, parts)) if bounded(&parts) => return balls(&parts, &v, radius),
                _ => return Region::Balls([(fit.t, rho)].into_iter().collect()),
            },
            2 => {
                let v = fit.fixed[0].cross(&fit.fixed[1]).normalize();
                match self.tube_intervals(&fit, &v, rho, self.bound) {
                    Some(parts) if parts.is_empty() => true,
                    Some(parts) if bounded(&parts) => return balls(&parts, &v, rho),
                    _ => false,
                }
            }
            1 if self.slab_excluded(&fit, rho) => true,
            1 => match self.circle_region(&fit, rho) {
                Some(region) => return region,
                None => false,
            },
            _ => self.slab_excluded(&fit, rho),
        };
        if empty {
            Region::Empty
        } else {
            Region::Open
        }
    }

    /// What the weighted rows' sum may reach: a solution t within the
    /// box makes each |a·t − b|/δ ≤ 1, so Σ (a·t − b)²/δ² ≤ m.
    fn allowed(&self) -> f64 {
        self.rows.len() as f64 * (1.0 + ALLOWED_MARGIN)
    }

    /// How far from t̂ the rows leave t along the directions they fix:
    /// within ρ of the minimiser, so within ρ + off of t̂ (with one
    /// direction v unfixed, anywhere on t̂ + s v, |s| ≤ T).
    fn reach(&self, fit: &Fit) -> f64 {
        ((self.allowed() - fit.value).max(0.0) / fit.lowest).sqrt() + fit.off
    }

    /// The least squares of the rows within the directions they fix (`None`
    /// when that leaves no region to test: no rows fixing a direction, or
    /// no bound along the others, where the minimum is not known to
    /// rounding).
    fn fit(&self) -> Option<Fit> {
        let fit = least_squares(&self.rows, &Matrix3::identity(), 0.0)?;
        if fit.fixed.len() == 3 {
            return Some(fit);
        }
        if !self.bound.is_finite() {
            return None;
        }
        // Directions the rows barely fix: a row's component along them
        // times |t| ≤ T widens it; fit again within the fixed ones.
        let mut p = Matrix3::zeros();
        for v in &fit.fixed {
            p += v * v.transpose();
        }
        least_squares(&self.rows, &p, self.bound)
    }

    /// A slab about t̂ (one direction fixed): only a sphere can miss it
    /// (|t − c| is at least its part along the fixed direction).
    fn slab_excluded(&self, fit: &Fit, rho: f64) -> bool {
        self.shells.iter().any(|(s, _)| {
            let off = fit.t - s.c;
            let seen = fit
                .fixed
                .iter()
                .map(|v| v.dot(&off).powi(2))
                .sum::<f64>()
                .sqrt();
            s.axis.is_none() && seen - rho > s.r + s.delta
        })
    }

    /// Where the rows fix one direction `n` (t within ρ of t̂ along it) and
    /// a shell holds t: the slab and the shell leave t within ε of one
    /// ellipse in the plane through t̂ across `n` ([`Conic::cut`]). Its
    /// arcs are halved (at most [`ARC_BUDGET`] tests): an arc of
    /// half-angle h about the point q goes when a row, a shell or the
    /// bound misses the ball of radius `L h + ε` about q (L: the
    /// ellipse's larger semi-axis, so its chords are no longer than `L h`),
    /// down to arcs whose ball is within [`ARC_FINEST`] of ε. The arcs
    /// left, joined, in at most [`MAX_BALLS`] balls; none left: empty.
    /// `None` where this decides nothing (no shell cuts the slab in an
    /// ellipse narrower than itself, the budget spent, more pieces than
    /// balls). Asked once the slab meets every sphere
    /// ([`Self::slab_excluded`]).
    fn circle_region(&self, fit: &Fit, rho: f64) -> Option<Region> {
        let n = fit.fixed[0].normalize();
        let beta = n.dot(&fit.t);
        let (cut, conic) = self
            .shells
            .iter()
            .enumerate()
            .filter_map(|(i, (s, _))| Some((i, Conic::cut(s, &n, beta, rho)?)))
            .min_by(|(_, a), (_, b)| (a.eps / a.lip).total_cmp(&(b.eps / b.lip)))?;
        let Conic { eps, lip, .. } = conic;
        if eps >= lip {
            return None;
        }
        let at = |phi: f64| conic.at(phi);
        let missed = |q: &Vector3<f64>, ball: f64| {
            q.norm() - ball > self.bound
                || self
                    .rows
                    .iter()
                    .any(|row| (row.a.dot(q) - row.b).abs() > row.delta + row.a.norm() * ball)
                || self.shells.iter().any(|(s, _)| s.misses(q, ball))
        };
        // A ball within the bound and every shell but the one cut (the
        // rows make the slab the ellipse is cut from): halving its arc
        // would exclude no part of it.
        let within = |q: &Vector3<f64>, ball: f64| {
            q.norm() + ball <= self.bound
                && self
                    .shells
                    .iter()
                    .enumerate()
                    .all(|(i, (s, _))| i == cut || s.holds(q, ball))
        };
        // Arcs (centre angle, half-angle), depth first; the finest left.
        let half0 = std::f64::consts::PI / FIRST_ARCS as f64;
        let mut stack: ArrayVec<(f64, f64), 64> = (0..FIRST_ARCS)
            .rev()
            .map(|i| ((2 * i + 1) as f64 * half0, half0))
            .collect();
        let mut left: ArrayVec<(f64, f64), 16> = ArrayVec::new();
        let mut tests = 0;
        while let Some((phi, half)) = stack.pop() {
            tests += 1;
            if tests > ARC_BUDGET {
                return None;
            }
            let (q, ball) = (at(phi), lip * half + eps);
            if missed(&q, ball) {
                continue;
            }
            if lip * half <= ARC_FINEST * eps || within(&q, ball) {
                // Joined to the last arc left when they touch.
                match left.last_mut() {
                    Some((a, b)) if (*b - (phi - half)).abs() <= 1e-12 * half0 => *b = phi + half,
                    _ => left.try_push((phi - half, phi + half)).ok()?,
                }
                continue;
            }
            // The lower half first off the stack: arcs leave in order.
            stack.try_push((phi + 0.5 * half, 0.5 * half)).ok()?;
            stack.try_push((phi - 0.5 * half, 0.5 * half)).ok()?;
        }
        // An arc through the angle 0 is one.
        let turn = 2.0 * std::f64::consts::PI;
        if let [(a, _), .., (_, b)] = left[..] {
            if a.abs() <= 1e-12 * half0 && (b - turn).abs() <= 1e-12 * half0 {
                let (last, _) = left.pop()?;
                left[0].0 = last - turn;
            }
        }
        if left.len() > MAX_BALLS {
            return None;
        }
        let ball = |&(a, b): &(f64, f64)| {
            let half = 0.5 * (b - a);
            (at(a + half), lip * half.min(2.0) + eps)
        };
        Some(if left.is_empty() {
            Region::Empty
        } else {
            Region::Balls(left.iter().map(ball).collect())
        })
    }

    /// A ball of radius ρ about t̂: each shell on its own.
    fn ball_excluded(&self, fit: &Fit, rho: f64) -> bool {
        self.shells.iter().any(|(s, _)| s.misses(&fit.t, rho))
    }

    /// Where a ball that the weighted rows leave, of radius ρ about t̂
    /// (`spare = allowed − value`, so `xᵀNx ≤ spare` for `x = t − t*`,
    /// the minimiser `t*` within `off` of t̂), is thin: its weakest
    /// direction `v`, and the radius of the tube about `t̂ + s v` (|s| ≤ ρ)
    /// that holds it (from the second-smallest eigenvalue of N, widened by
    /// what rounding can turn `v` by, and by `off`), when that tube is
    /// thinner than the ball.
    fn weak_tube(&self, spare: f64, rho: f64, off: f64) -> Option<(Vector3<f64>, f64)> {
        let mut n = Matrix3::zeros();
        for r in &self.rows {
            let a = r.a / r.delta;
            n += a * a.transpose();
        }
        // The tube is thinner only when the middle eigenvalue is well
        // above the smallest; its eigenvector is then the largest cross
        // product of two rows of N − λ₁I (rank two).
        let (low, top) = eigen_range(&n);
        let second = eigen_middle(&n, low, top) - EIGEN_ROUNDING * top;
        if !(second > 0.0 && second >= TUBE_GAIN * low.max(0.0)) {
            return None;
        }
        let m = n - Matrix3::identity() * low;
        let rows = [0, 1, 2].map(|i| m.row(i).transpose());
        let v = [(0, 1), (0, 2), (1, 2)]
            .map(|(i, j)| rows[i].cross(&rows[j]))
            .into_iter()
            .max_by(|a, b| a.norm_squared().total_cmp(&b.norm_squared()))?
            .try_normalize(0.0)?;
        let turned = EIGENVECTOR_ROUNDING * top / (second - low.max(0.0));
        let radius = (spare.max(0.0) / second).sqrt() + turned * rho + off;
        (radius < rho / TUBE_GAIN.sqrt()).then_some((v, radius))
    }

    /// The values of `s` where the tube of radius ρ about the line
    /// `t̂ + s v` (|s| ≤ `span`) meets every shell (the distance is
    /// 1-Lipschitz in t): intervals, none when it meets none, `None` when
    /// there are more than it keeps (nothing is proven then).
    fn tube_intervals(
        &self,
        fit: &Fit,
        v: &Vector3<f64>,
        rho: f64,
        span: f64,
    ) -> Option<Intervals> {
        let mut allowed_s = Intervals::new();
        allowed_s.push((-span, span));
        for (s, _) in &self.shells {
            let (q, qv) = (s.perp(fit.t - s.c), s.perp(*v));
            let within = |radius: f64| within_on_line(&q, &qv, radius);
            let outer = within(s.r + s.delta + rho);
            let inner = within(s.r - s.delta - rho);
            let mut next = Intervals::new();
            for &(lo, hi) in &allowed_s {
                let Some((a, b)) = outer else { continue };
                let (lo, hi) = (lo.max(a), hi.min(b));
                if lo > hi {
                    continue;
                }
                // Outside the open hole (c, d) only.
                let parts = match inner {
                    Some((c, d)) => [(lo, hi.min(c)), (lo.max(d), hi)],
                    None => [(lo, hi), (1.0, 0.0)],
                };
                for (x, y) in parts {
                    if x <= y {
                        next.try_push((x, y)).ok()?;
                    }
                }
            }
            allowed_s = next;
            if allowed_s.is_empty() {
                break;
            }
        }
        Some(allowed_s)
    }
}

/// An ellipse `centre + a cos φ + b sin φ` (`a ⊥ b`) that every
/// translation a slab and a shell leave is within `eps` of, at the same
/// angle; `lip`: the larger of `|a|`, `|b|`.
struct Conic {
    centre: Vector3<f64>,
    a: Vector3<f64>,
    b: Vector3<f64>,
    eps: f64,
    lip: f64,
}

/// Cylinders are cut by a slab when their axis is at least this far
/// (cosine) from the slab's plane: the ellipse's width ε grows as 1/cos.
const CUT_COS: f64 = 0.1;

impl Conic {
    /// The ellipse where shell `s` cuts the slab `|n·t − β| ≤ ρ`.
    ///
    /// A sphere (centre c, radii r ± δ, its centre h from the plane): the
    /// slab leaves the shell's points at radii from `lo` to `hi` about the
    /// foot of c, within ρ across the plane, so within ρ + (hi − lo)/2 of
    /// the circle of radius (lo + hi)/2.
    ///
    /// A cylinder (axis d at angle γ from `n`, through c): a point t of the
    /// slab is within ρ of its projection t' on the plane, and
    /// `|P_d(t' − c)|` is within r ± (δ + ρ); in the plane's frame `e₁`
    /// (along d's part in it), `e₂`, from the axis's foot c₀, that
    /// distance is `√(x² cos²γ + y²)`, so t' is within `(δ + ρ)/|cos γ|`
    /// of the ellipse `c₀ + (r/|cos γ|) cos φ e₁ + r sin φ e₂` at its angle.
    fn cut(s: &Shell, n: &Vector3<f64>, beta: f64, rho: f64) -> Option<Conic> {
        let margin = |centre: &Vector3<f64>, r: f64| SLACK * (centre.norm() + r + 1.0);
        match s.axis {
            None => {
                let h = beta - n.dot(&s.c);
                let (near, far) = ((h.abs() - rho).max(0.0), h.abs() + rho);
                let (inner, outer) = ((s.r - s.delta).max(0.0), s.r + s.delta);
                let lo = (inner * inner - far * far).max(0.0).sqrt();
                let hi = (outer * outer - near * near).max(0.0).sqrt();
                let r = 0.5 * (lo + hi);
                let centre = s.c + n * h;
                let (u, v) = plane_basis(&nalgebra::Unit::new_unchecked(*n));
                let eps = (rho + 0.5 * (hi - lo)) * (1.0 + SLACK) + margin(&centre, r);
                Some(Conic {
                    centre,
                    a: u * r,
                    b: v * r,
                    eps,
                    lip: r,
                })
            }
            Some(d) => {
                let cos = n.dot(&d);
                if cos.abs() < CUT_COS {
                    return None;
                }
                let along = d - n * cos;
                let e1 = if along.norm() > 1e-9 {
                    along.normalize()
                } else {
                    plane_basis(&nalgebra::Unit::new_unchecked(*n)).0
                };
                let e2 = n.cross(&e1);
                let centre = s.c + d * ((beta - n.dot(&s.c)) / cos);
                let wide = s.r / cos.abs();
                let eps =
                    (rho + (s.delta + rho) / cos.abs()) * (1.0 + SLACK) + margin(&centre, wide);
                Some(Conic {
                    centre,
                    a: e1 * wide,
                    b: e2 * s.r,
                    eps,
                    lip: wide,
                })
            }
        }
    }

    fn at(&self, phi: f64) -> Vector3<f64> {
        self.centre + self.a * phi.cos() + self.b * phi.sin()
    }
}

/// Intervals of a parameter.
type Intervals = ArrayVec<(f64, f64), 8>;

impl Shell {
    /// `x` without its component along the axis (a sphere: `x`).
    fn perp(&self, x: Vector3<f64>) -> Vector3<f64> {
        match self.axis {
            Some(d) => x - d * d.dot(&x),
            None => x,
        }
    }

    /// Whether the widened shell misses the ball of radius `rho` about `c`.
    fn misses(&self, c: &Vector3<f64>, rho: f64) -> bool {
        let q = self.perp(c - self.c).norm();
        q - rho > self.r + self.delta || q + rho < self.r - self.delta
    }

    /// Whether the widened shell holds the whole ball of radius `rho`
    /// about `c`.
    fn holds(&self, c: &Vector3<f64>, rho: f64) -> bool {
        let q = self.perp(c - self.c).norm();
        q + rho <= self.r + self.delta && q - rho >= self.r - self.delta
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Plane;
    use crate::solver::numeric::unique::tests::turning;
    use nalgebra::Point3;

    fn rot_z(th: f64) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), th)
    }

    fn about_z() -> Family<'static> {
        Family {
            dims: 1,
            rot: &|p| Rotation3::from_axis_angle(&Vector3::z_axis(), p[0]),
            radius: &|h| h[0],
            also: &[],
            off: &|_, _| false,
            omega: &|_| [Vector3::z(), Vector3::zeros()],
            params: &|r| Some([r.scaled_axis().z, 0.0]),
            length: 1.0,
        }
    }

    /// A fixed line along z through `(x, 0, 0)` that a mobile point at
    /// (0.1, 0.2, 0) is `r` from.
    fn near_z(x: f64, r: f64) -> Translational {
        let lf = Line::new(Point3::new(x, 0.0, 0.0), Vector3::z()).unwrap();
        Translational::PointLine {
            pm: Point3::new(0.1, 0.2, 0.0),
            lf,
            r,
        }
    }

    /// Two cylinders about parallel axes 3 apart, of radii 1 and 1.5, and
    /// the plane z = 0: they never meet, which only the plane of the
    /// cylinders' difference shows (the other row leaves a plane of
    /// translations).
    #[test]
    fn two_parallel_cylinders_that_miss_are_excluded_by_their_difference() {
        let mut k = Conditions::default();
        let floor = Translational::PointPlane {
            pm: Point3::new(0.3, 0.0, 0.0),
            pf: Plane::new(Point3::origin(), Vector3::z()).unwrap(),
        };
        let apart = [near_z(0.0, 1.0), near_z(3.0, 1.5), floor];
        let close = [near_z(0.0, 1.0), near_z(2.0, 1.5), floor];
        conditions_into(
            &Sweep::within(Rotation3::identity(), 1e-3),
            &apart,
            0.0,
            &mut k,
        );
        assert_eq!(k.rows.len(), 2);
        assert_eq!(k.region(), Region::Empty);
        // Radii 1 and 1.5 about axes 2 apart meet: not excluded.
        conditions_into(
            &Sweep::within(Rotation3::identity(), 1e-3),
            &close,
            0.0,
            &mut k,
        );
        assert_ne!(k.region(), Region::Empty);
    }

    /// Three cylinders about the axes x, y and z, of radius `r`, and the
    /// plane z = 0.5 (a point on them all is at `(±a, ±a, 0.5)` with
    /// `a² + 0.25 = r²`, `2a² = r²`): they meet for `r = √0.5` and nowhere
    /// for `r = 0.6`, which no row shows (the cylinders' axes cross): the
    /// boxes decide, and so does the circle the plane cuts from the z
    /// cylinder ([`Conditions::circle_region`]).
    #[test]
    fn cylinders_about_crossing_axes_that_miss_are_excluded_by_boxes() {
        let about = |d: Vector3<f64>, r: f64| Translational::PointLine {
            pm: Point3::origin(),
            lf: Line::new(Point3::origin(), d).unwrap(),
            r,
        };
        let plane = Plane::new(Point3::new(0.0, 0.0, 0.5), Vector3::z()).unwrap();
        let set = |r: f64| {
            [
                about(Vector3::x(), r),
                about(Vector3::y(), r),
                about(Vector3::z(), r),
                Translational::PointPlane {
                    pm: Point3::origin(),
                    pf: plane,
                },
            ]
        };
        let mut k = Conditions::default();
        let mut boxes = Boxes::new(SEARCH_BOXES);
        conditions_into(
            &Sweep::within(Rotation3::identity(), 1e-9),
            &set(0.6),
            0.0,
            &mut k,
        );
        // The plane cuts the z cylinder in a circle, which the ellipse's
        // arcs exclude too.
        assert_eq!(k.region(), Region::Empty);
        assert!(k.boxes_excluded(&mut boxes));
        conditions_into(
            &Sweep::within(Rotation3::identity(), 1e-9),
            &set(0.5f64.sqrt()),
            0.0,
            &mut k,
        );
        assert!(!k.boxes_excluded(&mut boxes));
    }

    /// A mobile point at (1, 0, 0) turning about z, on the fixed plane
    /// x = 0.5 and on the plane y = 0 − translation pinned by a third
    /// plane z = 0 and the point itself on the origin's sphere of radius 0.
    #[test]
    fn the_roots_of_a_turning_point_are_kept_and_the_rest_excluded() {
        // Point (1,0,0) turning about z: t pinned to 0 by three planes
        // through a mobile point at the origin, the first point on the
        // plane x = 0.5: cos θ = 0.5, θ = ±π/3.
        let plane =
            |p: [f64; 3], n: [f64; 3]| Plane::new(Point3::from(p), Vector3::from(n)).unwrap();
        let origin = Point3::origin();
        let on_x = |x: f64| Translational::PointPlane {
            pm: Point3::new(1.0, 0.0, 0.0),
            pf: plane([x, 0.0, 0.0], [1.0, 0.0, 0.0]),
        };
        let trans = [
            Translational::PointPlane {
                pm: origin,
                pf: plane([0.0; 3], [1.0, 0.0, 0.0]),
            },
            Translational::PointPlane {
                pm: origin,
                pf: plane([0.0; 3], [0.0, 1.0, 0.0]),
            },
            Translational::PointPlane {
                pm: origin,
                pf: plane([0.0; 3], [0.0, 0.0, 1.0]),
            },
            on_x(0.5),
        ];
        // The polish: the exact root of cos θ = 0.5 nearest.
        let third = std::f64::consts::FRAC_PI_3;
        let mut polish = |r: &Rotation3<f64>, _: bool| {
            let th = r.scaled_axis().z;
            Some(rot_z(if th < 0.0 { -third } else { third }))
        };
        let found = search(&about_z(), &trans, &mut polish).unwrap();
        assert_eq!(found.roots.len(), 2, "{found:?}");
        for root in [-third, third] {
            assert!(found.roots.iter().any(|r| angle(r, &rot_z(root)) < 1e-12));
        }
        // A polish that finds nothing leaves the roots to Newton's method
        // on the family, from the translations the cells admit.
        let found = search(&about_z(), &trans, &mut |_, _| None).unwrap();
        assert_eq!(found.roots.len(), 2, "{found:?}");
        for root in [-third, third] {
            assert!(found.roots.iter().any(|r| angle(r, &rot_z(root)) < 1e-12));
        }
        // The plane moved to x = 2: no root, and no polish asked for.
        let mut far = trans;
        far[3] = on_x(2.0);
        let found = search(&about_z(), &far, &mut |_, _| unreachable!()).unwrap();
        assert!(found.roots.is_empty());
    }

    #[test]
    fn two_spheres_too_far_apart_are_excluded_everywhere() {
        let trans = [
            Translational::PointPoint {
                pm: Point3::new(0.3, 0.0, 0.0),
                pf: Point3::origin(),
                r: 1.0,
            },
            Translational::PointPoint {
                pm: Point3::new(-0.3, 0.0, 0.0),
                pf: Point3::new(4.0, 0.0, 0.0),
                r: 1.0,
            },
        ];
        assert!(search(&about_z(), &trans, &mut |_, _| unreachable!())
            .unwrap()
            .roots
            .is_empty());
    }

    /// A polish that always lands on the same root (as a descent over every
    /// rotation can, from cells near another) leaves the other to Newton's
    /// method on the family from the translations a cell admits: the
    /// search finishes with both (without it, a cell at the resolution
    /// beside the second has no root near, and it gives up).
    #[test]
    fn a_root_the_polish_does_not_reach_is_found_by_newton_s_method() {
        let delta = 0.3;
        let fam = about_z();
        let one = Rotation3::from_axis_angle(&Vector3::z_axis(), delta);
        let mut polish = |_: &Rotation3<f64>, _| Some(one);
        let found = search(&fam, &turning(delta), &mut polish).expect("the search gives up");
        let mut at: Vec<f64> = found.roots.iter().map(|r| r.scaled_axis().z).collect();
        at.sort_by(f64::total_cmp);
        assert_eq!(at.len(), 2, "{at:?}");
        assert!(
            (at[0] + delta).abs() < 1e-12 && (at[1] - delta).abs() < 1e-12,
            "{at:?}"
        );
    }
}

#[cfg(test)]
mod sweep_tests {
    use super::*;
    use crate::solver::numeric::draws::{rng, unit};
    use rand::Rng;

    /// Over random cells of a cone (`R = Rot(v, φ)·B·Rot(u, ψ)`) and of an
    /// axis (`Rot(v, θ)·B`), wide and narrow, `R v` and `n·(R v)` move from
    /// the centre's by no more than [`Sweep::moved`] and
    /// [`Sweep::moved_along`], and `Rᵀ v` likewise by the inverse sweep's;
    /// somewhere the bounds are reached, and on a third of the cells at
    /// least they are a tenth tighter than `w|v|`.
    #[test]
    fn a_cell_s_vectors_move_within_the_sweep_s_bounds() {
        let mut g = rng(11);
        let (mut worst, mut tighter, mut cells) = (0.0f64, 0, 0);
        for case in 0..600 {
            let (u, v) = (unit(&mut g), unit(&mut g));
            let b = Rotation3::from_axis_angle(&unit(&mut g), g.gen_range(-3.0..3.0));
            let dims = 1 + case % 2;
            let rot = |p: &[f64; 2]| {
                let second = if dims == 2 { p[1] } else { 0.0 };
                Rotation3::from_axis_angle(&v, p[0]) * b * Rotation3::from_axis_angle(&u, second)
            };
            let omega = |r: &Rotation3<f64>| match dims {
                2 => [v.into_inner(), r * u.into_inner()],
                _ => [v.into_inner(), Vector3::zeros()],
            };
            let fam = Family {
                dims,
                rot: &rot,
                radius: &|h| h[0] + h[1],
                also: &[],
                off: &|_, _| false,
                omega: &omega,
                params: &|_| None,
                length: 1.0,
            };
            let scale = [0.5, 0.05, 1e-3][(case / 2) % 3];
            let mut half = [g.gen_range(0.0..scale), g.gen_range(0.0..scale)];
            half[1] *= (dims - 1) as f64;
            let c = Cell {
                centre: [g.gen_range(-3.0..3.0), g.gen_range(-3.0..3.0)],
                half,
            };
            let r0 = rot(&c.centre);
            let sweep = Sweep::of(&fam, &c, r0, half[0] + half[1]);
            let x = unit(&mut g).into_inner() * g.gen_range(0.1..2.0);
            let n = unit(&mut g).into_inner();
            for inverse in [false, true] {
                let s = if inverse { sweep.inverse() } else { sweep };
                let at = |r: Rotation3<f64>| if inverse { r.inverse() } else { r };
                let centre = at(r0) * x;
                let (bound, along) = (s.moved(&centre), s.moved_along(&centre, &n));
                cells += 1;
                tighter += usize::from(bound < 0.9 * s.w * x.norm());
                for k in 0..80 {
                    let mut t = || match k % 2 {
                        0 => g.gen_range(-1.0..1.0),
                        _ if g.gen_bool(0.5) => 1.0,
                        _ => -1.0,
                    };
                    let p = [c.centre[0] + half[0] * t(), c.centre[1] + half[1] * t()];
                    let d = at(rot(&p)) * x - centre;
                    let (m, m_n) = (d.norm(), d.dot(&n).abs());
                    assert!(
                        m <= bound * (1.0 + 1e-12) + 1e-15,
                        "case {case}: {m:e} past {bound:e}"
                    );
                    assert!(
                        m_n <= along * (1.0 + 1e-12) + 1e-15,
                        "case {case}: {m_n:e} past {along:e}"
                    );
                    worst = worst.max(m / bound.max(1e-300));
                }
            }
        }
        assert!(worst > 0.8, "the bound is never approached: {worst}");
        assert!(tighter * 3 > cells, "tighter on {tighter} of {cells} cells");
        println!("largest share of the bound taken: {worst:.3}; tighter than w|v| on {tighter} of {cells}");
    }

    /// Over random cone cells crossed by the curve of a second angle
    /// (through a rotation of the cell, so never missed), every rotation
    /// of the cell on the curve (roots of `F` along lines of constant φ
    /// and of constant ψ, by bisection) lies in the band's part of the
    /// cell and moves a vector from the band's centre by no more than the
    /// band's sweep allows; the band is narrower than the cell on many
    /// cells, and its bound is approached.
    #[test]
    fn a_second_angle_s_rotations_lie_within_the_band() {
        let mut g = rng(12);
        let (mut worst, mut narrower, mut shrunk, mut points) = (0.0f64, 0, 0, 0);
        for case in 0..400 {
            let (u, v) = (unit(&mut g), unit(&mut g));
            let b = Rotation3::from_axis_angle(&unit(&mut g), g.gen_range(-3.0..3.0));
            let rot = |p: &[f64; 2]| {
                Rotation3::from_axis_angle(&v, p[0]) * b * Rotation3::from_axis_angle(&u, p[1])
            };
            let scale = [0.4, 0.05, 1e-3][case % 3];
            let half = [g.gen_range(0.1..1.0) * scale, g.gen_range(0.1..1.0) * scale];
            let c = Cell {
                centre: [g.gen_range(-3.0..3.0), g.gen_range(-3.0..3.0)],
                half,
            };
            let on = [
                c.centre[0] + half[0] * g.gen_range(-1.0..1.0),
                c.centre[1] + half[1] * g.gen_range(-1.0..1.0),
            ];
            let (um, uf) = (unit(&mut g), unit(&mut g));
            let alpha = crate::geometry::angle_between(&(rot(&on) * um.into_inner()), &uf);
            let also = [crate::fundamental::Rotational { um, uf, alpha }];
            let omega = |r: &Rotation3<f64>| [v.into_inner(), r * u.into_inner()];
            let fam = Family {
                dims: 2,
                rot: &rot,
                radius: &|h| h[0] + h[1],
                also: &also,
                off: &|_, _| false,
                omega: &omega,
                params: &|_| None,
                length: 1.0,
            };
            let r0 = rot(&c.centre);
            let (sweep, within) = match Band::of(&fam, &c, &r0, half[0] + half[1]) {
                Band::Missed => panic!("case {case}: a cell the curve crosses is missed"),
                Band::On { sweep, within } => (sweep, within),
            };
            let inside = |p: &[f64; 2]| {
                (0..2).all(|i| {
                    (p[i] - within.centre[i]).abs() <= within.half[i] * (1.0 + 1e-9) + 1e-15
                })
            };
            assert!(
                inside(&on),
                "case {case}: the curve's point is outside the band's part"
            );
            narrower += usize::from(sweep.is_some());
            shrunk += usize::from((0..2).any(|i| within.half[i] < NARROWED * half[i]));
            let f = |p: &[f64; 2]| uf.dot(&(rot(p) * um.into_inner())) - alpha.cos();
            let x = unit(&mut g).into_inner() * g.gen_range(0.1..2.0);
            // The vector at the band's centre, and how far it may move.
            let probe = sweep.map(|s| (s.r * x, s.moved(&(s.r * x))));
            // Roots along 24 lines across each parameter.
            for k in 0..48 {
                let (i, s) = (k % 2, -1.0 + 2.0 * (k / 2) as f64 / 23.0);
                let at = |t: f64| {
                    let mut p = c.centre;
                    p[i] += half[i] * s;
                    p[1 - i] += half[1 - i] * t;
                    p
                };
                let steps = 64;
                for j in 0..steps {
                    let (mut lo, mut hi) = (
                        -1.0 + 2.0 * j as f64 / steps as f64,
                        -1.0 + 2.0 * (j + 1) as f64 / steps as f64,
                    );
                    if f(&at(lo)).signum() == f(&at(hi)).signum() {
                        continue;
                    }
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        if f(&at(mid)).signum() == f(&at(lo)).signum() {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    assert!(
                        inside(&at(lo)),
                        "case {case}: a point of the curve outside the band's part"
                    );
                    points += 1;
                    let Some((centre, bound)) = probe else {
                        continue;
                    };
                    let m = (rot(&at(lo)) * x - centre).norm();
                    assert!(
                        m <= bound * (1.0 + 1e-9) + 1e-14,
                        "case {case}: {m:e} past {bound:e}"
                    );
                    worst = worst.max(m / bound.max(1e-300));
                }
            }
        }
        assert!(narrower > 150, "narrower on {narrower} cells");
        assert!(
            shrunk > 100,
            "a part narrower than the cell on {shrunk} cells"
        );
        assert!(worst > 0.3, "the bound is never approached: {worst}");
        println!("sweep narrower on {narrower} of 400 cells, part narrower on {shrunk}; {points} points; largest share of the bound taken: {worst:.3}");
    }
}

#[cfg(test)]
mod conic_tests {
    use super::*;
    use crate::geometry::Plane;
    use crate::solver::numeric::draws::{rng, unit, Rng8};
    use rand::Rng;

    /// The region a cell's conditions leave, and the ellipse's own.
    fn regions(trans: &[Translational], w: f64) -> (Region, Option<Region>) {
        let mut k = Conditions::default();
        conditions_into(&Sweep::within(Rotation3::identity(), w), trans, 0.0, &mut k);
        let fit = k.fit().expect("a fit");
        let ellipse = (fit.fixed.len() == 1).then(|| k.circle_region(&fit, k.reach(&fit)));
        (k.region(), ellipse.flatten())
    }

    /// A mobile point `pm` at `t` on the sphere about `t + pm + r·e`, or on
    /// the cylinder of axis `d` through `t + pm + r·e` (`e ⊥ d`).
    fn through(
        t: &Vector3<f64>,
        pm: Point3<f64>,
        e: Vector3<f64>,
        r: f64,
        axis: Option<Vector3<f64>>,
    ) -> Translational {
        let at = pm + t;
        match axis {
            None => Translational::PointPoint {
                pm,
                pf: at + e * r,
                r,
            },
            Some(d) => {
                let across = (e - d * d.dot(&e)).normalize();
                let lf = Line::new(at + across * r, d).unwrap();
                Translational::PointLine { pm, lf, r }
            }
        }
    }

    /// Over 4 000 random sets that a translation t* holds (a plane through
    /// it and one to four spheres and cylinders, some of whose axes lie
    /// nearly in the plane, cells from 1e-9 to 0.1 wide), neither the
    /// ellipse nor the region built on it is empty, and t* is inside one
    /// of their balls; the ellipse decides (balls or empty) on most.
    #[test]
    fn an_ellipse_of_a_slab_and_a_shell_holds_every_translation_they_leave() {
        let mut g = rng(31);
        let mut decided = 0;
        for case in 0..4000 {
            let t: Vector3<f64> = Vector3::new(
                g.gen_range(-2.0..2.0),
                g.gen_range(-2.0..2.0),
                g.gen_range(-2.0..2.0),
            );
            let pm = |g: &mut Rng8| Point3::from(unit(g).into_inner() * g.gen_range(0.0..1.5));
            let n = unit(&mut g).into_inner();
            let p0 = pm(&mut g);
            let mut set = vec![Translational::PointPlane {
                pm: p0,
                pf: Plane::new(p0 + t, n).unwrap(),
            }];
            // At most one sphere: two would fix a second direction.
            for i in 0..g.gen_range(2..=5) {
                let axis = match g.gen_range(0..3) {
                    0 if i == 0 => None,
                    0 => Some(unit(&mut g).into_inner()),
                    1 => Some(unit(&mut g).into_inner()),
                    // Nearly in the plane.
                    _ => Some(
                        (unit(&mut g).into_inner().cross(&n) + n * g.gen_range(-0.05..0.05))
                            .normalize(),
                    ),
                };
                let r = if case % 7 == 0 {
                    g.gen_range(1e-6..1e-3)
                } else {
                    g.gen_range(0.05..2.0)
                };
                set.push(through(&t, pm(&mut g), unit(&mut g).into_inner(), r, axis));
            }
            let w = 10f64.powf(g.gen_range(-9.0..-1.0));
            let (region, ellipse) = regions(&set, w);
            let holds = |r: &Region| match r {
                Region::Empty => false,
                Region::Open => true,
                Region::Balls(balls) => balls
                    .iter()
                    .any(|(c, rho)| (c - t).norm() <= *rho * (1.0 + 1e-9)),
            };
            assert!(
                holds(&region),
                "case {case}: the region misses t*: {region:?}"
            );
            if let Some(e) = &ellipse {
                assert!(holds(e), "case {case}: the ellipse misses t*: {e:?}");
                decided += 1;
            }
        }
        assert!(decided > 2000, "the ellipse decided {decided} of 4000");
    }

    /// The plane z = 0 cuts the unit sphere about the origin in the unit
    /// circle, which the cylinder of radius 0.5 about the x axis crosses at
    /// (±√0.75, ±0.5, 0); the cylinder about the y axis of radius ρ holds
    /// those four points for ρ = √0.75 and misses them by a micrometre for
    /// ρ = √0.75 + 1e-6: in a cell 1e-9 wide the region is empty (which
    /// the boxes cannot show), else four balls about the points.
    #[test]
    fn a_circle_whose_crossings_miss_a_cylinder_by_a_micrometre_is_excluded() {
        // The mobile point pm, at t + pm.
        let (o, pm) = (Point3::origin(), Point3::new(0.3, -0.2, 0.1));
        let about = |d: Vector3<f64>, r: f64| Translational::PointLine {
            pm,
            lf: Line::new(o, d).unwrap(),
            r,
        };
        let set = |rho: f64| {
            [
                Translational::PointPlane {
                    pm,
                    pf: Plane::new(o, Vector3::z()).unwrap(),
                },
                Translational::PointPoint { pm, pf: o, r: 1.0 },
                about(Vector3::x(), 0.5),
                about(Vector3::y(), rho),
            ]
        };
        let meet = 0.75f64.sqrt();
        let (region, _) = regions(&set(meet + 1e-6), 1e-9);
        assert_eq!(region, Region::Empty);
        let mut k = Conditions::default();
        conditions_into(
            &Sweep::within(Rotation3::identity(), 1e-9),
            &set(meet + 1e-6),
            0.0,
            &mut k,
        );
        assert!(!k.boxes_excluded(&mut Boxes::new(SEARCH_BOXES)));
        let (region, _) = regions(&set(meet), 1e-9);
        let Region::Balls(balls) = region else {
            panic!("{region:?}")
        };
        assert_eq!(balls.len(), 4, "{balls:?}");
        for (t, r) in balls {
            let x = t + pm.coords;
            assert!(
                (x.x.abs() - meet).abs() < 1e-6 && (x.y.abs() - 0.5).abs() < 1e-6 && r < 1e-6,
                "{x:?} {r}"
            );
        }
    }
}

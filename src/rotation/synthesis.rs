//! Rotational synthesis proper (paper §2.3, DESIGN.md 3.5a): the rotational
//! constraints of a branch applied one after another to a family, starting
//! from the simplest (parallelisms first). Each step keeps the family
//! (redundant), narrows it (axis → fixed, cone → axis or two-angle, …),
//! splits it, or empties it (incompatible).

use arrayvec::ArrayVec;
use nalgebra::Rotation3;
use smallvec::SmallVec;
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use super::{cone_base, solve_turn, turn_coefficients, Intervals, RotFamily, Turn, TwoAngle};
use crate::fundamental::{Rotational, Sources, Tagged};
use crate::geometry::{angle_between, rot, rotation_between, Dir};
use crate::numeric::roots_on;
use crate::tol::{ANGULAR_EPS, CONSISTENCY_EPS, ROOT_SAMPLES};
use crate::trig::{TrigQuadratic, DISC_ROUNDING};

/// Samples per interval to decide that a two-angle family satisfies a third
/// angle throughout (redundant).
const REDUNDANCY_SAMPLES: usize = 64;

/// Unit vectors `w` with `w·a = ca` and `w·b = cb` (`a ∦ b`): 0, 1 or 2.
pub fn unit_vectors_with_dots(a: &Dir, ca: f64, b: &Dir, cb: f64) -> ArrayVec<Dir, 2> {
    let mut out = ArrayVec::new();
    let ab = a.dot(b);
    let det = 1.0 - ab * ab;
    if det < ANGULAR_EPS * ANGULAR_EPS {
        return out;
    }
    let x = (ca - cb * ab) / det;
    let y = (cb - ca * ab) / det;
    let base = a.into_inner() * x + b.into_inner() * y;
    let rest = 1.0 - base.norm_squared();
    let n = a.cross(b).normalize();
    if rest < -ANGULAR_EPS {
        return out;
    }
    let h = rest.max(0.0).sqrt();
    out.push(Dir::new_normalize(base + n * h));
    if h > ANGULAR_EPS {
        out.push(Dir::new_normalize(base - n * h));
    }
    out
}

/// A rotational family and what built it.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// The family.
    pub family: RotFamily,
    /// Rotational constraints found redundant on the way (input indices):
    /// the sources of each constraint the family did not need, but for
    /// those a constraint it needed carries too.
    pub redundant: Vec<usize>,
    /// The sources of the constraints the family was built from.
    needed: Sources,
}

/// Valid intervals of a [`RotFamily::TwoAngle`] parameter: where the
/// second constraint's discriminant `A² + B² − (cos α₂ − C)²`, a
/// trigonometric polynomial of degree 2 in φ, is at least zero, between
/// its roots ([`TrigQuadratic::roots`]). An interval runs across a root
/// where the discriminant only touches zero; where it touches zero from
/// below, the single rotation there is left out (a family of no extent),
/// and so are intervals narrower than [`NARROWEST_INTERVAL`].
fn two_angle_intervals(
    first: &Rotational,
    second: &Rotational,
    ralpha: &Rotation3<f64>,
) -> Intervals {
    let turn = Turn::of(first, second, ralpha);
    let (disc, terms) = TrigQuadratic::sampled(|cp, sp| turn.discriminant_cs(cp, sp));
    let zero = DISC_ROUNDING * terms;
    let roots = disc.roots(zero);
    let mut out = Intervals::new();
    if roots.is_empty() {
        if disc.value(0.0) >= 0.0 {
            out.push((-PI, PI));
        }
        return out;
    }
    // Arcs between neighbouring roots (the last across the turn's seam)
    // where the discriminant is positive, joined across touching roots.
    for (lo, hi, positive) in disc.arcs(&roots) {
        if !positive {
            continue;
        }
        match out.last_mut() {
            Some(last) if last.1 == lo => last.1 = hi,
            _ => {
                let _ = out.try_push((lo, hi));
            }
        }
    }
    // The first arc joined to the last across the seam's touching root.
    if out.len() > 1 && out[0].0 + TAU == out[out.len() - 1].1 {
        let first = out.remove(0);
        let last = out.len() - 1;
        out[last].1 = first.1 + TAU;
    }
    if out.len() == 1 && out[0].1 - out[0].0 >= TAU {
        // Positive all round but for touching roots.
        out[0] = (-PI, PI);
    }
    out.retain(|(lo, hi)| *hi - *lo >= NARROWEST_INTERVAL);
    out
}

/// Two-angle intervals narrower than this (radians) are left out: such an
/// arc between two close roots is where the second constraint's turn
/// nearly vanishes (its mobile vector nearly the first's, ψ barely
/// determined), a family too ill-conditioned to project onto; the
/// 64-sample scan the roots replaced did not see them either.
const NARROWEST_INTERVAL: f64 = 1e-3;

/// Candidates, stored inline while there are few.
pub type Candidates = SmallVec<[Candidate; 2]>;

/// Storage [`synthesize_into`] reuses from one call to the next.
#[derive(Debug, Default)]
pub struct SynthBuffers {
    next: Candidates,
    fams: Vec<RotFamily>,
}

/// The rotational subspaces allowed by `cs`, into `out` (cleared first),
/// reusing `buf`: returns the conflict (the input constraints involved and
/// why) when there is no candidate.
pub fn synthesize_into(
    cs: &[Tagged<Rotational>],
    out: &mut Candidates,
    buf: &mut SynthBuffers,
) -> Option<(Sources, String)> {
    out.clear();
    // Parallelisms first: they give the simplest family.
    let mut ordered = cs
        .iter()
        .filter(|c| c.c.is_parallel())
        .chain(cs.iter().filter(|c| !c.c.is_parallel()));
    let Some(first) = ordered.next() else {
        out.push(Candidate {
            family: RotFamily::Free,
            redundant: vec![],
            needed: Sources::default(),
        });
        return None;
    };
    let f0 = first.c;
    let initial = if f0.is_parallel() {
        RotFamily::Axis {
            r0: rotation_between(&f0.um, &f0.uf),
            axis: f0.uf,
        }
    } else {
        RotFamily::Cone {
            u: f0.um,
            v: f0.uf,
            ralpha: cone_base(&f0.um, &f0.uf, f0.alpha),
        }
    };
    out.push(Candidate {
        family: initial,
        redundant: vec![],
        needed: first.src,
    });
    let mut used = first.src;
    for c in ordered {
        used = used.union(&c.src);
        buf.next.clear();
        for cand in out.iter() {
            apply(&cand.family, &f0, &c.c, &mut buf.fams);
            for family in buf.fams.drain(..) {
                let mut redundant = cand.redundant.clone();
                let mut needed = cand.needed;
                if family == cand.family {
                    redundant.extend(c.src.iter());
                } else {
                    needed = needed.union(&c.src);
                }
                buf.next.push(Candidate {
                    family,
                    redundant,
                    needed,
                });
            }
        }
        std::mem::swap(out, &mut buf.next);
        if out.is_empty() {
            return Some((
                used,
                "the rotational constraints admit no common rotation".into(),
            ));
        }
    }
    for cand in out.iter_mut() {
        let needed = cand.needed;
        cand.redundant.retain(|&i| !needed.contains(i));
    }
    None
}

/// Restricts `fam` by `c`, appending the resulting families to `out`:
/// none means incompatible; `fam` itself unchanged means `c` was redundant.
fn apply(fam: &RotFamily, f0: &Rotational, c: &Rotational, out: &mut Vec<RotFamily>) {
    let mut keep_if = |ok: bool| {
        if ok {
            out.push(fam.clone())
        }
    };
    match fam {
        // synthesize() never starts from Free when there are constraints.
        RotFamily::Free => {}
        RotFamily::Fixed(r) => keep_if(
            (angle_between(&(r * c.um.into_inner()), &c.uf) - c.alpha).abs() < CONSISTENCY_EPS,
        ),
        RotFamily::Axis { r0, axis } if c.is_parallel() => {
            // R u = v exactly: well conditioned, unlike acos near 1.
            let w = r0 * c.um.into_inner();
            let v = c.uf.into_inner();
            let k = axis.into_inner();
            if (w.dot(&k) - v.dot(&k)).abs() > CONSISTENCY_EPS {
                return;
            }
            let wp = w - k * w.dot(&k);
            let vp = v - k * v.dot(&k);
            if wp.norm() < ANGULAR_EPS {
                return keep_if(vp.norm() < CONSISTENCY_EPS);
            }
            let th = wp.cross(&vp).dot(&k).atan2(wp.dot(&vp));
            out.push(RotFamily::Fixed(rot(axis, th) * r0));
        }
        RotFamily::Axis { r0, axis } => {
            let w = r0 * c.um.into_inner();
            let (a, b, cc) = turn_coefficients(axis, &w, &c.uf.into_inner());
            match solve_turn(a, b, cc, c.alpha.cos()) {
                None => keep_if((cc - c.alpha.cos()).abs() < ANGULAR_EPS),
                Some(ths) => out.extend(
                    ths.into_iter()
                        .map(|th| RotFamily::Fixed(rot(axis, th) * r0)),
                ),
            }
        }
        RotFamily::Cone { u, v, .. } => apply_to_cone(fam, (u, v), f0, c, out),
        RotFamily::TwoAngle(two) => apply_to_two_angle(fam, &two.intervals, c, out),
    }
}

/// [`apply`] on a cone `R u` at a fixed angle from `v` (both from `f0`).
fn apply_to_cone(
    fam: &RotFamily,
    (u, v): (&Dir, &Dir),
    f0: &Rotational,
    c: &Rotational,
    out: &mut Vec<RotFamily>,
) {
    let mut keep_if = |ok: bool| {
        if ok {
            out.push(fam.clone())
        }
    };
    let su = u.dot(&c.um);
    let sv = v.dot(&c.uf);
    let u_par = u.cross(&c.um).norm() < ANGULAR_EPS;
    let v_par = v.cross(&c.uf).norm() < ANGULAR_EPS;
    let ca = c.alpha.cos();
    if u_par && v_par {
        // Same pair of vectors: combination already compared them.
        return keep_if((f0.alpha.cos() - ca * su.signum() * sv.signum()).abs() < ANGULAR_EPS);
    }
    if u_par {
        // Both constrain R u: R u on two cones about world vectors.
        out.extend(
            unit_vectors_with_dots(v, f0.alpha.cos(), &c.uf, ca * su.signum())
                .into_iter()
                .map(|w| RotFamily::Axis {
                    r0: rotation_between(u, &w),
                    axis: w,
                }),
        );
    } else if v_par {
        // Both constrain Rᵀ v: on two cones about mobile vectors.
        out.extend(
            unit_vectors_with_dots(u, f0.alpha.cos(), &c.um, ca * sv.signum())
                .into_iter()
                .map(|m| RotFamily::Axis {
                    r0: rotation_between(&m, v),
                    axis: *v,
                }),
        );
    } else {
        let ralpha = cone_base(&f0.um, &f0.uf, f0.alpha);
        let intervals = two_angle_intervals(f0, c, &ralpha);
        if intervals.is_empty() {
            return;
        }
        out.extend([1.0, -1.0].into_iter().map(|sign| {
            RotFamily::TwoAngle(Arc::new(TwoAngle {
                first: *f0,
                second: *c,
                ralpha,
                sign,
                intervals: intervals.clone(),
                turn: Turn::of(f0, c, &ralpha),
            }))
        }));
    }
}

/// [`apply`] on a two-angle family: the roots of `c` along φ, or the
/// family itself when `c` holds throughout (redundant).
fn apply_to_two_angle(
    fam: &RotFamily,
    intervals: &Intervals,
    c: &Rotational,
    out: &mut Vec<RotFamily>,
) {
    let f = |phi: f64| {
        fam.instance(&[phi])
            .map(|r| (r * c.um.into_inner()).dot(&c.uf) - c.alpha.cos())
            .unwrap_or(f64::NAN)
    };
    let start = out.len();
    let mut max_abs: f64 = 0.0;
    for &(lo, hi) in intervals {
        for i in 0..=REDUNDANCY_SAMPLES {
            let v = f(lo + (hi - lo) * i as f64 / REDUNDANCY_SAMPLES as f64);
            if v.is_finite() {
                max_abs = max_abs.max(v.abs());
            }
        }
        for phi in roots_on(&f, lo, hi, ROOT_SAMPLES) {
            if let Some(r) = fam.instance(&[phi]) {
                out.push(RotFamily::Fixed(r));
            }
        }
    }
    if max_abs < ANGULAR_EPS {
        // The family satisfies `c` throughout: redundant.
        out.truncate(start);
        out.push(fam.clone());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Unit, Vector3};

    /// Result of rotational synthesis for one branch.
    #[derive(Debug, Clone, Default)]
    pub struct RotSynthesis {
        /// Rotational subspaces that satisfy every rotational constraint.
        pub candidates: Vec<Candidate>,
        /// When there are none: the input constraints in conflict and why.
        pub conflict: Option<(Sources, String)>,
    }

    /// The rotational subspaces allowed by `cs`.
    pub fn synthesize(cs: &[Tagged<Rotational>]) -> RotSynthesis {
        let mut candidates = Candidates::new();
        let conflict = synthesize_into(cs, &mut candidates, &mut SynthBuffers::default());
        RotSynthesis {
            candidates: candidates.into_vec(),
            conflict,
        }
    }

    fn tag(c: Rotational) -> Tagged<Rotational> {
        Tagged {
            c,
            src: Sources::one(0),
        }
    }

    #[test]
    fn two_parallelisms_with_matching_angles_fix_the_rotation() {
        let r = Rotation3::new(Vector3::new(0.3, -0.4, 1.1));
        let (a, b) = (
            Vector3::x_axis(),
            Unit::new_normalize(Vector3::new(0.2, 1.0, 0.3)),
        );
        let cs = [
            tag(Rotational::new(
                a,
                Unit::new_normalize(r * a.into_inner()),
                0.0,
            )),
            tag(Rotational::new(
                b,
                Unit::new_normalize(r * b.into_inner()),
                0.0,
            )),
        ];
        let s = synthesize(&cs);
        assert_eq!(s.candidates.len(), 1);
        let RotFamily::Fixed(got) = s.candidates[0].family else {
            panic!()
        };
        assert!((got.matrix() - r.matrix()).norm() < 1e-12);
    }

    #[test]
    fn two_parallelisms_with_different_angles_are_incompatible() {
        let cs = [
            tag(Rotational::new(Vector3::x_axis(), Vector3::x_axis(), 0.0)),
            tag(Rotational::new(
                Vector3::y_axis(),
                Unit::new_normalize(Vector3::new(1.0, 1.0, 0.0)),
                0.0,
            )),
        ];
        let s = synthesize(&cs);
        assert!(s.candidates.is_empty());
        assert!(s.conflict.is_some());
    }

    #[test]
    fn cone_projection_lands_on_the_cone() {
        let u = Unit::new_normalize(Vector3::new(1.0, 2.0, 0.5));
        let v = Unit::new_normalize(Vector3::new(-0.3, 0.2, 1.0));
        let fam = RotFamily::Cone {
            u,
            v,
            ralpha: cone_base(&u, &v, 0.7),
        };
        let target = Rotation3::new(Vector3::new(0.5, 0.1, -0.2));
        let (p, r) = fam.project(&target, None).unwrap();
        assert!((angle_between(&(r * u.into_inner()), &v) - 0.7).abs() < 1e-12);
        let again = fam.instance(&p).unwrap();
        assert!((again.matrix() - r.matrix()).norm() < 1e-10);
    }

    /// A random unit vector.
    fn unit(g: &mut rand_chacha::ChaCha8Rng) -> Dir {
        use rand::Rng;
        let v = Vector3::new(
            g.gen_range(-1.0..1.0),
            g.gen_range(-1.0..1.0),
            g.gen_range(-1.0..1.0),
        );
        Unit::new_normalize(v)
    }

    #[test]
    fn turn_weights_give_the_coefficients_of_the_turned_cone() {
        use rand::{Rng, SeedableRng};
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..100 {
            let first = Rotational::new(unit(&mut g), unit(&mut g), g.gen_range(0.0..3.0));
            let second = Rotational::new(unit(&mut g), unit(&mut g), g.gen_range(0.0..3.0));
            let ralpha = cone_base(&first.um, &first.uf, first.alpha);
            let turn = Turn::of(&first, &second, &ralpha);
            for i in 0..16 {
                let phi = -3.0 + 0.4 * i as f64;
                let m = crate::geometry::rot(&first.uf, phi) * ralpha;
                let z = m.inverse() * second.uf.into_inner();
                let (a, b, c) = turn_coefficients(&first.um, &second.um.into_inner(), &z);
                let (a2, b2, c2) = turn.at(phi);
                assert!((a - a2).abs() + (b - b2).abs() + (c - c2).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn a_two_angle_family_lies_on_its_own_side_and_its_sibling_on_the_other() {
        use rand::{Rng, SeedableRng};
        let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut families = 0;
        for _ in 0..200 {
            let x = Rotation3::new(Vector3::new(
                g.gen_range(-3.0..3.0),
                g.gen_range(-1.0..1.0),
                0.4,
            ));
            let (u1, u2) = (unit(&mut g), unit(&mut g));
            let (v1, v2) = (unit(&mut g), unit(&mut g));
            let angle = |u: &Dir, v: &Dir| angle_between(&(x * u.into_inner()), v);
            let cs = [
                tag(Rotational::new(u1, v1, angle(&u1, &v1))),
                tag(Rotational::new(u2, v2, angle(&u2, &v2))),
            ];
            let s = synthesize(&cs);
            let two: Vec<_> = s
                .candidates
                .iter()
                .filter_map(|c| match &c.family {
                    RotFamily::TwoAngle(t) => Some(t.clone()),
                    _ => None,
                })
                .collect();
            let [a, b] = &two[..] else { continue };
            families += 1;
            for (own, sibling) in [(a, b), (b, a)] {
                let fam = RotFamily::TwoAngle(own.clone());
                for i in 0..64 {
                    let phi = -3.1 + 0.097 * i as f64;
                    let Some(r) = fam.instance(&[phi]) else {
                        continue;
                    };
                    assert!(own.sibling_side(&r) <= 1e-12, "{}", own.sibling_side(&r));
                    assert!(sibling.sibling_side(&r) >= -1e-12);
                }
            }
        }
        assert!(families > 150, "{families}");
    }

    #[test]
    fn a_constraint_the_family_does_not_need_names_only_its_own_sources() {
        // R z = z (input 0), then an angle derived from inputs 0 and 1 that
        // the axis family holds throughout: only input 1 is redundant;
        // input 0 built the family.
        let z = Vector3::z_axis();
        let a = 0.4f64;
        let v = Unit::new_normalize(Vector3::new(a.sin(), 0.0, a.cos()));
        let cs = [
            tag(Rotational::new(z, z, 0.0)),
            Tagged {
                c: Rotational::new(z, v, a),
                src: Sources::one(0).union(&Sources::one(1)),
            },
        ];
        let s = synthesize(&cs);
        let [c] = &s.candidates[..] else {
            panic!("{s:?}")
        };
        assert!(matches!(c.family, RotFamily::Axis { .. }), "{:?}", c.family);
        assert_eq!(c.redundant, vec![1]);
    }
}

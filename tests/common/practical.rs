//! The configurations fixture and assembly engineers build, each from a
//! sampled pose X* (so it is satisfiable by construction): point contacts,
//! pins, axes, faces and stops. Each returns the problem and X*.

use super::{perp_to, pose, unit, vec3, Rng8};
use nalgebra::{Isometry3, Point3, Vector3};
use pmf::{Constraint, Element, Line, Plane, Problem, Relation, Sense};
use rand::Rng;

/// A practical configuration: its name and its generator.
pub type Config = (&'static str, fn(&mut Rng8) -> (Problem, Isometry3<f64>));

/// Every practical configuration.
pub fn configurations() -> Vec<Config> {
    vec![
        (
            "tetrahedron 3-2-1 (point on point, on line, on plane)",
            tetra_321,
        ),
        (
            "two pins in two holes (point on point, point on line)",
            two_pins,
        ),
        (
            "pin and a point on a face (point on point, point on plane)",
            pin_and_face,
        ),
        (
            "six points on three planes (3-2-1 point contacts)",
            six_points_321,
        ),
        (
            "trilateration of one point (three point distances)",
            trilateration_one_point,
        ),
        (
            "three-point registration (three point coincidences)",
            three_point_registration,
        ),
        ("pinned point and two distances", pinned_trilateration),
        (
            "trilateration 3-2-1 (distances: three to one point, two to another, one to a third)",
            trilateration_321,
        ),
        ("pin and two points on two faces", pin_and_two_faces),
        (
            "look-at (line through a point, a distance, a plane parallel to a line)",
            look_at,
        ),
        ("peg in hole (axis on axis, face on face)", peg_in_hole),
        (
            "box in a corner (three faces on three faces)",
            box_in_corner,
        ),
        (
            "face on table with stops (face, two points on a wall, one on another)",
            face_with_stops,
        ),
        ("point on point, line in plane", point_and_line_in_plane),
        (
            "two points on one line, a point on a plane",
            two_points_on_line_and_plane,
        ),
        (
            "hinge and stop (axis on axis, point on plane)",
            hinge_and_stop,
        ),
        ("pin in slot (point on line, face on face)", pin_in_slot),
        (
            "tip at a reach and a clearance, attitude held (axis and face parallel, distances to a point and a line)",
            reach_and_clearance_held,
        ),
        (
            "tip at a reach and a clearance, axis held parallel (distances to a point and a line)",
            reach_and_clearance_about_axis,
        ),
    ]
}

/// Builds a problem by adding constraints one by one.
struct Builder {
    x: Isometry3<f64>,
    pb: Problem,
}

impl Builder {
    fn new(r: &mut Rng8) -> Self {
        Builder {
            x: pose(r),
            pb: Problem::default(),
        }
    }

    /// A mobile element; returns its index.
    fn mobile(&mut self, e: Element) -> usize {
        self.pb.mobile.push(e);
        self.pb.mobile.len() - 1
    }

    /// A random mobile point (mobile frame, within 1 m).
    fn point(&mut self, r: &mut Rng8) -> usize {
        self.mobile(Element::Point(Point3::from(vec3(r, 1.0))))
    }

    /// Mobile element `m` in the world at X*.
    fn world(&self, m: usize) -> Element {
        self.pb.mobile[m].transformed(&self.x)
    }

    fn world_point(&self, m: usize) -> Point3<f64> {
        match self.world(m) {
            Element::Point(p) => p,
            Element::Line(l) => l.point,
            Element::Plane(p) => p.point,
        }
    }

    /// Adds constraint `rel` between mobile `m` and fixed element `f`.
    fn add(&mut self, rel: Relation, m: usize, f: Element, value: f64) -> usize {
        self.pb.fixed.push(f);
        let c = Constraint::new(rel, m, self.pb.fixed.len() - 1, value);
        self.pb.constraints.push(c);
        self.pb.constraints.len() - 1
    }

    fn sense(&mut self, c: usize, s: Sense) {
        self.pb.constraints[c].sense = s;
    }

    /// Mobile point `m` on a fixed point (where it is at X*).
    fn on_point(&mut self, m: usize) {
        let p = self.world_point(m);
        self.add(Relation::Coincident, m, Element::Point(p), 0.0);
    }

    /// Mobile point `m` on a random fixed line through it at X*.
    fn on_line(&mut self, r: &mut Rng8, m: usize) {
        let p = self.world_point(m);
        let d = unit(r);
        let l = Line::new(p + d * r.gen_range(-0.5..0.5), d).unwrap();
        self.add(Relation::Coincident, m, Element::Line(l), 0.0);
    }

    /// Mobile point `m` on fixed plane `pl` (which holds it at X*).
    fn on_plane(&mut self, m: usize, pl: Plane) {
        self.add(Relation::Coincident, m, Element::Plane(pl), 0.0);
    }

    /// Mobile point `m` at its X* distance from a random fixed point.
    fn distance_to_point(&mut self, r: &mut Rng8, m: usize) {
        let p = self.world_point(m);
        let f = Point3::from(vec3(r, 1.0));
        self.add(Relation::Distance, m, Element::Point(f), (p - f).norm());
    }

    /// Mobile point `m` at its X* distance from a random fixed line.
    fn distance_to_line(&mut self, r: &mut Rng8, m: usize) {
        let p = self.world_point(m);
        let l = Line::new(Point3::from(vec3(r, 1.0)), unit(r)).unwrap();
        let w = p - l.point;
        let off = w - l.dir.into_inner() * w.dot(&l.dir);
        self.add(Relation::Distance, m, Element::Line(l), off.norm());
    }

    fn done(self) -> (Problem, Isometry3<f64>) {
        (self.pb, self.x)
    }
}

/// A fixed plane through the world position of mobile point `m`, with
/// normal `n`.
fn plane_through(b: &Builder, m: usize, n: Vector3<f64>) -> Plane {
    Plane::new(b.world_point(m), n).unwrap()
}

fn tetra_321(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let (p, q, s) = (b.point(r), b.point(r), b.point(r));
    b.on_point(p);
    b.on_line(r, q);
    let pl = plane_through(&b, s, unit(r));
    b.on_plane(s, pl);
    b.done()
}

fn two_pins(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let (p, q) = (b.point(r), b.point(r));
    b.on_point(p);
    b.on_line(r, q);
    b.done()
}

fn pin_and_face(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let (p, q) = (b.point(r), b.point(r));
    b.on_point(p);
    let pl = plane_through(&b, q, unit(r));
    b.on_plane(q, pl);
    b.done()
}

fn six_points_321(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let pts: Vec<usize> = (0..6).map(|_| b.point(r)).collect();
    let w: Vec<Point3<f64>> = pts.iter().map(|&m| b.world_point(m)).collect();
    // Primary plane through the first three points, secondary through the
    // next two and perpendicular to it, tertiary through the last one and
    // perpendicular to both.
    let na = (w[1] - w[0]).cross(&(w[2] - w[0])).normalize();
    let nb = (w[4] - w[3]).cross(&na).normalize();
    let nc = na.cross(&nb);
    for (i, n) in [(0, na), (1, na), (2, na), (3, nb), (4, nb), (5, nc)] {
        let pl = Plane::new(
            w[if i < 3 {
                0
            } else if i < 5 {
                3
            } else {
                5
            }],
            n,
        )
        .unwrap();
        b.on_plane(pts[i], pl);
    }
    b.done()
}

fn trilateration_one_point(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let p = b.point(r);
    for _ in 0..3 {
        b.distance_to_point(r, p);
    }
    b.done()
}

fn three_point_registration(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    for _ in 0..3 {
        let p = b.point(r);
        b.on_point(p);
    }
    b.done()
}

fn pinned_trilateration(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let (p, q, s) = (b.point(r), b.point(r), b.point(r));
    b.on_point(p);
    b.distance_to_point(r, q);
    b.distance_to_point(r, s);
    b.done()
}

fn look_at(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let sight = b.mobile(Element::Line(
        Line::new(Point3::from(vec3(r, 0.5)), unit(r)).unwrap(),
    ));
    let Element::Line(lw) = b.world(sight) else {
        unreachable!()
    };
    let target = lw.point + lw.dir.into_inner() * r.gen_range(0.5..2.0);
    b.add(Relation::Coincident, sight, Element::Point(target), 0.0);
    let p = b.point(r);
    b.distance_to_point(r, p);
    let face = b.mobile(Element::Plane(
        Plane::new(Point3::from(vec3(r, 0.5)), unit(r)).unwrap(),
    ));
    let Element::Plane(fw) = b.world(face) else {
        unreachable!()
    };
    let along = perp_to(r, &fw.normal);
    let l = Line::new(Point3::from(vec3(r, 1.0)), along).unwrap();
    b.add(Relation::Parallel, face, Element::Line(l), 0.0);
    b.done()
}

/// A mobile axis and a mobile face perpendicular to it (a peg and its
/// shoulder), placed at X*.
fn axis_and_face(b: &mut Builder, r: &mut Rng8) -> (usize, usize) {
    let o = Point3::from(vec3(r, 0.5));
    let d = unit(r);
    let axis = b.mobile(Element::Line(Line::new(o, d).unwrap()));
    let face = b.mobile(Element::Plane(Plane::new(o + d * 0.1, d).unwrap()));
    (axis, face)
}

fn peg_in_hole(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let (axis, face) = axis_and_face(&mut b, r);
    let (Element::Line(aw), Element::Plane(fw)) = (b.world(axis), b.world(face)) else {
        unreachable!()
    };
    let hole = Line::new(aw.point + aw.dir.into_inner() * 0.3, aw.dir.into_inner()).unwrap();
    let c = b.add(Relation::Coincident, axis, Element::Line(hole), 0.0);
    b.sense(c, Sense::Aligned);
    let top = Plane::new(
        fw.point + perp_to(r, &fw.normal) * 0.2,
        -fw.normal.into_inner(),
    )
    .unwrap();
    b.add(Relation::Coincident, face, Element::Plane(top), 0.0);
    b.done()
}

/// Three mutually perpendicular mobile faces through one corner.
fn corner(b: &mut Builder, r: &mut Rng8) -> [usize; 3] {
    let o = Point3::from(vec3(r, 0.5));
    let e1 = unit(r);
    let e2 = perp_to(r, &e1);
    let e3 = e1.cross(&e2);
    [e1, e2, e3].map(|n| b.mobile(Element::Plane(Plane::new(o, n).unwrap())))
}

/// Fixed plane on mobile face `m` at X*, facing it (normal opposed), moved
/// within the plane.
fn facing(b: &Builder, r: &mut Rng8, m: usize) -> Plane {
    let Element::Plane(w) = b.world(m) else {
        unreachable!()
    };
    let shift = perp_to(r, &w.normal) * r.gen_range(-0.5..0.5);
    Plane::new(w.point + shift, -w.normal.into_inner()).unwrap()
}

fn box_in_corner(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    for m in corner(&mut b, r) {
        let f = facing(&b, r, m);
        let c = b.add(Relation::Coincident, m, Element::Plane(f), 0.0);
        b.sense(c, Sense::Opposed);
    }
    b.done()
}

fn face_with_stops(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let bottom = b.mobile(Element::Plane(
        Plane::new(Point3::from(vec3(r, 0.5)), unit(r)).unwrap(),
    ));
    let table = facing(&b, r, bottom);
    b.add(Relation::Coincident, bottom, Element::Plane(table), 0.0);
    // Two stops on a wall perpendicular to the table, one on a third wall.
    let (p, q, s) = (b.point(r), b.point(r), b.point(r));
    let (wp, wq, ws) = (b.world_point(p), b.world_point(q), b.world_point(s));
    let nt = table.normal.into_inner();
    let along = wq - wp;
    let n_wall = (along - nt * along.dot(&nt)).cross(&nt).normalize();
    b.on_plane(p, Plane::new(wp, n_wall).unwrap());
    b.on_plane(q, Plane::new(wp, n_wall).unwrap());
    b.on_plane(s, Plane::new(ws, nt.cross(&n_wall)).unwrap());
    b.done()
}

fn point_and_line_in_plane(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let p = b.point(r);
    b.on_point(p);
    let edge = b.mobile(Element::Line(
        Line::new(Point3::from(vec3(r, 0.5)), unit(r)).unwrap(),
    ));
    let Element::Line(ew) = b.world(edge) else {
        unreachable!()
    };
    let pl = Plane::new(ew.point, perp_to(r, &ew.dir)).unwrap();
    b.add(Relation::Coincident, edge, Element::Plane(pl), 0.0);
    b.done()
}

fn two_points_on_line_and_plane(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let (p, q, s) = (b.point(r), b.point(r), b.point(r));
    let (wp, wq) = (b.world_point(p), b.world_point(q));
    let l = Line::new(wp, wq - wp).unwrap();
    b.add(Relation::Coincident, p, Element::Line(l), 0.0);
    b.add(Relation::Coincident, q, Element::Line(l), 0.0);
    let pl = plane_through(&b, s, unit(r));
    b.on_plane(s, pl);
    b.done()
}

fn hinge_and_stop(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let axis = b.mobile(Element::Line(
        Line::new(Point3::from(vec3(r, 0.5)), unit(r)).unwrap(),
    ));
    let Element::Line(aw) = b.world(axis) else {
        unreachable!()
    };
    let hinge = Line::new(aw.point + aw.dir.into_inner() * 0.2, aw.dir.into_inner()).unwrap();
    b.add(Relation::Coincident, axis, Element::Line(hinge), 0.0);
    let p = b.point(r);
    let pl = plane_through(&b, p, unit(r));
    b.on_plane(p, pl);
    b.done()
}

fn pin_in_slot(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let face = b.mobile(Element::Plane(
        Plane::new(Point3::from(vec3(r, 0.5)), unit(r)).unwrap(),
    ));
    let f = facing(&b, r, face);
    b.add(Relation::Coincident, face, Element::Plane(f), 0.0);
    let p = b.point(r);
    let wp = b.world_point(p);
    let slot = Line::new(wp, perp_to(r, &f.normal)).unwrap();
    b.add(Relation::Coincident, p, Element::Line(slot), 0.0);
    b.done()
}

fn trilateration_321(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let (p, q, s) = (b.point(r), b.point(r), b.point(r));
    for (m, n) in [(p, 3), (q, 2), (s, 1)] {
        for _ in 0..n {
            b.distance_to_point(r, m);
        }
    }
    b.done()
}

fn pin_and_two_faces(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    let (p, q, s) = (b.point(r), b.point(r), b.point(r));
    b.on_point(p);
    let pl = plane_through(&b, q, unit(r));
    b.on_plane(q, pl);
    let pl = plane_through(&b, s, unit(r));
    b.on_plane(s, pl);
    b.done()
}

/// A tool's axis held parallel to a fixed axis (sense either), its tip at
/// its X* distances from a fixed point and from a fixed line: the tip's
/// sphere and cylinder meet in a space curve.
fn reach_and_clearance(b: &mut Builder, r: &mut Rng8) -> usize {
    let o = Point3::from(vec3(r, 0.5));
    let axis = b.mobile(Element::Line(Line::new(o, unit(r)).unwrap()));
    let Element::Line(aw) = b.world(axis) else {
        unreachable!()
    };
    let guide = Line::new(Point3::from(vec3(r, 1.0)), aw.dir.into_inner()).unwrap();
    b.add(Relation::Parallel, axis, Element::Line(guide), 0.0);
    let tip = b.point(r);
    b.distance_to_point(r, tip);
    b.distance_to_line(r, tip);
    tip
}

/// [`reach_and_clearance`] with a face of the tool parallel to a fixed
/// face as well: the attitude is held (up to the senses), 1 DOF a branch.
fn reach_and_clearance_held(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    reach_and_clearance(&mut b, r);
    let face = b.mobile(Element::Plane(
        Plane::new(Point3::from(vec3(r, 0.5)), unit(r)).unwrap(),
    ));
    let Element::Plane(fw) = b.world(face) else {
        unreachable!()
    };
    let datum = Plane::new(Point3::from(vec3(r, 1.0)), fw.normal.into_inner()).unwrap();
    b.add(Relation::Parallel, face, Element::Plane(datum), 0.0);
    b.done()
}

/// [`reach_and_clearance`] alone: the tool turns about its axis, 2 DOF.
fn reach_and_clearance_about_axis(r: &mut Rng8) -> (Problem, Isometry3<f64>) {
    let mut b = Builder::new(r);
    reach_and_clearance(&mut b, r);
    b.done()
}

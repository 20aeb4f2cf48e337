//! `visualization_msgs/MarkerArray` of the active subspace: the
//! translational locus of the mobile frame origin at the target's rotation,
//! the fixed elements, and the target pose.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

use super::convert::{point_to_wire, pose_to_wire};
use super::wire::{ColorRGBA, Header, Marker, MarkerArray, Point, Vector3 as WVec};
use pmf::geometry::Element;
use pmf::solution::Solution;
use pmf::translation::Piece;

const ARROW: i32 = 0;
const CUBE: i32 = 1;
const SPHERE: i32 = 2;
const CYLINDER: i32 = 3;
const LINE_STRIP: i32 = 4;
const LINE_LIST: i32 = 5;
const SPHERE_LIST: i32 = 7;
const TEXT: i32 = 9;
const DELETEALL: i32 = 3;

fn p(v: &Vector3<f64>) -> Point {
    point_to_wire(v)
}

fn color(r: f32, g: f32, b: f32, a: f32) -> ColorRGBA {
    ColorRGBA { r, g, b, a }
}

fn facing(n: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), n)
        .unwrap_or_else(|| UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0))
}

fn marker(
    header: &Header,
    ns: &str,
    id: i32,
    kind: i32,
    pose: Isometry3<f64>,
    scale: [f64; 3],
    c: ColorRGBA,
) -> Marker {
    Marker {
        header: header.clone(),
        ns: ns.into(),
        id,
        r#type: kind,
        action: 0,
        pose: pose_to_wire(&pose),
        scale: WVec {
            x: scale[0],
            y: scale[1],
            z: scale[2],
        },
        color: c,
        ..Default::default()
    }
}

fn at(t: Vector3<f64>, q: UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(t.into(), q)
}

/// The markers for `subspace` (with the target pose, if any) and the fixed
/// elements. Sizes in metres.
pub fn subspace_markers(
    header: &Header,
    subspace: Option<&Solution>,
    target: Option<&Isometry3<f64>>,
    fixed: &[Element],
) -> MarkerArray {
    let mut m = vec![Marker {
        header: header.clone(),
        action: DELETEALL,
        ..Default::default()
    }];
    if let Some(s) = subspace {
        let rot = target
            .map(|t| t.rotation)
            .unwrap_or(s.representative.rotation);
        if let Some(piece) = s.piece_at(&rot.to_rotation_matrix()) {
            m.extend(piece_marker(header, &piece));
        }
        let mut text = marker(
            header,
            "locus",
            1,
            TEXT,
            at(
                s.representative.translation.vector + Vector3::z() * 0.1,
                UnitQuaternion::identity(),
            ),
            [0.0, 0.0, 0.05],
            color(1.0, 1.0, 1.0, 1.0),
        );
        text.text = format!("{} DOF: {}", s.dof(), s.locus_kind);
        m.push(text);
    }
    if let Some(t) = target {
        m.push(target_marker(header, t));
    }
    fixed_markers(header, fixed, &mut m);
    MarkerArray { markers: m }
}

/// The translational piece of the mobile frame origin (none for a free
/// translation).
fn piece_marker(header: &Header, piece: &Piece) -> Option<Marker> {
    let c = color(0.1, 0.8, 0.3, 0.5);
    let q = UnitQuaternion::identity();
    let strip = |points: Vec<Point>| {
        let mut k = marker(
            header,
            "locus",
            0,
            LINE_STRIP,
            Isometry3::identity(),
            [0.005, 0.0, 0.0],
            c.clone(),
        );
        k.points = points;
        k
    };
    Some(match *piece {
        Piece::Plane { o, e1, e2 } => marker(
            header,
            "locus",
            0,
            CUBE,
            at(o, facing(&e1.cross(&e2))),
            [2.0, 2.0, 0.002],
            c.clone(),
        ),
        Piece::Line { o, d } => strip(vec![p(&(o - d)), p(&(o + d))]),
        Piece::Point(t) => marker(header, "locus", 0, SPHERE, at(t, q), [0.02; 3], c.clone()),
        Piece::Sphere { c: centre, r } => marker(
            header,
            "locus",
            0,
            SPHERE,
            at(centre, q),
            [2.0 * r; 3],
            c.clone(),
        ),
        Piece::Cylinder { a, d, r, .. } => marker(
            header,
            "locus",
            0,
            CYLINDER,
            at(a, facing(&d)),
            [2.0 * r, 2.0 * r, 2.0],
            c.clone(),
        ),
        Piece::Circle { .. } | Piece::Ellipse { .. } | Piece::Curve(_) => strip(
            (0..=CURVE_SEGMENTS)
                .map(|i| p(&piece.at(&[std::f64::consts::TAU * i as f64 / CURVE_SEGMENTS as f64])))
                .collect(),
        ),
        Piece::Free => return None,
    })
}

/// Segments of the polyline that draws a circle, an ellipse or a curve.
const CURVE_SEGMENTS: usize = 64;

/// The target's tool z axis as an arrow.
fn target_marker(header: &Header, t: &Isometry3<f64>) -> Marker {
    let z = t.rotation * Vector3::z();
    let along_z =
        facing(&z) * UnitQuaternion::from_euler_angles(0.0, -std::f64::consts::FRAC_PI_2, 0.0);
    marker(
        header,
        "target",
        0,
        ARROW,
        at(t.translation.vector, along_z),
        [0.15, 0.01, 0.01],
        color(1.0, 0.5, 0.0, 1.0),
    )
}

/// The fixed elements: points as a sphere list, lines as a line list,
/// planes as thin squares.
fn fixed_markers(header: &Header, fixed: &[Element], m: &mut Vec<Marker>) {
    let blue = color(0.2, 0.4, 1.0, 1.0);
    let id = Isometry3::identity();
    let mut points = marker(header, "fixed", 0, SPHERE_LIST, id, [0.02; 3], blue.clone());
    let mut lines = marker(header, "fixed", 1, LINE_LIST, id, [0.004, 0.0, 0.0], blue);
    let mut k = 2;
    for e in fixed {
        match e {
            Element::Point(x) => points.points.push(p(&x.coords)),
            Element::Line(l) => {
                let d = l.dir.into_inner();
                lines.points.push(p(&(l.point.coords - d)));
                lines.points.push(p(&(l.point.coords + d)));
            }
            Element::Plane(pl) => {
                let c = Point3::from(pl.point.coords);
                let pose = at(c.coords, facing(&pl.normal));
                m.push(marker(
                    header,
                    "fixed",
                    k,
                    CUBE,
                    pose,
                    [1.0, 1.0, 0.002],
                    color(0.2, 0.4, 1.0, 0.3),
                ));
                k += 1;
            }
        }
    }
    if !points.points.is_empty() {
        m.push(points);
    }
    if !lines.points.is_empty() {
        m.push(lines);
    }
}

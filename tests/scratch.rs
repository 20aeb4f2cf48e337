use nalgebra::{Rotation3, Unit, Vector3};
use pmf::fundamental::{Rotational, Sources, Tagged};
use pmf::rotation::*;
#[test]
fn scratch() {
    let u1 = Unit::new_normalize(Vector3::new(0.8228, -0.1942, -0.5341));
    let v1 = Unit::new_normalize(Vector3::new(-0.0241, -0.3518, 0.9357));
    let u2 = Unit::new_normalize(Vector3::new(0.5927, 0.5180, 0.6167));
    let rs = Rotation3::new(Vector3::new(0.3, -1.2, 0.8));
    let a1 = (rs * u1.into_inner()).angle(&v1);
    let w = rs * u2.into_inner();
    let v2 = Unit::new_normalize(w.cross(&Vector3::new(0.1, 0.2, 0.9)));
    let cs = [Tagged{c: Rotational::new(u1, v1, a1), src: Sources::one(0)}, Tagged{c: Rotational::new(u2, v2, std::f64::consts::FRAC_PI_2), src: Sources::one(1)}];
    let s = synthesize(&cs);
    for c in &s.candidates {
        let p = c.family.project(&rs, None).unwrap();
        println!("{} err {}", c.family.describe(), (p.1.matrix() - rs.matrix()).norm());
        for i in 0..32 { let phi = -3.14159 + i as f64 * 0.196; if let Some(r) = c.family.instance(&[phi]) { print!("{:.3} ", (r.inverse()*rs).matrix().trace()); } else { print!("None "); } }
        println!();
    }
}

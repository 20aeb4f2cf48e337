//! `project()` must not allocate: it runs inside the 1 kHz guidance loop.
//! Counted with a global allocator wrapper (this test binary only).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use pmf::solver::solve;
use pmf::task::Task;

/// The allocation counter is global: the tests take turns.
static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn project_does_not_allocate() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    for name in ["painting.yaml", "assembly_a.yaml", "thirty_two.yaml"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("config/tasks")
            .join(name);
        let p = Task::load(&path).unwrap().compile(name).unwrap().problem;
        let rep = solve(&p).unwrap();
        let master = Isometry3::from_parts(
            Translation3::new(0.55, 0.3, -0.4),
            UnitQuaternion::from_euler_angles(0.3, 1.2, -0.2),
        );
        for s in &rep.solutions {
            let before = ALLOCS.load(Ordering::SeqCst);
            let out = s.project(&master, None);
            let after = ALLOCS.load(Ordering::SeqCst);
            assert!(out.is_some());
            assert_eq!(after - before, 0, "{name}: project allocated");
        }
    }
}

/// The same on a numeric subspace (a local chart), near its representative
/// where guidance works.
#[test]
fn project_on_a_numeric_subspace_does_not_allocate() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/tasks/two_rails_reach.yaml");
    let p = Task::load(&path).unwrap().compile("rails").unwrap().problem;
    let rep = solve(&p).unwrap();
    let s = &rep.solutions[0];
    assert_eq!(s.method(), "numeric");
    let master = Translation3::new(0.02, -0.01, 0.01) * s.representative;
    let before = ALLOCS.load(Ordering::SeqCst);
    let out = s.project(&master, None);
    let after = ALLOCS.load(Ordering::SeqCst);
    assert!(out.is_some());
    assert_eq!(after - before, 0, "project on a chart allocated");
}

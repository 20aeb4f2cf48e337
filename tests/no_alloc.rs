//! `project()` must not allocate: it runs inside the 1 kHz guidance loop.
//! Counted with a global allocator wrapper (this test binary only), on
//! the measuring test's thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Only the measuring test's own thread counts: the harness's main
    /// thread allocates while it reports other tests.
    static COUNTED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if COUNTED.with(|c| c.get()) {
            ALLOCS.fetch_add(1, Ordering::SeqCst);
        }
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

/// Counts this thread's allocations while it lives: dropped at the end of
/// the test (before its lock on the counter), so the harness's work on
/// the same thread after the test (sending its result) is not counted
/// against a test that runs next.
struct CountHere;

fn count_here() -> CountHere {
    COUNTED.with(|c| c.set(true));
    CountHere
}

impl Drop for CountHere {
    fn drop(&mut self) {
        COUNTED.with(|c| c.set(false));
    }
}

#[test]
fn project_does_not_allocate() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let _counting = count_here();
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
    let _counting = count_here();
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

/// A whole guidance scenario through `step()` does not allocate once its
/// memory exists: the master outrunning the motion limits (the limited
/// target path), a re-solve joined and one disconnected, the clutch, the
/// two-angle family's folds.
#[test]
fn guidance_step_does_not_allocate() {
    use pmf::guidance::{step, GuidanceParams, Input, Memory};
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let _counting = count_here();
    let load = |name: &str, dx: f64| {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("config/tasks")
            .join(name);
        let mut task = Task::load(&path).unwrap();
        for o in &mut task.fixed {
            o.pose.position[0] += dx;
        }
        let p = task.compile(name).unwrap().problem;
        solve(&p).unwrap().solutions.remove(0)
    };
    let two = {
        let fold = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("config/tasks/two_angle_fold.yaml");
        let p = Task::load(&fold).unwrap().compile("t").unwrap().problem;
        solve(&p).unwrap().solutions.remove(0)
    };
    let subspaces = [
        load("painting.yaml", 0.0),
        load("painting.yaml", 0.01),
        load("painting.yaml", 0.05),
        two,
    ];
    let gp = GuidanceParams::default();
    let mut mem = Memory::default();
    let mut t: f64 = 0.0;
    let mut allocated = 0;
    for (k, s) in subspaces.iter().enumerate() {
        if k > 0 {
            mem.engage();
        }
        for i in 0..1500 {
            t += 1e-3;
            let a = 3.0 * t;
            let master = Isometry3::from_parts(
                Translation3::new(0.78, 0.1 + 0.1 * a.cos(), 0.2 + 0.1 * a.sin()),
                UnitQuaternion::from_euler_angles(0.3 * a.sin(), 1.5, 2.0 * a),
            );
            let input = Input {
                master: Some(&master),
                age: 0.0,
                subspace: Some(s),
                incompatible: false,
                enabled: true,
                present: !(700..800).contains(&i),
                dt: 1e-3,
                sample_time: t,
                advance: true,
            };
            let before = ALLOCS.load(Ordering::SeqCst);
            let out = step(&input, &gp, &mut mem);
            allocated += ALLOCS.load(Ordering::SeqCst) - before;
            assert!(out.target.is_some());
        }
    }
    assert_eq!(allocated, 0, "step allocated");
}

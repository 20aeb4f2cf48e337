//! Named tolerances used across the solver.
//!
//! Lengths are in metres and angles in radians. The thresholds that decide
//! geometry ("parallel?", "on the locus?") and that verification uses are
//! here; the numerical ones that belong to a single algorithm (iteration
//! counts, difference steps, sampling densities) are named constants beside
//! it, each with the reason for its value. No algorithm uses a bare literal
//! as a threshold.

/// Two lengths closer than this (metres) are treated as equal; a length below
/// it is treated as zero (coincident points, zero distances).
pub const LINEAR_EPS: f64 = 1e-9;

/// Two directions whose angle is below this (radians) are treated as
/// parallel; an angle within it of π/2 is treated as perpendicular.
pub const ANGULAR_EPS: f64 = 1e-9;

/// Largest residual (metres or radians) a returned pose may have on any input
/// constraint. Solutions are verified against it before they are returned.
pub const RESIDUAL_TOL: f64 = 1e-9;

/// Up to this extent (metres: [`crate::solver::extent`], the largest
/// diagonal of a task's elements) residuals in metres are held to
/// [`RESIDUAL_TOL`] itself; beyond it, to that share of the extent over
/// this length (1e-10 of it): a double carries 1e-16 of a coordinate per
/// rounding, so no absolute bound holds at every scale, and a set scaled
/// by 1e4 then keeps the answers it has at unit scale. Angles are held to
/// [`RESIDUAL_TOL`] radians at every scale.
pub const RESIDUAL_LENGTH: f64 = 10.0;

/// The solver's own verification accepts at most this residual: half of
/// [`RESIDUAL_TOL`], so the promise still holds when the pose is checked by
/// another evaluation of the constraints with its own rounding.
pub const VERIFY_TOL: f64 = 0.5 * RESIDUAL_TOL;

/// Squared norm below which a vector is treated as zero when normalising.
pub const ZERO_NORM_SQ: f64 = 1e-24;

/// Number of samples used to bracket roots of one-variable functions on a
/// full turn (2π) before bisection.
pub const ROOT_SAMPLES: usize = 256;

/// Bisection stops when the bracket is narrower than this (radians).
pub const ROOT_WIDTH: f64 = 1e-14;

/// Threshold (radians or metres) for deciding that a derived condition
/// holds (a redundancy) rather than fails (an incompatibility), where the
/// quantity compared comes out of a closed-form solve and carries its
/// rounding.
pub const CONSISTENCY_EPS: f64 = 1e-8;

/// Most translational constraints one branch may carry (the translational
/// intersection runs on fixed-size storage, without heap allocation).
pub const MAX_BRANCH_TRANSLATIONAL: usize = 16;

/// A divisor (a curvature, a squared slope) below this is treated as zero
/// before dividing by it: the quotient would overflow or be rounding
/// amplified past any use.
pub const UNDERFLOW_GUARD: f64 = 1e-300;

//! PMF ("Positioning Mobile with respect to Fixed"): a geometric constraint
//! solver for the relational positioning of a rigid mobile object, after
//! Rodríguez, Basañez and Celaya, "Robot task specification and execution
//! through relational positioning".
//!
//! The core (this crate's library) never touches ROS. Lengths are metres,
//! angles radians; mobile elements are in the mobile object's frame, fixed
//! elements in the world frame; a solution is the pose of the mobile frame
//! in the world (`p_world = R p_mobile + t`).
#![warn(missing_docs)]

pub mod catalogue;
pub mod combine;
pub mod frames;
pub mod fundamental;
pub mod geometry;
pub mod manifold;
pub mod multi;
pub mod numeric;
pub mod rotation;
pub mod solution;
pub mod solver;
pub mod stamp;
pub mod tol;
pub mod translation;
pub(crate) mod trig;

pub use catalogue::{Constraint, Relation, Sense, Side};
pub use geometry::{Element, ElementKind, Line, Plane};
pub use solution::{Solution, Status};
pub use solver::{solve, solve_with, Problem, SolveError, SolveOptions, SolveReport};
pub mod guidance;
pub mod report;
pub mod sequence;
pub mod session;
pub mod task;

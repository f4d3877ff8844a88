//! Exact solutions and measured data that the tests of slosh compare against.
//!
//! Written independently of the solvers (this crate depends on nothing of the project):
//! each reference problem is a struct holding its set-up, the *problem*, with methods that
//! give its exact answer, the *solution* (where none is known in closed form, an
//! independent numerical one that says how close a solver must come). A test builds the
//! problem, gives the same numbers to the solver under test, and compares. See the README
//! for which test uses which.

pub mod channel;
pub mod dam_break;
pub mod empty_tank;
pub mod experiments;
pub mod sloshing;
pub mod tank;

/// Standard gravity as the SPEC's cases use it [m/s^2].
pub const G: f64 = 9.81;

//! The double pendulum's dynamics, eqs (1)–(4), under their older path: every item is
//! re-exported from [`crate::model::double`] (the equations of motion, with their
//! derivation) and [`crate::model`] (the parameters and loads, the trigonometry), so that
//! `dpcrane_core::dynamics::…` keeps working.

pub(crate) use crate::model::double::Solver;
pub use crate::model::double::{
    accelerations, accelerations_loaded, actuator_forces, energy, horizontal_momentum,
    mass_matrix_and_bias, payload_velocity, positions, swing_accelerations,
    swing_accelerations_loaded, swing_residuals,
};
pub use crate::model::trig::sin_cos;
pub(crate) use crate::model::trig::trig;
pub use crate::model::{Loads, Params};

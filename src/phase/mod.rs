//! The phase changes of ch. 4 (evaporation and condensation) on the particle side.
//!
//! - [`adjust`]: dynamic particle adjustment (Sec. 4.4.4, Eq. 4.12): merging small particles
//!   and redistributing mass between unequal ones.

pub mod adjust;

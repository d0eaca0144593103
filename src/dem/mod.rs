//! The discrete element engine: discs, contacts, walls and the explicit time stepper.
//!
//! No I/O happens here. Units are SI throughout (m, kg, s, N, Pa); discs are slabs of the
//! world's thickness `t`, so 2D forces are in newtons for that slab.

pub mod contact;
pub mod error;
pub mod grid;
pub mod measure;
pub mod models;
pub mod particles;
pub mod wall;
pub mod world;

pub use contact::{Contact, Law, NewContactRule};
pub use error::SimError;
pub use models::{BreakMode, Materials, ModelKind};
pub use particles::{fix, Particles};
pub use wall::{Wall, WallShape};
pub use world::{BreakEvent, SimParams, World};

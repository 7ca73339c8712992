//! REST routes, one module per resource. Handlers parse, call the owning module, and map
//! results to JSON; none holds logic of its own.

pub mod assets;
pub mod automata;
pub mod health;
pub mod robot;
pub mod runs;
pub mod scenarios;
pub mod session;
pub mod specs;
pub mod teach;

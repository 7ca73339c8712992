//! The simulated Franka Panda: URDF model, rigid-body dynamics, impedance control.

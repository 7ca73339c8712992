//! The discrete task planner: the paper's Algorithm 1 over a compiled automaton.

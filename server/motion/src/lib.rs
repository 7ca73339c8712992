//! The continuous motion planner: learned nominal DS, CLF-CBF QPs, STL reach, mixing.

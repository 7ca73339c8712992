//! Scenarios and the closed loop (the paper's Fig. 2), clocked in batch or real time.

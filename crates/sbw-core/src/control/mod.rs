//! The three haptic controllers (paper §III): open loop (9), torque control
//! (13) and position control (25), (29). (Work in progress.)

//! Linear analysis of the haptic loops (paper §III, SPEC §5). (Work in progress.)

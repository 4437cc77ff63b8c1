//! What a run in a terminal needs: the progress line and Ctrl-C.

pub(crate) mod interrupt;
pub(crate) mod progress;

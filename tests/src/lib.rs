//! Helpers shared by the end-to-end and verification tests.

//! Numerical studies that test the seed paper's claims in numbers.

// Matrix code indexes rows and columns by name (i, j), as the formulas do.
#![allow(clippy::needless_range_loop)]

pub mod wordlength;

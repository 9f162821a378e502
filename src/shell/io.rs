//! Output (filled in below).

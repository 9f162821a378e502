//! Bubbly vertex model (BVM) shells: curved interfaces on top of the discrete VM shells
//! (issue: BVM). Built in its own modules below.
